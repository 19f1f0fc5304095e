#!/usr/bin/env python3
"""The HTML report of one sensitivity study (`rowflow sensitivity`).

    python3 sensitivity_report.py REPORT.json OUT.html

REPORT.json is what `rowflow sensitivity` writes; OUT.html is one
self-contained page (see html_report.py) showing:

  - a summary: the study, its case, the outputs, which analyses ran and which
    did not, and the evaluation settings (settings.note: the coarse mesh and
    time steps every evaluation uses);
  - the parameter table: unit, distribution, range (uniform) or mean and
    standard deviation (normal, truncated to [lower, upper] when given), the
    width delta_p of its range-scaled effects, nominal value and where the
    distribution came from;
  - per output: the gradient table (dJ/dp [output unit / parameter unit], the
    elasticity p/J dJ/dp [1] at the nominal point, the range-scaled effect
    delta_p dJ/dp [output unit]) with a tornado plot of the range-scaled
    effects; the Morris screening (mu, mu*, sigma table and mu*-sigma scatter
    plot, survivors marked, the screening rule stated); the Sobol first and
    total indices with their bootstrap confidence intervals (table and bars
    with error bars); the DGSM table (nu and the upper bound on the total
    index it gives). Morris effects and DGSM measures are per unit of the
    parameter's quantile u in [0, 1] (the whole range of a uniform parameter),
    as `rowflow sensitivity` computes them (optimize/sensitivity/parameter_space.h);
  - the verification log of the gradients: adjoint against finite
    difference, relative error, pass or fail against the stated tolerance;
  - the evaluation counts and the failures table (index, phase, cause);
  - notes (optional) and the provenance (code version, seeds, ranks, threads,
    command, generated).

Any subset of the optional analyses "local", "verification", "morris",
"sobol" and "dgsm" may be present (absent or null: not run; the summary says
which were not run). Numbers may be null (or NaN) for "not available" (a
parameter not identified, an evaluation that failed); the page shows those
as an em dash. The page carries one tiny inline script (IMAGES_LOADED_SCRIPT)
that, after the window's load event, records on <body> how many of its
images loaded (data-images-loaded="loaded/total"), for browser_check.py; it
loads nothing and changes nothing the reader sees.

REPORT.json (required top-level keys: REQUIRED_KEYS; "?" marks an optional
key, "|null" a value that may be null; names of parameters and outputs are
the keys of the per-output and per-parameter objects, and must be among
"outputs" and "parameters"; keys not listed are ignored):

  title: string
  study: {name: string, path?: string, case?: string, description?: string}
  settings?: {note?: string, fixed_strokes?: int|null, average_strokes?: int|null}
  outputs: [{name: string, unit?: string, nominal?: number|null}, ...] (at least one)
  parameters: [{name: string, unit?: string, distribution: "uniform"|"normal",
                lower, upper (finite, lower < upper, for uniform; a normal
                one's truncation), mean, std (finite, std > 0, for normal):
                number|null, nominal?: number|null,
                effect_width?: number|null (> 0; absent: upper - lower for
                uniform, 2 std for normal), source?: string}, ...] (at least one)
  local?: {method: string, outputs: {OUTPUT: {value?: number|null,
           gradient: {PARAM: number|null}, elasticity?: {PARAM: number|null},
           range_effect?: {PARAM: number|null}}}}
      (elasticity absent: p_nominal / value * gradient; range_effect absent:
      effect_width * gradient)
  verification?: {tolerance: number > 0, step_relative?: number|null,
                  error_measure?: string,
                  checks: [{output, parameter: string, adjoint,
                            finite_difference, relative_error: number|null,
                            passed?: bool|null, difference?: string,
                            step?: number|null}]}
      (passed null or absent: relative_error <= tolerance)
  morris?: {trajectories: int, levels: int, seed?: int|null, evaluations?: int|null,
            relative_threshold: number, max_survivors?: int|null, unit?: string,
            survivors: [PARAM], outputs: {OUTPUT: {PARAM: {mu?, mu_star, sigma: number|null}}}}
  sobol?: {base_samples: int, seed?: int|null, bootstrap_resamples?: int|null,
           confidence?: number|null (in (0, 1)), parameters: [PARAM],
           evaluations?: int|null, estimators?: string,
           outputs: {OUTPUT: {mean?, variance?: number|null, failed_rows?: int|null,
                              indices: {PARAM (of sobol.parameters): {first, total,
                                        first_low?, first_high?, total_low?,
                                        total_high?: number|null}}}}}
  dgsm?: {samples: int, seed?: int|null, evaluations?: int|null, unit?: string,
          outputs: {OUTPUT: {variance?: number|null, failed?: int|null,
                             indices: {PARAM: {nu, total_upper_bound: number|null}}}}}
  evaluations: {total: int, failed: int, new?, from_record?, forward_runs?,
                adjoint_sweeps?: int|null, wall_time_s?: number|null,
                failures?: [{index: int, phase: string, message: string,
                             x?: {PARAM: number|null}}]}
  provenance: {code_version?, command?, generated?, processes?: string|null,
               seeds?: {NAME: int|null}, ranks?: int|null, threads?: int|null}
  notes?: [string]

The page is written atomically (OUT.html.tmp, then renamed). Exit codes:
0 written; 2 bad input (usage, unreadable or invalid JSON, a missing
required key or a value of the wrong type; the message names the key path,
e.g. sobol.outputs.mean_speed_m_s.indices, and nothing is written); 1
anything else (matplotlib missing, OUT not writable).
"""

import math
import sys
from dataclasses import dataclass, field

if __name__ == "__main__":
    sys.dont_write_bytecode = True
    import report_input
    report_input.ensure_modules("sensitivity_report", ("matplotlib",), ("python3-matplotlib",))

import matplotlib  # noqa: E402

import html_report as hr  # noqa: E402
import report_input as ri  # noqa: E402
from report_input import DataError  # noqa: E402

REQUIRED_KEYS = ("title", "study", "outputs", "parameters", "evaluations", "provenance")
"""Top-level keys REPORT.json must have."""

ANALYSES = (("local", "local gradients"), ("verification", "gradient verification"),
            ("morris", "Morris screening"), ("sobol", "Sobol indices"), ("dgsm", "DGSM"))
"""The optional analyses: REPORT.json key, what the page calls it."""

DISTRIBUTIONS = {"uniform": ("lower", "upper"), "normal": ("mean", "std")}
"""Parameter distributions and the keys each needs (finite numbers)."""

DASH = "\u2014"
"""What the page shows for a value that is not available (null, NaN)."""

