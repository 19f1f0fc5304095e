#!/usr/bin/env python3
"""The HTML report of one wave calibration (`rowflow calibrate`).

    python3 calibration_report.py DATA.json OUT.html

DATA.json is what `rowflow calibrate` writes for the report (a Ceres fit of
a boat-wave model's parameters to gridded video wave frames and a boat
track; its top-level required keys are listed in REQUIRED_KEYS and read by
`read_calibration`; JSON null means "not available"). OUT.html is one
self-contained page (see html_report.py) showing:

  - a summary: termination and Ceres' message, iterations, initial and final
    cost, the observations used, the noise standard deviations (sigma) that
    weight the residuals, and the computational cost in forward-run units per
    iteration against its target;
  - the parameter table: true value (when known), start value, estimate,
    standard deviation (or "not identified"), estimate - true in standard
    deviations, bounds and whether the data identify the parameter, with a
    sentence naming the parameters the data do not determine;
  - the correlation matrix of the estimates (a table and a heat map);
  - the singular values of the sigma-weighted Jacobian relative to the
    largest, with their directions, flagging those below the
    identifiability threshold (a table and a log-scale figure);
  - the convergence history: cost (log axis), largest gradient component and
    step norm per iteration;
  - per shown wave frame, observed and modelled wave elevation [mm] on one
    diverging colour scale and the residual observed - modelled [mm] on its
    own, missing pixels grey; a residual table per frame;
  - a histogram of all shown frames' residuals, in units of sigma_waves with
    the standard normal density overlaid (in mm when sigma_waves is unknown);
  - the track fit: surge (or its residual, when the surge's range dwarfs it),
    heave and pitch, observed and modelled, against time, with RMS residuals;
  - repeated calibrations of synthetic data ("draws"): the spread of the
    estimates against the standard deviation the calibration reports;
  - notes and the provenance.

Sections whose data are absent or null are left out (or say so). The page is
written atomically (OUT.html.tmp, then renamed). Exit codes: 0 written; 2 bad
input (usage, unreadable or invalid JSON, a missing required key or a value
of the wrong type or shape; the message names the key path, e.g.
frames[1].observed_m, and nothing is written); 1 anything else (matplotlib
missing, OUT not writable).
"""

import json
import math
import sys
from dataclasses import dataclass, field

if __name__ == "__main__":
    sys.dont_write_bytecode = True
    import report_input
    report_input.ensure_modules("calibration_report", ("matplotlib", "numpy"),
                                ("python3-matplotlib", "python3-numpy"))

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402

import html_report as hr  # noqa: E402
import report_input as ri  # noqa: E402
from report_input import DataError  # noqa: E402

REQUIRED_KEYS = ("title", "termination", "iterations", "initial_cost", "final_cost",
                 "observations", "parameters", "history", "frames")
"""Top-level keys DATA.json must have."""

PROVENANCE_KEYS = ("study_path", "code_version", "command", "generated")
"""Top-level keys of DATA.json saying where its content came from (all optional)."""

OBSERVATION_KEYS = (("waves", "wave observations (pixels of all frames)"),
                    ("track", "track observations"),
                    ("uncovered", "uncovered wave pixels (observed, outside the model)"))
"""Keys of "observations" (all required, integers) and what they count."""

SIGMA_KEYS = (("waves_m", "wave elevation", "m"), ("surge_m", "surge", "m"),
              ("heave_m", "heave", "m"), ("pitch_rad", "pitch", "rad"))
"""Keys of "sigma": the noise standard deviation of each kind of observation, its unit."""

FRAME_KINDS = ("earth_fixed", "boat_fixed")
"""The coordinate frames a wave frame's x, y may be in."""

TRACK_CHANNELS = ("surge_m", "heave_m", "pitch_rad")
"""The track's series: surge [m], heave [m], pitch [rad]."""

SURGE_DWARF_RATIO = 100.0
"""When the surge's range over the track exceeds this many times the largest
|observed - modelled| surge, the track figure shows the surge residual [mm]
instead of the surge itself, whose fit a plot of the whole range would hide."""

DRAW_RATIO_LIMIT = 1.5
"""spread / reported std within [1 / limit, limit] counts as consistent [1]."""

WAVE_COLOURS = "RdBu_r"
MISSING_COLOUR = "0.8"
"""Diverging colour map of wave elevations and residuals; grey of missing pixels."""


# --- reading DATA.json ------------------------------------------------------


@dataclass
class Parameter:
    """A calibrated parameter, all values in `unit`: the estimate and its
    standard deviation (NaN when the data cannot determine it), the true value
    (NaN unless the data are synthetic), the start value and the bounds."""
    name: str
    unit: str
    estimate: float
    std: float
    true: float
    initial: float
    lower: float
    upper: float
    identified: bool

    @property
    def deviation(self):
        """(estimate - true) / std [standard deviations]; NaN unless both are known."""
        if not (math.isfinite(self.true) and math.isfinite(self.std)) or self.std <= 0.0:
            return math.nan
        return (self.estimate - self.true) / self.std


@dataclass
class Iteration:
    """One Ceres iteration: cost [1] (half the sum of squared sigma-weighted
    residuals), largest gradient component and step norm (as Ceres records
    them), elapsed wall time [s]; NaN where not recorded."""
    iteration: int
    cost: float
    gradient_max_norm: float
    step_norm: float
    elapsed_s: float


