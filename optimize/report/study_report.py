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

import json
import math
import sys
from dataclasses import dataclass, field

if __name__ == "__main__":
    sys.dont_write_bytecode = True
    import report_input
    report_input.ensure_modules("study_report", ("matplotlib",), ("python3-matplotlib",))

import matplotlib  # noqa: E402

import html_report as hr  # noqa: E402
import report_input as ri  # noqa: E402
from report_input import DataError  # noqa: E402

REQUIRED_KEYS = ("title", "objective", "algorithm", "termination", "history",
                 "variables", "objective_values")
"""Top-level keys DATA.json must have."""

PROVENANCE_KEYS = ("study_path", "fingerprint", "code_version", "command", "generated")
"""Top-level keys of DATA.json saying where its content came from (all optional)."""

SENSES = ("maximize", "minimize")
KIND_SYMBOLS = {"=": "=", "<=": "\u2264", ">=": "\u2265"}
"""Constraint kinds as DATA.json spells them, and as the page shows them."""

STROKE_TIME = "time_s"
STROKE_SERIES = (("speed_m_s", "speed", "m/s"), ("pitch_deg", "pitch", "deg"),
                 ("heave_m", "heave", "m"))
"""Series of a stroke curve: DATA.json key, what it is, its unit."""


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


def _read_objective(data):
    """The "objective" object."""
    value = ri.mapping(data["objective"], "objective")
    sense = ri.text(ri.require(value, "sense", "objective"), "objective.sense")
    if sense not in SENSES:
        raise DataError(f"'objective.sense' must be one of {', '.join(SENSES)}, not '{sense}'")
    return Objective(name=ri.text(ri.require(value, "name", "objective"), "objective.name"),
                     unit=ri.text(value.get("unit"), "objective.unit"), sense=sense)


def _read_evaluation(entry, position, has_constraints):
    """history[position]."""
    path = f"history[{position}]"
    entry = ri.mapping(entry, path)
    objective = ri.number(ri.require(entry, "objective", path), f"{path}.objective")
    feasible = entry.get("feasible")
    if feasible is not None and not isinstance(feasible, bool):
        raise DataError(f"'{path}.feasible' must be true, false or null")
    if feasible is None and not has_constraints:
        feasible = math.isfinite(objective)
    index = entry.get("eval", position)
    if index is None or not ri.is_number(index):
        raise DataError(f"'{path}.eval' must be an integer")
    return Evaluation(
        index=int(index), objective=objective,
        max_violation=ri.number(entry.get("max_violation"), f"{path}.max_violation"),
        gradient_norm=ri.number(entry.get("gradient_norm"), f"{path}.gradient_norm"),
        feasible=feasible, elapsed_s=ri.number(entry.get("elapsed_s"), f"{path}.elapsed_s"))


def _read_variable(entry, position):
    """variables[position]."""
    path = f"variables[{position}]"
    entry = ri.mapping(entry, path)
    numbers = {key: ri.number(ri.require(entry, key, path), f"{path}.{key}")
               for key in ("lower", "upper", "baseline", "optimum")}
    return Variable(name=ri.text(ri.require(entry, "name", path), f"{path}.name"),
                    unit=ri.text(entry.get("unit"), f"{path}.unit"), **numbers)


def _read_constraint(entry, position):
    """constraints[position]."""
    path = f"constraints[{position}]"
    entry = ri.mapping(entry, path)
    kind = ri.text(ri.require(entry, "kind", path), f"{path}.kind")
    if kind not in KIND_SYMBOLS:
        raise DataError(f"'{path}.kind' must be one of {', '.join(KIND_SYMBOLS)}, not '{kind}'")
    numbers = {key: ri.number(ri.require(entry, key, path), f"{path}.{key}")
               for key in ("bound", "baseline", "optimum")}
    return Constraint(name=ri.text(ri.require(entry, "name", path), f"{path}.name"),
                      unit=ri.text(entry.get("unit"), f"{path}.unit"), kind=kind, **numbers)


