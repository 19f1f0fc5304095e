#!/usr/bin/env python3
"""The HTML report of one optimization study.

    python3 study_report.py DATA.json OUT.html

DATA.json is what `rowflow optimize` writes for the report (its keys are
listed in REQUIRED_KEYS and read by `read_study`); OUT.html is one
self-contained page (see html_report.py): the study's summary, a results
table (baseline vs optimum), the convergence history, the stroke at baseline
and optimum (when DATA.json has "stroke"), the design variables' change,
notes, the confirmation run and the provenance.

The page is written atomically (OUT.html.tmp, then renamed). Exit codes:
0 written; 2 bad input (usage, unreadable or invalid JSON, a missing
required key or a value of the wrong type; the message names the key, and
nothing is written); 1 anything else (matplotlib missing, OUT not writable).
"""

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass, field

DEBIAN_PYTHON = "/usr/bin/python3"
"""The interpreter Debian's python3-matplotlib belongs to."""

_REEXEC_GUARD = "ROWFLOW_REPORT_REEXEC"


def ensure_matplotlib():
    """Makes sure matplotlib can be imported, re-running this script under
    DEBIAN_PYTHON when the current interpreter (a pyenv or venv python3 first
    on PATH, say) lacks it. Exits with 1 and a message when neither has it."""
    try:
        import matplotlib  # noqa: F401
        return
    except ImportError:
        pass
    own = os.path.realpath(sys.executable or "")
    if (os.environ.get(_REEXEC_GUARD) is None and os.path.exists(DEBIAN_PYTHON)
            and os.path.realpath(DEBIAN_PYTHON) != own):
        os.environ[_REEXEC_GUARD] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    sys.exit(f"study_report: matplotlib is not importable by {sys.executable}; "
             "install the Debian package python3-matplotlib")


if __name__ == "__main__":
    sys.dont_write_bytecode = True
    ensure_matplotlib()

import matplotlib  # noqa: E402

import html_report as hr  # noqa: E402

REQUIRED_KEYS = ("title", "objective", "algorithm", "termination", "history",
                 "variables", "objective_values")
"""Top-level keys DATA.json must have."""

SENSES = ("maximize", "minimize")
KIND_SYMBOLS = {"=": "=", "<=": "\u2264", ">=": "\u2265"}
"""Constraint kinds as DATA.json spells them, and as the page shows them."""

STROKE_TIME = "time_s"
STROKE_SERIES = (("speed_m_s", "speed", "m/s"), ("pitch_deg", "pitch", "deg"),
                 ("heave_m", "heave", "m"))
"""Series of a stroke curve: DATA.json key, what it is, its unit."""


class DataError(Exception):
    """DATA.json is unusable; the message names the offending key."""


# --- reading DATA.json ------------------------------------------------------


@dataclass
class Objective:
    """The objective J: its name, unit and whether it is maximized or minimized."""
    name: str
    unit: str
    sense: str


@dataclass
class Evaluation:
    """One evaluation of the history. objective [objective unit], max_violation
    (largest constraint violation) [constraint units], gradient_norm [as the
    driver records it], elapsed_s [s]; NaN where not available. feasible is
    None when DATA.json does not say."""
    index: int
    objective: float
    max_violation: float
    gradient_norm: float
    feasible: object
    elapsed_s: float


@dataclass
class Variable:
    """A design variable: bounds, baseline and optimum in `unit`."""
    name: str
    unit: str
    lower: float
    upper: float
    baseline: float
    optimum: float

    @property
    def relative_change(self):
        """(optimum - baseline) / (upper - lower) [1]; NaN when the range is unknown or empty."""
        span = self.upper - self.lower
        if not math.isfinite(span) or span == 0.0:
            return math.nan
        return (self.optimum - self.baseline) / span


@dataclass
class Constraint:
    """A constraint c kind bound, its values at baseline and optimum, in `unit`."""
    name: str
    unit: str
    kind: str
    bound: float
    baseline: float
    optimum: float

    def violation(self, value):
        """How far `value` of c is from satisfying the constraint [unit]:
        |c - bound| for =, max(0, c - bound) for <=, max(0, bound - c) for >=."""
        if self.kind == "=":
            return abs(value - self.bound)
        if self.kind == "<=":
            return max(0.0, value - self.bound) if math.isfinite(value) else math.nan
        return max(0.0, self.bound - value) if math.isfinite(value) else math.nan