@dataclass
class Frame:
    """One video wave frame at the estimate: pixel centres x [m] (nx) and y [m]
    (ny), observed and modelled wave elevation [m] as (ny, nx) masked arrays
    (masked: missing pixel, or not covered by the model)."""
    index: int
    time_s: float
    kind: object
    x_m: object
    y_m: object
    observed_m: object
    modelled_m: object

    @property
    def residual_m(self):
        """observed - modelled [m], masked where either is missing."""
        return self.observed_m - self.modelled_m


@dataclass
class Track:
    """The boat track: time [s] and, observed and modelled, surge [m], heave [m]
    and pitch [rad] per sample (NaN where missing)."""
    time_s: object
    observed: dict
    modelled: dict


@dataclass
class Draw:
    """One parameter over repeated calibrations of synthetic data: mean and
    spread (standard deviation) of the estimates, the std the calibration
    reports, spread / reported std [1] and the true value; NaN when not available."""
    name: str
    mean: float
    spread: float
    reported_std: float
    ratio: float
    true: float


@dataclass
class Calibration:
    """Everything the page shows, read from DATA.json."""
    title: str
    termination: str
    message: str
    iterations: int
    initial_cost: float
    final_cost: float
    observations: dict
    sigma: dict
    parameters: list
    history: list
    frames: list
    correlation: object = None
    singular_values: list = field(default_factory=list)
    singular_directions: list = field(default_factory=list)
    threshold: float = math.nan
    track: object = None
    cost: dict = field(default_factory=dict)
    draw_count: object = None
    draws: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    provenance: dict = field(default_factory=dict)


def _numbers(value, path, length=None, length_of=None, unit_of="value"):
    """A JSON array of numbers or nulls as a float numpy array (NaN for null);
    when `length` is given it must have that many entries (`length_of` names
    the key that sets it, which counts `unit_of`s)."""
    items = ri.array(value, path)
    if length is not None and len(items) != length:
        raise DataError(f"'{path}' has {ri.counted(len(items), 'value')}, "
                        f"'{length_of}' has {ri.counted(length, unit_of)}")
    return np.array([ri.number(x, f"{path}[{i}]") for i, x in enumerate(items)], dtype=float)


def _coordinates(value, path):
    """Pixel centres [m]: a non-empty array of finite numbers, strictly monotonic."""
    items = ri.array(value, path)
    if not items:
        raise DataError(f"'{path}' must have at least one value")
    centres = np.array([ri.finite(x, f"{path}[{i}]") for i, x in enumerate(items)])
    steps = np.diff(centres)
    if steps.size and not (np.all(steps > 0.0) or np.all(steps < 0.0)):
        raise DataError(f"'{path}' must be strictly increasing or decreasing")
    return centres


def _grid(value, path, x_path, y_path, nx, ny):
    """A wave field [m]: ny rows (one per y) of nx numbers or nulls, as a
    masked (ny, nx) array, masked where null or NaN."""
    rows = ri.array(value, path)
    if len(rows) != ny:
        raise DataError(f"'{path}' has {ri.counted(len(rows), 'row')}, "
                        f"'{y_path}' has {ri.counted(ny, 'value')} "
                        "(one row per y)")
    field_m = np.full((ny, nx), np.nan)
    for j, row in enumerate(rows):
        row = ri.array(row, f"{path}[{j}]")
        if len(row) != nx:
            raise DataError(f"'{path}[{j}]' has {ri.counted(len(row), 'value')}, "
                            f"'{x_path}' has {ri.counted(nx, 'value')}")
        for i, item in enumerate(row):
            if item is None:
                continue
            if not ri.is_number(item):
                raise DataError(f"'{path}[{j}][{i}]' must be a number or null, "
                                f"not {ri.json_type(item)}")
            field_m[j, i] = item
    return np.ma.masked_invalid(field_m)


def _read_parameter(entry, position):
    """parameters[position]."""
    path = f"parameters[{position}]"
    entry = ri.mapping(entry, path)
    values = {key: ri.number(entry.get(key), f"{path}.{key}")
              for key in ("std", "true", "initial", "lower", "upper")}
    estimate = ri.number(ri.require(entry, "estimate", path), f"{path}.estimate")
    identified = entry.get("identified")
    if identified is None:
        identified = math.isfinite(values["std"])
    elif not isinstance(identified, bool):
        raise DataError(f"'{path}.identified' must be true or false, "
                        f"not {ri.json_type(identified)}")
    return Parameter(name=ri.text(ri.require(entry, "name", path), f"{path}.name"),
                     unit=ri.text(entry.get("unit"), f"{path}.unit"), estimate=estimate,
                     identified=identified, **values)


def _read_observations(value):
    """The "observations" object: its counts by key."""
    value = ri.mapping(value, "observations")
    return {key: ri.integer(ri.require(value, key, "observations"), f"observations.{key}")
            for key, _ in OBSERVATION_KEYS}


def _read_sigma(value):
    """The optional "sigma" object: each key's standard deviation (NaN when not available)."""
    if value is None:
        return {}
    value = ri.mapping(value, "sigma")
    return {key: ri.number(value.get(key), f"sigma.{key}") for key, _, _ in SIGMA_KEYS}


