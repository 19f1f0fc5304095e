"""Self-contained HTML report pages with embedded matplotlib figures.

A page (`HtmlReport`) is one HTML file that needs nothing else: the style
sheet is in the page, figures are PNG images embedded as base64 `data:` URIs,
there is no JavaScript and no reference to any URL or file. Every piece of
text given to the page is HTML-escaped. Given the same inputs the page is
byte-identical, apart from whatever generation time the caller puts in its
provenance block (`utc_now_iso` honours SOURCE_DATE_EPOCH to pin that too).

Reused by the optimization study report (study_report.py) and the wave
calibration report (calibration_report.py), and meant for the sensitivity
reports (tornado plots, Morris and Sobol charts) as well.
"""

import base64
import datetime
import html
import io
import math
import numbers
import os
import sys

import matplotlib

from report_input import is_number

matplotlib.use("Agg")

PNG_DPI = 100
"""Resolution of embedded figures [pixels per inch of figure size]."""

MISSING = "n/a"
"""What a table shows for a value that is not available (JSON null, NaN)."""

_STYLE = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 60em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; border-bottom: 2px solid #345; padding-bottom: 0.2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #bbb; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: 0.3em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; vertical-align: top; }
thead th { background: #eef2f6; }
tbody th { text-align: left; font-weight: normal; background: #f7f9fb; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.text { text-align: left; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.92em; color: #444; margin-top: 0.3em; }
code, .mono { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 0.9em; }
section.provenance { margin-top: 2.5em; font-size: 0.88em; color: #444; }
section.provenance td { word-break: break-all; }
""".strip()


def escape(text):
    """`text` (any object, via str) made safe as HTML element content or attribute value."""
    return html.escape(str(text), quote=True)


def utc_now_iso():
    """The current UTC time as ISO 8601 ("2026-12-13T20:00:00Z").

    When the environment sets SOURCE_DATE_EPOCH (seconds since 1970, the
    reproducible-builds convention) that time is returned instead, so that a
    page can be made fully byte-reproducible.
    """
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().lstrip("-").isdigit():
        moment = datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc)
    else:
        moment = datetime.datetime.now(datetime.timezone.utc)
    return moment.replace(microsecond=0).strftime("%Y-%m-%dT%H:%M:%SZ")


def page_origin(data_path, script, modules, generated=None):
    """The provenance rows saying how a report page itself came about: when it
    was generated (`generated`, by default now: utc_now_iso), from which report
    data file `data_path`, and by what: `script` with the versions of the
    imported `modules` (matplotlib, ...) and of Python."""
    versions = "".join(f", {module.__name__} {module.__version__}" for module in modules)
    return [("report generated", generated or utc_now_iso()),
            ("report data", data_path),
            ("report tool", f"{script}{versions}, Python {sys.version.split()[0]}")]


def is_missing(value):
    """Whether `value` means "not available": None or a NaN."""
    return value is None or (is_number(value) and math.isnan(value))


def format_value(value, digits=6):
    """A table cell's text for `value`: numbers to `digits` significant digits,
    None and NaN as MISSING, booleans as yes/no, anything else via str."""
    if is_missing(value):
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(value)
    if is_number(value):
        return f"{float(value):.{digits}g}"
    return str(value)


def format_duration(seconds):
    """A wall time [s] as "312.5 s (5 min 12.5 s)"; MISSING when not available."""
    if not math.isfinite(seconds):
        return MISSING
    text = f"{seconds:.4g} s"
    if seconds >= 60.0:
        hours, rest = divmod(seconds, 3600.0)
        minutes, secs = divmod(rest, 60.0)
        parts = ([f"{int(hours)} h"] if hours else []) + [f"{int(minutes)} min", f"{secs:.3g} s"]
        text += f" ({' '.join(parts)})"
    return text


def header_label(name, unit=None):
    """A column or axis label with its unit in brackets: "speed [m/s]".

    An empty or None unit gives the bare name; unit "1" (dimensionless) is
    shown as "[1]".
    """
    return f"{name} [{unit}]" if unit else str(name)


class Column:
    """A table column: its heading, the unit its values are in (None when the
    column is not one quantity), and whether its cells are numbers (right-aligned)."""

    def __init__(self, name, unit=None, numeric=True):
        self.name = name
        self.unit = unit
        self.numeric = numeric

    @property
    def label(self):
        """The heading with the unit in brackets."""
        return header_label(self.name, self.unit)


def new_figure(nrows=1, ncols=1, width_in=8.0, height_in=4.5, **subplot_kw):
    """A matplotlib Figure (not registered with pyplot) and its axes.

    Size in inches; the figure uses the constrained layout. `subplot_kw` goes to
    Figure.subplots (sharex, squeeze, gridspec_kw, ...). Returns (figure, axes).
    matplotlib.figure (0.2 s) is imported here, on first use, not with the module.
    """
    from matplotlib.figure import Figure
    figure = Figure(figsize=(width_in, height_in), dpi=PNG_DPI, layout="constrained")
    axes = figure.subplots(nrows, ncols, **subplot_kw)
    return figure, axes


def finish_panels(axes, xlabel):
    """Finishes a column of panels sharing an x axis that counts (iterations,
    evaluations): `xlabel` under the bottom panel, whole-number ticks, and a
    grid at the major ticks of every panel."""
    axes[-1].set_xlabel(xlabel)
    axes[-1].xaxis.get_major_locator().set_params(integer=True)
    for panel in axes:
        panel.grid(True, which="major", alpha=0.3)


def figure_png(figure, dpi=PNG_DPI):
    """The PNG bytes of `figure`, free of timestamps and software tags."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    return buffer.getvalue()


def _release(figure):
    """Drops pyplot's reference to `figure`, if pyplot holds one."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(figure)


def _cell(value, numeric):
    """One <td>: right-aligned in a `numeric` column, left-aligned otherwise."""
    css = "num" if numeric else "text"
    return f'<td class="{css}">{escape(format_value(value))}</td>'


class HtmlReport:
    """One self-contained HTML page, built top to bottom and written whole.

    Add content in reading order (heading, section or section_or_note,
    paragraph, bullets, key_values, table, figure, provenance), then `render()`
    to a string or `write(path)` atomically. All text arguments are plain text,
    never HTML.
    """

    def __init__(self, title):
        self.title = title
        self._body = [f"<h1>{escape(title)}</h1>"]
        self._figures = 0

    @property
    def figure_count(self):
        """How many figures the page embeds so far."""
        return self._figures

    def heading(self, text, level=2):
        """A heading of `level` 2 to 6 (level 1 is the page title)."""
        level = min(max(int(level), 2), 6)
        self._body.append(f"<h{level}>{escape(text)}</h{level}>")

    def section(self, title):
        """Starts a section: a level-2 heading."""
        self.heading(title, 2)

    def section_or_note(self, title, content, note):
        """Starts a section `title` about `content` (anything with a truth
        value: a list, a count); when `content` is empty the section only says
        `note`. Returns whether there is content to fill the section with."""
        self.section(title)
        if not content:
            self.paragraph(note)
        return bool(content)

    def paragraph(self, text):
        """A paragraph of plain text."""
        self._body.append(f"<p>{escape(text)}</p>")

    def bullets(self, items):
        """An unordered list, one item per string."""
        rows = "".join(f"<li>{escape(item)}</li>" for item in items)
        self._body.append(f"<ul>{rows}</ul>")

    def key_values(self, pairs, caption=None):
        """A two-column table of (label, value) pairs; values formatted by format_value."""
        rows = "".join(
            f'<tr><th scope="row">{escape(label)}</th>'
            f"{_cell(value, is_number(value) or is_missing(value))}</tr>"
            for label, value in pairs)
        self._body.append(f"<table>{self._caption(caption)}<tbody>{rows}</tbody></table>")

    def table(self, columns, rows, caption=None):
        """A table: `columns` are Column objects or plain headings, `rows` are
        sequences of cell values (numbers, strings, None), one per column."""
        columns = [c if isinstance(c, Column) else Column(c, numeric=False) for c in columns]
        head = "".join(f'<th scope="col">{escape(c.label)}</th>' for c in columns)
        body = "".join(self._row(columns, row) for row in rows)
        self._body.append(
            f"<table>{self._caption(caption)}<thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>")

    def figure(self, figure, caption, alt=None):
        """Embeds a matplotlib Figure as a PNG, numbered "Figure N." in its
        caption, and closes it in pyplot if pyplot made it. Returns N."""
        png = figure_png(figure)
        _release(figure)
        self._figures += 1
        number = self._figures
        data = base64.b64encode(png).decode("ascii")
        alt_text = escape(alt if alt is not None else caption)
        self._body.append(
            f'<figure id="figure-{number}"><img src="data:image/png;base64,{data}" '
            f'alt="{alt_text}"><figcaption>Figure {number}. {escape(caption)}'
            f"</figcaption></figure>")
        return number

    def provenance(self, pairs, title="Provenance"):
        """The block saying where the page's content came from: (label, value) pairs."""
        rows = "".join(
            f'<tr><th scope="row">{escape(label)}</th>'
            f'<td class="text mono">{escape(format_value(value))}</td></tr>'
            for label, value in pairs)
        self._body.append(
            f'<section class="provenance"><h2>{escape(title)}</h2>'
            f"<table><tbody>{rows}</tbody></table></section>")

    def render(self):
        """The whole page as a string."""
        body = "\n".join(self._body)
        return (
            "<!DOCTYPE html>\n"
            '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{escape(self.title)}</title>\n<style>\n{_STYLE}\n</style>\n"
            f"</head>\n<body>\n{body}\n</body>\n</html>\n")

    def write(self, path):
        """Writes the page to `path` atomically: `path`.tmp, then renamed over `path`."""
        temporary = f"{path}.tmp"
        try:
            with open(temporary, "w", encoding="utf-8", newline="\n") as stream:
                stream.write(self.render())
            os.replace(temporary, path)
        except BaseException:
            if os.path.exists(temporary):
                os.remove(temporary)
            raise

    @staticmethod
    def _caption(caption):
        """A <caption> element, or nothing."""
        return f"<caption>{escape(caption)}</caption>" if caption else ""

    @staticmethod
    def _row(columns, row):
        """One <tr> of a table."""
        cells = "".join(_cell(value, column.numeric) for column, value in zip(columns, row))
        return f"<tr>{cells}</tr>"
