#!/usr/bin/env python3
"""Tests of browser_check.py: a sensitivity report passes in headless
Chromium, broken and blank pages fail.

    python3 optimize/report/test_browser_check.py

Plain unittest; exit code 0 when every test passes. The tests that need a
browser are skipped, saying why, only when Chromium is not installed ($CHROMIUM,
else `chromium` on PATH; Debian's package chromium, see scripts/install-deps).
When the python3 first on PATH lacks matplotlib or numpy, the test re-runs
itself under /usr/bin/python3.
"""

import sys

sys.dont_write_bytecode = True

import report_input  # noqa: E402

report_input.ensure_modules("test_browser_check", ("matplotlib", "numpy"),
                            ("python3-matplotlib", "python3-numpy"))

import os  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import unittest  # noqa: E402

import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

import report_test_support as support  # noqa: E402
import test_sensitivity_report as samples  # noqa: E402

CHROMIUM = shutil.which(os.environ.get("CHROMIUM") or "chromium")
"""The browser the check would use; None when it is not installed."""

NO_CHROMIUM = (f"chromium is not installed ({os.environ.get('CHROMIUM') or 'chromium'} "
               "not found; Debian's package chromium, scripts/install-deps)")

if CHROMIUM is None:
    print(f"test_browser_check: skipping the browser tests: {NO_CHROMIUM}", file=sys.stderr)

needs_chromium = unittest.skipIf(CHROMIUM is None, NO_CHROMIUM)

BROKEN_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>broken</title></head>
<body><h1>A page with a broken image</h1>
<p>Some text so that the screenshot is not blank.</p>
<img src="data:image/png;base64,AAAA" alt="broken">
<script>throw new Error("x")</script>
</body></html>
"""

BLANK_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>blank</title></head>
<body></body></html>
"""


class BrowserCheckTest(support.ReportTestCase):
    """browser_check.py on a sensitivity report and on pages that must fail."""

    SCRIPT_NAME = "sensitivity_report.py"
    DATA_NAME = "sensitivity"

    def browser_check(self, page_path, environment=None):
        """Runs browser_check.py on `page_path`; returns (process, screenshot path)."""
        screenshot = os.path.splitext(page_path)[0] + ".png"
        process = subprocess.run(
            [sys.executable, os.path.join(support.DIRECTORY, "browser_check.py"), page_path,
             screenshot], capture_output=True, text=True, timeout=400,
            env=dict(os.environ, **(environment or {})))
        return process, screenshot

    def write_page(self, name, text):
        """Writes `text` as NAME.html in the case's directory; returns its path."""
        path = os.path.join(self.directory, f"{name}.html")
        with open(path, "w", encoding="utf-8") as stream:
            stream.write(text)
        return path

    def report_page(self):
        """The sample sensitivity report, rendered: (its path, its text)."""
        process, page_path = self.run_report(samples.sample_data())
        self.assertEqual(process.returncode, 0, process.stderr)
        with open(page_path, encoding="utf-8") as stream:
            return page_path, stream.read()

    def assert_not_blank(self, screenshot):
        """The screenshot is a 1280 x 4000 PNG, more than 1 % of its pixels differ
        from the most common colour, and it has at least 16 colours."""
        pixels = matplotlib.image.imread(screenshot, format="png")
        self.assertEqual(pixels.shape[:2], (4000, 1280))
        colours = np.rint(pixels[:, :, :3] * 255.0).astype(np.uint32)
        codes = (colours[:, :, 0] << 16) | (colours[:, :, 1] << 8) | colours[:, :, 2]
        values, counts = np.unique(codes, return_counts=True)
        self.assertGreater(1.0 - counts.max() / codes.size, 0.01)
        self.assertGreaterEqual(values.size, 16)

    @needs_chromium
    def test_report_passes(self):
        page_path, page = self.report_page()
        images = page.count('<img src="data:image/png;base64,')
        self.assertEqual(images, samples.FULL_FIGURES)
        process, screenshot = self.browser_check(page_path)
        print(f"\n{process.stdout.strip()}", file=sys.stderr)
        self.assertEqual(process.returncode, 0, process.stdout + process.stderr)
        self.assertIn(f"images loaded {images}/{images}", process.stdout)
        self.assertIn("no console errors", process.stdout)
        self.assertNotIn("note:", process.stderr)
        self.assert_not_blank(screenshot)

    @needs_chromium
    def test_broken_page_fails(self):
        process, screenshot = self.browser_check(self.write_page("broken", BROKEN_PAGE))
        self.assertEqual(process.returncode, 1, process.stdout + process.stderr)
        self.assertIn("1 of 1 images did not load", process.stderr)
        self.assertRegex(process.stderr, r"console error: .*Uncaught Error: x")
        self.assertIn("FAILED", process.stdout)
        self.assertTrue(os.path.exists(screenshot))

    @needs_chromium
    def test_report_with_a_broken_figure_fails(self):
        """The report's own script counts a figure that does not decode."""
        page_path, page = self.report_page()
        second = [m.start(1) for m in re.finditer(r'<img src="data:image/png;base64,([^"]+)"',
                                                  page)][1]
        end = page.index('"', second)
        broken = self.write_page("broken_figure", page[:second] + "AAAA" + page[end:])
        process, _ = self.browser_check(broken)
        self.assertEqual(process.returncode, 1, process.stdout + process.stderr)
        self.assertIn(f"1 of {samples.FULL_FIGURES} images did not load", process.stderr)
        self.assertNotIn("console error", process.stderr)
        self.assertNotIn("note:", process.stderr)

    @needs_chromium
    def test_blank_page_fails(self):
        process, _ = self.browser_check(self.write_page("blank", BLANK_PAGE))
        self.assertEqual(process.returncode, 1, process.stdout + process.stderr)
        self.assertIn("the screenshot is blank", process.stderr)
        self.assertIn("images loaded 0/0", process.stdout)

    def test_chromium_missing(self):
        page_path = self.write_page("blank", BLANK_PAGE)
        process, screenshot = self.browser_check(
            page_path, environment={"CHROMIUM": os.path.join(self.directory, "no-chromium")})
        self.assertEqual(process.returncode, 2, process.stderr)
        self.assertIn("chromium not found: install Debian's chromium (scripts/install-deps)",
                      process.stderr)
        self.assertFalse(os.path.exists(screenshot))

    def test_usage(self):
        script = os.path.join(support.DIRECTORY, "browser_check.py")
        for arguments in ([], ["page.html"], [os.path.join(self.directory, "none.html"),
                                              os.path.join(self.directory, "shot.png")]):
            with self.subTest(arguments=arguments):
                process = subprocess.run([sys.executable, script, *arguments],
                                         capture_output=True, text=True, timeout=60)
                self.assertEqual(process.returncode, 2, process.stderr)


if __name__ == "__main__":
    unittest.main()
