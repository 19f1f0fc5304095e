#!/usr/bin/env python3
"""Tests of sensitivity_report.py, run as a subprocess on sample REPORT.json files.

    python3 optimize/report/test_sensitivity_report.py

Plain unittest; exit code 0 when every test passes. Each case writes its data
and page into a temporary directory. When the python3 first on PATH lacks
matplotlib (a pyenv or venv interpreter), the test re-runs itself under
/usr/bin/python3, whose python3-matplotlib Debian provides.

`sample_data()` and `minimal_data()` are also what test_browser_check.py renders.
"""

import sys

sys.dont_write_bytecode = True

import report_input  # noqa: E402

report_input.ensure_modules("test_sensitivity_report", ("matplotlib",), ("python3-matplotlib",))

import copy  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import unittest  # noqa: E402

import report_test_support as support  # noqa: E402
import sensitivity_report  # noqa: E402

REQUIRED_KEYS = ("title", "study", "outputs", "parameters", "evaluations", "provenance")
HOSTILE_TITLE = 'quad: sensitivity of speed <script>alert("x")</script> & drag'
DASH = "\u2014"

OUTPUTS = [{"name": "mean_speed_m_s", "unit": "m/s", "nominal": 5.94},
           {"name": "mean_drag_N", "unit": "N", "nominal": 180.0},
           {"name": "pitch_rms_deg", "unit": "deg", "nominal": 0.3}]
PARAMETERS = [
    {"name": "crew.rower_2.phase_offset", "unit": "1", "distribution": "uniform",
     "lower": -0.05, "upper": 0.05, "mean": None, "std": None, "nominal": 0.0,
     "effect_width": 0.1, "source": "study"},
    {"name": "drag.friction_scale", "unit": "1", "distribution": "normal", "lower": 0.076,
     "upper": 0.084, "mean": 0.08, "std": 0.001, "nominal": 0.08, "effect_width": 0.002,
     "source": "out/twin/calibrated.json"},
    {"name": "boat.mass_kg", "unit": "kg", "distribution": "uniform", "lower": 90.0,
     "upper": 110.0, "nominal": 100.0, "effect_width": 20.0, "source": "study"},
    {"name": "water.depth_m", "unit": "m", "distribution": "uniform", "lower": 2.0,
     "upper": 4.0, "nominal": 3.0, "effect_width": 2.0, "source": "study"}]
NAMES = [p["name"] for p in PARAMETERS]
UNDETERMINED = "water.depth_m"
"""The parameter whose gradient of pitch and whose Sobol index are null in sample_data()."""

SURVIVORS = ["crew.rower_2.phase_offset", "drag.friction_scale", "boat.mass_kg"]

FULL_FIGURES = 9
"""Figures of sample_data(): per output (3) a tornado, a Morris and a Sobol plot."""


def _local():
    """Gradients of the three outputs; the pitch's gradient in water.depth_m is null."""
    outputs = {}
    for k, output in enumerate(OUTPUTS):
        gradient = {name: (0.1 * (k + 1) * (-1) ** i) / (1 + i * i)
                    for i, name in enumerate(NAMES)}
        if output["name"] == "pitch_rms_deg":
            gradient[UNDETERMINED] = None
        spans = {p["name"]: p["effect_width"] for p in PARAMETERS}
        outputs[output["name"]] = {
            "value": output["nominal"], "unit": output["unit"], "gradient": gradient,
            "elasticity": {p["name"]: None if gradient[p["name"]] is None else
                           p["nominal"] / output["nominal"] * gradient[p["name"]]
                           for p in PARAMETERS},
            "range_effect": {n: None if g is None else spans[n] * g
                             for n, g in gradient.items()}}
    return {"method": "adjoint", "outputs": outputs}