def _read_iteration(entry, position):
    """history[position]."""
    path = f"history[{position}]"
    entry = ri.mapping(entry, path)
    return Iteration(
        iteration=ri.integer(entry.get("iteration", position), f"{path}.iteration"),
        cost=ri.number(ri.require(entry, "cost", path), f"{path}.cost"),
        **{key: ri.number(entry.get(key), f"{path}.{key}")
           for key in ("gradient_max_norm", "step_norm", "elapsed_s")})


def _read_frame(entry, position):
    """frames[position]."""
    path = f"frames[{position}]"
    entry = ri.mapping(entry, path)
    kind = entry.get("frame")
    if kind is not None and kind not in FRAME_KINDS:
        raise DataError(f"'{path}.frame' must be one of {', '.join(FRAME_KINDS)}, "
                        f"not {json.dumps(kind)}")
    x_m = _coordinates(ri.require(entry, "x_m", path), f"{path}.x_m")
    y_m = _coordinates(ri.require(entry, "y_m", path), f"{path}.y_m")
    grids = {key: _grid(ri.require(entry, key, path), f"{path}.{key}", f"{path}.x_m",
                        f"{path}.y_m", len(x_m), len(y_m))
             for key in ("observed_m", "modelled_m")}
    return Frame(index=ri.integer(entry.get("index", position), f"{path}.index"),
                 time_s=ri.number(entry.get("time_s"), f"{path}.time_s"), kind=kind,
                 x_m=x_m, y_m=y_m, **grids)


def _read_track(value):
    """The optional "track" object (None when absent or null)."""
    if value is None:
        return None
    value = ri.mapping(value, "track")
    time_s = _numbers(ri.require(value, "time_s", "track"), "track.time_s")
    series = {}
    for side in ("observed", "modelled"):
        curves = ri.mapping(ri.require(value, side, "track"), f"track.{side}")
        series[side] = {key: _numbers(ri.require(curves, key, f"track.{side}"),
                                      f"track.{side}.{key}", len(time_s), "track.time_s")
                        for key in TRACK_CHANNELS}
    return Track(time_s=time_s, **series)


def _read_correlation(value, count):
    """The optional n x n "correlation" matrix [1] as a float array (NaN for null)."""
    if value is None:
        return None
    rows = ri.array(value, "correlation")
    if len(rows) != count:
        raise DataError(f"'correlation' has {ri.counted(len(rows), 'row')}, "
                        f"'parameters' has {ri.counted(count, 'entry')}")
    return np.array([_numbers(row, f"correlation[{i}]", count, "parameters", "entry")
                     for i, row in enumerate(rows)], dtype=float).reshape(count, count)


def _read_singular(data, count):
    """The optional singular values [1] and their directions (count components each)."""
    values = data.get("singular_values")
    if values is None:
        return [], []
    values = list(_numbers(values, "singular_values"))
    if len(values) > count:
        raise DataError(f"'singular_values' has {ri.counted(len(values), 'value')}, "
                        f"'parameters' has {ri.counted(count, 'entry')}")
    directions = data.get("singular_directions")
    if directions is None:
        return values, []
    directions = ri.array(directions, "singular_directions")
    if len(directions) != len(values):
        raise DataError(f"'singular_directions' has {ri.counted(len(directions), 'entry')}, "
                        f"'singular_values' has {ri.counted(len(values), 'value')}")
    return values, [list(_numbers(d, f"singular_directions[{i}]", count, "parameters", "entry"))
                    for i, d in enumerate(directions)]


def _read_cost(value):
    """The optional "cost" object: forward runs, sweeps, forward-run units, wall time."""
    if value is None:
        return {}
    value = ri.mapping(value, "cost")
    cost = {key: ri.integer(value.get(key), f"cost.{key}", nullable=True)
            for key in ("forward_runs", "tangent_sweeps")}
    cost.update({key: ri.number(value.get(key), f"cost.{key}")
                 for key in ("tangent_sweep_forward_units", "forward_units_per_iteration",
                             "target_forward_units_per_iteration", "wall_time_s")})
    return cost


def _read_draws(value):
    """The optional "draws" object: (count, [Draw])."""
    if value is None:
        return None, []
    value = ri.mapping(value, "draws")
    count = ri.integer(value.get("count"), "draws.count", nullable=True)
    draws = []
    entries = ri.array(ri.require(value, "parameters", "draws"), "draws.parameters")
    for i, entry in enumerate(entries):
        path = f"draws.parameters[{i}]"
        entry = ri.mapping(entry, path)
        draws.append(Draw(name=ri.text(ri.require(entry, "name", path), f"{path}.name"),
                          **{key: ri.number(entry.get(key), f"{path}.{key}")
                             for key in ("mean", "spread", "reported_std", "ratio", "true")}))
    return count, draws


