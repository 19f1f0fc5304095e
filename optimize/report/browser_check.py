#!/usr/bin/env python3
"""Checks a report page in headless Chromium: it renders, its images load and
it raises no errors.

    python3 browser_check.py PAGE.html SCREENSHOT.png

Runs Debian's `chromium` (the command in $CHROMIUM, else `chromium` on PATH)
headless twice on PAGE.html, with a temporary profile (--user-data-dir) each
time, and checks:

  1. the screenshot (--screenshot, written to SCREENSHOT.png, a window of
     WINDOW pixels) is not blank: more than MIN_FOREGROUND_FRACTION of its
     pixels differ from the most common colour, and it has at least
     MIN_COLOURS distinct colours;
  2. the page raises no error: Chromium's log on stderr (--enable-logging=stderr
     --v=0) has no line of a console message at ERROR or FATAL severity and no
     "Uncaught" (an exception no script caught). Chromium 156 logs the page's
     console messages at INFO whatever their level, so a console.error() the
     page itself writes is not told from a console.log(); uncaught exceptions are;
  3. every <img> of the page loaded: the DOM Chromium dumps after the load
     event (--dump-dom, with --virtual-time-budget so that timers run) has
     <body data-images-loaded="LOADED/TOTAL"> with LOADED = TOTAL = the number
     of <img> elements in PAGE.html. sensitivity_report.py's pages set that
     attribute themselves (sensitivity_report.IMAGES_LOADED_SCRIPT); for a
     page without that script (the study and calibration reports) the DOM is
     that of a temporary copy with the script added at the end of <body> and
     a <base> naming PAGE.html's directory, so that relative references
     resolve as they would for the page itself.

Exit codes: 0 every check passed; 1 a check failed (one line per failure on
stderr), or Chromium failed or timed out; 2 usage, PAGE.html unreadable,
SCREENSHOT.png's directory missing, or chromium not found.
"""

import argparse
import html.parser
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile

if __name__ == "__main__":
    sys.dont_write_bytecode = True
    import report_input
    report_input.ensure_modules("browser_check", ("matplotlib", "numpy"),
                                ("python3-matplotlib", "python3-numpy"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

from sensitivity_report import IMAGES_LOADED_ATTRIBUTE, IMAGES_LOADED_SCRIPT  # noqa: E402

SCRIPT = "browser_check"

WINDOW = (1280, 4000)
"""The headless window (and so the screenshot) [pixels]: width, height."""

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                  f"--window-size={WINDOW[0]},{WINDOW[1]}", "--no-first-run",
                  "--disable-dev-shm-usage")
"""Flags of every Chromium run (a temporary --user-data-dir is added)."""

LOG_FLAGS = ("--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom")
"""Flags of the run that dumps the DOM and logs the console on stderr."""

TIMEOUT_S = 120.0
"""Wall time one Chromium run may take [s]."""

MIN_FOREGROUND_FRACTION = 0.01
"""A screenshot is blank unless more than this fraction of its pixels differ
from its most common colour [1]."""

MIN_COLOURS = 16
"""A screenshot is blank unless it has at least this many distinct colours."""

CONSOLE_ERROR = re.compile(r":(ERROR|FATAL):CONSOLE|Uncaught")
"""A line of Chromium's stderr log that reports an error of the page."""

NOT_FOUND = "chromium not found: install Debian's chromium (scripts/install-deps)"


class UsageError(Exception):
    """The check cannot run (exit code 2)."""


class PageImages(html.parser.HTMLParser):
    """Counts <img> elements and reads <body data-images-loaded>."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.images = 0
        self.loaded = None

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images += 1
        elif tag == "body":
            self.loaded = dict(attrs).get(IMAGES_LOADED_ATTRIBUTE, self.loaded)

    @classmethod
    def of(cls, text):
        """The parser fed with `text`."""
        parser = cls()
        parser.feed(text)
        parser.close()
        return parser


def find_chromium():
    """The path of the Chromium command ($CHROMIUM, else `chromium`), or UsageError."""
    command = os.environ.get("CHROMIUM") or "chromium"
    path = shutil.which(command)
    if path is None:
        where = f" ($CHROMIUM is '{command}')" if os.environ.get("CHROMIUM") else ""
        raise UsageError(NOT_FOUND + where)
    return path


def run_chromium(chromium, flags, url):
    """Runs `chromium` with CHROMIUM_FLAGS, `flags` and a temporary profile on
    `url`; returns (exit code, stdout, stderr); exit code None on a timeout
    (the run's process group is then killed)."""
    # Chromium's helpers may still be writing the profile as it is removed.
    with tempfile.TemporaryDirectory(prefix="browser_check_profile_",
                                     ignore_cleanup_errors=True) as profile:
        command = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *flags, url]
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   stdin=subprocess.DEVNULL, text=True, errors="replace",
                                   start_new_session=True)
        try:
            out, err = process.communicate(timeout=TIMEOUT_S)
            code = process.returncode
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            out, err = process.communicate()
            code = None
    return code, out, err


