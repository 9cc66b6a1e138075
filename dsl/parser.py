"""Parse task formulas into AST nodes whose spans are positions in the task file.

Five entry points share one LALR grammar (``grammar.lark``), each taking the text of a
YAML scalar and its :class:`~ipu.dsl.source.Origin`::

    >>> from ipu.dsl.source import Origin
    >>> parse_expression("b.level + 1", Origin.plain("t.yaml", 3, 10)).span.col
    10

Every failure is an :class:`ExpressionSyntaxError` at the offending token, with a hint
naming what could have come there; no lark or Python exception escapes for any string.
"""

from __future__ import annotations

import functools
import math
import unicodedata
from collections.abc import Iterator
from dataclasses import replace
from typing import NamedTuple

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, VisitError

from . import ast
from .errors import ExpressionSyntaxError
from .source import Origin, Span

__all__ = [
    "parse_expression", "parse_statement", "parse_type", "parse_signature", "parse_binding",
]

# Words that are keywords wherever they appear (see the header of grammar.lark).
RESERVED = frozenset(
    "and or not in if else implies for true false True False".split()
)
# Deeper trees are refused: every later pass walks the AST recursively.
MAX_DEPTH = 100
# The largest integer literal; it leaves room for -2**63, the smallest int64.
MAX_INT = 2**63
_NOUNS = {
    "expression": "expression", "statement": "statement", "type": "type",
    "signature": "signature", "binding": "loop head",
}


def parse_expression(text: str, origin: Origin) -> ast.Expr:
    """Parse a formula, e.g. ``all(b.level >= 0 for b in box)``."""
    return _parse(text, origin, "expression")


def parse_statement(text: str, origin: Origin) -> ast.Stmt:
    """Parse one effect, e.g. ``b.x = x`` or ``every u in box if u.level > k: u.level = -1``."""
    return _parse(text, origin, "statement")


def parse_type(text: str, origin: Origin) -> ast.TypeExpr:
    """Parse a property type, e.g. ``hidden int in 0..length-1 = 0``."""
    return _parse(text, origin, "type")


def parse_signature(text: str, origin: Origin) -> ast.Signature:
    """Parse an action or derived head, e.g. ``place(b: box, x: int in -r..r)``."""
    return _parse(text, origin, "signature")


def parse_binding(text: str, origin: Origin) -> ast.Binding:
    """Parse a loop head, e.g. ``k in 0..top - 1`` or ``u in box if u.level > k``."""
    return _parse(text, origin, "binding")


def _parse(text: str, origin: Origin, start: str):
    noun = _NOUNS[start]
    if not text.strip():
        raise ExpressionSyntaxError(f"empty {noun}", origin.span(0, 1))
    try:
        tree = _lark().parse(text, start=start)
        _check_depth(tree, origin, noun)
        return _Builder(origin).transform(tree)
    except UnexpectedInput as e:
        raise _syntax_error(e, text, origin, start) from None
    except VisitError as e:
        if isinstance(e.orig_exc, ExpressionSyntaxError):
            raise e.orig_exc from None
        if isinstance(e.orig_exc, RecursionError):
            raise _too_deep(origin, 0, len(text), noun) from None
        raise
    except RecursionError:
        # Only reachable when the caller's own stack is already nearly full.
        raise _too_deep(origin, 0, len(text), noun) from None
    except LarkError as e:  # pragma: no cover - a grammar bug, not a user mistake
        raise ExpressionSyntaxError(f"cannot parse this {noun} ({e})", origin.span(0, 1)) from None


class _Words:
    """Post-lexer: a reserved word is always its keyword, never a NAME."""

    # NAME in every contextual-lexer state makes keywords match whole words only.
    always_accept = ("NAME",)

    def __init__(self) -> None:
        self.keyword_types: dict[str, str] = {}

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        for tok in stream:
            if tok.type == "NAME" and tok.value in RESERVED:
                tok = Token.new_borrow_pos(self.keyword_types[tok.value], tok.value, tok)
            yield tok


@functools.cache
def _lark() -> Lark:
    return _build()


def _build() -> Lark:
    # No on-disk cache: lark's cache is a pickle in the shared temp directory, and the
    # grammar builds in about 0.2 s anyway.
    words = _Words()
    lark = Lark.open(
        "grammar.lark", rel_to=__file__, parser="lalr", lexer="contextual",
        start=list(_NOUNS), propagate_positions=True, maybe_placeholders=True, postlex=words,
    )
    words.keyword_types = {
        t.pattern.value: t.name for t in lark.terminals if t.pattern.value in RESERVED
    }
    return lark


