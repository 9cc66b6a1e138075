"""Showing errors to people: compiler-style text on stderr, never a traceback."""

from __future__ import annotations

import os
import stat
import sys
import tempfile
import traceback

from ipu.dsl.errors import TaskError, TaskErrors, escape_controls
from ipu.dsl.source import TEXTS

EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT = 0, 1, 2


# Text that is not in a file but that errors point into, such as the -p options.
_SOURCES = TEXTS


# A file with thousands of mistakes is usually one mistake repeated; the first ones
# say what it is, and printing all of them would only scroll it away.
MAX_SHOWN = 50

_LINES: dict[str, list[str] | None] = {}


def _source_lines(path: str) -> list[str] | None:
    """The lines of a file errors point into, read and split once."""
    if path not in _LINES or path in _SOURCES:     # remembered text may be replaced
        text = _SOURCES.get(path)
        if text is None:
            text = _task_file_text(path)
        _LINES[path] = text.splitlines() if text is not None else None
    return _LINES[path]


def _task_file_text(path: str) -> str | None:
    """The text of the file at ``path`` when it is an ipu file (a regular file with a
    version key: ``ipu:``, ``ipu-lib:`` or ``ipu-prefs:``), else None: an error that
    points into another file (a process environment, a password file) shows no line
    of it. A device or a pipe is not even opened."""
    from ipu.dsl.yamlpos import MAX_TEXT_CHARS, looks_like_ipu_file
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        with open(path, encoding="utf-8") as f:
            text = f.read(MAX_TEXT_CHARS + 1)
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return text if looks_like_ipu_file(text) else None


def printable(text: str) -> str:
    """Text for the terminal: every control character but the line break escaped, so a
    task file cannot move the cursor, recolour or clear the user's terminal."""
    return escape_controls(text, keep="\n")


def render_error(err: TaskError) -> str:
    return printable(err.render(_source_lines(err.span.file) if err.span else None))


def errors_of(exc: BaseException) -> list[TaskError]:
    return list(exc.errors) if isinstance(exc, TaskErrors) else [exc]


def _print_first(items, stream, what: str) -> None:
    """The first MAX_SHOWN errors or warnings, and how many more there are."""
    for item in items[:MAX_SHOWN]:
        print(render_error(item), file=stream)
    if len(items) > MAX_SHOWN:
        print(f"... and {len(items) - MAX_SHOWN:,} more{what}", file=stream)


def print_errors(exc: BaseException, stream=None) -> None:
    stream = stream or sys.stderr
    errs = errors_of(exc)
    _print_first(errs, stream, "")
    if len(errs) > 1:
        print(f"{len(errs):,} errors", file=stream)


def print_warnings(warnings, stream=None) -> None:
    _print_first(warnings, stream or sys.stderr, " warnings")


def print_json(value) -> None:
    """One JSON document on stdout, strict: null where a number is undefined (NaN and
    infinities are not JSON, and strict parsers refuse them)."""
    import json

    from ipu.runtime.documents import strict_json
    print(json.dumps(strict_json(value), indent=2, allow_nan=False))


def bad_input(message: str, hint: str | None = None) -> int:
    """One clear message (and a hint when there is one) for input ipu cannot use."""
    print(printable(f"ipu: error: {message}"), file=sys.stderr)
    if hint:
        print(printable(f"  hint: {hint}"), file=sys.stderr)
    return EXIT_BAD_INPUT


def report_bug(exc: BaseException) -> int:
    """An unexpected exception: a short message, the traceback in a log file."""
    fd, path = tempfile.mkstemp(prefix="ipu-crash-", suffix=".log")
    with os.fdopen(fd, "w") as f:
        traceback.print_exception(exc, file=f)
    print(f"ipu: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
    print(f"ipu: the traceback is in {path}; please report it", file=sys.stderr)
    return EXIT_BUG
