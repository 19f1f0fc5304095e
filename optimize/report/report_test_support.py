"""What the tests of the report scripts share: running a script as a
subprocess on a DATA.json in a temporary directory, and checking the page it
writes (well-formed, self-contained, figures that decode and are not blank) or
its refusal of bad data (exit code 2, the key named, nothing written).

Imports matplotlib: a test runs report_input.ensure_modules before importing
this module.
"""

import base64
import html.parser
import io
import json
import os
import re
import struct
import subprocess
import sys
import tempfile
import unittest

import matplotlib

matplotlib.use("Agg")

import matplotlib.image  # noqa: E402

DIRECTORY = os.path.dirname(os.path.abspath(__file__))
"""optimize/report/, where the report scripts are."""

DATA_URI_PNG = "data:image/png;base64,"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
VOID_ELEMENTS = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link",
                 "meta", "source", "track", "wbr"}
"""HTML elements that have no end tag."""

PINNED_TIME = {"SOURCE_DATE_EPOCH": "1800000000"}
PINNED_TIME_TEXT = b"2027-01-15T08:00:00Z"
"""An environment pinning the page's generation time, and that time as the page shows it."""


class PageParser(html.parser.HTMLParser):
    """Collects src and href attributes and the text; checks that non-void
    elements nest and close."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.sources, self.open, self.errors, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.sources += [value or "" for name, value in attrs if name in ("src", "href")]
        if tag not in VOID_ELEMENTS:
            self.open.append(tag)

    def handle_endtag(self, tag):
        if not self.open or self.open[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.open[-1] if self.open else None}>")
        else:
            self.open.pop()

    def handle_data(self, data):
        self.text.append(data)


class ReportTestCase(unittest.TestCase):
    """A test of the report script SCRIPT_NAME (in DIRECTORY), each case in a
    temporary directory of its own where DATA.json and the page are written."""

    SCRIPT_NAME = None
    """The report script's file name, "study_report.py"."""

    DATA_NAME = "report"
    """The default name of a case's files: NAME.json, NAME.html."""

    MIN_IMAGE_PIXELS = 0
    """A figure must have more pixels than this."""

    @property
    def script(self):
        """The report script's path."""
        return os.path.join(DIRECTORY, self.SCRIPT_NAME)

    def setUp(self):
        prefix = os.path.splitext(self.SCRIPT_NAME)[0] + "_test_"
        self._directory = tempfile.TemporaryDirectory(prefix=prefix)
        self.directory = self._directory.name

    def tearDown(self):
        self._directory.cleanup()

    def run_report(self, data, name=None, arguments=None, environment=None):
        """Writes `data` (an object, or the file's text) as NAME.json and runs
        the report on it (with `arguments` instead of DATA.json OUT.html when
        given, with `environment` added); returns (process, out path)."""
        name = name or self.DATA_NAME
        data_path = os.path.join(self.directory, f"{name}.json")
        out_path = os.path.join(self.directory, f"{name}.html")
        with open(data_path, "w", encoding="utf-8") as stream:
            stream.write(data if isinstance(data, str) else json.dumps(data))
        process = subprocess.run(
            [sys.executable, self.script] + (arguments if arguments is not None
                                             else [data_path, out_path]),
            capture_output=True, text=True, timeout=60,
            env=dict(os.environ, **(environment or {})))
        return process, out_path

    def check_page(self, data, expected_images, expected_text=()):
        """Runs the report on `data` and checks the page it writes: written
        whole, well-formed, `expected_images` figures that are PNGs and not
        blank, no reference outside the page, each of `expected_text` in its
        text. Returns (page, text)."""
        process, out_path = self.run_report(data)
        self.assertEqual(process.returncode, 0, process.stderr)
        self.assertFalse(os.path.exists(out_path + ".tmp"))
        with open(out_path, encoding="utf-8") as stream:
            page = stream.read()
        parser = PageParser()
        parser.feed(page)
        parser.close()
        self.assertEqual(parser.errors, [])
        self.assertEqual(parser.open, [])
        self.assertEqual(page.count(f'<img src="{DATA_URI_PNG}'), expected_images)
        self.assertEqual(len(parser.sources), expected_images)
        for source in parser.sources:
            self.check_png(source)
        self.check_self_contained(page)
        text = "".join(parser.text)
        for expected in expected_text:
            self.assertIn(expected, text)
        return page, text

    def check_self_contained(self, page):
        """`page` refers to no URL or file and runs no script: its only
        sources are embedded PNG images."""
        for forbidden in ("http:", "https:", "<script", "url("):
            self.assertNotIn(forbidden, page)
        for source in re.findall(r"""(?:src|href)\s*=\s*["']?([^"'\s>]*)""", page):
            self.assertTrue(source.startswith(DATA_URI_PNG), source[:40])

    def check_png(self, source):
        """`source` is a data URI of a PNG of more than MIN_IMAGE_PIXELS pixels
        whose pixels are not all one value."""
        self.assertTrue(source.startswith(DATA_URI_PNG))
        png = base64.b64decode(source.split(",", 1)[1], validate=True)
        self.assertTrue(png.startswith(PNG_SIGNATURE))
        width, height = struct.unpack(">II", png[16:24])
        self.assertGreater(width, 0)
        self.assertGreater(height, 0)
        self.assertGreater(width * height, self.MIN_IMAGE_PIXELS)
        pixels = matplotlib.image.imread(io.BytesIO(png), format="png")
        self.assertEqual(pixels.shape[:2], (height, width))
        self.assertTrue((pixels != pixels[0, 0]).any(), "image is blank: one pixel value")

    def check_same_page_twice(self, data):
        """Two runs on `data` with the generation time pinned write the same bytes."""
        first, out_path = self.run_report(data, environment=PINNED_TIME)
        with open(out_path, "rb") as stream:
            page = stream.read()
        second, _ = self.run_report(data, environment=PINNED_TIME)
        self.assertEqual((first.returncode, second.returncode), (0, 0), second.stderr)
        with open(out_path, "rb") as stream:
            self.assertEqual(stream.read(), page)
        self.assertIn(PINNED_TIME_TEXT, page)

    def assert_refused(self, data, named):
        """The report exits with 2, says `named` on stderr, and writes nothing."""
        process, out_path = self.run_report(data, name="refused")
        self.check_refused(process, out_path, named)

    def check_refused(self, process, out_path, named):
        """`process` exited with 2, said `named` on stderr and wrote neither
        `out_path` nor its temporary file."""
        self.assertEqual(process.returncode, 2, process.stderr)
        self.assertIn(named, process.stderr)
        self.assertFalse(os.path.exists(out_path))
        self.assertFalse(os.path.exists(out_path + ".tmp"))

    def check_wrong_usage(self, data):
        """Usage errors (no arguments, one, three) exit with 2, say "usage"
        and write nothing beside the data file."""
        data_path = os.path.join(self.directory, "refused.json")
        for arguments in ([], [data_path], [data_path, data_path + ".html", "extra"]):
            with self.subTest(arguments=len(arguments)):
                process, _ = self.run_report(data, name="refused", arguments=arguments)
                self.assertEqual(process.returncode, 2, process.stderr)
                self.assertIn("usage", process.stderr)
                self.assertEqual(os.listdir(self.directory), ["refused.json"])