def _failed_run(what, code, err):
    """The message for a Chromium run that did not end well, with the end of its log."""
    if code is None:
        return f"chromium did not finish the {what} within {TIMEOUT_S:g} s"
    tail = [line for line in err.splitlines() if "dbus" not in line][-5:]
    return f"chromium exited with {code} in the {what}: " + " | ".join(tail)


def screenshot_failures(path):
    """Why the PNG at `path` counts as blank (an empty list when it does not),
    and a summary of it."""
    try:
        pixels = matplotlib.image.imread(path, format="png")
    except (OSError, ValueError, SyntaxError) as error:
        return [f"the screenshot {path} is not a readable PNG: {error}"], ""
    if pixels.ndim == 2:
        pixels = pixels[:, :, np.newaxis]
    height, width = pixels.shape[:2]
    if pixels.dtype != np.uint8:
        pixels = np.rint(np.clip(pixels, 0.0, 1.0) * 255.0).astype(np.uint32)
    colour = pixels[:, :, :3].astype(np.uint32)
    codes = np.zeros((height, width), dtype=np.uint32)
    for channel in range(colour.shape[2]):
        codes = (codes << 8) | colour[:, :, channel]
    values, counts = np.unique(codes, return_counts=True)
    foreground = 1.0 - counts.max() / codes.size if codes.size else 0.0
    summary = (f"screenshot {width}x{height}, {100.0 * foreground:.1f} % of pixels not "
               f"the background colour, {values.size} colours")
    failures = []
    if foreground <= MIN_FOREGROUND_FRACTION:
        failures.append(f"the screenshot is blank: {100.0 * foreground:.2f} % of its pixels "
                        f"differ from the most common colour (more than "
                        f"{100.0 * MIN_FOREGROUND_FRACTION:g} % needed)")
    if values.size < MIN_COLOURS:
        failures.append(f"the screenshot is blank: {values.size} distinct colours "
                        f"(at least {MIN_COLOURS} needed)")
    return failures, summary


def console_failures(log):
    """One message per line of Chromium's stderr `log` that reports a page error."""
    return [f"console error: {line.strip()}" for line in log.splitlines()
            if CONSOLE_ERROR.search(line)]


def image_failures(dom, expected):
    """Why the dumped `dom` does not show all `expected` images loaded (an
    empty list when it does), and a summary."""
    reported = PageImages.of(dom).loaded
    if reported is None:
        return [f"the page did not report its images: no {IMAGES_LOADED_ATTRIBUTE} "
                "attribute on <body> in the DOM after the load event (a script failed, "
                "or the load event never came)"], ""
    match = re.fullmatch(r"(\d+)/(\d+)", reported.strip())
    if match is None:
        return [f"<body {IMAGES_LOADED_ATTRIBUTE}=\"{reported}\"> is not LOADED/TOTAL"], ""
    loaded, total = int(match.group(1)), int(match.group(2))
    failures = []
    if loaded != total:
        failures.append(f"{total - loaded} of {total} images did not load "
                        "(not complete, or no natural width)")
    if total != expected:
        failures.append(f"the browser counted {total} images, the page has {expected} <img>")
    return failures, f"images loaded {loaded}/{total}"