def parse_calibration(data):
    """A Calibration from the parsed DATA.json, or DataError naming what is wrong."""
    data = ri.top_level(data, REQUIRED_KEYS)
    parameters = [_read_parameter(entry, i)
                  for i, entry in enumerate(ri.array(data["parameters"], "parameters"))]
    if not parameters:
        raise DataError("'parameters' must have at least one entry")
    values, directions = _read_singular(data, len(parameters))
    count, draws = _read_draws(data.get("draws"))
    return Calibration(
        title=ri.text(data["title"], "title"),
        termination=ri.text(data["termination"], "termination"),
        message=ri.text(data.get("message"), "message"),
        iterations=ri.integer(data["iterations"], "iterations"),
        initial_cost=ri.number(data["initial_cost"], "initial_cost"),
        final_cost=ri.number(data["final_cost"], "final_cost"),
        observations=_read_observations(data["observations"]),
        sigma=_read_sigma(data.get("sigma")),
        parameters=parameters,
        history=[_read_iteration(entry, i)
                 for i, entry in enumerate(ri.array(data["history"], "history"))],
        frames=[_read_frame(entry, i)
                for i, entry in enumerate(ri.array(data["frames"], "frames"))],
        correlation=_read_correlation(data.get("correlation"), len(parameters)),
        singular_values=values, singular_directions=directions,
        threshold=ri.number(data.get("identifiability_threshold"), "identifiability_threshold"),
        track=_read_track(data.get("track")),
        cost=_read_cost(data.get("cost")),
        draw_count=count, draws=draws,
        notes=ri.notes(data.get("notes")),
        provenance=ri.provenance(data, PROVENANCE_KEYS))


def read_calibration(path):
    """The Calibration in the JSON file at `path`, or DataError."""
    return parse_calibration(ri.load_json(path))


# --- derived quantities -------------------------------------------------------


def _signed(value, digits=3):
    """A signed number ("+0.847"); NaN gives None (shown as MISSING)."""
    return None if not math.isfinite(value) else f"{value:+.{digits}g}"


def _fixed(value, decimals=3):
    """A number to fixed decimals with its sign ("-0.412"); NaN gives None."""
    return None if not math.isfinite(value) else f"{value:+.{decimals}f}"


def _ratio(numerator, denominator):
    """numerator / denominator, NaN unless both are finite and the denominator positive."""
    if not (math.isfinite(numerator) and math.isfinite(denominator)) or denominator <= 0.0:
        return math.nan
    return numerator / denominator


def _rms(values):
    """Root mean square of the finite entries of `values`; NaN when there are none."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(values ** 2))) if values.size else math.nan


def sigma_waves(calibration):
    """sigma of the wave elevation [m] when it is a positive number, else NaN."""
    value = calibration.sigma.get("waves_m", math.nan)
    return value if math.isfinite(value) and value > 0.0 else math.nan


def relative_singular_values(calibration):
    """s / s_max [1] per singular value; NaN when s or s_max is not available."""
    finite = [s for s in calibration.singular_values if math.isfinite(s)]
    largest = max(finite) if finite else math.nan
    return [_ratio(s, largest) for s in calibration.singular_values]


def frame_residuals_m(frames):
    """observed - modelled [m] at every pixel of `frames` where both are present."""
    if not frames:
        return np.zeros(0)
    return np.concatenate([f.residual_m.compressed() for f in frames])


def draw_ratio(draw):
    """spread / reported std [1]: DATA.json's ratio, or computed when it gives none."""
    if math.isfinite(draw.ratio):
        return draw.ratio
    return _ratio(draw.spread, draw.reported_std)


def surge_dwarfs_residual(track):
    """Whether the observed and modelled surge range exceeds SURGE_DWARF_RATIO
    times the largest |observed - modelled| surge (both in m)."""
    observed, modelled = track.observed["surge_m"], track.modelled["surge_m"]
    both = np.concatenate([observed, modelled])
    both = both[np.isfinite(both)]
    residual = np.abs(observed - modelled)
    residual = residual[np.isfinite(residual)]
    if both.size < 2 or residual.size == 0:
        return False
    span = float(both.max() - both.min())
    largest = float(residual.max())
    return span > 0.0 and span > SURGE_DWARF_RATIO * largest


# --- figures ------------------------------------------------------------------


def _positive(xs, values):
    """(x, value) lists of the finite positive values, for log-scale axes."""
    pairs = [(x, v) for x, v in zip(xs, values) if math.isfinite(v) and v > 0.0]
    return [x for x, _ in pairs], [v for _, v in pairs]


def _wave_colours():
    """The diverging colour map, grey where a pixel is missing."""
    return matplotlib.colormaps[WAVE_COLOURS].with_extremes(bad=MISSING_COLOUR)


def correlation_figure(calibration):
    """Figure: the correlation matrix [1] as a heat map from -1 to 1, values written in."""
    names = [p.name for p in calibration.parameters]
    count = len(names)
    size = 2.4 + 0.55 * count
    figure, axes = hr.new_figure(width_in=size + 1.6, height_in=size)
    matrix = np.ma.masked_invalid(calibration.correlation)
    image = axes.imshow(matrix, cmap=_wave_colours(), vmin=-1.0, vmax=1.0)
    if count <= 12:
        for i in range(count):
            for j in range(count):
                value = calibration.correlation[i, j]
                text = f"{value:+.2f}" if math.isfinite(value) else hr.MISSING
                colour = "white" if math.isfinite(value) and abs(value) > 0.6 else "black"
                axes.text(j, i, text, ha="center", va="center", fontsize="small", color=colour)
    axes.set_xticks(range(count), names, rotation=40, ha="right", fontsize="small")
    axes.set_yticks(range(count), names, fontsize="small")
    figure.colorbar(image, ax=axes, label="correlation [1]", shrink=0.85)
    return figure