@dataclass
class Study:
    """Everything the page shows, read from DATA.json."""
    title: str
    objective: Objective
    algorithm: str
    termination: str
    evaluations: object
    wall_time_s: float
    history: list
    variables: list
    constraints: list
    objective_baseline: float
    objective_optimum: float
    stroke: dict = field(default_factory=dict)
    confirmation: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    provenance: dict = field(default_factory=dict)


def _require(mapping, key, path):
    """mapping[key], or DataError naming path.key."""
    if key not in mapping:
        raise DataError(f"missing required key '{_join(path, key)}'")
    return mapping[key]


def _join(path, key):
    """The dotted name of `key` inside `path`."""
    return f"{path}.{key}" if path else str(key)


def _mapping(value, path):
    """`value` as a JSON object, or DataError."""
    if not isinstance(value, dict):
        raise DataError(f"'{path}' must be an object, not {_json_type(value)}")
    return value


def _list(value, path):
    """`value` as a JSON array, or DataError."""
    if not isinstance(value, list):
        raise DataError(f"'{path}' must be an array, not {_json_type(value)}")
    return value


def _number(value, path):
    """`value` as a float: null gives NaN; anything but a number is a DataError."""
    if value is None:
        return math.nan
    if not hr.is_number(value):
        raise DataError(f"'{path}' must be a number or null, not {_json_type(value)}")
    return float(value)


def _text(value, path, default=""):
    """`value` as a string: null gives `default`; numbers are printed; objects are a DataError."""
    if value is None:
        return default
    if isinstance(value, (dict, list)):
        raise DataError(f"'{path}' must be a string, not {_json_type(value)}")
    return hr.format_value(value) if hr.is_number(value) else str(value)