def _verification():
    """Four checks: three pass, one fails, one has no relative error (passed null)."""
    checks = []
    for k, (output, name, error) in enumerate((("mean_speed_m_s", NAMES[0], 3e-7),
                                               ("mean_speed_m_s", NAMES[2], 2e-6),
                                               ("mean_drag_N", NAMES[1], 4.5e-4),
                                               ("pitch_rms_deg", NAMES[3], None))):
        adjoint = 0.1 * (k + 1)
        checks.append({"output": output, "parameter": name, "adjoint": adjoint,
                       "finite_difference": None if error is None else adjoint * (1 + error),
                       "difference": "central" if k else "forward", "step": 1e-6 * (k + 1),
                       "relative_error": error,
                       "passed": None if error is None else error <= 1e-4})
    return {"tolerance": 1e-4, "step_relative": 1e-6, "passed": 2, "checks_run": 4,
            "error_measure": "|adjoint - fd| w / max_j |dJ/dp_j| w_j", "checks": checks}


def _morris():
    """mu, mu*, sigma per output and parameter; water.depth_m is screened out."""
    outputs = {}
    for k, output in enumerate(OUTPUTS):
        outputs[output["name"]] = {
            name: {"mu": (0.05 * (k + 1) * (4 - i)) * (-1) ** i,
                   "mu_star": 0.05 * (k + 1) * (4 - i) if i < 3 else 0.001 * (k + 1),
                   "sigma": 0.02 * (k + 1) * (1 + i % 2), "effects": [0.1, -0.2]}
            for i, name in enumerate(NAMES)}
    outputs["pitch_rms_deg"][NAMES[2]]["sigma"] = None
    return {"trajectories": 10, "levels": 4, "seed": 1, "evaluations": 50,
            "relative_threshold": 0.1, "max_survivors": 3, "survivors": SURVIVORS,
            "unit": "output unit per parameter range (per unit of the quantile u)",
            "outputs": outputs}


def _sobol():
    """Indices of the three outputs for the survivors; one total index of the
    pitch not identified (null, and its interval)."""
    outputs = {}
    for k, output in enumerate(OUTPUTS):
        indices = {}
        for i, name in enumerate(SURVIVORS):
            first = 0.6 / (i + 1) - 0.05 * k
            total = first + 0.08
            indices[name] = {"first": first, "first_low": first - 0.07,
                             "first_high": first + 0.06, "total": total,
                             "total_low": total - 0.05, "total_high": total + 0.09}
        outputs[output["name"]] = {"mean": output["nominal"], "variance": 1e-4 * (k + 1),
                                   "failed_rows": k, "indices": indices}
    pitch = outputs["pitch_rms_deg"]["indices"][SURVIVORS[2]]
    pitch.update(total=None, total_low=None, total_high=None)
    return {"base_samples": 64, "seed": 2, "bootstrap_resamples": 500, "confidence": 0.95,
            "parameters": SURVIVORS, "evaluations": 320, "outputs": outputs,
            "estimators": "first: Saltelli et al. 2010; total: Jansen 1999"}


def _dgsm():
    """nu and the bound on the total index; one bound NaN."""
    outputs = {}
    for k, output in enumerate(OUTPUTS):
        outputs[output["name"]] = {"variance": 1e-4 * (k + 1), "failed": k, "indices": {
            name: {"nu": 1e-3 * (i + 1), "total_upper_bound": 0.3 / (i + 1)}
            for i, name in enumerate(NAMES)}}
    outputs["mean_drag_N"]["indices"][UNDETERMINED]["total_upper_bound"] = float("nan")
    return {"samples": 16, "seed": 3, "evaluations": 16, "outputs": outputs,
            "unit": "nu: (output unit)^2 per unit of the quantile u squared"}