def singular_values_figure(calibration):
    """Figure: s / s_max per singular value on a log axis with the threshold line."""
    relative = relative_singular_values(calibration)
    threshold = calibration.threshold
    figure, axes = hr.new_figure(width_in=7.0, height_in=3.6)
    positions, shown = _positive(range(1, len(relative) + 1), relative)
    below = [(x, v) for x, v in zip(positions, shown) if math.isfinite(threshold) and v < threshold]
    above = [(x, v) for x, v in zip(positions, shown) if (x, v) not in below]
    if above:
        axes.semilogy(*zip(*above), "o", color="C0", markersize=7, label="identified")
    if below:
        axes.semilogy(*zip(*below), "X", color="C3", markersize=8, label="below threshold")
    if math.isfinite(threshold) and threshold > 0.0:
        axes.axhline(threshold, color="C3", linestyle="--", linewidth=1.0,
                     label=f"threshold {threshold:.3g}")
    axes.set_yscale("log")
    axes.set_xlim(0.5, len(relative) + 0.5)
    axes.set_xticks(range(1, len(relative) + 1))
    axes.set_xlabel("singular value number")
    axes.set_ylabel("s / s_max [1]")
    axes.grid(True, which="both", alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize="small", loc="best")
    return figure


def convergence_figure(calibration):
    """Figure: cost [1] per iteration on a log axis, then (when recorded) the
    largest gradient component and the step norm, also on a log axis."""
    history = calibration.history
    x = [h.iteration for h in history]
    gradients = _positive(x, [h.gradient_max_norm for h in history])
    steps = _positive(x, [h.step_norm for h in history])
    panels = 2 if gradients[1] or steps[1] else 1
    figure, axes = hr.new_figure(panels, 1, height_in=1.0 + 2.6 * panels, sharex=True,
                                 squeeze=False)
    axes = list(axes[:, 0])
    costs = _positive(x, [h.cost for h in history])
    if costs[1]:
        axes[0].semilogy(*costs, "o-", color="C0", markersize=4, linewidth=1.2, label="cost")
    else:
        axes[0].set_yticks([])
    axes[0].set_ylabel("cost \u00bd\u03a3(r/\u03c3)\u00b2 [1]")
    axes[0].set_title("cost" + ("" if costs[1] else " (not positive, not shown)"),
                      fontsize="medium")
    if panels == 2:
        if gradients[1]:
            axes[1].semilogy(*gradients, "s-", color="C2", markersize=3.5, linewidth=1.0,
                             label="largest gradient component")
        if steps[1]:
            axes[1].semilogy(*steps, "^-", color="C1", markersize=3.5, linewidth=1.0,
                             label="step norm")
        axes[1].set_ylabel("norm")
        axes[1].legend(fontsize="small", loc="best")
    hr.finish_panels(axes, "iteration")
    return figure