def _json_type(value):
    """The JSON name of `value`'s type, for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if hr.is_number(value):
        return "a number"
    return {str: "a string", list: "an array", dict: "an object"}.get(type(value), "?")


def _read_objective(data):
    """The "objective" object."""
    value = _mapping(data["objective"], "objective")
    sense = _text(_require(value, "sense", "objective"), "objective.sense")
    if sense not in SENSES:
        raise DataError(f"'objective.sense' must be one of {', '.join(SENSES)}, not '{sense}'")
    return Objective(name=_text(_require(value, "name", "objective"), "objective.name"),
                     unit=_text(value.get("unit"), "objective.unit"), sense=sense)


def _read_evaluation(entry, position, has_constraints):
    """history[position]."""
    path = f"history[{position}]"
    entry = _mapping(entry, path)
    objective = _number(_require(entry, "objective", path), f"{path}.objective")
    feasible = entry.get("feasible")
    if feasible is not None and not isinstance(feasible, bool):
        raise DataError(f"'{path}.feasible' must be true, false or null")
    if feasible is None and not has_constraints:
        feasible = math.isfinite(objective)
    index = entry.get("eval", position)
    if index is None or not hr.is_number(index):
        raise DataError(f"'{path}.eval' must be an integer")
    return Evaluation(
        index=int(index), objective=objective,
        max_violation=_number(entry.get("max_violation"), f"{path}.max_violation"),
        gradient_norm=_number(entry.get("gradient_norm"), f"{path}.gradient_norm"),
        feasible=feasible, elapsed_s=_number(entry.get("elapsed_s"), f"{path}.elapsed_s"))


def _read_variable(entry, position):
    """variables[position]."""
    path = f"variables[{position}]"
    entry = _mapping(entry, path)
    numbers = {key: _number(_require(entry, key, path), f"{path}.{key}")
               for key in ("lower", "upper", "baseline", "optimum")}
    return Variable(name=_text(_require(entry, "name", path), f"{path}.name"),
                    unit=_text(entry.get("unit"), f"{path}.unit"), **numbers)


def _read_constraint(entry, position):
    """constraints[position]."""
    path = f"constraints[{position}]"
    entry = _mapping(entry, path)
    kind = _text(_require(entry, "kind", path), f"{path}.kind")
    if kind not in KIND_SYMBOLS:
        raise DataError(f"'{path}.kind' must be one of {', '.join(KIND_SYMBOLS)}, not '{kind}'")
    numbers = {key: _number(_require(entry, key, path), f"{path}.{key}")
               for key in ("bound", "baseline", "optimum")}
    return Constraint(name=_text(_require(entry, "name", path), f"{path}.name"),
                      unit=_text(entry.get("unit"), f"{path}.unit"), kind=kind, **numbers)


def _read_curve(value, path):
    """One stroke curve: series key -> list of floats (NaN for null), all as long as time_s."""
    value = _mapping(value, path)
    curve = {}
    for key in (STROKE_TIME,) + tuple(series[0] for series in STROKE_SERIES):
        samples = _list(_require(value, key, path), f"{path}.{key}")
        curve[key] = [_number(x, f"{path}.{key}[{i}]") for i, x in enumerate(samples)]
        if len(curve[key]) != len(curve[STROKE_TIME]):
            raise DataError(f"'{path}.{key}' has {len(curve[key])} samples, "
                            f"'{path}.{STROKE_TIME}' has {len(curve[STROKE_TIME])}")
    return curve


def _read_stroke(value):
    """The optional "stroke" object: {"baseline": curve, "optimum": curve}, either may be absent."""
    if value is None:
        return {}
    value = _mapping(value, "stroke")
    curves = {name: _read_curve(value[name], f"stroke.{name}")
              for name in ("baseline", "optimum") if value.get(name) is not None}
    if not curves:
        raise DataError("'stroke' has neither 'baseline' nor 'optimum'")
    return curves


def _read_confirmation(value):
    """The optional "confirmation" object as (name, value) pairs; nested values as compact JSON."""
    if value is None:
        return []
    value = _mapping(value, "confirmation")
    return [(name, json.dumps(item, sort_keys=True) if isinstance(item, (dict, list)) else item)
            for name, item in value.items()]


def _read_notes(value):
    """The optional "notes" array of strings."""
    if value is None:
        return []
    return [_text(note, f"notes[{i}]") for i, note in enumerate(_list(value, "notes"))]


def _read_provenance(data):
    """The provenance strings DATA.json may carry (missing ones are None)."""
    keys = ("study_path", "fingerprint", "code_version", "command", "generated")
    return {key: _text(data.get(key), key, default=None) for key in keys}


def parse_study(data):
    """A Study from the parsed DATA.json, or DataError naming what is wrong."""
    data = _mapping(data, "DATA.json top level")
    for key in REQUIRED_KEYS:
        _require(data, key, "")
    constraints = [_read_constraint(entry, i)
                   for i, entry in enumerate(_list(data.get("constraints") or [], "constraints"))]
    history = [_read_evaluation(entry, i, bool(constraints))
               for i, entry in enumerate(_list(data["history"], "history"))]
    values = _mapping(data["objective_values"], "objective_values")
    evaluations = data.get("evaluations", len(history))
    if evaluations is not None and not hr.is_number(evaluations):
        raise DataError("'evaluations' must be an integer or null")
    return Study(
        title=_text(data["title"], "title"), objective=_read_objective(data),
        algorithm=_text(data["algorithm"], "algorithm"),
        termination=_text(data["termination"], "termination"),
        evaluations=evaluations,
        wall_time_s=_number(data.get("wall_time_s"), "wall_time_s"),
        history=history,
        variables=[_read_variable(entry, i)
                   for i, entry in enumerate(_list(data["variables"], "variables"))],
        constraints=constraints,
        objective_baseline=_number(_require(values, "baseline", "objective_values"),
                                   "objective_values.baseline"),
        objective_optimum=_number(_require(values, "optimum", "objective_values"),
                                  "objective_values.optimum"),
        stroke=_read_stroke(data.get("stroke")),
        confirmation=_read_confirmation(data.get("confirmation")),
        notes=_read_notes(data.get("notes")),
        provenance=_read_provenance(data))


def read_study(path):
    """The Study in the JSON file at `path`, or DataError."""
    try:
        with open(path, encoding="utf-8") as stream:
            data = json.load(stream)
    except OSError as error:
        raise DataError(f"cannot read: {error.strerror}") from error
    except ValueError as error:
        raise DataError(f"not valid JSON: {error}") from error
    return parse_study(data)


# --- derived quantities -------------------------------------------------------


def percent_change(baseline, optimum):
    """100 (optimum - baseline) / |baseline| [%]; None when baseline is 0 or either is missing."""
    if not (math.isfinite(baseline) and math.isfinite(optimum)) or baseline == 0.0:
        return None
    return 100.0 * (optimum - baseline) / abs(baseline)


def best_so_far(history, sense):
    """Per evaluation, the best feasible objective up to and including it
    [objective unit]; NaN before the first feasible evaluation."""
    better = max if sense == "maximize" else min
    best, trace = math.nan, []
    for evaluation in history:
        if evaluation.feasible and math.isfinite(evaluation.objective):
            best = evaluation.objective if math.isnan(best) else better(best, evaluation.objective)
        trace.append(best)
    return trace


def format_duration(seconds):
    """A wall time [s] as "312.5 s (5 min 12.5 s)"; MISSING when not available."""
    if not math.isfinite(seconds):
        return hr.MISSING
    text = f"{seconds:.4g} s"
    if seconds >= 60.0:
        hours, rest = divmod(seconds, 3600.0)
        minutes, secs = divmod(rest, 60.0)
        parts = ([f"{int(hours)} h"] if hours else []) + [f"{int(minutes)} min", f"{secs:.3g} s"]
        text += f" ({' '.join(parts)})"
    return text


def _signed(value, digits=3):
    """A change with its sign ("+0.847"); None stays None (shown as MISSING)."""
    return None if value is None else f"{value:+.{digits}g}"


# --- figures ------------------------------------------------------------------


def _positive(values):
    """(indices, values) of the finite positive entries, for log-scale axes."""
    pairs = [(i, v) for i, v in enumerate(values) if math.isfinite(v) and v > 0.0]
    return [i for i, _ in pairs], [v for _, v in pairs]


def _plot_objective(axes, study):
    """Objective per evaluation (feasible dots, infeasible crosses), best feasible so far."""
    x = [e.index for e in study.history]
    feasible = [e for e in study.history if e.feasible]
    infeasible = [e for e in study.history if not e.feasible]
    axes.plot(x, [e.objective for e in study.history], color="0.75", linewidth=0.8, zorder=1)
    if feasible:
        axes.plot([e.index for e in feasible], [e.objective for e in feasible], "o",
                  color="C0", markersize=4, label="feasible evaluation", zorder=2)
    if infeasible:
        axes.plot([e.index for e in infeasible], [e.objective for e in infeasible], "x",
                  color="C3", markersize=5, label="infeasible or unknown", zorder=2)
    if feasible:
        axes.step(x, best_so_far(study.history, study.objective.sense), where="post",
                  color="C1", linewidth=2.0, label="best feasible so far", zorder=3)
    if math.isfinite(study.objective_baseline):
        axes.axhline(study.objective_baseline, color="0.4", linestyle=":", linewidth=1.0,
                     label="baseline")
    axes.set_ylabel(hr.header_label(study.objective.name, study.objective.unit))
    axes.set_title(f"objective ({study.objective.sense})", fontsize="medium")
    axes.legend(fontsize="small", loc="best")


def _zero_note(values, shown):
    """The title's remark on values a log axis cannot show [text]."""
    zeros = sum(1 for v in values if math.isfinite(v) and v <= 0.0)
    if not shown:
        return " (zero at every evaluation)" if zeros else " (not recorded)"
    return f" ({zeros} zero {'value' if zeros == 1 else 'values'} not shown)" if zeros else ""


