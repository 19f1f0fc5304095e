#!/usr/bin/env python3
"""Tests of study_report.py, run as a subprocess on sample DATA.json files.

    python3 optimize/report/test_study_report.py

Plain unittest; exit code 0 when every test passes. Each case writes its data
and page into a temporary directory. When the python3 first on PATH lacks
matplotlib (a pyenv or venv interpreter), the test re-runs itself under
/usr/bin/python3, whose python3-matplotlib Debian provides.
"""

import os
import sys

DEBIAN_PYTHON = "/usr/bin/python3"


def _reexec_with_matplotlib():
    """Re-runs this file under DEBIAN_PYTHON when this interpreter has no matplotlib."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        if (os.environ.get("ROWFLOW_REPORT_REEXEC") is None and os.path.exists(DEBIAN_PYTHON)
                and os.path.realpath(DEBIAN_PYTHON) != os.path.realpath(sys.executable)):
            os.environ["ROWFLOW_REPORT_REEXEC"] = "1"
            os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
        raise


_reexec_with_matplotlib()

import base64  # noqa: E402
import copy  # noqa: E402
import html.parser  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import unittest  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.image  # noqa: E402

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "study_report.py")
REQUIRED_KEYS = ("title", "objective", "algorithm", "termination", "history",
                 "variables", "objective_values")
IMAGE_PREFIX = '<img src="data:image/png;base64,'
VOID_ELEMENTS = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link",
                 "meta", "source", "track", "wbr"}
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


class _PageParser(html.parser.HTMLParser):
    """Collects <img> sources and checks that non-void elements nest and close."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.images, self.open, self.errors, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs).get("src", ""))
        if tag not in VOID_ELEMENTS:
            self.open.append(tag)

    def handle_endtag(self, tag):
        if not self.open or self.open[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.open[-1] if self.open else None}>")
        else:
            self.open.pop()

    def handle_data(self, data):
        self.text.append(data)


class StudyReportTest(unittest.TestCase):
    """study_report.py on sample data: the page it writes, and its refusals."""

    def setUp(self):
        self._directory = tempfile.TemporaryDirectory(prefix="study_report_test_")
        self.directory = self._directory.name

    def tearDown(self):
        self._directory.cleanup()

    def run_report(self, data, name="study", environment=None):
        """Writes `data` as NAME.json, runs the report; returns (process, out path)."""
        data_path = os.path.join(self.directory, f"{name}.json")
        out_path = os.path.join(self.directory, f"{name}.html")
        with open(data_path, "w", encoding="utf-8") as stream:
            stream.write(data if isinstance(data, str) else json.dumps(data))
        process = subprocess.run([sys.executable, SCRIPT, data_path, out_path],
                                 capture_output=True, text=True, timeout=60,
                                 env=dict(os.environ, **(environment or {})))
        return process, out_path

    def check_page(self, data, expected_images):
        """Runs the report on `data` and checks the page it writes; returns the page."""
        process, out_path = self.run_report(data)
        self.assertEqual(process.returncode, 0, process.stderr)
        self.assertFalse(os.path.exists(out_path + ".tmp"))
        with open(out_path, encoding="utf-8") as stream:
            page = stream.read()
        parser = _PageParser()
        parser.feed(page)
        parser.close()
        self.assertEqual(parser.errors, [])
        self.assertEqual(parser.open, [])
        self.assertEqual(page.count(IMAGE_PREFIX), expected_images)
        self.assertEqual(len(parser.images), expected_images)
        for source in parser.images:
            self.check_png(source)
        for forbidden in ("http://", "https://", 'src="/', "<script"):
            self.assertNotIn(forbidden, page)
        text = "".join(parser.text)
        for expected in (HOSTILE_TITLE, "XTOL_REACHED", "nlopt LD_SLSQP",
                         "crew.rower_3.phase_offset", "Provenance"):
            self.assertIn(expected, text)
        return page, text

    def check_full_content(self, text):
        """The page shows the optional parts of sample_data() too, escaped."""
        for expected in ("mean_speed_m_s [m/s], maximize", "0123abcd4567ef89", "coarse mesh",
                         "a <b>bold</b> & claim", "baseline_mean_speed_m_s", "+0.847",
                         "312.5 s (5 min 12.5 s)"):
            self.assertIn(expected, text)

    def check_png(self, source):
        """`source` is a data URI of a PNG whose pixels are not all one colour."""
        self.assertTrue(source.startswith("data:image/png;base64,"))
        png = base64.b64decode(source.split(",", 1)[1], validate=True)
        self.assertTrue(png.startswith(b"\x89PNG\r\n\x1a\n"))
        pixels = matplotlib.image.imread(io.BytesIO(png), format="png")
        self.assertGreater(pixels.shape[0] * pixels.shape[1], 10000)
        self.assertTrue((pixels != pixels[0, 0]).any(), "image is one colour")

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
        pinned = {"SOURCE_DATE_EPOCH": "1800000000"}
        first, out_path = self.run_report(sample_data(), environment=pinned)
        with open(out_path, "rb") as stream:
            page = stream.read()
        second, _ = self.run_report(sample_data(), environment=pinned)
        self.assertEqual((first.returncode, second.returncode), (0, 0), second.stderr)
        with open(out_path, "rb") as stream:
            self.assertEqual(stream.read(), page)
        self.assertIn(b"2027-01-15T08:00:00Z", page)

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

    def assert_refused(self, data, named):
        """The report exits with 2, names `named` on stderr, and writes nothing."""
        process, out_path = self.run_report(data, name="refused")
        self.assertEqual(process.returncode, 2, process.stderr)
        self.assertRegex(process.stderr, re.escape(named))
        self.assertFalse(os.path.exists(out_path))
        self.assertFalse(os.path.exists(out_path + ".tmp"))


if __name__ == "__main__":
    unittest.main()