def instrumented_copy(page, page_path, directory):
    """A copy of `page` (the text of `page_path`) in `directory` with
    IMAGES_LOADED_SCRIPT at the end of <body> and a <base> naming page_path's
    directory; returns the copy's path."""
    base = f'<base href="{pathlib.Path(os.path.dirname(page_path)).as_uri()}/">'
    if re.search(r"<base[\s>]", page, re.IGNORECASE) is None:
        head = re.search(r"<head[^>]*>", page, re.IGNORECASE)
        page = (page[:head.end()] + base + page[head.end():]) if head else base + page
    end = page.lower().rfind("</body>")
    page = (page[:end] + IMAGES_LOADED_SCRIPT + page[end:]) if end >= 0 else (
        page + IMAGES_LOADED_SCRIPT)
    copy_path = os.path.join(directory, "page.html")
    with open(copy_path, "w", encoding="utf-8") as stream:
        stream.write(page)
    return copy_path


def check(page_path, screenshot_path, chromium):
    """Runs the checks; returns (failures, summary lines, notes)."""
    try:
        with open(page_path, encoding="utf-8", errors="replace") as stream:
            page = stream.read()
    except OSError as error:
        raise UsageError(f"cannot read {page_path}: {error.strerror}") from error
    directory = os.path.dirname(os.path.abspath(screenshot_path))
    if not os.path.isdir(directory):
        raise UsageError(f"cannot write {screenshot_path}: no directory {directory}")
    page_path = os.path.abspath(page_path)
    screenshot_path = os.path.abspath(screenshot_path)
    failures, summaries, notes = [], [], []

    if os.path.exists(screenshot_path):
        os.remove(screenshot_path)
    code, _, err = run_chromium(chromium, [f"--screenshot={screenshot_path}"],
                                pathlib.Path(page_path).as_uri())
    if code != 0 or not os.path.exists(screenshot_path):
        failures.append(_failed_run("screenshot", code, err) if code != 0 else
                        f"chromium wrote no screenshot {screenshot_path}")
    else:
        found, summary = screenshot_failures(screenshot_path)
        failures += found
        summaries.append(summary)

    with tempfile.TemporaryDirectory(prefix="browser_check_page_") as scratch:
        target = page_path
        if IMAGES_LOADED_SCRIPT not in page:
            target = instrumented_copy(page, page_path, scratch)
            notes.append("the page has no images-loaded script: its images were counted "
                         "in a copy with the script added")
        code, dom, err = run_chromium(chromium, LOG_FLAGS, pathlib.Path(target).as_uri())
        err = err.replace(pathlib.Path(target).as_uri(), pathlib.Path(page_path).as_uri())
    failures += console_failures(err)
    if code != 0:
        failures.append(_failed_run("DOM dump", code, err))
    else:
        found, summary = image_failures(dom, PageImages.of(page).images)
        failures += found
        summaries.append(summary)
        if not console_failures(err):
            summaries.append("no console errors")
    return failures, [s for s in summaries if s], notes


def main(argv=None):
    """Runs the command line; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog=f"{SCRIPT}.py",
        description="Checks a report page in headless Chromium: a non-blank screenshot, "
                    "no console errors, every image loaded.")
    parser.add_argument("page", metavar="PAGE.html", help="the page to check")
    parser.add_argument("screenshot", metavar="SCREENSHOT.png",
                        help="where to write the screenshot")
    args = parser.parse_args(argv)
    try:
        chromium = find_chromium()
        failures, summaries, notes = check(args.page, args.screenshot, chromium)
    except UsageError as error:
        print(f"{SCRIPT}: {error}", file=sys.stderr)
        return 2
    for note in notes:
        print(f"{SCRIPT}: {args.page}: note: {note}", file=sys.stderr)
    for failure in failures:
        print(f"{SCRIPT}: {args.page}: {failure}", file=sys.stderr)
    verdict = "FAILED" if failures else "ok"
    print(f"{SCRIPT}: {args.page}: {verdict}: {'; '.join(summaries) or 'nothing checked'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