def _plot_log_series(axes, history, values, title, ylabel, color):
    """`values` per evaluation on a log axis (NaN and non-positive ones left out)."""
    positions, shown = _positive(values)
    if shown:
        axes.semilogy([history[i].index for i in positions], shown, "o-", color=color,
                      markersize=3.5, linewidth=1.0)
    else:
        axes.set_yticks([])
    axes.set_ylabel(ylabel)
    axes.set_title(title + _zero_note(values, shown), fontsize="medium")


def convergence_figure(study):
    """Figure: objective per evaluation, then (log scale) the largest constraint
    violation when there are constraints, and the gradient norm when recorded."""
    gradients = [e.gradient_norm for e in study.history]
    panels = ["objective"]
    if study.constraints:
        panels.append("violation")
    if _positive(gradients)[1]:
        panels.append("gradient")
    figure, axes = hr.new_figure(len(panels), 1, height_in=1.0 + 2.4 * len(panels),
                                 sharex=True, squeeze=False)
    axes = list(axes[:, 0])
    _plot_objective(axes[0], study)
    for name, panel in zip(panels[1:], axes[1:]):
        if name == "violation":
            _plot_log_series(panel, study.history, [e.max_violation for e in study.history],
                             "largest constraint violation", "violation [constraint unit]", "C3")
        else:
            _plot_log_series(panel, study.history, gradients, "gradient norm", "norm", "C2")
    axes[-1].set_xlabel("evaluation")
    axes[-1].xaxis.get_major_locator().set_params(integer=True)
    for panel in axes:
        panel.grid(True, which="major", alpha=0.3)
    return figure