def _check_depth(tree: Tree, origin: Origin, noun: str) -> None:
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise _too_deep(origin, node.meta.start_pos, node.meta.end_pos, noun)
        stack.extend((c, depth + 1) for c in node.children if isinstance(c, Tree))


def _too_deep(origin: Origin, start: int, end: int, noun: str) -> ExpressionSyntaxError:
    return ExpressionSyntaxError(
        f"{noun} is nested too deeply (more than {MAX_DEPTH} levels)",
        origin.span(start, end),
        "split it into named derived expressions",
    )


def _syntax_error(e: UnexpectedInput, text: str, origin: Origin, start: str):
    noun = _NOUNS[start]
    if isinstance(e, UnexpectedCharacters):
        pos = e.pos_in_stream
        hint = _CHARACTER_HINTS.get(text[pos]) or _expected_hint(_accepted(text, start, pos), noun)
        message = f"unknown character {_show_char(text[pos])}"
        return ExpressionSyntaxError(message, origin.span(pos, pos + 1), hint)
    token = getattr(e, "token", None)
    if token is None or token.type == "$END":
        end = len(text.rstrip())
        hint = _expected_hint(_accepted(text, start, len(text)), noun)
        return ExpressionSyntaxError(f"unexpected end of {noun}", origin.span(end, end + 1), hint)
    span = origin.span(token.start_pos, token.end_pos)
    hint = _expected_hint(_accepted(text, start, token.start_pos), noun, found=token.value)
    if token.type == "NAME" and text[: token.start_pos][-1:].isdigit():
        hint = f"{hint}; a number needs an operator before a name (2 * x), exponents are 1e3"
    return ExpressionSyntaxError(f"unexpected {_describe(token)} in {noun}", span, hint)


def _accepted(text: str, start: str, pos: int) -> set[str]:
    """The terminals that could have come at ``pos``.

    The parser that failed has already reduced on the bad token and so forgotten some of
    them (after ``int in 0`` it no longer takes ``*``); a parser fed only the text before
    ``pos`` still knows them all.
    """
    try:
        parser = _lark().parse_interactive(text[:pos], start=start)
        parser.exhaust_lexer()
        return set(parser.accepts())
    except LarkError:  # pragma: no cover - the prefix parsed once already
        return set()


# ---------------------------------------------------------------- error wording

_CHARACTER_HINTS = {
    '"': "names and enum values are written without quotes",
    "'": "names and enum values are written without quotes",
    "&": "write 'and'", "|": "write 'or'", "!": "write 'not', or '!=' to compare",
    "^": "write '**' for a power", "\u2264": "write '<='", "\u2265": "write '>='",
    "\u2260": "write '!='", "\u2212": "write '-'", "\u00d7": "write '*'",
}
# Tokens that can start an operand, and tokens that can follow one; long lists of
# either are summed up as "an expression" and "an operator".
_STARTERS = {"NAME", "NUMBER", "(", "[", "-", "+", "not", "true", "True", "false", "False"}
_OPERATORS = {
    "+", "-", "*", "/", "//", "%", "**", "<", "<=", ">", ">=", "==", "!=", "in", "not",
    "and", "or", "implies", "if", ".", "[", "(",
}
_TYPE_WORDS = {"int", "float", "bool", "enum", "NAME"}
_ORDER = (")", "]", "}", ",", ":", "=", "~", "in", "if", "else", "for", "default", "..")


def _expected_hint(accepts: set[str], noun: str, found: str | None = None) -> str | None:
    texts = {_terminal_text(name) for name in accepts}
    words = _expected_words(texts, noun)
    parts = ["expected " + _join(words)] if words else []
    advice = _advice(found, texts, noun)
    return "; ".join(parts + ([advice] if advice else [])) or None


def _advice(found: str | None, texts: set[str], noun: str) -> str | None:
    """A word on the likely slip behind an unexpected token, when there is one."""
    if found == "=" and "==" in texts:
        return "to compare, write '=='"
    if found == "==" and "=" in texts:
        return "to assign, write '='"
    if found in RESERVED and "NAME" in texts:
        return f"'{found}' is a reserved word and cannot be a name"
    if found == "(" and "(" not in texts and noun != "signature":
        return "only a plain name can be called, as in f(x)"
    if found == "else" and noun == "statement":
        return "before 'else', an inline 'if' takes one assignment or resampling"
    return None