IMAGES_LOADED_ATTRIBUTE = "data-images-loaded"
IMAGES_LOADED_SCRIPT = (
    '<script>window.addEventListener("load",function(){'
    "var all=Array.prototype.slice.call(document.images);"
    "var loaded=all.filter(function(i){return i.complete&&i.naturalWidth>0;}).length;"
    'document.body.dataset.imagesLoaded=loaded+"/"+all.length;});</script>')
"""The page's one script: after the load event it sets <body
data-images-loaded="loaded/total"> (browser_check.py reads it from the DOM)."""


# --- reading REPORT.json ----------------------------------------------------


@dataclass
class Output:
    """An output J: its name, unit and value at the nominal parameters [unit]."""
    name: str
    unit: str
    nominal: float


@dataclass
class Parameter:
    """An uncertain parameter p, all values in `unit`: its distribution
    (uniform on [lower, upper], or normal with mean and std, truncated to
    [lower, upper] when those are given), nominal value, the width delta_p a
    range-scaled effect uses, and where the distribution came from."""
    name: str
    unit: str
    distribution: str
    lower: float
    upper: float
    mean: float
    std: float
    nominal: float
    effect_width: float
    source: str

    @property
    def width(self):
        """delta_p [unit]: REPORT.json's effect_width, else upper - lower
        (uniform) or 2 std (normal, -1 to +1 standard deviation)."""
        if math.isfinite(self.effect_width):
            return self.effect_width
        return self.upper - self.lower if self.distribution == "uniform" else 2.0 * self.std

    @property
    def spread_text(self):
        """"-0.05 to 0.05" (uniform) or "mean 0.08, std 0.001" (normal, with
        ", truncated to 0.076 to 0.084" when it is)."""
        bounds = f"{hr.format_value(self.lower)} to {hr.format_value(self.upper)}"
        if self.distribution == "uniform":
            return bounds
        text = f"mean {hr.format_value(self.mean)}, std {hr.format_value(self.std)}"
        if math.isfinite(self.lower) or math.isfinite(self.upper):
            text += f", truncated to {bounds.replace('n/a', DASH)}"
        return text


@dataclass
class LocalOutput:
    """One output's local sensitivities at the nominal point: its value
    [output unit], and per parameter dJ/dp [output unit / parameter unit],
    the elasticity p/J dJ/dp [1] and the range-scaled effect delta_p dJ/dp
    [output unit] (NaN where not available)."""
    value: float
    gradient: dict
    elasticity: dict
    range_effect: dict


@dataclass
class Local:
    """The local analysis: how the gradients were computed, per output."""
    method: str
    outputs: dict


@dataclass
class Check:
    """One verified gradient component: adjoint and finite-difference dJ/dp
    [output unit / parameter unit], their relative error [1], whether it passed
    (None when unknown)."""
    output: str
    parameter: str
    adjoint: float
    finite_difference: float
    relative_error: float
    passed: object
    difference: str = None
    step: float = math.nan


@dataclass
class Verification:
    """The gradient verification: tolerance on the relative error [1], the
    finite-difference step relative to the parameter [1], the checks."""
    tolerance: float
    step_relative: float
    checks: list
    error_measure: str = None


@dataclass
class MorrisStats:
    """One parameter's elementary effects on one output [output unit]: mean mu,
    mean of absolute values mu*, standard deviation sigma."""
    mu: float
    mu_star: float
    sigma: float


@dataclass
class Morris:
    """The Morris screening: design, screening rule, survivors, statistics
    per output and parameter."""
    trajectories: int
    levels: int
    seed: object
    evaluations: object
    relative_threshold: float
    max_survivors: object
    survivors: list
    outputs: dict
    unit: str = None


@dataclass
class SobolIndex:
    """One parameter's first-order and total Sobol index [1] with the bounds
    of their confidence intervals (NaN where not available)."""
    first: float
    first_low: float
    first_high: float
    total: float
    total_low: float
    total_high: float


@dataclass
class SobolOutput:
    """One output's Sobol estimate: mean [unit], variance [unit^2], rows of the
    sample lost to failed evaluations, indices per parameter."""
    mean: float
    variance: float
    failed_rows: object
    indices: dict


@dataclass
class Sobol:
    """The Sobol analysis: sample design, the parameters analysed, per output."""
    base_samples: int
    seed: object
    bootstrap_resamples: object
    confidence: float
    parameters: list
    evaluations: object
    outputs: dict
    estimators: str = None


@dataclass
class DgsmIndex:
    """One parameter's DGSM: nu = E[(dJ/du)^2] [(output unit)^2], u the
    parameter's quantile, and the upper bound on the total Sobol index it gives [1]."""
    nu: float
    total_upper_bound: float


@dataclass
class DgsmOutput:
    """One output's DGSM: the output's variance [unit^2], indices per
    parameter, samples whose evaluation failed."""
    variance: float
    indices: dict
    failed: object = None


@dataclass
class Dgsm:
    """The derivative-based global sensitivity measures."""
    samples: int
    seed: object
    evaluations: object
    outputs: dict
    unit: str = None


@dataclass
class Failure:
    """A failed evaluation: its index, the analysis it belonged to, the
    parameters it ran at (name -> value), what went wrong."""
    index: int
    phase: str
    x: dict
    message: str


@dataclass
class Evaluations:
    """What the study cost, and the evaluations that failed."""
    total: int
    failed: int
    forward_runs: object
    adjoint_sweeps: object
    wall_time_s: float
    failures: list
    new: object = None
    from_record: object = None


@dataclass
class Report:
    """Everything the page shows, read from REPORT.json."""
    title: str
    study: dict
    settings: dict
    outputs: list
    parameters: list
    evaluations: Evaluations
    provenance: dict
    local: object = None
    verification: object = None
    morris: object = None
    sobol: object = None
    dgsm: object = None
    notes: list = field(default_factory=list)

    def ran(self, key):
        """Whether the optional analysis `key` (of ANALYSES) ran."""
        return getattr(self, key) is not None

    def parameter(self, name):
        """The Parameter called `name`."""
        return next(p for p in self.parameters if p.name == name)


def _name(entry, path):
    """entry["name"]: a non-empty string."""
    name = ri.text(ri.require(entry, "name", path), f"{path}.name")
    if not name:
        raise DataError(f"'{path}.name' must not be empty")
    return name


def _unique(items, path, what):
    """`items` (Outputs or Parameters), or DataError when a name repeats."""
    seen = set()
    for i, item in enumerate(items):
        if item.name in seen:
            raise DataError(f"'{path}[{i}].name' repeats the {what} '{item.name}'")
        seen.add(item.name)
    if not items:
        raise DataError(f"'{path}' must have at least one entry")
    return items


def _keyed(value, path, known, what):
    """The JSON object `value` at `path`, whose keys must be among the names
    `known` (of `what`): its (key, item, key path) in the order of `known`."""
    value = ri.mapping(value, path)
    for key in value:
        if key not in known:
            raise DataError(f"'{ri.key_path(path, key)}' is not one of the {what} "
                            f"({', '.join(known)})")
    return [(key, value[key], ri.key_path(path, key)) for key in known if key in value]