def stroke_figure(study):
    """Figure: speed, pitch and heave over one stroke at baseline and optimum."""
    figure, axes = hr.new_figure(len(STROKE_SERIES), 1, height_in=7.0, sharex=True)
    styles = {"baseline": dict(color="C0", linestyle="--"),
              "optimum": dict(color="C1", linestyle="-")}
    for panel, (key, label, unit) in zip(axes, STROKE_SERIES):
        for name, curve in study.stroke.items():
            panel.plot(curve[STROKE_TIME], curve[key], label=name, linewidth=1.5, **styles[name])
        panel.set_ylabel(hr.header_label(label, unit))
        panel.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small", loc="best")
    axes[-1].set_xlabel(hr.header_label("time", "s"))
    return figure


def variables_figure(study):
    """Figure: per design variable, (optimum - baseline) / (upper - lower) as a horizontal bar."""
    names = [v.name for v in study.variables]
    changes = [v.relative_change for v in study.variables]
    figure, axes = hr.new_figure(height_in=1.4 + 0.38 * len(names))
    positions = range(len(names))
    axes.barh(positions, [c if math.isfinite(c) else 0.0 for c in changes], color="C0", height=0.6)
    reach = max([abs(c) for c in changes if math.isfinite(c)] + [0.01])
    for position, change in zip(positions, changes):
        text = f"{change:+.3g}" if math.isfinite(change) else hr.MISSING
        side = 1.0 if not math.isfinite(change) or change >= 0.0 else -1.0
        axes.text(side * 0.03 * reach + (change if math.isfinite(change) else 0.0), position,
                  text, va="center", ha="left" if side > 0 else "right", fontsize="small")
    axes.set_xlim(-1.3 * reach, 1.3 * reach)
    axes.set_yticks(list(positions), names)
    axes.invert_yaxis()
    axes.axvline(0.0, color="0.3", linewidth=0.8)
    axes.set_xlabel("(optimum \u2212 baseline) / (upper \u2212 lower)  [1]")
    axes.grid(True, axis="x", alpha=0.3)
    return figure


# --- the page -----------------------------------------------------------------


def _summary(page, study):
    """The study's header: what was optimized, how, and how it ended."""
    objective = study.objective
    page.key_values([
        ("study file", study.provenance.get("study_path")),
        ("objective", f"{hr.header_label(objective.name, objective.unit)}, {objective.sense}"),
        ("algorithm", study.algorithm),
        ("termination", study.termination),
        ("evaluations", study.evaluations),
        ("wall time", format_duration(study.wall_time_s)),
    ], caption="Study")


def _results(page, study):
    """Baseline vs optimum of the objective and each constraint."""
    page.section("Results")
    columns = [hr.Column("quantity", numeric=False), hr.Column("requirement", numeric=False),
               hr.Column("unit", numeric=False), hr.Column("baseline"), hr.Column("optimum"),
               hr.Column("change", "%"), hr.Column("violation at optimum")]
    rows = [[study.objective.name, study.objective.sense, study.objective.unit,
             study.objective_baseline, study.objective_optimum,
             _signed(percent_change(study.objective_baseline, study.objective_optimum)), ""]]
    for c in study.constraints:
        rows.append([c.name, f"{KIND_SYMBOLS[c.kind]} {hr.format_value(c.bound)}", c.unit,
                     c.baseline, c.optimum, _signed(percent_change(c.baseline, c.optimum)),
                     c.violation(c.optimum)])
    page.table(columns, rows, caption="Objective and constraints, baseline and optimum")
    if not study.constraints:
        page.paragraph("The study has no constraints.")


