"""The root of every error a task file can cause, and how it is shown to people."""

from __future__ import annotations

import unicodedata

from .source import Span


def escape_controls(text: str, keep: str = "") -> str:
    """``text`` with control and formatting characters (line breaks, terminal escapes,
    bidirectional overrides) written as escapes, but those in ``keep``."""
    return "".join(c if c in keep or unicodedata.category(c) not in ("Cc", "Cf") else
                   c.encode("unicode_escape").decode("ascii") for c in text)


def shown(text: str, limit: int = 80) -> str:
    """User text fit to quote in a message: escaped, and at most ``limit`` characters."""
    out = escape_controls(str(text))
    return out if len(out) <= limit else out[:limit - 1] + "…"


class TaskError(Exception):
    """A mistake in a task file (or a warning about one), with a position and a hint."""

    severity = "error"

    def __init__(self, message: str, span: Span | None = None, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.span = span
        self.hint = hint

    def headline(self) -> str:
        where = f"{self.span}: " if self.span else ""
        return f"{where}{self.severity}: {self.message}"

    def render(self, source: str | list[str] | None = None) -> str:
        """Compiler-style text: headline, the source line, a caret run, the hint.
        ``source``: the file's text, or its lines (split once for many errors)."""
        lines = [self.headline()]
        if self.span and source is not None:
            text = source.splitlines() if isinstance(source, str) else source
            if 1 <= self.span.line <= len(text):
                src = text[self.span.line - 1].replace("\t", " ")
                start = max(self.span.col - 1, 0)
                stop = self.span.end_col - 1 if self.span.end_line == self.span.line else len(src)
                width = max(min(stop, len(src)) - start, 1)
                lines.append(f"    {src}")
                lines.append("    " + " " * start + "^" * width)
        if self.hint:
            lines.append(f"  hint: {self.hint}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.headline()


class TaskWarning(TaskError):
    severity = "warning"


class DslError(TaskError):
    """Raised while loading a task file: YAML, schema or expression syntax."""


class YamlError(DslError):
    pass


class SchemaError(DslError):
    pass


class ExpressionSyntaxError(DslError):
    pass


class TaskErrors(Exception):
    """Several errors of one stage, reported together."""

    def __init__(self, errors: list[TaskError]):
        super().__init__(f"{len(errors)} errors")
        self.errors = sorted(errors, key=_position)

    @property
    def first(self) -> TaskError:
        return self.errors[0]


def _position(err: TaskError):
    s = err.span
    return (s.file, s.line, s.col) if s else ("", 0, 0)