def sample_data():
    """A full REPORT.json as `rowflow sensitivity` writes it: every analysis,
    nulls and a NaN where values are not available, two failed evaluations."""
    return copy.deepcopy({
        "title": HOSTILE_TITLE,
        "study": {"name": "quad_sensitivity", "path": "experiments/quad_sensitivity.toml",
                  "case": "quad_scull.toml",
                  "description": "which crew and drag parameters move the quad's speed"},
        "settings": {"note": "coarse: 0.68 m mesh, 75 steps per stroke, 4 strokes per "
                             "evaluation", "fixed_strokes": 4, "average_strokes": 3},
        "outputs": OUTPUTS, "parameters": PARAMETERS,
        "local": _local(), "verification": _verification(), "morris": _morris(),
        "sobol": _sobol(), "dgsm": _dgsm(),
        "evaluations": {"total": 392, "new": 380, "from_record": 12, "failed": 2,
                        "forward_runs": 400, "adjoint_sweeps": 24,
                        "wall_time_s": 600.0, "failures": [
                            {"index": 17, "phase": "sobol", "x": {NAMES[0]: 0.049,
                                                                   NAMES[2]: 91.0},
                             "message": "the hull leaves the water"},
                            {"index": 203, "phase": "morris", "x": {NAMES[3]: None},
                             "message": "contact solver: no <convergence> & stop"}]},
        "provenance": {"code_version": "0.1.0 (git abc123)",
                       "seeds": {"morris": 1, "sobol": 2, "dgsm": 3}, "ranks": 2,
                       "threads": 1, "processes": "2 ranks on 1 host",
                       "command": "rowflow sensitivity experiments/quad_sensitivity.toml "
                                  "--out out/quad_sensitivity",
                       "generated": "2026-12-21T12:00:00Z"},
        "notes": ["a <b>bold</b> & claim"],
    })


def minimal_data():
    """The required keys and "local" only: one output, two parameters."""
    data = {key: sample_data()[key] for key in REQUIRED_KEYS}
    data["outputs"] = data["outputs"][:1]
    data["parameters"] = data["parameters"][:2]
    for parameter in data["parameters"]:
        del parameter["effect_width"]
    data["study"] = {"name": "minimal"}
    data["evaluations"] = {"total": 1, "failed": 0}
    data["provenance"] = {}
    data["local"] = {"method": "adjoint", "outputs": {"mean_speed_m_s": {
        "value": 5.94, "gradient": {NAMES[0]: 0.25, NAMES[1]: -12.0}}}}
    return data


def _locate(data, key):
    """(container, index or key) of the key path `key` ("verification.checks[1].passed")
    in `data`. Parameter names have dots: in an object, a key of it that the path
    continues with is taken whole, and in an object keyed by such names a new
    name is the rest of the path."""
    container, rest = data, key
    while True:
        if isinstance(container, dict):
            part = next((name for name in container if rest == name
                         or rest.startswith(name + ".") or rest.startswith(name + "[")), None)
            if part is None:
                dotted = any("." in name for name in container) and "[" not in rest
                part = rest if dotted else re.match(r"[^.\[\]]+", rest).group(0)
            rest = rest[len(part):].lstrip(".")
        else:
            match = re.match(r"\[(\d+)\]\.?", rest)
            part, rest = int(match.group(1)), rest[match.end():]
        if not rest:
            return container, part
        container = container[part]


def _changed(key, value):
    """sample_data() with the value at key path `key` replaced by `value`."""
    data = sample_data()
    parent, leaf = _locate(data, key)
    parent[leaf] = value
    return data


def _without(key):
    """sample_data() without the key path `key`."""
    data = sample_data()
    parent, leaf = _locate(data, key)
    del parent[leaf]
    return data


