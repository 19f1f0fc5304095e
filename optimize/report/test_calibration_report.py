#!/usr/bin/env python3
"""Tests of calibration_report.py, run as a subprocess on sample DATA.json files.

    python3 optimize/report/test_calibration_report.py

Plain unittest; exit code 0 when every test passes. Each case writes its data
and page into a temporary directory. When the python3 first on PATH lacks
matplotlib (a pyenv or venv interpreter), the test re-runs itself under
/usr/bin/python3, whose python3-matplotlib and python3-numpy Debian provides.
"""

import os
import sys

sys.dont_write_bytecode = True

import report_input  # noqa: E402

report_input.ensure_modules("test_calibration_report", ("matplotlib", "numpy"),
                            ("python3-matplotlib", "python3-numpy"))

import concurrent.futures  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import unittest  # noqa: E402

import report_test_support as support  # noqa: E402

REQUIRED_KEYS = ("title", "termination", "iterations", "initial_cost", "final_cost",
                 "observations", "parameters", "history", "frames")
HOSTILE_TITLE = 'rowflow calibrate: scull <script>alert("x")</script> & waves'
UNIDENTIFIED = "drag.form_factor"
NX, NY = 20, 10
"""Pixels of a sample frame along x and y."""

FULL_FIGURES = 7
"""Figures of the full sample: correlation, singular values, convergence, two
frames, residual histogram, track."""


def _frame(index, time_s, kind):
    """A 20 x 10 pixel frame [m] over 19 m x 4.5 m: a wave of 8 mm amplitude;
    the model misses a 0.5 mm ripple; a few missing observed and modelled pixels."""
    x = [-5.0 + 1.0 * i for i in range(NX)]
    y = [-2.0 + 0.5 * j for j in range(NY)]
    observed, modelled = [], []
    for j, yj in enumerate(y):
        row_o, row_m = [], []
        for i, xi in enumerate(x):
            wave = 0.008 * math.sin(0.6 * xi + 0.3 * time_s) * math.exp(-0.1 * abs(yj))
            ripple = 0.0005 * math.sin(3.1 * xi + 2.3 * yj + index)
            row_o.append(None if (i + 3 * j + index) % 17 == 0 else wave + ripple)
            row_m.append(None if i >= NX - 2 and j < 3 else wave)
        observed.append(row_o)
        modelled.append(row_m)
    return {"index": index, "time_s": time_s, "frame": kind, "x_m": x, "y_m": y,
            "observed_m": observed, "modelled_m": modelled}


def _track():
    """Sixty samples over 6 s: surge from 0 to about 30 m with a millimetre misfit,
    heave [m] and pitch [rad] with small misfits, one missing observation."""
    times = [0.1 * k for k in range(60)]
    modelled = {"surge_m": [5.0 * t for t in times],
                "heave_m": [0.01 * math.sin(2.0 * t) for t in times],
                "pitch_rad": [0.004 * math.cos(2.0 * t) for t in times]}
    observed = {"surge_m": [s + 0.002 * math.sin(7.0 * t)
                            for s, t in zip(modelled["surge_m"], times)],
                "heave_m": [h + 0.0008 * math.cos(5.0 * t) if k != 11 else None
                            for k, (h, t) in enumerate(zip(modelled["heave_m"], times))],
                "pitch_rad": [p + 0.0002 * math.sin(3.0 * t)
                              for p, t in zip(modelled["pitch_rad"], times)]}
    return {"time_s": times, "observed": observed, "modelled": modelled}


def _history():
    """Six Ceres iterations with the cost falling from 4e3 to about 1e2."""
    return [{"iteration": k, "cost": 100.0 + 3900.0 * 0.3 ** k,
             "gradient_max_norm": 50.0 * 0.1 ** k, "step_norm": 0.0 if k == 0 else 0.2 * 0.4 ** k,
             "elapsed_s": 12.0 * (k + 1)} for k in range(6)]