def _number_map(value, path, known, what="parameters"):
    """{name: float} of the object at `path` (null values give NaN)."""
    return {key: ri.number(item, item_path) for key, item, item_path
            in _keyed(value, path, known, what)}


def _numbers(entry, path, required=(), optional=()):
    """{key: float} of the object `entry`: `required` keys must be present
    (their values may be null: NaN), `optional` ones may be absent."""
    values = {key: ri.number(ri.require(entry, key, path), ri.key_path(path, key))
              for key in required}
    values.update({key: ri.number(entry.get(key), ri.key_path(path, key)) for key in optional})
    return values


def _counts(entry, path, required=(), optional=()):
    """{key: int} of the object `entry`: `required` keys must be integers,
    `optional` ones may be absent or null (None)."""
    values = {key: ri.integer(ri.require(entry, key, path), ri.key_path(path, key))
              for key in required}
    values.update({key: ri.integer(entry.get(key), ri.key_path(path, key), nullable=True)
                   for key in optional})
    return values


def _known_name(value, path, known, what="parameters"):
    """The string `value`, which must be one of the names `known` (of `what`)."""
    name = ri.text(value, path)
    if name not in known:
        raise DataError(f"'{path}' ('{name}') is not one of the {what} ({', '.join(known)})")
    return name


def _names(value, path, known, what="parameters"):
    """An array of names, each among `known`."""
    return [_known_name(item, f"{path}[{i}]", known, what)
            for i, item in enumerate(ri.array(value, path))]


def _flag(value, path):
    """true, false or null (None)."""
    if value is not None and not isinstance(value, bool):
        raise DataError(f"'{path}' must be true, false or null, not {ri.json_type(value)}")
    return value


def _optional_text(entry, key, path):
    """entry[key] as a string; None when absent, null or empty."""
    return ri.text(entry.get(key), ri.key_path(path, key), default=None) or None


def _read_study(value):
    """The "study" object: name, path, case, description (strings; None when absent)."""
    value = ri.mapping(value, "study")
    study = {"name": _name(value, "study")}
    study.update({key: _optional_text(value, key, "study")
                  for key in ("path", "case", "description")})
    return study


def _read_settings(value):
    """The optional "settings" object."""
    if value is None:
        return {}
    value = ri.mapping(value, "settings")
    settings = {"note": _optional_text(value, "note", "settings")}
    settings.update(_counts(value, "settings", optional=("fixed_strokes", "average_strokes")))
    return settings


def _read_output(entry, position):
    """outputs[position]."""
    path = f"outputs[{position}]"
    entry = ri.mapping(entry, path)
    return Output(name=_name(entry, path), unit=ri.text(entry.get("unit"), f"{path}.unit"),
                  nominal=ri.number(entry.get("nominal"), f"{path}.nominal"))


def _read_parameter(entry, position):
    """parameters[position]; the keys its distribution needs must be finite."""
    path = f"parameters[{position}]"
    entry = ri.mapping(entry, path)
    distribution = ri.text(ri.require(entry, "distribution", path), f"{path}.distribution")
    if distribution not in DISTRIBUTIONS:
        raise DataError(f"'{path}.distribution' must be one of {', '.join(DISTRIBUTIONS)}, "
                        f"not '{distribution}'")
    values = _numbers(entry, path, optional=("lower", "upper", "mean", "std", "nominal",
                                             "effect_width"))
    for key in DISTRIBUTIONS[distribution]:
        ri.finite(ri.require(entry, key, path), f"{path}.{key}")
    if distribution == "uniform" and not values["lower"] < values["upper"]:
        raise DataError(f"'{path}.upper' must be greater than '{path}.lower'")
    if distribution == "normal" and not values["std"] > 0.0:
        raise DataError(f"'{path}.std' must be positive")
    if values["lower"] >= values["upper"]:
        raise DataError(f"'{path}.upper' must be greater than '{path}.lower'")
    if values["effect_width"] <= 0.0:
        raise DataError(f"'{path}.effect_width' must be positive")
    return Parameter(name=_name(entry, path), unit=ri.text(entry.get("unit"), f"{path}.unit"),
                     distribution=distribution,
                     source=ri.text(entry.get("source"), f"{path}.source", default=None),
                     **values)


def _elasticity(parameters, value, gradient):
    """p_nominal / J dJ/dp [1] per parameter of `gradient`; NaN when J is 0 or
    not available."""
    usable = math.isfinite(value) and value != 0.0
    return {p.name: p.nominal / value * gradient[p.name] if usable else math.nan
            for p in parameters if p.name in gradient}


def _read_local(value, outputs, parameters):
    """The optional "local" object (None when not run)."""
    if value is None:
        return None
    value = ri.mapping(value, "local")
    names = [p.name for p in parameters]
    local = Local(method=ri.text(ri.require(value, "method", "local"), "local.method"),
                  outputs={})
    for output, entry, path in _keyed(ri.require(value, "outputs", "local"), "local.outputs",
                                      [o.name for o in outputs], "outputs"):
        entry = ri.mapping(entry, path)
        J = ri.number(entry.get("value"), f"{path}.value")
        gradient = _number_map(ri.require(entry, "gradient", path), f"{path}.gradient", names)
        if entry.get("elasticity") is None:
            elasticity = _elasticity(parameters, J, gradient)
        else:
            elasticity = _number_map(entry["elasticity"], f"{path}.elasticity", names)
        if entry.get("range_effect") is None:
            range_effect = {p.name: p.width * gradient[p.name]
                            for p in parameters if p.name in gradient}
        else:
            range_effect = _number_map(entry["range_effect"], f"{path}.range_effect", names)
        local.outputs[output] = LocalOutput(value=J, gradient=gradient, elasticity=elasticity,
                                            range_effect=range_effect)
    return local


def _read_verification(value, outputs, parameters):
    """The optional "verification" object (None when not run)."""
    if value is None:
        return None
    value = ri.mapping(value, "verification")
    tolerance = ri.finite(ri.require(value, "tolerance", "verification"),
                          "verification.tolerance")
    if tolerance <= 0.0:
        raise DataError("'verification.tolerance' must be positive")
    checks = []
    entries = ri.array(ri.require(value, "checks", "verification"), "verification.checks")
    for i, entry in enumerate(entries):
        path = f"verification.checks[{i}]"
        entry = ri.mapping(entry, path)
        output = _known_name(ri.require(entry, "output", path), f"{path}.output",
                             [o.name for o in outputs], "outputs")
        parameter = _known_name(ri.require(entry, "parameter", path), f"{path}.parameter",
                                [p.name for p in parameters])
        checks.append(Check(output=output, parameter=parameter,
                            passed=_flag(entry.get("passed"), f"{path}.passed"),
                            difference=_optional_text(entry, "difference", path),
                            step=ri.number(entry.get("step"), f"{path}.step"),
                            **_numbers(entry, path, required=("adjoint", "finite_difference",
                                                              "relative_error"))))
    return Verification(tolerance=tolerance,
                        step_relative=ri.number(value.get("step_relative"),
                                                "verification.step_relative"),
                        checks=checks,
                        error_measure=_optional_text(value, "error_measure", "verification"))