def _expected_words(texts: set[str], noun: str) -> list[str]:
    words = []
    if "NUMBER" in texts:
        words.append("an expression")
        texts = texts - _STARTERS
    elif "int" in texts:
        words.append("a type")
        texts = texts - _TYPE_WORDS
    if len(texts & _OPERATORS) >= 4:
        words.append("an operator")
        # `..` is worth naming only where no comparison could come (in `int in lo..hi`).
        texts = texts - _OPERATORS - ({".."} if "==" in texts else set())
    words += [f"'{t}'" for t in _ORDER if t in texts]
    words += [f"'{t}'" for t in sorted(texts - set(_ORDER) - {"NAME", "$END"})]
    if "NAME" in texts:
        words.append("a name")
    if "$END" in texts:
        words.append(f"the end of the {noun}")
    return words


def _terminal_text(name: str) -> str:
    """``RPAR`` -> ``)``: the literal text of a keyword or punctuation terminal."""
    if name in ("NAME", "NUMBER", "$END"):
        return name
    try:
        return _lark().get_terminal(name).pattern.value
    except KeyError:
        return name


def _join(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _describe(token: Token) -> str:
    text = token.value if len(token.value) <= 24 else token.value[:20] + "..."
    if token.type == "NAME":
        return f"name '{text}'"
    if token.type == "NUMBER":
        return f"number {text}"
    return _quote(text)


def _show_char(char: str) -> str:
    if char.isprintable() and not char.isspace():
        return _quote(char)
    name = unicodedata.name(char, "")
    return f"U+{ord(char):04X}" + (f" ({name})" if name else "")


def _quote(text: str) -> str:
    return f'"{text}"' if "'" in text else f"'{text}'"


# ---------------------------------------------------------------- building the AST


_WHAT = {
    ast.Num: "a number", ast.Bool: "a truth value", ast.Call: "a call",
    ast.Comprehension: "a call", ast.Index: "an element", ast.ListLit: "a list",
    ast.TupleLit: "a tuple",
}


class _Keyword(NamedTuple):
    name: str
    value: ast.Expr
    span: Span


def _fail(message: str, span: Span, hint: str | None = None):
    raise ExpressionSyntaxError(message, span, hint)


@v_args(inline=True, meta=True)
class _Builder(Transformer):
    """Turns lark's tree into AST nodes; one instance per parse, bound to an origin."""

    def __init__(self, origin: Origin):
        super().__init__(visit_tokens=False)
        self._origin = origin

    def _span(self, meta) -> Span:
        return self._origin.span(meta.start_pos, meta.end_pos)

    def _tok(self, tok: Token) -> Span:
        return self._origin.span(tok.start_pos, tok.end_pos)

    # -- entry points
    def expression(self, meta, expr):
        return expr

    def statement(self, meta, stmt):
        return stmt

    def type(self, meta, observability, body, default):
        return replace(body, observability=observability, default=default, span=self._span(meta))

    def signature(self, meta, name, *params):
        params = tuple(p for p in params if p is not None)
        seen = set()
        for p in params:
            if p.name in seen:
                _fail(f"parameter '{p.name}' is declared twice", p.span)
            seen.add(p.name)
        return ast.Signature(str(name), params, span=self._span(meta))

    def binding(self, meta, var, source, cond):
        return ast.Binding(str(var), source, cond, span=self._span(meta))

    # -- statements
    def every(self, meta, var, source, cond, body):
        return ast.Every(str(var), source, cond, (body,), span=self._span(meta))

    def if_stmt(self, meta, cond, then):
        return ast.If(cond, (then,), (), span=self._span(meta))

    def if_else_stmt(self, meta, cond, then, other):
        return ast.If(cond, (then,), (other,), span=self._span(meta))

    def assign(self, meta, target, value):
        return ast.Assign(self._target(target, "="), value, span=self._span(meta))

    def resample_uniform(self, meta, target):
        return ast.Resample(self._target(target, "~"), None, span=self._span(meta))

    def resample_named(self, meta, target, name):
        named = ast.Name(str(name), span=self._tok(name))
        return ast.Resample(self._target(target, "~"), None, span=self._span(meta), named=named)

    def resample(self, meta, target, *outcomes):
        return ast.Resample(self._target(target, "~"), outcomes, span=self._span(meta))

    def outcome(self, meta, value, prob):
        return (value, prob)

    def _target(self, node, op: str):
        if not isinstance(node, (ast.Name, ast.Attr)):
            what = _WHAT.get(type(node), "this expression")
            _fail(f"cannot assign to {what}", node.span,
                  f"the left side of '{op}' must be a name or a property such as b.level")
        return node

    # -- types and heads
    def observability(self, meta, word):
        return str(word)

    def int_type(self, meta, lo, hi):
        return ast.TypeExpr("int", lo, hi, span=self._span(meta))

    def float_type(self, meta):
        return ast.TypeExpr("float", span=self._span(meta))

    def bool_type(self, meta):
        return ast.TypeExpr("bool", span=self._span(meta))

    def enum_type(self, meta, *names):
        seen = set()
        for tok in names:
            if tok.value in seen:
                _fail(f"enum value '{tok.value}' is listed twice", self._tok(tok))
            seen.add(tok.value)
        return ast.TypeExpr("enum", values=tuple(map(str, names)), span=self._span(meta))

    def named_type(self, meta, name):
        return ast.TypeExpr("named", enum_name=str(name), span=self._span(meta))

    def param(self, meta, name, kind):
        span = self._span(meta)
        if kind is None:
            return ast.ParamDecl(str(name), span=span)
        return ast.ParamDecl(str(name), kind.kind, kind.enum_name, kind.lo, kind.hi, span=span)

    def source(self, meta, node):
        if not isinstance(node, (ast.Name, ast.Range)):
            _fail("a loop runs over a type name or a range lo..hi", node.span)
        return node

    def comp_for(self, meta, var, source):
        return ast.Generator(str(var), source, span=self._span(meta))

    # -- expressions
    def ifelse(self, meta, then, cond, other):
        return ast.IfElse(cond, then, other, span=self._span(meta))

    def implies(self, meta, left, right):
        return ast.BoolOp("implies", left, right, span=self._span(meta))

    def or_(self, meta, left, right):
        return ast.BoolOp("or", left, right, span=self._span(meta))

    def and_(self, meta, left, right):
        return ast.BoolOp("and", left, right, span=self._span(meta))

    def not_(self, meta, operand):
        return ast.Unary("not", operand, span=self._span(meta))

    def compare(self, meta, first, *rest):
        ops, operands = rest[0::2], rest[1::2]
        return ast.Compare(first, tuple(ops), tuple(operands), span=self._span(meta))

    def compop(self, meta, *words):
        return " ".join(words)

    def range(self, meta, lo, hi):
        return ast.Range(lo, hi, span=self._span(meta))

    def sum(self, meta, left, op, right):
        return ast.BinOp(op.value, left, right, span=self._span(meta))

    term = sum

    def factor(self, meta, op, operand):
        return ast.Unary(op.value, operand, span=self._span(meta))

    def power(self, meta, base, exponent):
        return ast.BinOp("**", base, exponent, span=self._span(meta))

    def attr(self, meta, obj, name):
        return ast.Attr(obj, str(name), span=self._span(meta), name_span=self._tok(name))

    def index(self, meta, base, index):
        return ast.Index(base, index, span=self._span(meta))

    def number(self, meta, tok):
        return ast.Num(_number_value(tok.value, self._tok(tok)), span=self._span(meta))

    def true(self, meta):
        return ast.Bool(True, span=self._span(meta))

    def false(self, meta):
        return ast.Bool(False, span=self._span(meta))

    def name(self, meta, tok):
        return ast.Name(str(tok), span=self._span(meta))

    def call(self, meta, func, *items):
        args, kwargs = [], {}
        for item in items:
            if isinstance(item, _Keyword):
                if item.name in kwargs:
                    _fail(f"keyword argument '{item.name}' is given twice", item.span)
                kwargs[item.name] = item.value
            elif item is not None and kwargs:
                _fail("a positional argument cannot follow a keyword argument", item.span)
            elif item is not None:
                args.append(item)
        return ast.Call(str(func), tuple(args), tuple(kwargs.items()), span=self._span(meta))

    def kwarg(self, meta, name, value):
        return _Keyword(str(name), value, self._span(meta))

    def comprehension(self, meta, func, body, *rest):
        *gens, cond, default = rest
        return ast.Comprehension(str(func), body, tuple(gens), cond, default, span=self._span(meta))

    def tuple(self, meta, *items):
        return ast.TupleLit(tuple(i for i in items if i is not None), span=self._span(meta))

    def list(self, meta, *items):
        return ast.ListLit(tuple(i for i in items if i is not None), span=self._span(meta))


def _number_value(text: str, span: Span) -> int | float:
    """``12`` is an int, ``0.5`` and ``1e3`` are floats; out-of-range literals are refused."""
    shown = text if len(text) <= 24 else text[:20] + "..."
    if text.isdigit():
        digits = text.lstrip("0") or "0"
        # Compare lengths first: int() of thousands of digits is slow or refused.
        if len(digits) > len(str(MAX_INT)) or int(digits) > MAX_INT:
            _fail(f"integer {shown} is too large", span, "integers go up to 2**63")
        return int(digits)
    value = float(text)
    if not math.isfinite(value):
        _fail(f"number {shown} is too large", span, "numbers go up to about 1.8e308")
    return value