def sample_data():
    """A full DATA.json as `rowflow calibrate` writes it: 3 parameters (one not
    identified), 2 frames, a track, history, draws."""
    return {
        "title": HOSTILE_TITLE,
        "study_path": "experiments/scull_calibration.toml",
        "code_version": "0.1.0 (git abc123)",
        "command": "rowflow calibrate experiments/scull_calibration.toml --out out/cal",
        "generated": "2026-12-13T20:00:00Z",
        "termination": "CONVERGENCE",
        "message": "Function tolerance reached. |cost_change|/cost: 3.1e-07 <= 1e-06",
        "iterations": 6, "initial_cost": 4000.0, "final_cost": 100.9,
        "observations": {"waves": 376, "track": 180, "uncovered": 6},
        "sigma": {"waves_m": 0.0005, "surge_m": 0.002, "heave_m": 0.001, "pitch_rad": None},
        "parameters": [
            {"name": "water.chezy", "unit": "m^0.5/s", "estimate": 61.2, "std": 0.8,
             "true": 60.0, "initial": 50.0, "lower": 20.0, "upper": 120.0, "identified": True},
            {"name": "drag.friction_scale", "unit": "1", "estimate": 1.04, "std": 0.02,
             "true": 1.0, "initial": 1.2, "lower": 0.5, "upper": 2.0, "identified": True},
            {"name": UNIDENTIFIED, "unit": "1", "estimate": 0.3, "std": None,
             "initial": 0.3, "lower": 0.0, "upper": 1.0, "identified": False}],
        "correlation": [[1.0, -0.72, None], [-0.72, 1.0, None], [None, None, 1.0]],
        "singular_values": [310.0, 42.0, 1e-7],
        "singular_directions": [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]],
        "identifiability_threshold": 1e-6,
        "history": _history(),
        "frames": [_frame(3, 1.25, "earth_fixed"), _frame(17, 4.75, "boat_fixed")],
        "track": _track(),
        "cost": {"forward_runs": 9, "tangent_sweeps": 7, "tangent_sweep_forward_units": 1.8,
                 "forward_units_per_iteration": 3.6, "target_forward_units_per_iteration": 4.0,
                 "wall_time_s": 312.5},
        "draws": {"count": 20, "parameters": [
            {"name": "water.chezy", "mean": 60.1, "spread": 0.9, "reported_std": 0.8,
             "ratio": 1.125, "true": 60.0},
            {"name": "drag.friction_scale", "mean": 1.01, "spread": 0.05, "reported_std": 0.02,
             "ratio": 2.5, "true": 1.0},
            {"name": UNIDENTIFIED, "mean": 0.3, "spread": None, "reported_std": None,
             "ratio": None, "true": None}]},
        "notes": ["synthetic data from rowflow synthesize", "a <b>bold</b> & claim"],
    }


def minimal_data():
    """Only the required keys: one parameter, no history, no frames."""
    return {"title": "minimal calibration", "termination": "NO_CONVERGENCE",
            "iterations": 0, "initial_cost": 12.0, "final_cost": 12.0,
            "observations": {"waves": 0, "track": 0, "uncovered": 0},
            "parameters": [{"name": "water.chezy", "estimate": 50.0, "std": None,
                            "identified": False}],
            "history": [], "frames": []}