def _edges(centres):
    """Pixel edges [m] from pixel centres [m]: midpoints, extended by half a pixel at the ends."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2.0 * centres[0] - middle[0]], middle,
                           [2.0 * centres[-1] - middle[-1]]])


def _symmetric_limit(*fields_mm):
    """The largest |value| [mm] over the unmasked pixels of `fields_mm`; 1 mm
    when there are none or all are zero."""
    values = [np.abs(f.compressed()) for f in fields_mm if f.count()]
    largest = max((float(v.max()) for v in values if v.size), default=0.0)
    return largest if largest > 0.0 else 1.0


def frame_title(frame):
    """"frame 12, t = 3.250 s, earth-fixed"."""
    when = f"t = {frame.time_s:.3f} s" if math.isfinite(frame.time_s) else "t = n/a"
    kind = f", {frame.kind.replace('_', '-')}" if frame.kind else ""
    return f"frame {frame.index}, {when}{kind}"


def frame_figure(frame):
    """Figure: observed, modelled (one symmetric scale) and residual (its own)
    wave elevation [mm] side by side, missing pixels grey."""
    x_edges, y_edges = _edges(frame.x_m), _edges(frame.y_m)
    aspect = abs(y_edges[-1] - y_edges[0]) / abs(x_edges[-1] - x_edges[0])
    figure, axes = hr.new_figure(1, 3, width_in=13.0,
                                 height_in=min(max(1.5 + 3.6 * aspect, 2.5), 8.0))
    observed, modelled = 1000.0 * frame.observed_m, 1000.0 * frame.modelled_m
    residual = 1000.0 * frame.residual_m
    wave_limit = _symmetric_limit(observed, modelled)
    residual_limit = _symmetric_limit(residual)
    colours = _wave_colours()
    panels = ((observed, "observed", wave_limit, "wave elevation [mm]"),
              (modelled, "modelled", wave_limit, "wave elevation [mm]"),
              (residual, "residual observed \u2212 modelled", residual_limit, "residual [mm]"))
    for panel, (values, title, limit, label) in zip(axes, panels):
        panel.set_facecolor(MISSING_COLOUR)
        mesh = panel.pcolormesh(x_edges, y_edges, values, cmap=colours, vmin=-limit,
                                vmax=limit, shading="flat")
        panel.set_aspect("equal")
        panel.set_title(title, fontsize="medium")
        panel.set_xlabel(hr.header_label("x", "m"))
        figure.colorbar(mesh, ax=panel, orientation="horizontal", label=label, shrink=0.9)
    axes[0].set_ylabel(hr.header_label("y", "m"))
    figure.suptitle(frame_title(frame))
    return figure


def residual_histogram_figure(residuals_m, sigma_m):
    """Figure: histogram of wave residuals, in units of sigma [1] with the
    standard normal density when sigma_m is known, else in mm. Returns
    (figure, unit text, number of residuals outside the plotted range)."""
    normalized = math.isfinite(sigma_m)
    values = residuals_m / sigma_m if normalized else 1000.0 * residuals_m
    magnitude = float(np.percentile(np.abs(values), 99.5)) if values.size else 0.0
    limit = max(4.0, magnitude) if normalized else (magnitude if magnitude > 0.0 else 1.0)
    bins = int(min(80, max(20, 2.0 * math.sqrt(values.size))))
    figure, axes = hr.new_figure(width_in=7.5, height_in=4.0)
    axes.hist(values, bins=bins, range=(-limit, limit), density=True, color="C0", alpha=0.7,
              label=f"{values.size} pixels")
    if normalized:
        grid = np.linspace(-limit, limit, 401)
        axes.plot(grid, np.exp(-0.5 * grid ** 2) / math.sqrt(2.0 * math.pi), color="C3",
                  linewidth=1.6, label="standard normal")
        axes.set_xlabel("residual / \u03c3_waves [1]")
    else:
        axes.set_xlabel(hr.header_label("residual observed \u2212 modelled", "mm"))
    axes.set_ylabel("probability density [1]" if normalized else "probability density [1/mm]")
    axes.set_xlim(-limit, limit)
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small", loc="best")
    outside = int(np.count_nonzero(np.abs(values) > limit))
    return figure, ("\u03c3_waves" if normalized else "mm"), outside


def track_figure(track):
    """Figure: surge (or its residual [mm]), heave [mm] and pitch [mrad] against
    time [s]: observed as points, modelled as a line. Returns (figure, whether
    the surge panel shows the residual)."""
    residual_surge = surge_dwarfs_residual(track)
    figure, axes = hr.new_figure(3, 1, width_in=8.0, height_in=7.5, sharex=True)
    t = track.time_s
    point = dict(linestyle="none", marker="o", markersize=3, color="C0", label="observed")
    line = dict(color="C1", linewidth=1.5, label="modelled")
    if residual_surge:
        residual = 1000.0 * (track.observed["surge_m"] - track.modelled["surge_m"])
        axes[0].axhline(0.0, **line)
        axes[0].plot(t, residual, **{**point, "label": "observed \u2212 modelled"})
        axes[0].set_ylabel("surge residual [mm]")
    else:
        axes[0].plot(t, track.observed["surge_m"], **point)
        axes[0].plot(t, track.modelled["surge_m"], **line)
        axes[0].set_ylabel(hr.header_label("surge", "m"))
    for panel, key, label, unit in ((axes[1], "heave_m", "heave", "mm"),
                                    (axes[2], "pitch_rad", "pitch", "mrad")):
        panel.plot(t, 1000.0 * track.observed[key], **point)
        panel.plot(t, 1000.0 * track.modelled[key], **line)
        panel.set_ylabel(hr.header_label(label, unit))
    for panel in axes:
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize="small", loc="best")
    axes[-1].set_xlabel(hr.header_label("time", "s"))
    return figure, residual_surge


# --- the page -----------------------------------------------------------------


def _summary(page, calibration):
    """How the calibration ended, what it fitted and what it cost."""
    c = calibration
    identified = sum(1 for p in c.parameters if p.identified)
    page.key_values([
        ("study file", c.provenance.get("study_path")),
        ("termination", c.termination),
        ("message", c.message or None),
        ("iterations", c.iterations),
        ("initial cost \u00bd\u03a3(r/\u03c3)\u00b2 [1]", c.initial_cost),
        ("final cost \u00bd\u03a3(r/\u03c3)\u00b2 [1]", c.final_cost),
        ("final / initial cost [1]", _ratio(c.final_cost, c.initial_cost)),
        ("parameters identified", f"{identified} of {len(c.parameters)}"),
    ] + [(label, c.observations[key]) for key, label in OBSERVATION_KEYS],
        caption="Calibration")
    if c.sigma:
        page.key_values([(f"\u03c3 {label} [{unit}]", c.sigma[key])
                         for key, label, unit in SIGMA_KEYS],
                        caption="Noise standard deviations \u03c3 weighting the residuals")
    if c.cost:
        _cost(page, c.cost)


def _cost(page, cost):
    """The computational cost, in forward runs (one forward unit: the cost of one forward run)."""
    per_iteration = cost["forward_units_per_iteration"]
    target = cost["target_forward_units_per_iteration"]
    share = _ratio(per_iteration, target)
    verdict = (f"{share:.3g} \u00d7 target ({'within' if share <= 1.0 else 'over'} target)"
               if math.isfinite(share) else None)
    page.key_values([
        ("forward runs", cost["forward_runs"]),
        ("tangent sweeps", cost["tangent_sweeps"]),
        ("one tangent sweep [forward units]", cost["tangent_sweep_forward_units"]),
        ("per iteration [forward units]", per_iteration),
        ("target per iteration [forward units]", target),
        ("per iteration against target", verdict),
        ("wall time", hr.format_duration(cost["wall_time_s"])),
    ], caption="Cost (a forward unit is the cost of one forward run)")


def _parameters(page, calibration):
    """The parameter table and which parameters the data do not determine."""
    page.section("Parameters")
    parameters = calibration.parameters
    with_true = any(math.isfinite(p.true) for p in parameters)
    columns = [hr.Column("parameter", numeric=False), hr.Column("unit", numeric=False)]
    columns += [hr.Column("true")] if with_true else []
    columns += [hr.Column("initial"), hr.Column("estimate"), hr.Column("std")]
    columns += [hr.Column("estimate \u2212 true", "std")] if with_true else []
    columns += [hr.Column("lower"), hr.Column("upper"), hr.Column("identified", numeric=False)]
    rows = []
    for p in parameters:
        std = p.std if math.isfinite(p.std) else "not identified"
        row = [p.name, p.unit] + ([p.true] if with_true else [])
        row += [p.initial, p.estimate, std] + ([_signed(p.deviation)] if with_true else [])
        rows.append(row + [p.lower, p.upper, p.identified])
    page.table(columns, rows, caption="Parameters (values in each parameter's unit; std: "
                                      "standard deviation of the estimate)")
    unidentified = [p.name for p in parameters if not p.identified]
    if unidentified:
        page.paragraph("Not identified by the data (the data do not determine "
                       + ("this parameter" if len(unidentified) == 1 else "these parameters")
                       + "): " + ", ".join(unidentified) + ".")
    else:
        page.paragraph("The data identify every parameter.")


def _correlation(page, calibration):
    """The correlation matrix of the estimates: table and heat map."""
    if calibration.correlation is None:
        return
    page.section("Correlation of the estimates")
    names = [p.name for p in calibration.parameters]
    columns = [hr.Column("parameter", numeric=False)] + [hr.Column(name) for name in names]
    rows = [[name] + [_fixed(v) for v in row]
            for name, row in zip(names, calibration.correlation)]
    page.table(columns, rows, caption="Correlation matrix [1] (n/a: a parameter without "
                                      "a standard deviation)")
    page.figure(correlation_figure(calibration),
                "Correlation matrix of the estimates [1], from \u22121 (blue) to +1 (red); "
                "grey: not available.", alt="correlation matrix heat map")


def _singular(page, calibration):
    """The sigma-weighted Jacobian's singular values, directions and the threshold."""
    c = calibration
    if not c.singular_values:
        return
    page.section("Identifiability")
    threshold = c.threshold
    page.paragraph(
        "Singular values s of the \u03c3-weighted Jacobian (residuals per parameter, the "
        "parameters scaled by their start values), relative to the largest. A direction "
        "with s / s_max below the threshold "
        + (f"({threshold:.3g}) " if math.isfinite(threshold) else "(not given) ")
        + "is one the data do not identify. Direction components are those of the "
          "parameters scaled by their start values [1].")
    names = [p.name for p in c.parameters]
    columns = [hr.Column("number", numeric=False), hr.Column("s", "1"),
               hr.Column("s / s_max", "1"), hr.Column("identified", numeric=False)]
    if c.singular_directions:
        columns += [hr.Column(name) for name in names]
    rows = []
    for k, (s, relative) in enumerate(zip(c.singular_values, relative_singular_values(c))):
        if not (math.isfinite(threshold) and math.isfinite(relative)):
            flag = None
        else:
            flag = "yes" if relative >= threshold else "NO (below threshold)"
        row = [str(k + 1), s, relative, flag]
        if c.singular_directions:
            row += [_fixed(v) for v in c.singular_directions[k]]
        rows.append(row)
    page.table(columns, rows, caption="Singular values and their directions")
    page.figure(singular_values_figure(c),
                "Singular values of the \u03c3-weighted Jacobian relative to the largest, "
                "s / s_max [1], on a log axis; the dashed line is the identifiability "
                "threshold, crosses fall below it.", alt="singular values")