def _read_morris(value, outputs, parameters):
    """The optional "morris" object (None when not run)."""
    if value is None:
        return None
    value = ri.mapping(value, "morris")
    names = [p.name for p in parameters]
    morris = Morris(
        relative_threshold=ri.finite(ri.require(value, "relative_threshold", "morris"),
                                     "morris.relative_threshold"),
        survivors=_names(ri.require(value, "survivors", "morris"), "morris.survivors", names),
        outputs={}, unit=_optional_text(value, "unit", "morris"),
        **_counts(value, "morris", required=("trajectories", "levels"),
                  optional=("seed", "evaluations", "max_survivors")))
    for output, entry, path in _keyed(ri.require(value, "outputs", "morris"), "morris.outputs",
                                      [o.name for o in outputs], "outputs"):
        morris.outputs[output] = {
            name: MorrisStats(**_numbers(ri.mapping(stats, stats_path), stats_path,
                                         required=("mu_star", "sigma"), optional=("mu",)))
            for name, stats, stats_path in _keyed(entry, path, names, "parameters")}
    return morris


def _read_sobol(value, outputs, parameters):
    """The optional "sobol" object (None when not run)."""
    if value is None:
        return None
    value = ri.mapping(value, "sobol")
    analysed = _names(ri.require(value, "parameters", "sobol"), "sobol.parameters",
                      [p.name for p in parameters])
    confidence = ri.number(value.get("confidence"), "sobol.confidence")
    if math.isfinite(confidence) and not 0.0 < confidence < 1.0:
        raise DataError("'sobol.confidence' must be between 0 and 1")
    sobol = Sobol(confidence=confidence, parameters=analysed, outputs={},
                  estimators=_optional_text(value, "estimators", "sobol"),
                  **_counts(value, "sobol", required=("base_samples",),
                            optional=("seed", "bootstrap_resamples", "evaluations")))
    for output, entry, path in _keyed(ri.require(value, "outputs", "sobol"), "sobol.outputs",
                                      [o.name for o in outputs], "outputs"):
        entry = ri.mapping(entry, path)
        indices = {
            name: SobolIndex(**_numbers(ri.mapping(item, item_path), item_path,
                                        required=("first", "total"),
                                        optional=("first_low", "first_high", "total_low",
                                                  "total_high")))
            for name, item, item_path in _keyed(ri.require(entry, "indices", path),
                                                f"{path}.indices", analysed, "sobol.parameters")}
        sobol.outputs[output] = SobolOutput(
            indices=indices,
            failed_rows=ri.integer(entry.get("failed_rows"), f"{path}.failed_rows", nullable=True),
            **_numbers(entry, path, optional=("mean", "variance")))
    return sobol


def _read_dgsm(value, outputs, parameters):
    """The optional "dgsm" object (None when not run)."""
    if value is None:
        return None
    value = ri.mapping(value, "dgsm")
    dgsm = Dgsm(outputs={}, unit=_optional_text(value, "unit", "dgsm"),
                **_counts(value, "dgsm", required=("samples",), optional=("seed", "evaluations")))
    for output, entry, path in _keyed(ri.require(value, "outputs", "dgsm"), "dgsm.outputs",
                                      [o.name for o in outputs], "outputs"):
        entry = ri.mapping(entry, path)
        indices = {
            name: DgsmIndex(**_numbers(ri.mapping(item, item_path), item_path,
                                       required=("nu", "total_upper_bound")))
            for name, item, item_path in _keyed(ri.require(entry, "indices", path),
                                                f"{path}.indices", [p.name for p in parameters],
                                                "parameters")}
        dgsm.outputs[output] = DgsmOutput(
            indices=indices, variance=ri.number(entry.get("variance"), f"{path}.variance"),
            failed=ri.integer(entry.get("failed"), f"{path}.failed", nullable=True))
    return dgsm


def _read_evaluations(value, parameters):
    """The "evaluations" object."""
    value = ri.mapping(value, "evaluations")
    failures = []
    entries = ri.array(value.get("failures") or [], "evaluations.failures")
    for i, entry in enumerate(entries):
        path = f"evaluations.failures[{i}]"
        entry = ri.mapping(entry, path)
        x = entry.get("x")
        failures.append(Failure(
            index=ri.integer(ri.require(entry, "index", path), f"{path}.index"),
            phase=ri.text(ri.require(entry, "phase", path), f"{path}.phase"),
            message=ri.text(ri.require(entry, "message", path), f"{path}.message"),
            x={} if x is None else _number_map(x, f"{path}.x", [p.name for p in parameters])))
    return Evaluations(
        wall_time_s=ri.number(value.get("wall_time_s"), "evaluations.wall_time_s"),
        failures=failures,
        **_counts(value, "evaluations", required=("total", "failed"),
                  optional=("new", "from_record", "forward_runs", "adjoint_sweeps")))


def _read_provenance(value):
    """The "provenance" object: strings, seeds by analysis, ranks, threads."""
    value = ri.mapping(value, "provenance")
    provenance = {key: _optional_text(value, key, "provenance")
                  for key in ("code_version", "command", "generated", "processes")}
    provenance.update(_counts(value, "provenance", optional=("ranks", "threads")))
    seeds = value.get("seeds")
    provenance["seeds"] = {} if seeds is None else {
        name: ri.integer(seed, ri.key_path("provenance.seeds", name), nullable=True)
        for name, seed in ri.mapping(seeds, "provenance.seeds").items()}
    return provenance


def parse_report(data):
    """A Report from the parsed REPORT.json, or DataError naming what is wrong."""
    data = ri.top_level(data, REQUIRED_KEYS)
    outputs = _unique([_read_output(entry, i)
                       for i, entry in enumerate(ri.array(data["outputs"], "outputs"))],
                      "outputs", "output")
    parameters = _unique([_read_parameter(entry, i)
                          for i, entry in enumerate(ri.array(data["parameters"], "parameters"))],
                         "parameters", "parameter")
    return Report(
        title=ri.text(data["title"], "title"),
        study=_read_study(data["study"]),
        settings=_read_settings(data.get("settings")),
        outputs=outputs, parameters=parameters,
        evaluations=_read_evaluations(data["evaluations"], parameters),
        provenance=_read_provenance(data["provenance"]),
        local=_read_local(data.get("local"), outputs, parameters),
        verification=_read_verification(data.get("verification"), outputs, parameters),
        morris=_read_morris(data.get("morris"), outputs, parameters),
        sobol=_read_sobol(data.get("sobol"), outputs, parameters),
        dgsm=_read_dgsm(data.get("dgsm"), outputs, parameters),
        notes=ri.notes(data.get("notes")))