class CalibrationReportTest(support.ReportTestCase):
    """calibration_report.py on sample data: the page it writes, and its refusals."""

    SCRIPT_NAME = "calibration_report.py"
    DATA_NAME = "calibration"

    def check_page(self, data, expected_images):
        """Runs the report on `data` and checks the page it writes; returns (page, text)."""
        return super().check_page(data, expected_images, (
            data["title"], data["termination"], "Parameters", "Provenance", "water.chezy"))

    _full = None
    """(page, text) of sample_data(), rendered and checked once for the tests that read it."""

    def full_page(self):
        """(page, text) of sample_data(), checked by check_page on first use."""
        if CalibrationReportTest._full is None:
            CalibrationReportTest._full = self.check_page(sample_data(), FULL_FIGURES)
        return CalibrationReportTest._full

    def test_full_sample(self):
        page, text = self.full_page()
        for expected in (
                "Function tolerance reached", "376", "\u03c3 wave elevation [m]",
                "\u03c3 pitch [rad]", "0.9 \u00d7 target (within target)",
                "312.5 s (5 min 12.5 s)", "estimate \u2212 true [std]", "+1.5", "+2",
                "Correlation of the estimates", "-0.720", "NO (below threshold)",
                "Convergence", "Frame 3, t = 1.250 s, earth-fixed",
                "Frame 17, t = 4.750 s, boat-fixed", "in units of \u03c3_waves",
                "standard normal", "Surge residual observed \u2212 modelled [mm]",
                "heave [mm] and pitch [mrad]", "Repeated calibrations", "20 calibrations",
                "synthetic data from rowflow synthesize", "a <b>bold</b> & claim",
                "experiments/scull_calibration.toml", "0.1.0 (git abc123)"):
            self.assertIn(expected, text)
        self.assertNotIn("<b>bold</b>", page)

    def test_unidentified_parameter_named(self):
        _, text = self.full_page()
        sentence = re.search(r"Not identified by the data[^:]*: (.*?)\.\n", text)
        self.assertIsNotNone(sentence, "no sentence naming the unidentified parameters")
        self.assertEqual(sentence.group(1).split(", "), [UNIDENTIFIED])
        self.assertIn("not identified", text)
        row = re.search(re.escape(UNIDENTIFIED) + r"1.*?not identified", text)
        self.assertIsNotNone(row, "the std cell of the unidentified parameter")

    def test_draws_consistency(self):
        page, _ = self.full_page()
        draws = page[page.index("Repeated calibrations (values"):]
        rows = [row for row in re.findall(r"<tr>(.*?)</tr>", draws) if "<td" in row][:3]
        self.assertEqual([re.findall(r">([^<]*)</td>$", row)[0] for row in rows],
                         ["yes", "no", "n/a"])

    def test_optional_sections_absent(self):
        data = sample_data()
        for key in ("track", "draws"):
            del data[key]
        data["frames"], data["history"] = [], []
        _, text = self.check_page(data, 2)
        self.assertIn("No wave frames are shown.", text)
        self.assertIn("No iterations were recorded.", text)
        for absent in ("Track", "Repeated calibrations", "standard normal"):
            self.assertNotIn(absent, text)
        with self.subTest(null="track and draws null"):
            data["track"], data["draws"] = None, None
            self.check_page(data, 2)

    def test_minimal_data(self):
        _, text = self.check_page(minimal_data(), 0)
        self.assertIn("Not identified by the data", text)
        for absent in ("Correlation", "Identifiability", "Notes", "true"):
            self.assertNotIn(absent, text)

    def test_track_surge_plotted_directly(self):
        data = minimal_data()
        track = _track()
        track["observed"]["surge_m"] = [0.05 * math.sin(t) for t in track["time_s"]]
        track["modelled"]["surge_m"] = [0.045 * math.sin(t) for t in track["time_s"]]
        data["track"] = track
        _, text = self.check_page(data, 1)
        self.assertIn("Surge [m], heave [mm] and pitch [mrad]", text)

    def test_frames_without_sigma(self):
        data = minimal_data()
        data["frames"] = [_frame(0, 0.0, "earth_fixed")]
        data["sigma"] = {"waves_m": None}
        _, text = self.check_page(data, 2)
        self.assertIn("in mm (\u03c3_waves is not available)", text)

    def test_same_input_same_page(self):
        data = minimal_data()
        data.update(frames=[_frame(0, 0.5, "earth_fixed")], history=_history(),
                    sigma=sample_data()["sigma"])
        self.check_same_page_twice(data)

    def test_missing_required_key(self):
        cases = []
        for key in REQUIRED_KEYS + ("observations.waves", "parameters[1].estimate",
                                    "frames[1].observed_m", "track.modelled.pitch_rad"):
            data = sample_data()
            parent, leaf = self._locate(data, key)
            del parent[leaf]
            cases.append((key, data))
        self.assert_all_refused(cases)

    def test_bad_values(self):
        def changed(key, value):
            """sample_data() with the value at key path `key` replaced by `value`
            (a function of the old value)."""
            data = sample_data()
            parent, leaf = self._locate(data, key)
            parent[leaf] = value(parent[leaf])
            return data

        self.assert_all_refused([
            ("frames[0].observed_m", changed("frames[0].observed_m", lambda rows: rows[:-1])),
            ("frames[0].observed_m[4]", changed("frames[0].observed_m[4]", lambda row: row[1:])),
            ("frames[0].observed_m", changed("frames[0].observed_m", lambda _: "pixels.bin")),
            ("frames[0].observed_m[2][5]", changed("frames[0].observed_m[2][5]", lambda _: "0.1")),
            ("frames[1].observed_m", changed("frames[1].observed_m", lambda rows: [rows])),
            ("frames[0].frame", changed("frames[0].frame", lambda _: "lab_fixed")),
            ("frames[1].x_m", changed("frames[1].x_m", lambda x: x[:3] + x[2:-1])),
            ("parameters", changed("parameters", lambda _: [])),
            ("parameters[2].identified", changed("parameters[2].identified", lambda _: "no")),
            ("iterations", changed("iterations", lambda _: "six")),
            ("correlation[1]", changed("correlation[1]", lambda row: row[:1])),
            ("track.observed.heave_m", changed("track.observed.heave_m", lambda h: h[:-1]))])

    def test_not_json(self):
        self.assert_refused('{"title": ', "not valid JSON")
        self.assert_refused("", "not valid JSON")

    def test_wrong_usage(self):
        self.check_wrong_usage(sample_data())

    def test_unwritable_output(self):
        missing_directory = os.path.join(self.directory, "no", "such", "page.html")
        data_path = os.path.join(self.directory, "calibration.json")
        process, _ = self.run_report(minimal_data(), arguments=[data_path, missing_directory])
        self.assertEqual(process.returncode, 1, process.stderr)
        self.assertIn("cannot write", process.stderr)

    @staticmethod
    def _locate(data, key):
        """(container, index or key) of the key path `key` ("frames[1].observed_m") in `data`."""
        parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", key)]
        container = data
        for part in parts[:-1]:
            container = container[part]
        return container, parts[-1]

    def assert_all_refused(self, cases):
        """For every (key path, data) of `cases`: the report refuses the data,
        naming the key path in quotes. The reports run a few at a time (each is
        mostly interpreter and matplotlib start-up)."""
        workers = max(2, os.cpu_count() or 1)
        with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
            runs = list(pool.map(lambda item: self.run_report(item[1][1], f"refused_{item[0]}"),
                                 enumerate(cases)))
        for (named, _), (process, out_path) in zip(cases, runs):
            with self.subTest(key=named):
                self.check_refused(process, out_path, f"'{named}'")


if __name__ == "__main__":
    unittest.main()