def _convergence(page, calibration):
    """Figure: the convergence history."""
    if not page.section_or_note("Convergence", calibration.history, "No iterations were recorded."):
        return
    page.figure(convergence_figure(calibration),
                "Convergence history: cost \u00bd\u03a3(r/\u03c3)\u00b2 [1] per iteration; "
                "largest gradient component and step norm where recorded, as Ceres records "
                "them (log axes).", alt="convergence history")


def _frames(page, calibration):
    """Per frame, observed / modelled / residual; a residual table and histogram."""
    frames = calibration.frames
    if not page.section_or_note("Wave frames", frames, "No wave frames are shown."):
        return
    sigma_m = sigma_waves(calibration)
    for frame in frames:
        title = frame_title(frame)
        page.figure(frame_figure(frame),
                    f"{title[0].upper()}{title[1:]}: observed and modelled wave elevation "
                    "[mm] on one diverging scale symmetric about 0, and the residual "
                    "observed \u2212 modelled [mm] on its own symmetric scale; grey pixels "
                    "are missing (not observed, or not covered by the model). Axes x, y [m].",
                    alt=f"wave frame {frame.index}")
    columns = [hr.Column("frame", numeric=False), hr.Column("time", "s"),
               hr.Column("coordinates", numeric=False), hr.Column("observed pixels"),
               hr.Column("compared pixels"), hr.Column("RMS residual", "mm"),
               hr.Column("RMS residual / \u03c3_waves", "1")]
    rows = []
    for frame in frames:
        residual = frame.residual_m.compressed()
        rms = _rms(residual)
        rows.append([str(frame.index), frame.time_s, frame.kind, int(frame.observed_m.count()),
                     int(residual.size), 1000.0 * rms, _ratio(rms, sigma_m)])
    page.table(columns, rows, caption="Wave residuals observed \u2212 modelled per frame")
    residuals = frame_residuals_m(frames)
    if residuals.size == 0:
        page.paragraph("No pixel of the shown frames has both an observation and a model value.")
        return
    figure, unit, outside = residual_histogram_figure(residuals, sigma_m)
    normalized = unit != "mm"
    scaled = residuals / sigma_m if normalized else 1000.0 * residuals
    caption = (f"Residuals observed \u2212 modelled over the {residuals.size} compared pixels of "
               "the shown frames, "
               + ("in units of \u03c3_waves [1], with the standard normal density"
                  if normalized else "in mm (\u03c3_waves is not available)")
               + f"; mean {float(np.mean(scaled)):.3g}, standard deviation "
               + f"{float(np.std(scaled)):.3g} [{'1' if normalized else 'mm'}]"
               + (f"; {outside} outside the plotted range" if outside else "") + ".")
    page.figure(figure, caption, alt="residual histogram")