def read_report(path):
    """The Report in the JSON file at `path`, or DataError."""
    return parse_report(ri.load_json(path))


# --- derived quantities and formatting ---------------------------------------


def shown(value):
    """A cell value as the page shows it: DASH for null or NaN, else `value`."""
    return DASH if hr.is_missing(value) else value


def _rows(rows):
    """Table rows with every missing value shown as DASH."""
    return [[shown(value) for value in row] for row in rows]


def _compound(unit):
    """`unit` bracketed when it is a compound ("m/s" -> "(m/s)") for use in a quotient."""
    return f"({unit})" if any(c in unit for c in "/*\u00b7 ^") else unit


def per_unit(numerator, denominator):
    """The unit of numerator / denominator: "N/m", "(m/s)/(1/min)", "m/s" over "1"."""
    numerator = numerator or "1"
    if denominator in ("", "1", None):
        return numerator
    return f"{_compound(numerator) if numerator != '1' else '1'}/{_compound(denominator)}"


def squared_unit(unit):
    """`unit` squared: "1" stays "1", "N" -> "N\u00b2", "m/s" -> "(m/s)\u00b2"."""
    return "1" if unit in ("", "1") else f"{_compound(unit)}\u00b2"


def check_passed(check, tolerance):
    """Whether `check` passed: REPORT.json's verdict, else relative error <=
    tolerance; None when neither says."""
    if check.passed is not None:
        return check.passed
    if not math.isfinite(check.relative_error):
        return None
    return check.relative_error <= tolerance


def _verdict(passed):
    """"pass", "FAIL" or None (shown as DASH)."""
    return None if passed is None else ("pass" if passed else "FAIL")


def morris_threshold(morris, output):
    """relative_threshold x the largest finite mu* of `output` [output unit]; NaN when none."""
    stars = [s.mu_star for s in morris.outputs.get(output, {}).values()
             if math.isfinite(s.mu_star)]
    return morris.relative_threshold * max(stars) if stars else math.nan


def screening_rule(morris):
    """The Morris screening rule, as a sentence."""
    rule = (f"A parameter survives the screening when, for at least one output, its \u03bc* "
            f"is at least {morris.relative_threshold:g} \u00d7 the largest \u03bc* of that "
            "output")
    if morris.max_survivors is not None:
        rule += (f"; at most {morris.max_survivors} survive (those with the largest \u03bc* "
                 "relative to their output's largest)")
    return rule + "."


def by_magnitude(values):
    """(name, value) of `values` (name -> float), largest |value| first, NaN last."""
    return sorted(values.items(),
                  key=lambda item: (not math.isfinite(item[1]),
                                    -abs(item[1]) if math.isfinite(item[1]) else 0.0))


def _listing(names):
    """"a, b and c"."""
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _finite_or_zero(value):
    """`value`, or 0 where it is not finite (a bar of no length)."""
    return value if math.isfinite(value) else 0.0


def _quantity(value, unit):
    """"5.94 m/s"; DASH when `value` is not available; no unit when dimensionless."""
    text = hr.format_value(shown(value))
    return f"{text} {unit}" if unit and unit != "1" and not hr.is_missing(value) else text


# --- figures ------------------------------------------------------------------


def tornado_figure(output, effects):
    """Figure: the range-scaled effects delta_p dJ/dp [output unit] (name ->
    float) as horizontal bars, largest |effect| at the top; missing ones at
    the bottom, marked with a dash."""
    ordered = by_magnitude(effects)
    figure, axes = hr.new_figure(height_in=1.4 + 0.42 * len(ordered))
    positions = list(range(len(ordered)))
    values = [v for _, v in ordered]
    colours = ["C0" if not math.isfinite(v) or v >= 0.0 else "C3" for v in values]
    axes.barh(positions, [_finite_or_zero(v) for v in values], color=colours, height=0.6)
    reach = max([abs(v) for v in values if math.isfinite(v)] + [0.0]) or 1.0
    for position, value in zip(positions, values):
        label = f"{value:+.3g}" if math.isfinite(value) else DASH
        side = -1.0 if math.isfinite(value) and value < 0.0 else 1.0
        axes.text(_finite_or_zero(value) + side * 0.03 * reach, position, label, va="center",
                  ha="left" if side > 0 else "right", fontsize="small")
    axes.set_xlim(-1.35 * reach, 1.35 * reach)
    axes.set_yticks(positions, [name for name, _ in ordered])
    axes.set_ylim(len(ordered) - 0.5, -0.5)
    axes.axvline(0.0, color="0.3", linewidth=0.8)
    axes.set_xlabel(hr.header_label("\u0394p \u00b7 dJ/dp", output.unit or "1"))
    axes.set_ylabel("parameter")
    axes.set_title(f"range-scaled effect on {output.name}", fontsize="medium")
    axes.grid(True, axis="x", alpha=0.3)
    return figure


