"""What the report scripts share in reading their input: the interpreter they
run under and the DATA.json they are given.

`ensure_modules` is the interpreter check: a report needs modules (matplotlib,
numpy) that Debian packages for /usr/bin/python3, while the python3 first on
PATH may be a pyenv or venv interpreter without them. This module imports
nothing outside the standard library, so that it can run that check before
anything imports matplotlib.

`command_line` is what every report's command line does, `SCRIPT.py
DATA.json OUT.html`, with its exit codes: 0 written; 2 bad input (usage, or
DATA.json unusable, nothing written); 1 anything else (OUT not writable).

The rest reads DATA.json: `load_json` and `top_level` open it, and the
helpers (`require`, `mapping`, `array`, `number`, `finite`, `integer`, `text`,
`notes`, `provenance`) take one JSON value each, with `path`, the key path it
stands at ("frames[1].observed_m"). They return the value as the report uses
it or raise DataError whose message names that key path; the scripts turn a
DataError into exit code 2 and write nothing.
"""

import argparse
import json
import math
import numbers
import os
import sys

DEBIAN_PYTHON = "/usr/bin/python3"
"""The interpreter Debian's python3-matplotlib and python3-numpy belong to."""

REEXEC_GUARD = "ROWFLOW_REPORT_REEXEC"
"""Environment variable set when a script is re-run under DEBIAN_PYTHON, so
that it is re-run at most once."""


def ensure_modules(script, modules, packages):
    """Makes sure each of `modules` can be imported, re-running the running
    script (sys.argv) under DEBIAN_PYTHON when the current interpreter lacks
    one. When neither has them, exits with 1 and a message, prefixed with
    `script`, naming the Debian `packages` that provide them."""
    try:
        for module in modules:
            __import__(module)
        return
    except ImportError:
        pass
    own = os.path.realpath(sys.executable or "")
    if (os.environ.get(REEXEC_GUARD) is None and os.path.exists(DEBIAN_PYTHON)
            and os.path.realpath(DEBIAN_PYTHON) != own):
        os.environ[REEXEC_GUARD] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    package_word = "package" if len(packages) == 1 else "packages"
    sys.exit(f"{script}: {' or '.join(modules)} is not importable by {sys.executable}; "
             f"install the Debian {package_word} {' and '.join(packages)}")


class DataError(Exception):
    """DATA.json is unusable; the message names the offending key path."""


def command_line(argv, script, description, data_help, read, build):
    """Runs the command line `script`.py DATA.json OUT.html (`argv`, None for
    sys.argv): the content `read`(DATA.json path), its page
    `build`(content, DATA.json path), an html_report.HtmlReport, written
    atomically to OUT.html. Messages go out prefixed with `script`; returns the
    exit code (argparse exits with 2 itself on a usage error)."""
    parser = argparse.ArgumentParser(prog=f"{script}.py", description=description)
    parser.add_argument("data", metavar="DATA.json", help=data_help)
    parser.add_argument("out", metavar="OUT.html", help="the page to write (atomically)")
    args = parser.parse_args(argv)
    try:
        content = read(args.data)
    except DataError as error:
        print(f"{script}: {args.data}: {error}; nothing written", file=sys.stderr)
        return 2
    page = build(content, args.data)
    try:
        page.write(args.out)
    except OSError as error:
        print(f"{script}: cannot write {args.out}: {error.strerror}", file=sys.stderr)
        return 1
    print(f"{script}: wrote {args.out} ({page.figure_count} figures)")
    return 0


def is_number(value):
    """Whether `value` is a real number (bool is not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def json_type(value):
    """The JSON name of `value`'s type, for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if is_number(value):
        return "a number"
    return {str: "a string", list: "an array", dict: "an object"}.get(type(value), "?")


def counted(number, noun):
    """"1 row", "3 rows", "1 entry", "2 entries", for messages."""
    plural = noun[:-1] + "ies" if noun.endswith("y") else noun + "s"
    return f"{number} {noun if number == 1 else plural}"


def key_path(path, key):
    """The dotted name of `key` inside `path` (the top level when `path` is empty)."""
    return f"{path}.{key}" if path else str(key)


def load_json(path):
    """The parsed JSON file at `path`, or DataError."""
    try:
        with open(path, encoding="utf-8") as stream:
            return json.load(stream)
    except OSError as error:
        raise DataError(f"cannot read: {error.strerror}") from error
    except ValueError as error:
        raise DataError(f"not valid JSON: {error}") from error


def top_level(data, required_keys):
    """The parsed DATA.json as an object having each of `required_keys`, or DataError."""
    data = mapping(data, "DATA.json top level")
    for key in required_keys:
        require(data, key, "")
    return data


def require(value, key, path):
    """value[key] of the object `value` at `path`, or DataError naming path.key."""
    if key not in value:
        raise DataError(f"missing required key '{key_path(path, key)}'")
    return value[key]


def mapping(value, path):
    """`value` as a JSON object, or DataError."""
    if not isinstance(value, dict):
        raise DataError(f"'{path}' must be an object, not {json_type(value)}")
    return value


def array(value, path):
    """`value` as a JSON array, or DataError."""
    if not isinstance(value, list):
        raise DataError(f"'{path}' must be an array, not {json_type(value)}")
    return value


def number(value, path):
    """`value` as a float: null gives NaN; anything but a number is a DataError."""
    if value is None:
        return math.nan
    if not is_number(value):
        raise DataError(f"'{path}' must be a number or null, not {json_type(value)}")
    return float(value)


def finite(value, path):
    """`value` as a finite float; null, NaN or anything else is a DataError."""
    if not is_number(value) or not math.isfinite(value):
        raise DataError(f"'{path}' must be a finite number, not {json_type(value)}")
    return float(value)


def integer(value, path, nullable=False):
    """`value` as an int (null gives None when `nullable`), or DataError."""
    if value is None and nullable:
        return None
    if not is_number(value) or not math.isfinite(value) or value != int(value):
        raise DataError(f"'{path}' must be an integer, not {json_type(value)}")
    return int(value)


def text(value, path, default=""):
    """`value` as a string: null gives `default`; numbers are printed as the
    page prints them (html_report.format_value); objects are a DataError."""
    if value is None:
        return default
    if isinstance(value, (dict, list)):
        raise DataError(f"'{path}' must be a string, not {json_type(value)}")
    if not is_number(value):
        return str(value)
    # html_report needs matplotlib, which ensure_modules may first have to find.
    import html_report
    return html_report.format_value(value)


def notes(value):
    """The optional "notes" array of strings."""
    if value is None:
        return []
    return [text(note, f"notes[{i}]") for i, note in enumerate(array(value, "notes"))]


def provenance(data, keys):
    """The provenance strings `keys` of DATA.json's top level (missing ones are None)."""
    return {key: text(data.get(key), key, default=None) for key in keys}
