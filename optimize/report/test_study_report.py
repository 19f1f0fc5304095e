#!/usr/bin/env python3
"""Tests of study_report.py, run as a subprocess on sample DATA.json files.

    python3 optimize/report/test_study_report.py

Plain unittest; exit code 0 when every test passes. Each case writes its data
and page into a temporary directory. When the python3 first on PATH lacks
matplotlib (a pyenv or venv interpreter), the test re-runs itself under
/usr/bin/python3, whose python3-matplotlib Debian provides.
"""

import sys

sys.dont_write_bytecode = True

import report_input  # noqa: E402

report_input.ensure_modules("test_study_report", ("matplotlib",), ("python3-matplotlib",))

import copy  # noqa: E402
import math  # noqa: E402
import unittest  # noqa: E402

import report_test_support as support  # noqa: E402

REQUIRED_KEYS = ("title", "objective", "algorithm", "termination", "history",
                 "variables", "objective_values")
HOSTILE_TITLE = 'rowflow study: quad_timing <script>alert("x")</script> & co'


def _stroke_curve(amplitude):
    """One stroke sampled at 50 points: time [s], speed [m/s], pitch [deg], heave [m]."""
    times = [1.6 * i / 49 for i in range(50)]
    phase = [2.0 * math.pi * t / 1.6 for t in times]
    return {"time_s": times,
            "speed_m_s": [5.9 + amplitude * math.sin(p) for p in phase],
            "pitch_deg": [0.2 * amplitude * math.cos(p) for p in phase],
            "heave_m": [0.01 * math.sin(2.0 * p) if i != 7 else None
                        for i, p in enumerate(phase)]}


def _history(constrained):
    """Twelve evaluations: one failed (null objective), a null gradient norm, and
    (constrained) violations shrinking to zero with two infeasible points."""
    entries = []
    for i in range(12):
        violation = 10.0 ** (-i) if constrained and i < 8 else 0.0
        entries.append({
            "eval": i, "objective": None if i == 5 else 5.9 + 0.05 * (1.0 - 0.7 ** i),
            "max_violation": violation if constrained else None,
            "gradient_norm": None if i in (3, 5) else 0.01 * 0.5 ** i,
            "feasible": (violation < 1e-3) if constrained else True,
            "elapsed_s": 10.0 * (i + 1)})
    return entries


def sample_data(constrained=True, stroke=True):
    """A DATA.json as the C++ side writes it."""
    data = {
        "title": HOSTILE_TITLE,
        "study_path": "experiments/quad_study.toml", "fingerprint": "0123abcd4567ef89",
        "code_version": "0.1.0 (git abc123)",
        "command": "rowflow optimize experiments/quad_study.toml --out out/quad",
        "generated": "2026-12-13T20:00:00Z",
        "objective": {"name": "mean_speed_m_s", "unit": "m/s", "sense": "maximize"},
        "algorithm": "nlopt LD_SLSQP", "termination": "XTOL_REACHED",
        "evaluations": 12, "wall_time_s": 312.5,
        "history": _history(constrained),
        "variables": [
            {"name": "crew.rower_2.phase_offset", "unit": "1", "lower": -0.1, "upper": 0.1,
             "baseline": 0.0, "optimum": 0.03},
            {"name": "crew.rower_3.phase_offset", "unit": "1", "lower": -0.1, "upper": 0.1,
             "baseline": 0.0, "optimum": -0.045},
            {"name": "stroke.rate_spm", "unit": "1/min", "lower": None, "upper": None,
             "baseline": 34.0, "optimum": 35.0}],
        "constraints": [
            {"name": "mean_power_W", "unit": "W", "kind": "=", "bound": 2000.0,
             "baseline": 2000.0, "optimum": 1999.9},
            {"name": "pitch_rms_deg", "unit": "deg", "kind": "<=", "bound": 0.5,
             "baseline": 0.45, "optimum": None}] if constrained else [],
        "objective_values": {"baseline": 5.9, "optimum": 5.95},
        "confirmation": {"mesh": "default", "baseline_mean_speed_m_s": 5.94,
                         "optimum_mean_speed_m_s": None},
        "notes": ["coarse mesh used for the optimization", "a <b>bold</b> & claim"],
    }
    if stroke:
        data["stroke"] = {"baseline": _stroke_curve(0.4), "optimum": _stroke_curve(0.3)}
    return data


class StudyReportTest(support.ReportTestCase):
    """study_report.py on sample data: the page it writes, and its refusals."""

    SCRIPT_NAME = "study_report.py"
    DATA_NAME = "study"
    MIN_IMAGE_PIXELS = 10000

    def check_page(self, data, expected_images):
        """Runs the report on `data` and checks the page it writes; returns (page, text)."""
        return super().check_page(data, expected_images, (
            HOSTILE_TITLE, "XTOL_REACHED", "nlopt LD_SLSQP", "crew.rower_3.phase_offset",
            "Provenance"))

    def check_full_content(self, text):
        """The page shows the optional parts of sample_data() too, escaped."""
        for expected in ("mean_speed_m_s [m/s], maximize", "0123abcd4567ef89", "coarse mesh",
                         "a <b>bold</b> & claim", "baseline_mean_speed_m_s", "+0.847",
                         "312.5 s (5 min 12.5 s)"):
            self.assertIn(expected, text)

    def test_constrained_with_stroke(self):
        _, text = self.check_page(sample_data(constrained=True, stroke=True), 3)
        self.check_full_content(text)
        for expected in ("mean_power_W", "pitch_rms_deg", "One stroke", "\u2264 0.5"):
            self.assertIn(expected, text)

    def test_unconstrained_without_stroke(self):
        _, text = self.check_page(sample_data(constrained=False, stroke=False), 2)
        self.check_full_content(text)
        self.assertNotIn("One stroke", text)
        self.assertIn("no constraints", text)

    def test_minimal_data(self):
        data = {key: sample_data()[key] for key in REQUIRED_KEYS}
        data["objective"] = {"name": "drag_N", "sense": "minimize"}
        data["history"][0]["gradient_norm"] = None
        self.check_page(data, 2)

    def test_same_input_same_page(self):
        self.check_same_page_twice(sample_data())

    def test_missing_required_key(self):
        for key in REQUIRED_KEYS + ("objective.sense", "objective_values.optimum"):
            with self.subTest(key=key):
                data = sample_data()
                parent, _, leaf = key.rpartition(".")
                del (data[parent] if parent else data)[leaf]
                self.assert_refused(data, key)

    def test_bad_values(self):
        cases = {"objective.sense": ("objective", "sense", "maximise"),
                 "history[2].objective": ("history", 2, {"objective": "fast"}),
                 "stroke.optimum.heave_m": ("stroke", "optimum", {**_stroke_curve(0.3),
                                                                  "heave_m": [0.0]})}
        for key, (top, index, value) in cases.items():
            with self.subTest(key=key):
                data = copy.deepcopy(sample_data())
                data[top][index] = value
                self.assert_refused(data, key)
        with self.subTest(key="invalid JSON"):
            self.assert_refused('{"title": ', "not valid JSON")


if __name__ == "__main__":
    unittest.main()