def _convergence(page, study):
    """Figure: the convergence history."""
    page.section("Convergence")
    if not study.history:
        page.paragraph("No evaluations were recorded.")
        return
    page.figure(convergence_figure(study),
                "Convergence history: objective per evaluation with the best feasible value "
                "so far" + ("; largest constraint violation" if study.constraints else "")
                + "; gradient norm where recorded (log scales).",
                alt="convergence history")


def _stroke(page, study):
    """Figure: one stroke at baseline and optimum (only when DATA.json has "stroke")."""
    if not study.stroke:
        return
    page.section("One stroke")
    which = " and ".join(study.stroke)
    page.figure(stroke_figure(study), f"Speed, pitch and heave over one stroke: {which}.",
                alt="stroke at baseline and optimum")


def _variables(page, study):
    """Figure and table: how far each design variable moved within its bounds."""
    page.section("Design variables")
    if not study.variables:
        page.paragraph("The study has no design variables.")
        return
    page.figure(variables_figure(study),
                "Change of each design variable from baseline to optimum, as a fraction of "
                "its range (upper \u2212 lower).", alt="design variable changes")
    columns = [hr.Column("variable", numeric=False), hr.Column("unit", numeric=False),
               hr.Column("lower"), hr.Column("upper"), hr.Column("baseline"),
               hr.Column("optimum"), hr.Column("change / range", "1")]
    rows = [[v.name, v.unit, v.lower, v.upper, v.baseline, v.optimum, v.relative_change]
            for v in study.variables]
    page.table(columns, rows, caption="Design variables (values in each variable's unit)")


def _notes(page, study):
    """Notes and the confirmation run, when DATA.json has them."""
    if not (study.notes or study.confirmation):
        return
    page.section("Notes and confirmation")
    if study.notes:
        page.bullets(study.notes)
    if study.confirmation:
        page.table([hr.Column("name", numeric=False), hr.Column("value")], study.confirmation,
                   caption="Confirmation")


def _provenance(page, study, data_path):
    """Where the page came from."""
    p = study.provenance
    page.provenance([
        ("code version", p.get("code_version")),
        ("study file", p.get("study_path")),
        ("study fingerprint", p.get("fingerprint")),
        ("command line", p.get("command")),
        ("data generated", p.get("generated")),
        ("report generated", hr.utc_now_iso()),
        ("report data", data_path),
        ("report tool", f"study_report.py, matplotlib {matplotlib.__version__}, "
                        f"Python {sys.version.split()[0]}"),
    ])


def build_page(study, data_path):
    """The HtmlReport of `study`; `data_path` is the DATA.json it came from."""
    page = hr.HtmlReport(study.title)
    _summary(page, study)
    _results(page, study)
    _convergence(page, study)
    _stroke(page, study)
    _variables(page, study)
    _notes(page, study)
    _provenance(page, study, data_path)
    return page


def parse_args(argv):
    """The command line: DATA.json and OUT.html."""
    parser = argparse.ArgumentParser(
        prog="study_report.py", description="Writes the HTML report of an optimization study.")
    parser.add_argument("data", metavar="DATA.json", help="the study's report data")
    parser.add_argument("out", metavar="OUT.html", help="the page to write (atomically)")
    return parser.parse_args(argv)


def main(argv=None):
    """Runs the command line; returns the exit code."""
    args = parse_args(argv)
    try:
        study = read_study(args.data)
    except DataError as error:
        print(f"study_report: {args.data}: {error}; nothing written", file=sys.stderr)
        return 2
    page = build_page(study, args.data)
    try:
        page.write(args.out)
    except OSError as error:
        print(f"study_report: cannot write {args.out}: {error.strerror}", file=sys.stderr)
        return 1
    print(f"study_report: wrote {args.out} ({page.figure_count} figures)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