def _track(page, calibration):
    """The track fit: figure and RMS residual per channel."""
    track = calibration.track
    if track is None:
        return
    if not page.section_or_note("Track", track.time_s.size, "The track has no samples."):
        return
    figure, residual_surge = track_figure(track)
    page.figure(figure,
                ("Surge residual observed \u2212 modelled [mm] (the surge's range dwarfs it)"
                 if residual_surge else "Surge [m]")
                + ", heave [mm] and pitch [mrad] against time [s]: observed as points, "
                  "the calibrated model as a line.", alt="track fit")
    columns = [hr.Column("channel", numeric=False), hr.Column("unit", numeric=False),
               hr.Column("samples"), hr.Column("RMS residual"), hr.Column("\u03c3"),
               hr.Column("RMS residual / \u03c3", "1")]
    rows = []
    for key, label, unit in SIGMA_KEYS[1:]:
        residual = track.observed[key] - track.modelled[key]
        rms = _rms(residual)
        sigma = calibration.sigma.get(key, math.nan)
        rows.append([label, unit, int(np.count_nonzero(np.isfinite(residual))), rms, sigma,
                     _ratio(rms, sigma)])
    page.table(columns, rows, caption="Track residuals observed \u2212 modelled "
                                      "(values in each channel's unit)")


def _draws(page, calibration):
    """Repeated calibrations of synthetic data: spread against reported std."""
    if not calibration.draws:
        return
    page.section("Repeated calibrations")
    count = calibration.draw_count
    page.paragraph(
        "Spread (standard deviation) of the estimates over "
        + (f"{count} calibrations" if count is not None else "repeated calibrations")
        + " of synthetic data with independent noise draws, against the standard deviation "
          "one calibration reports. The reported std is consistent when "
          f"1/{DRAW_RATIO_LIMIT:g} \u2264 spread / reported \u2264 {DRAW_RATIO_LIMIT:g}.")
    units = {p.name: p.unit for p in calibration.parameters}
    columns = [hr.Column("parameter", numeric=False), hr.Column("unit", numeric=False),
               hr.Column("true"), hr.Column("mean"), hr.Column("spread"),
               hr.Column("reported std"), hr.Column("spread / reported", "1"),
               hr.Column("consistent", numeric=False)]
    rows = []
    for draw in calibration.draws:
        ratio = draw_ratio(draw)
        consistent = (1.0 / DRAW_RATIO_LIMIT <= ratio <= DRAW_RATIO_LIMIT
                      if math.isfinite(ratio) else None)
        rows.append([draw.name, units.get(draw.name, ""), draw.true, draw.mean, draw.spread,
                     draw.reported_std, ratio, consistent])
    page.table(columns, rows, caption="Repeated calibrations (values in each parameter's unit)")


def _notes(page, calibration):
    """Notes, when DATA.json has them."""
    if calibration.notes:
        page.section("Notes")
        page.bullets(calibration.notes)


def _provenance(page, calibration, data_path):
    """Where the page came from."""
    p = calibration.provenance
    now = hr.utc_now_iso()
    page.provenance([
        ("code version", p.get("code_version")),
        ("study file", p.get("study_path")),
        ("command line", p.get("command")),
        ("data generated", p.get("generated") or now),
    ] + hr.page_origin(data_path, "calibration_report.py", (matplotlib, np), now))


def build_page(calibration, data_path):
    """The HtmlReport of `calibration`; `data_path` is the DATA.json it came from."""
    page = hr.HtmlReport(calibration.title)
    for section in (_summary, _parameters, _correlation, _singular, _convergence, _frames,
                    _track, _draws, _notes):
        section(page, calibration)
    _provenance(page, calibration, data_path)
    return page


def main(argv=None):
    """Runs the command line; returns the exit code."""
    return ri.command_line(
        argv, "calibration_report",
        "Writes the HTML report of a wave calibration (rowflow calibrate).",
        "the calibration's report data", read_calibration, build_page)


if __name__ == "__main__":
    sys.exit(main())