class SensitivityReportTest(support.ReportTestCase):
    """sensitivity_report.py on sample data: the page it writes, and its refusals."""

    SCRIPT_NAME = "sensitivity_report.py"
    DATA_NAME = "sensitivity"
    MIN_IMAGE_PIXELS = 10000

    def check_self_contained(self, page):
        """As ReportTestCase's, except for the one known inline script, which must
        be there exactly once, last in the body."""
        script = sensitivity_report.IMAGES_LOADED_SCRIPT
        self.assertEqual(page.count("<script"), 1)
        self.assertEqual(page.count(script), 1)
        self.assertTrue(page.endswith(f"{script}\n</body>\n</html>\n"))
        super().check_self_contained(page.replace(script, ""))

    def check_page(self, data, expected_images, expected_text=()):
        """Runs the report on `data` and checks the page it writes; returns (page, text)."""
        return super().check_page(data, expected_images, (
            data["title"], "Parameters", "Provenance", data["parameters"][0]["name"])
            + tuple(expected_text))

    _full = None
    """(page, text) of sample_data(), rendered and checked once for the tests that read it."""

    def full_page(self):
        """(page, text) of sample_data(), checked by check_page on first use."""
        if SensitivityReportTest._full is None:
            SensitivityReportTest._full = self.check_page(sample_data(), FULL_FIGURES)
        return SensitivityReportTest._full

    def table_rows(self, page, caption):
        """The rows of the table whose caption starts with `caption`, as lists of cell texts."""
        start = page.index(f"<caption>{caption}")
        table = page[start:page.index("</table>", start)]
        return [re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row)
                for row in re.findall(r"<tr>(.*?)</tr>", table)]

    def test_full_sample(self):
        page, text = self.full_page()
        for expected in (
                "quad_sensitivity", "experiments/quad_sensitivity.toml", "quad_scull.toml",
                "coarse: 0.68 m mesh, 75 steps per stroke, 4 strokes per evaluation",
                "mean_speed_m_s [m/s], mean_drag_N [N], pitch_rms_deg [deg]",
                "analyses not run", "none (all ran)",
                "-0.05 to 0.05", "mean 0.08, std 0.001", "out/twin/calibrated.json",
                "Output mean_drag_N [N]", "Local gradients (adjoint)", "unit of dJ/dp",
                "N/kg", "(m/s)/m", "elasticity p/J dJ/dp [1]", "\u0394p \u00b7 dJ/dp [deg]",
                "Tornado plot of mean_speed_m_s",
                "Morris screening", "at least 0.1 \u00d7 the largest \u03bc*",
                "at most 3 survive", "\u03bc* [m/s]", "Sobol indices of pitch_rms_deg",
                "95 % bootstrap", "500 resamples", "first-order 95 % interval",
                "DGSM", "\u03bd = E[(dJ/du)\u00b2] [(m/s)\u00b2]", "\u03bd / (\u03c0\u00b2 Var J)",
                "mean 0.08, std 0.001, truncated to 0.076 to 0.084", "effect width \u0394p",
                "per unit of the quantile u", "Jansen 1999", "2 ranks on 1 host",
                "from the record", "|adjoint - fd| w / max_j |dJ/dp_j| w_j", "central",
                "upper bound on total index [1]", "Sobol total index [1]",
                "Gradient verification", "2 of 4 checks pass", "1 fail", "1 undetermined",
                "FAIL", "the hull leaves the water", "contact solver: no <convergence> & stop",
                "sobol", "crew.rower_2.phase_offset = 0.049, boat.mass_kg = 91",
                "600 s (10 min 0 s)", "0.1.0 (git abc123)", "morris 1, sobol 2, dgsm 3",
                "rowflow sensitivity experiments/quad_sensitivity.toml",
                "2026-12-21T12:00:00Z", "a <b>bold</b> & claim"):
            self.assertIn(expected, text)
        self.assertNotIn("<b>bold</b>", page)
        self.assertNotIn("<convergence>", page)
        self.assertNotIn(">n/a<", page)

    def test_every_figure_embedded(self):
        page, _ = self.full_page()
        images = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
        self.assertEqual(len(images), FULL_FIGURES)
        self.assertEqual(page.count("<img"), FULL_FIGURES)
        self.assertEqual(len(set(images)), FULL_FIGURES, "two figures are the same image")
        self.assertEqual(len(re.findall(r"<figcaption>Figure \d+\. ", page)), FULL_FIGURES)

    def test_missing_values_shown_as_dash(self):
        page, _ = self.full_page()
        gradients = self.table_rows(page, "Gradients of pitch_rms_deg")
        depth = next(row for row in gradients if row[0] == UNDETERMINED)
        self.assertEqual(depth[1], DASH)
        self.assertEqual(depth[3:], [DASH, DASH])
        sobol = self.table_rows(page, "Sobol indices of pitch_rms_deg")
        mass = next(row for row in sobol if row[0] == SURVIVORS[2])
        self.assertEqual(mass[3:], [DASH, DASH])
        dgsm = self.table_rows(page, "DGSM of mean_drag_N")
        self.assertEqual(next(row for row in dgsm if row[0] == UNDETERMINED)[2], DASH)
        checks = self.table_rows(page, "Adjoint against finite-difference gradients")
        self.assertEqual([row[-1] for row in checks[1:]], ["pass", "pass", "FAIL", DASH])
        self.assertEqual(checks[-1][3], DASH)
        morris = self.table_rows(page, "Elementary effects on pitch_rms_deg")
        self.assertEqual(next(row for row in morris if row[0] == NAMES[2])[3], DASH)

    def test_survivors_marked(self):
        page, _ = self.full_page()
        rows = self.table_rows(page, "Elementary effects on mean_speed_m_s")[1:]
        self.assertEqual({row[0]: row[-1] for row in rows},
                         {name: "yes" if name in SURVIVORS else "no" for name in NAMES})

    def test_tornado_sorted_by_magnitude(self):
        report = sensitivity_report.parse_report(sample_data())
        effects = report.local.outputs["pitch_rms_deg"].range_effect
        order = [name for name, _ in sensitivity_report.by_magnitude(effects)]
        magnitudes = [abs(effects[name]) for name in order[:-1]]
        self.assertEqual(magnitudes, sorted(magnitudes, reverse=True))
        self.assertEqual(order[-1], UNDETERMINED)
        figure = sensitivity_report.tornado_figure(report.outputs[2], effects)
        labels = [label.get_text() for label in figure.axes[0].get_yticklabels()]
        self.assertEqual(labels, order)

    def test_figure_axes_labelled_with_units(self):
        report = sensitivity_report.parse_report(sample_data())
        output = report.outputs[0]
        figures = {
            "tornado": sensitivity_report.tornado_figure(
                output, report.local.outputs[output.name].range_effect),
            "morris": sensitivity_report.morris_figure(output, report.morris),
            "sobol": sensitivity_report.sobol_figure(output, report.sobol)}
        for name, figure in figures.items():
            with self.subTest(figure=name):
                axes = figure.axes[0]
                numeric = axes.get_xlabel()
                self.assertRegex(numeric, r"\[(m/s|1)\]$")
                self.assertTrue(axes.get_ylabel())
                if name == "morris":
                    self.assertTrue(axes.get_ylabel().endswith("[m/s]"))

    def test_minimal_only_local(self):
        page, text = self.check_page(minimal_data(), 1, (
            "Local gradients (adjoint)", "Tornado plot of mean_speed_m_s",
            "Not run in this study: gradient verification, Morris screening, Sobol indices "
            "and DGSM."))
        for absent in ("Elementary effects", "Sobol indices of", "Gradient verification",
                       "Failed evaluations", "Notes"):
            self.assertNotIn(absent, text)
        self.assertIn("No evaluation failed.", text)
        rows = self.table_rows(page, "Gradients of mean_speed_m_s")
        # Computed where REPORT.json gives none: elasticity p/J dJ/dp, range effect
        # delta_p dJ/dp, delta_p = upper - lower (uniform) or 2 std (normal).
        self.assertEqual(rows[1][1:], ["0.25", "m/s", "0", "0.025"])
        self.assertEqual(rows[2][1:], ["-12", "m/s", f"{0.08 / 5.94 * -12.0:.6g}", "-0.024"])
        parameters = self.table_rows(page, "Parameters (values")
        self.assertEqual([row[5] for row in parameters[1:]], ["0.1", "0.002"])

    def test_each_analysis_alone(self):
        for key, figures, shown in (("verification", 1, "Gradient verification"),
                                    ("morris", 4, "Elementary effects on pitch_rms_deg"),
                                    ("sobol", 4, "Sobol indices of mean_drag_N"),
                                    ("dgsm", 1, "DGSM of mean_speed_m_s")):
            with self.subTest(analysis=key):
                data = minimal_data()
                data["outputs"] = copy.deepcopy(OUTPUTS)
                data["parameters"] = copy.deepcopy(PARAMETERS)
                data[key] = sample_data()[key]
                _, text = self.check_page(data, figures, (shown, "Not run in this study"))
                self.assertIn("has no gradients of this output", text)

    def test_without_local(self):
        """As `rowflow sensitivity` writes it with only the Morris screening: no
        gradients, the outputs' nominal values null."""
        data = minimal_data()
        data["outputs"] = [dict(output, nominal=None) for output in OUTPUTS]
        data["parameters"] = copy.deepcopy(PARAMETERS)
        data["morris"] = sample_data()["morris"]
        del data["local"]
        _, text = self.check_page(data, 3, (
            "The nominal value was not evaluated.", "Elementary effects on mean_drag_N",
            "Not run in this study: local gradients, gradient verification, Sobol indices "
            "and DGSM."))
        self.assertNotIn("Local gradients (", text)

    def test_null_sections_not_run(self):
        data = sample_data()
        for key in ("verification", "morris", "sobol", "dgsm"):
            data[key] = None
        _, text = self.check_page(data, 3, ("Not run in this study: gradient verification, "
                                            "Morris screening, Sobol indices and DGSM.",))
        self.assertNotIn("survivor", text)

    def test_same_input_same_page(self):
        self.check_same_page_twice(sample_data())

    def test_missing_required_key(self):
        keys = REQUIRED_KEYS + (
            "study.name", "outputs[1].name", "parameters[0].distribution",
            "parameters[0].lower", "parameters[1].std", "local.method",
            "local.outputs.mean_drag_N.gradient", "verification.tolerance",
            "verification.checks[2].relative_error", "morris.relative_threshold",
            "morris.survivors", "morris.outputs.mean_speed_m_s.boat.mass_kg.mu_star",
            "sobol.base_samples", "sobol.outputs.pitch_rms_deg.indices",
            "sobol.outputs.mean_drag_N.indices.drag.friction_scale.total",
            "dgsm.outputs.mean_speed_m_s.indices.water.depth_m.nu",
            "evaluations.total", "evaluations.failures[1].message")
        for key in keys:
            with self.subTest(key=key):
                self.assert_refused(_without(key), f"missing required key '{key}'")

    def test_bad_values(self):
        cases = [
            ("title", ["a", "list"]),
            ("study", "quad"),
            ("outputs", []),
            ("outputs[2].name", "mean_speed_m_s"),
            ("parameters[0].distribution", "lognormal"),
            ("parameters[0].upper", -0.1),
            ("parameters[1].std", None),
            ("parameters[1].std", 0.0),
            ("parameters[1].upper", 0.07),
            ("parameters[2].effect_width", -1.0),
            ("parameters[3].nominal", "three"),
            ("local.outputs.mean_speed_m_s.gradient.drag.friction_scale", "steep"),
            ("local.outputs.top_speed_m_s", {"gradient": {}}),
            ("local.outputs.mean_drag_N.gradient.hull.length_m", 1.0),
            ("verification.tolerance", 0.0),
            ("verification.checks[0].passed", "yes"),
            ("verification.checks[1].parameter", "hull.length_m"),
            ("morris.trajectories", 2.5),
            ("morris.survivors[0]", "hull.length_m"),
            ("sobol.confidence", 95),
            ("sobol.outputs.mean_speed_m_s.indices.water.depth_m",
             {"first": 0.1, "total": 0.2}),
            ("dgsm.outputs.pitch_rms_deg.variance", [1e-4]),
            ("evaluations.failed", None),
            ("evaluations.failures[0].index", "17"),
            ("provenance.ranks", "two"),
            ("provenance.seeds.sobol", 2.5),
        ]
        for key, value in cases:
            with self.subTest(key=key):
                self.assert_refused(_changed(key, value), f"'{key}'")
        with self.subTest(key="invalid JSON"):
            self.assert_refused('{"title": ', "not valid JSON")

    def test_wrong_usage(self):
        self.check_wrong_usage(sample_data())

    def test_refused_data_leaves_old_page(self):
        out_path = os.path.join(self.directory, "refused.html")
        with open(out_path, "w", encoding="utf-8") as stream:
            stream.write("old page")
        process, _ = self.run_report(_without("outputs"), name="refused")
        self.assertEqual(process.returncode, 2, process.stderr)
        with open(out_path, encoding="utf-8") as stream:
            self.assertEqual(stream.read(), "old page")
        self.assertFalse(os.path.exists(out_path + ".tmp"))

    def test_unwritable_output(self):
        data_path = os.path.join(self.directory, "sensitivity.json")
        occupied = os.path.join(self.directory, "occupied.html")
        os.mkdir(occupied)
        for out_path in (os.path.join(self.directory, "no", "such", "page.html"), occupied):
            with self.subTest(out=os.path.basename(out_path)):
                process, _ = self.run_report(minimal_data(), arguments=[data_path, out_path])
                self.assertEqual(process.returncode, 1, process.stderr)
                self.assertIn("cannot write", process.stderr)
                self.assertFalse(os.path.exists(out_path + ".tmp"))
        self.assertTrue(os.path.isdir(occupied))

    def test_not_written_half(self):
        """A page whose rendering fails part way leaves the old page and no temporary file."""
        out_path = os.path.join(self.directory, "page.html")
        with open(out_path, "w", encoding="utf-8") as stream:
            stream.write("old page")
        report = sensitivity_report.parse_report(minimal_data())
        page = sensitivity_report.build_page(report, "sensitivity.json")

        class Failing(io.StringIO):
            """A stream that takes half the page, then fails (a full disc)."""
            def write(self, text):
                super().write(text[:len(text) // 2])
                raise OSError(28, "No space left on device")

        import builtins
        real_open = builtins.open

        def failing_open(path, mode="r", *args, **kwargs):
            if str(path).endswith(".tmp") and "w" in mode:
                real_open(path, mode, *args, **kwargs).close()
                return Failing()
            return real_open(path, mode, *args, **kwargs)

        builtins.open = failing_open
        try:
            with self.assertRaises(OSError):
                page.write(out_path)
        finally:
            builtins.open = real_open
        with open(out_path, encoding="utf-8") as stream:
            self.assertEqual(stream.read(), "old page")
        self.assertFalse(os.path.exists(out_path + ".tmp"))
        page.write(out_path)
        with open(out_path, encoding="utf-8") as stream:
            self.assertTrue(stream.read().endswith("</body>\n</html>\n"))

    def test_nan_in_json(self):
        """NaN written by a JSON writer that allows it is read as "not available"."""
        data = minimal_data()
        data["local"]["outputs"]["mean_speed_m_s"]["gradient"][NAMES[0]] = math.nan
        text = json.dumps(data)
        self.assertIn("NaN", text)
        process, out_path = self.run_report(text)
        self.assertEqual(process.returncode, 0, process.stderr)
        with open(out_path, encoding="utf-8") as stream:
            rows = self.table_rows(stream.read(), "Gradients of mean_speed_m_s")
        self.assertEqual(rows[1][1], DASH)
        self.assertEqual(rows[1][4], DASH)


if __name__ == "__main__":
    unittest.main()