def _read_curve(value, path):
    """One stroke curve: series key -> list of floats (NaN for null), all as long as time_s."""
    value = ri.mapping(value, path)
    curve = {}
    for key in (STROKE_TIME,) + tuple(series[0] for series in STROKE_SERIES):
        samples = ri.array(ri.require(value, key, path), f"{path}.{key}")
        curve[key] = [ri.number(x, f"{path}.{key}[{i}]") for i, x in enumerate(samples)]
        if len(curve[key]) != len(curve[STROKE_TIME]):
            raise DataError(f"'{path}.{key}' has {len(curve[key])} samples, "
                            f"'{path}.{STROKE_TIME}' has {len(curve[STROKE_TIME])}")
    return curve


def _read_stroke(value):
    """The optional "stroke" object: {"baseline": curve, "optimum": curve}, either may be absent."""
    if value is None:
        return {}
    value = ri.mapping(value, "stroke")
    curves = {name: _read_curve(value[name], f"stroke.{name}")
              for name in ("baseline", "optimum") if value.get(name) is not None}
    if not curves:
        raise DataError("'stroke' has neither 'baseline' nor 'optimum'")
    return curves


def _read_confirmation(value):
    """The optional "confirmation" object as (name, value) pairs; nested values as compact JSON."""
    if value is None:
        return []
    value = ri.mapping(value, "confirmation")
    return [(name, json.dumps(item, sort_keys=True) if isinstance(item, (dict, list)) else item)
            for name, item in value.items()]


def parse_study(data):
    """A Study from the parsed DATA.json, or DataError naming what is wrong."""
    data = ri.top_level(data, REQUIRED_KEYS)
    constraints = [_read_constraint(entry, i) for i, entry
                   in enumerate(ri.array(data.get("constraints") or [], "constraints"))]
    history = [_read_evaluation(entry, i, bool(constraints))
               for i, entry in enumerate(ri.array(data["history"], "history"))]
    values = ri.mapping(data["objective_values"], "objective_values")
    evaluations = data.get("evaluations", len(history))
    if evaluations is not None and not ri.is_number(evaluations):
        raise DataError("'evaluations' must be an integer or null")
    return Study(
        title=ri.text(data["title"], "title"), objective=_read_objective(data),
        algorithm=ri.text(data["algorithm"], "algorithm"),
        termination=ri.text(data["termination"], "termination"),
        evaluations=evaluations,
        wall_time_s=ri.number(data.get("wall_time_s"), "wall_time_s"),
        history=history,
        variables=[_read_variable(entry, i)
                   for i, entry in enumerate(ri.array(data["variables"], "variables"))],
        constraints=constraints,
        objective_baseline=ri.number(ri.require(values, "baseline", "objective_values"),
                                     "objective_values.baseline"),
        objective_optimum=ri.number(ri.require(values, "optimum", "objective_values"),
                                    "objective_values.optimum"),
        stroke=_read_stroke(data.get("stroke")),
        confirmation=_read_confirmation(data.get("confirmation")),
        notes=ri.notes(data.get("notes")),
        provenance=ri.provenance(data, PROVENANCE_KEYS))


def read_study(path):
    """The Study in the JSON file at `path`, or DataError."""
    return parse_study(ri.load_json(path))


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
    hr.finish_panels(axes, "evaluation")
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
        ("wall time", hr.format_duration(study.wall_time_s)),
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
    if not page.section_or_note("Convergence", study.history, "No evaluations were recorded."):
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
    if not page.section_or_note("Design variables", study.variables,
                                "The study has no design variables."):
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
    ] + hr.page_origin(data_path, "study_report.py", (matplotlib,)))


def build_page(study, data_path):
    """The HtmlReport of `study`; `data_path` is the DATA.json it came from."""
    page = hr.HtmlReport(study.title)
    for section in (_summary, _results, _convergence, _stroke, _variables, _notes):
        section(page, study)
    _provenance(page, study, data_path)
    return page


def main(argv=None):
    """Runs the command line; returns the exit code."""
    return ri.command_line(argv, "study_report",
                           "Writes the HTML report of an optimization study.",
                           "the study's report data", read_study, build_page)


if __name__ == "__main__":
    sys.exit(main())