def morris_figure(output, morris):
    """Figure: mu* against sigma [output unit] per parameter, names written
    beside the points; survivors filled, the others hollow; the screening
    threshold as a dashed vertical line and sigma = mu* dotted."""
    stats = morris.outputs[output.name]
    unit = output.unit or "1"
    figure, axes = hr.new_figure(width_in=8.0, height_in=5.0)
    points = [(name, s) for name, s in stats.items()
              if math.isfinite(s.mu_star) and math.isfinite(s.sigma)]
    survivors = [(n, s) for n, s in points if n in morris.survivors]
    others = [(n, s) for n, s in points if n not in morris.survivors]
    if survivors:
        axes.plot([s.mu_star for _, s in survivors], [s.sigma for _, s in survivors], "o",
                  color="C1", markersize=8, label="survivor")
    if others:
        axes.plot([s.mu_star for _, s in others], [s.sigma for _, s in others], "o",
                  markerfacecolor="none", markeredgecolor="C0", markersize=8,
                  label="screened out")
    reach = max([max(s.mu_star, s.sigma) for _, s in points] + [0.0]) or 1.0
    # Log axes when the effects span more than two decades (the names near
    # the origin would overlap on linear ones); zeros cannot be shown there.
    positive = [s.mu_star for _, s in points if s.mu_star > 0.0]
    logarithmic = len(positive) >= 2 and max(positive) > 100.0 * min(positive)
    floor = min([v for _, s in points for v in (s.mu_star, s.sigma) if v > 0.0] + [reach]) / 3.0
    for name, s in points:
        if logarithmic:
            left = s.mu_star > math.sqrt(reach * floor) * (reach / floor) ** 0.2
        else:
            left = s.mu_star > 0.6 * reach
        axes.annotate(name, (max(s.mu_star, floor) if logarithmic else s.mu_star,
                             max(s.sigma, floor) if logarithmic else s.sigma),
                      xytext=(-5 if left else 5, 5),
                      textcoords="offset points", ha="right" if left else "left",
                      fontsize="small")
    low = floor if logarithmic else 0.0
    axes.plot([low, 1.1 * reach], [low, 1.1 * reach], ":", color="0.5", linewidth=1.0,
              label="\u03c3 = \u03bc*")
    threshold = morris_threshold(morris, output.name)
    if math.isfinite(threshold):
        axes.axvline(threshold, color="C3", linestyle="--", linewidth=1.0,
                     label=f"threshold {morris.relative_threshold:g} \u00d7 largest \u03bc*")
    if logarithmic:
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.set_xlim(floor, 3.0 * reach)
        axes.set_ylim(floor, 3.0 * reach)
    else:
        axes.set_xlim(0.0, 1.25 * reach)
        axes.set_ylim(0.0, 1.15 * reach)
    axes.set_xlabel(hr.header_label("\u03bc* (mean |elementary effect|)", unit))
    axes.set_ylabel(hr.header_label("\u03c3 (std of elementary effects)", unit))
    missing = len(stats) - len(points)
    axes.set_title(f"Morris screening of {output.name}"
                   + (f" ({missing} not available, not shown)" if missing else ""),
                   fontsize="medium")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small", loc="upper left")
    return figure


def sobol_figure(output, sobol):
    """Figure: first-order and total Sobol indices [1] per analysed parameter
    as horizontal bars, their confidence intervals as error bars; missing
    values marked with a dash."""
    indices = sobol.outputs[output.name].indices
    names = [name for name in sobol.parameters if name in indices]
    figure, axes = hr.new_figure(height_in=1.6 + 0.6 * len(names))
    height = 0.38
    for offset, kind, colour in ((-0.5 * height, "first", "C0"), (0.5 * height, "total", "C1")):
        positions = [i + offset for i in range(len(names))]
        values = [getattr(indices[n], kind) for n in names]
        lows = [getattr(indices[n], f"{kind}_low") for n in names]
        highs = [getattr(indices[n], f"{kind}_high") for n in names]
        errors = [[max(0.0, v - lo) if math.isfinite(v) and math.isfinite(lo) else 0.0
                   for v, lo in zip(values, lows)],
                  [max(0.0, hi - v) if math.isfinite(v) and math.isfinite(hi) else 0.0
                   for v, hi in zip(values, highs)]]
        axes.barh(positions, [_finite_or_zero(v) for v in values], height=height, color=colour,
                  xerr=errors, capsize=3, error_kw=dict(ecolor="0.2", linewidth=1.0),
                  label=f"{kind}-order index" if kind == "first" else "total index")
        for position, value in zip(positions, values):
            if not math.isfinite(value):
                axes.text(0.01, position, DASH, va="center", ha="left", fontsize="small")
    axes.set_yticks(range(len(names)), names)
    axes.set_ylim(len(names) - 0.5, -0.5)
    axes.axvline(0.0, color="0.3", linewidth=0.8)
    right = max([1.0] + [v for n in names for v in (indices[n].first_high, indices[n].total_high,
                                                     indices[n].first, indices[n].total)
                         if math.isfinite(v)])
    left = min([0.0] + [v for n in names for v in (indices[n].first_low, indices[n].total_low)
                        if math.isfinite(v)])
    axes.set_xlim(min(left, 0.0) - 0.02, 1.05 * right)
    axes.set_xlabel("Sobol index [1]")
    axes.set_ylabel("parameter")
    axes.set_title(f"Sobol indices of {output.name}", fontsize="medium")
    axes.grid(True, axis="x", alpha=0.3)
    axes.legend(fontsize="small", loc="lower right")
    return figure


# --- the page -----------------------------------------------------------------


class SensitivityPage(hr.HtmlReport):
    """An HtmlReport that also carries IMAGES_LOADED_SCRIPT, at the end of its body."""

    def render(self):
        head, tag, tail = super().render().rpartition("</body>")
        return f"{head}{IMAGES_LOADED_SCRIPT}\n{tag}{tail}"


def _key_values(page, pairs, caption=None):
    """page.key_values with missing values shown as DASH."""
    page.key_values([(label, shown(value)) for label, value in pairs], caption=caption)


def _summary(page, report):
    """The study, its case and outputs, which analyses ran, the evaluation settings."""
    study, settings = report.study, report.settings
    ran = [label for key, label in ANALYSES if report.ran(key)]
    not_run = [label for key, label in ANALYSES if not report.ran(key)]
    strokes = settings.get("fixed_strokes")
    average = settings.get("average_strokes")
    _key_values(page, [
        ("study", study["name"]),
        ("study file", study["path"]),
        ("case", study["case"]),
        ("description", study["description"]),
        ("outputs", ", ".join(hr.header_label(o.name, o.unit) for o in report.outputs)),
        ("parameters", len(report.parameters)),
        ("analyses run", ", ".join(ran) if ran else "none"),
        ("analyses not run", ", ".join(not_run) if not_run else "none (all ran)"),
        ("evaluation settings", settings.get("note")),
        ("strokes per evaluation", strokes),
        ("strokes averaged", average),
    ], caption="Study")
    if settings.get("note"):
        page.paragraph("Every evaluation uses the evaluation settings above: the "
                       "sensitivities are those of the model at these settings.")
    if not_run:
        page.paragraph(f"Not run in this study: {_listing(not_run)}.")


def _parameters(page, report):
    """The parameter table."""
    page.section("Parameters")
    columns = [hr.Column("parameter", numeric=False), hr.Column("unit", numeric=False),
               hr.Column("distribution", numeric=False),
               hr.Column("range or mean, std", numeric=False), hr.Column("nominal"),
               hr.Column("effect width Δp"), hr.Column("source", numeric=False)]
    rows = [[p.name, p.unit, p.distribution, p.spread_text, p.nominal, p.width, p.source]
            for p in report.parameters]
    page.table(columns, _rows(rows), caption="Parameters (values in each parameter's unit)")
    page.paragraph("The effect width Δp scales the gradients into range-scaled effects "
                   "Δp · dJ/dp: upper − lower for a uniform parameter, 2 std "
                   "(−1 to +1 standard deviation) for a normal one. Morris effects and "
                   "DGSM measures are per unit of the parameter's quantile u in [0, 1] (its "
                   "whole range, for a uniform parameter).")


