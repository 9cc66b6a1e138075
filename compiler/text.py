"""From located YAML values to AST: parse strings, wrap numbers and bools."""

from __future__ import annotations

from ipu.dsl import ast, parser
from ipu.dsl.source import Origin, Span


def span_of(value, fallback: Span | None = None) -> Span | None:
    return getattr(value, "span", None) or fallback


def _origin(value, fallback: Span | None) -> Origin:
    origin = getattr(value, "origin", None)
    if origin is not None:
        return origin
    span = span_of(value, fallback)
    if span is None:
        return Origin.plain("<input>", 1, 1)
    return Origin.plain(span.file, span.line, span.col)


def expression(value, fallback: Span | None = None) -> ast.Node:
    """An expression from a YAML scalar: strings are parsed, numbers and bools wrapped."""
    span = span_of(value, fallback) or Span("<input>", 1, 1, 1, 2)
    if isinstance(value, bool):
        return ast.Bool(value=value, span=span)
    if isinstance(value, (int, float)):
        return ast.Num(value=value, span=span)
    if value is None:
        from ipu.dsl.errors import SchemaError
        raise SchemaError("an expression is missing here", span, "write a value")
    return parser.parse_expression(str(value), _origin(value, fallback))


def statement(value, fallback=None):
    return parser.parse_statement(str(value), _origin(value, fallback))


def type_expr(value, fallback=None):
    return parser.parse_type(str(value), _origin(value, fallback))


def signature(value, fallback=None):
    return parser.parse_signature(str(value), _origin(value, fallback))


def binding(value, fallback=None):
    return parser.parse_binding(str(value), _origin(value, fallback))
