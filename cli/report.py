"""Showing errors to people: compiler-style text on stderr, never a traceback."""

from __future__ import annotations

import os
import sys
import tempfile
import traceback

from ipu.dsl.errors import TaskError, TaskErrors

EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT = 0, 1, 2


# Text that is not in a file but that errors point into, such as the -p options.
_SOURCES: dict[str, str] = {}


def remember_source(name: str, text: str) -> None:
    _SOURCES[name] = text


def _source(path: str) -> str | None:
    if path in _SOURCES:
        return _SOURCES[path]
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except (OSError, UnicodeDecodeError):
        return None


def render_error(err: TaskError) -> str:
    return err.render(_source(err.span.file) if err.span else None)


def errors_of(exc: BaseException) -> list[TaskError]:
    return list(exc.errors) if isinstance(exc, TaskErrors) else [exc]


def print_errors(exc: BaseException, stream=None) -> None:
    stream = stream or sys.stderr
    errs = errors_of(exc)
    for err in errs:
        print(render_error(err), file=stream)
    if len(errs) > 1:
        print(f"{len(errs)} errors", file=stream)


def print_warnings(warnings, stream=None) -> None:
    for w in warnings:
        print(render_error(w), file=stream or sys.stderr)


def bad_input(message: str, hint: str | None = None) -> int:
    """One clear message (and a hint when there is one) for input ipu cannot use."""
    print(f"ipu: error: {message}", file=sys.stderr)
    if hint:
        print(f"  hint: {hint}", file=sys.stderr)
    return EXIT_BAD_INPUT


def report_bug(exc: BaseException) -> int:
    """An unexpected exception: a short message, the traceback in a log file."""
    fd, path = tempfile.mkstemp(prefix="ipu-crash-", suffix=".log")
    with os.fdopen(fd, "w") as f:
        traceback.print_exception(exc, file=f)
    print(f"ipu: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
    print(f"ipu: the traceback is in {path}; please report it", file=sys.stderr)
    return EXIT_BUG