def _analyses(page, report):
    """How each analysis that ran was set up, and the screening rule."""
    page.section("Analyses")
    items = []
    if report.local is not None:
        items.append("Local gradients dJ/dp at the nominal parameters, method: "
                     f"{report.local.method}.")
    if report.verification is not None:
        v = report.verification
        items.append(f"Gradient verification against finite differences: "
                     f"{ri.counted(len(v.checks), 'check')}, tolerance {v.tolerance:g} on the "
                     "relative error"
                     + (f" ({v.error_measure})" if v.error_measure else "") + ", relative step "
                     + (f"{v.step_relative:g}" if math.isfinite(v.step_relative) else DASH)
                     + ".")
    if report.morris is not None:
        m = report.morris
        items.append(f"Morris screening: {m.trajectories} trajectories on {m.levels} levels, "
                     f"seed {shown(m.seed)}, {shown(m.evaluations)} evaluations; survivors: "
                     + (", ".join(m.survivors) if m.survivors else "none") + ".")
    if report.sobol is not None:
        s = report.sobol
        level = (f"{100.0 * s.confidence:g} % " if math.isfinite(s.confidence) else "")
        items.append(f"Sobol indices: {s.base_samples} base samples, seed "
                     f"{shown(s.seed)}, {shown(s.evaluations)} evaluations, {level}bootstrap "
                     f"confidence intervals from {shown(s.bootstrap_resamples)} resamples; "
                     "parameters: " + (", ".join(s.parameters) or "none")
                     + (f"; estimators: {s.estimators}" if s.estimators else "") + ".")
    if report.dgsm is not None:
        d = report.dgsm
        items.append(f"DGSM: \u03bd = E[(dJ/du)\u00b2], u the parameter's quantile, from "
                     f"{d.samples} samples, seed {shown(d.seed)}, {shown(d.evaluations)} "
                     "evaluations; the upper bound on the total index is "
                     "\u03bd / (\u03c0\u00b2 Var J).")
    if not items:
        page.paragraph("No analysis ran: the study has only its evaluation counts.")
        return
    page.bullets(items)
    if report.morris is not None:
        page.paragraph(screening_rule(report.morris))


def _local(page, report, output):
    """One output's gradient table and tornado plot."""
    page.heading(f"Local gradients ({report.local.method})", 3)
    local = report.local.outputs.get(output.name)
    if local is None:
        page.paragraph("The local analysis has no gradients of this output.")
        return
    columns = [hr.Column("parameter", numeric=False), hr.Column("dJ/dp"),
               hr.Column("unit of dJ/dp", numeric=False), hr.Column("elasticity p/J dJ/dp", "1"),
               hr.Column("\u0394p \u00b7 dJ/dp", output.unit or "1")]
    rows = [[p.name, local.gradient.get(p.name, math.nan), per_unit(output.unit, p.unit),
             local.elasticity.get(p.name, math.nan), local.range_effect.get(p.name, math.nan)]
            for p in report.parameters]
    page.table(columns, _rows(rows),
               caption=f"Gradients of {output.name} at the nominal parameters "
                       f"(J = {_quantity(local.value, output.unit)}; \u0394p: the parameter's "
                       "effect width)")
    effects = {p.name: local.range_effect.get(p.name, math.nan) for p in report.parameters}
    if not any(math.isfinite(v) for v in effects.values()):
        page.paragraph("No range-scaled effect of this output is available: no tornado plot.")
        return
    page.figure(tornado_figure(output, effects),
                f"Tornado plot of {output.name}: the range-scaled effect \u0394p \u00b7 dJ/dp "
                f"[{output.unit or '1'}] of each parameter, largest magnitude at the top "
                f"(blue: J increases with p, red: J decreases; {DASH}: not available).",
                alt=f"tornado plot of {output.name}")


def _morris(page, report, output):
    """One output's Morris table and mu*-sigma plot."""
    page.heading("Morris screening", 3)
    morris = report.morris
    stats = morris.outputs.get(output.name)
    if not stats:
        page.paragraph("The Morris screening has no results for this output.")
        return
    unit = output.unit or "1"
    threshold = morris_threshold(morris, output.name)
    columns = [hr.Column("parameter", numeric=False), hr.Column("\u03bc", unit),
               hr.Column("\u03bc*", unit), hr.Column("\u03c3", unit),
               hr.Column("\u03bc* / threshold", "1"), hr.Column("survivor", numeric=False)]
    rows = []
    for name, s in stats.items():
        ratio = s.mu_star / threshold if math.isfinite(threshold) and threshold > 0 else math.nan
        rows.append([name, s.mu, s.mu_star, s.sigma, ratio,
                     "yes" if name in morris.survivors else "no"])
    page.table(columns, _rows(rows),
               caption=f"Elementary effects on {output.name} per unit of each parameter's "
                       f"quantile u ({morris.unit or 'output unit per parameter range'}); "
                       f"threshold {_quantity(threshold, unit)}")
    page.figure(morris_figure(output, morris),
                f"Morris screening of {output.name}: \u03bc* against \u03c3 of the elementary "
                f"effects [{unit}]; filled points are the survivors, hollow ones were "
                f"screened out. {screening_rule(morris)} The dashed line is this output's "
                "threshold; points above the dotted line \u03c3 = \u03bc* act nonlinearly or "
                "through interactions.", alt=f"Morris plot of {output.name}")


def _sobol(page, report, output):
    """One output's Sobol indices: table and bars with confidence intervals."""
    page.heading("Sobol indices", 3)
    sobol = report.sobol
    result = sobol.outputs.get(output.name)
    if result is None or not result.indices:
        page.paragraph("The Sobol analysis has no indices of this output.")
        return
    unit = output.unit or "1"
    level = f"{100.0 * sobol.confidence:g} %" if math.isfinite(sobol.confidence) else DASH
    page.paragraph(f"Mean {hr.format_value(shown(result.mean))} {unit}, variance "
                   f"{hr.format_value(shown(result.variance))} {squared_unit(unit)}, "
                   f"{shown(result.failed_rows)} sample rows lost to failed evaluations.")

    def interval(low, high):
        if hr.is_missing(low) and hr.is_missing(high):
            return None
        return f"{hr.format_value(shown(low), 3)} to {hr.format_value(shown(high), 3)}"

    columns = [hr.Column("parameter", numeric=False), hr.Column("first-order index", "1"),
               hr.Column(f"first-order {level} interval", numeric=False),
               hr.Column("total index", "1"),
               hr.Column(f"total {level} interval", numeric=False)]
    rows = [[name, i.first, interval(i.first_low, i.first_high), i.total,
             interval(i.total_low, i.total_high)] for name, i in result.indices.items()]
    page.table(columns, _rows(rows), caption=f"Sobol indices of {output.name} with their "
                                             f"{level} bootstrap confidence intervals")
    page.figure(sobol_figure(output, sobol),
                f"Sobol indices of {output.name} [1]: first-order (blue) and total (orange) "
                f"per parameter, the error bars their {level} bootstrap confidence intervals "
                f"({DASH}: not available).", alt=f"Sobol indices of {output.name}")


def _dgsm(page, report, output):
    """One output's DGSM table."""
    page.heading("DGSM", 3)
    result = report.dgsm.outputs.get(output.name)
    if result is None or not result.indices:
        page.paragraph("The DGSM analysis has no measures of this output.")
        return
    sobol = report.sobol.outputs.get(output.name) if report.sobol is not None else None
    columns = [hr.Column("parameter", numeric=False),
               hr.Column("\u03bd = E[(dJ/du)\u00b2]", squared_unit(output.unit or "1")),
               hr.Column("upper bound on total index", "1")]
    if sobol is not None:
        columns.append(hr.Column("Sobol total index", "1"))
    rows = []
    for name, index in result.indices.items():
        row = [name, index.nu, index.total_upper_bound]
        if sobol is not None:
            row.append(sobol.indices[name].total if name in sobol.indices else None)
        rows.append(row)
    page.table(columns, _rows(rows),
               caption=f"DGSM of {output.name} (u: the parameter's quantile; output variance "
                       f"{_quantity(result.variance, squared_unit(output.unit or '1'))}"
                       + (f"; {ri.counted(result.failed, 'sample')} failed"
                          if result.failed else "") + ")")


def _outputs(page, report):
    """Per output: its local gradients, Morris, Sobol and DGSM results."""
    for output in report.outputs:
        page.section(f"Output {hr.header_label(output.name, output.unit)}")
        page.paragraph(f"Nominal value {_quantity(output.nominal, output.unit)}."
                       if not hr.is_missing(output.nominal) else
                       "The nominal value was not evaluated.")
        for key, show in (("local", _local), ("morris", _morris), ("sobol", _sobol),
                          ("dgsm", _dgsm)):
            if report.ran(key):
                show(page, report, output)


def _verification(page, report):
    """The gradients' verification log."""
    verification = report.verification
    if verification is None:
        return
    if not page.section_or_note("Gradient verification", verification.checks,
                                "The verification ran no checks."):
        return
    units = {o.name: o.unit for o in report.outputs}
    verdicts = [check_passed(c, verification.tolerance) for c in verification.checks]
    passed = sum(1 for v in verdicts if v)
    failed = sum(1 for v in verdicts if v is False)
    page.paragraph(f"{passed} of {len(verdicts)} checks pass (relative error \u2264 "
                   f"{verification.tolerance:g})"
                   + (f", {failed} fail" if failed else "")
                   + (f", {len(verdicts) - passed - failed} undetermined"
                      if len(verdicts) - passed - failed else "") + ".")
    if verification.error_measure:
        page.paragraph(f"Relative error: {verification.error_measure}.")
    detail = any(c.difference or math.isfinite(c.step) for c in verification.checks)
    columns = [hr.Column("output", numeric=False), hr.Column("parameter", numeric=False),
               hr.Column("adjoint dJ/dp"), hr.Column("finite difference dJ/dp"),
               hr.Column("unit", numeric=False)]
    if detail:
        columns += [hr.Column("difference", numeric=False), hr.Column("step")]
    columns += [hr.Column("relative error", "1"),
                hr.Column(f"result (tolerance {verification.tolerance:g})", numeric=False)]
    rows = []
    for c, verdict in zip(verification.checks, verdicts):
        row = [c.output, c.parameter, c.adjoint, c.finite_difference,
               per_unit(units[c.output], report.parameter(c.parameter).unit)]
        row += [c.difference, c.step] if detail else []
        rows.append(row + [c.relative_error, _verdict(verdict)])
    page.table(columns, _rows(rows), caption="Adjoint against finite-difference gradients"
               + (" (step in the parameter's unit)" if detail else ""))


def _evaluations(page, report):
    """The evaluation counts and the failures."""
    e = report.evaluations
    page.section("Evaluations")
    reuse = [("new", e.new), ("from the record", e.from_record)]
    _key_values(page, [("evaluations", e.total)]
                + [(label, count) for label, count in reuse if count is not None] + [
        ("failed", e.failed),
        ("forward runs", e.forward_runs),
        ("adjoint sweeps", e.adjoint_sweeps),
        ("wall time", hr.format_duration(e.wall_time_s) if math.isfinite(e.wall_time_s)
         else None),
    ], caption="Evaluations")
    if not e.failures:
        page.paragraph("No evaluation failed." if e.failed == 0 else
                       f"{ri.counted(e.failed, 'evaluation')} failed; REPORT.json lists none.")
        return
    names = [p.name for p in report.parameters]
    columns = [hr.Column("index"), hr.Column("phase", numeric=False),
               hr.Column("cause", numeric=False), hr.Column("parameters", numeric=False)]
    rows = [[f.index, f.phase, f.message,
             ", ".join(f"{n} = {hr.format_value(shown(f.x[n]))}" for n in names if n in f.x)
             or None] for f in e.failures]
    caption = "Failed evaluations"
    if len(e.failures) != e.failed:
        caption += f" ({len(e.failures)} listed of {e.failed})"
    page.table(columns, _rows(rows), caption=caption)


def _notes(page, report):
    """Notes, when REPORT.json has them."""
    if report.notes:
        page.section("Notes")
        page.bullets(report.notes)


def _provenance(page, report, data_path):
    """Where the page came from."""
    p = report.provenance
    now = hr.utc_now_iso()
    seeds = ", ".join(f"{name} {shown(seed)}" for name, seed in p["seeds"].items())
    pairs = [("code version", p["code_version"]), ("seeds", seeds or None),
             ("ranks", p["ranks"]), ("threads", p["threads"])]
    pairs += [("processes", p["processes"])] if p["processes"] else []
    pairs += [("command line", p["command"]), ("data generated", p["generated"])]
    pairs += hr.page_origin(data_path, "sensitivity_report.py", (matplotlib,), now)
    page.provenance([(label, shown(value)) for label, value in pairs])


def build_page(report, data_path):
    """The page of `report`; `data_path` is the REPORT.json it came from."""
    page = SensitivityPage(report.title)
    for section in (_summary, _parameters, _analyses, _outputs, _verification, _evaluations,
                    _notes):
        section(page, report)
    _provenance(page, report, data_path)
    return page


def main(argv=None):
    """Runs the command line; returns the exit code."""
    return ri.command_line(argv, "sensitivity_report",
                           "Writes the HTML report of a sensitivity study (rowflow sensitivity).",
                           "the sensitivity study's report (REPORT.json)", read_report,
                           build_page)


if __name__ == "__main__":
    sys.exit(main())
