"""Print AST nodes back as formula text, and compare trees without their spans.

``render`` is the inverse of the parser up to spans and redundant parentheses::

    >>> from ipu.dsl.parser import parse_expression
    >>> from ipu.dsl.source import Origin
    >>> render(parse_expression("(a+b)*c  if  x else-y", Origin.plain("t", 1, 1)))
    '(a + b) * c if x else -y'

so ``strip_spans(parse(render(n))) == strip_spans(n)`` for every node the text syntax
can say. ``OneOf`` and blocks of several statements exist only in YAML form; rendering
them raises ``ValueError``.
"""

from __future__ import annotations

import dataclasses
from functools import singledispatch

from . import ast
from .source import Span

# A span for trees built by hand or compared with ``same_ast``.
NO_SPAN = Span("", 0, 0, 0, 0)

# Binding strength, one per grammar level (weakest first, as in grammar.lark).
IFELSE, IMPLIES, OR, AND, NOT, COMPARE, RANGE, SUM, TERM, FACTOR, POWER, POSTFIX, ATOM = (
    range(1, 14)
)
_BINARY = {"+": SUM, "-": SUM, "*": TERM, "/": TERM, "//": TERM, "%": TERM}
_BOOL = {"implies": IMPLIES, "or": OR, "and": AND}


def strip_spans(node):
    """A copy of ``node`` with every span (``span``, ``name_span``...) set to ``NO_SPAN``."""
    if isinstance(node, tuple):
        return tuple(strip_spans(item) for item in node)
    if dataclasses.is_dataclass(node) and not isinstance(node, (type, Span)):
        changes = {
            f.name: NO_SPAN if f.name.endswith("span") else strip_spans(getattr(node, f.name))
            for f in dataclasses.fields(node)
        }
        return dataclasses.replace(node, **changes)
    return node


def same_ast(a, b) -> bool:
    """True when two trees are equal apart from their spans."""
    return strip_spans(a) == strip_spans(b)


@singledispatch
def render(node) -> str:
    """Source text for ``node``: an expression, statement, type, signature or binding."""
    if isinstance(node, ast.Expr):
        return _sub(node, IFELSE)
    raise TypeError(f"cannot render {type(node).__name__}")


def _sub(node: ast.Expr, weakest: int) -> str:
    """``node`` as an operand that must bind at least as tightly as ``weakest``."""
    text, strength = _expr(node)
    return f"({text})" if strength < weakest else text


# ---------------------------------------------------------------- expressions
# Each returns (text, binding strength of that text).


@singledispatch
def _expr(node) -> tuple[str, int]:
    raise TypeError(f"cannot render {type(node).__name__} as an expression")


@_expr.register
def _(node: ast.Num):
    text = repr(node.value) if isinstance(node.value, float) else str(node.value)
    return text, FACTOR if text.startswith("-") else ATOM


@_expr.register
def _(node: ast.Bool):
    return ("true" if node.value else "false"), ATOM


@_expr.register
def _(node: ast.Name):
    return node.id, ATOM


@_expr.register
def _(node: ast.Attr):
    return f"{_sub(node.obj, POSTFIX)}.{node.name}", POSTFIX


@_expr.register
def _(node: ast.Index):
    return f"{_sub(node.base, POSTFIX)}[{_sub(node.index, IFELSE)}]", POSTFIX


@_expr.register
def _(node: ast.Unary):
    if node.op == "not":
        return f"not {_sub(node.operand, NOT)}", NOT
    operand = _sub(node.operand, FACTOR)
    gap = " " if operand[0] in "+-" else ""  # `- -x` reads better than `--x`
    return f"{node.op}{gap}{operand}", FACTOR


@_expr.register
def _(node: ast.BinOp):
    if node.op == "**":  # right associative, and binds tighter than a unary minus on its left
        return f"{_sub(node.left, POSTFIX)} ** {_sub(node.right, FACTOR)}", POWER
    level = _BINARY[node.op]
    return f"{_sub(node.left, level)} {node.op} {_sub(node.right, level + 1)}", level


@_expr.register
def _(node: ast.BoolOp):
    level = _BOOL[node.op]
    if node.op == "implies":  # right associative
        return f"{_sub(node.left, OR)} implies {_sub(node.right, IMPLIES)}", level
    return f"{_sub(node.left, level)} {node.op} {_sub(node.right, level + 1)}", level


@_expr.register
def _(node: ast.Compare):
    parts = [_sub(node.first, RANGE)]
    for op, operand in zip(node.ops, node.rest):
        parts += [op, _sub(operand, RANGE)]
    return " ".join(parts), COMPARE


@_expr.register
def _(node: ast.IfElse):
    then, cond = _sub(node.then, IMPLIES), _sub(node.cond, IMPLIES)
    return f"{then} if {cond} else {_sub(node.other, IFELSE)}", IFELSE


@_expr.register
def _(node: ast.Range):
    return f"{_sub(node.lo, SUM)}..{_sub(node.hi, SUM)}", RANGE


@_expr.register
def _(node: ast.Call):
    args = [render(a) for a in node.args] + [f"{k}={render(v)}" for k, v in node.kwargs]
    return f"{node.func}({', '.join(args)})", ATOM


@_expr.register
def _(node: ast.Comprehension):
    parts = [render(node.body)]
    parts += [f"for {g.var} in {_source(g.source)}" for g in node.gens]
    if node.cond is not None:
        parts.append(f"if {render(node.cond)}")
    default = "" if node.default is None else f", default={render(node.default)}"
    return f"{node.func}({' '.join(parts)}{default})", ATOM


@_expr.register
def _(node: ast.ListLit):
    return f"[{', '.join(map(render, node.items))}]", ATOM


@_expr.register
def _(node: ast.TupleLit):
    if len(node.items) == 1:
        return f"({render(node.items[0])},)", ATOM
    return f"({', '.join(map(render, node.items))})", ATOM


def _source(node: ast.Name | ast.Range) -> str:
    return _sub(node, RANGE)


# ---------------------------------------------------------------- statements


@render.register
def _(node: ast.Assign) -> str:
    return f"{render(node.target)} = {render(node.value)}"


@render.register
def _(node: ast.Resample) -> str:
    if node.dist is None:
        return f"{render(node.target)} ~ uniform"
    outcomes = ", ".join(f"{render(v)}: {render(p)}" for v, p in node.dist)
    return f"{render(node.target)} ~ {{{outcomes}}}"


@render.register
def _(node: ast.Every) -> str:
    cond = "" if node.cond is None else f" if {render(node.cond)}"
    return f"every {node.var} in {_source(node.source)}{cond}: {_inline(node.body)}"


@render.register
def _(node: ast.If) -> str:
    head = f"if {render(node.cond)}: {_inline(node.then)}"
    if not node.other:
        return head
    if not isinstance(node.then[0], (ast.Assign, ast.Resample)):
        # The grammar keeps `else` for simple then-branches (no dangling else).
        raise ValueError("an inline 'if' with 'else' needs a simple then-branch")
    return f"{head} else: {_inline(node.other)}"


@render.register
def _(node: ast.OneOf) -> str:
    raise ValueError("'one of' has no inline form; it is written as YAML")


def _inline(block: tuple[ast.Stmt, ...]) -> str:
    if len(block) != 1:
        raise ValueError(f"a block of {len(block)} statements has no inline form")
    return render(block[0])


# ---------------------------------------------------------------- types and heads


@render.register
def _(node: ast.TypeExpr) -> str:
    words = [node.observability] if node.observability else []
    words.append(_kind(node.kind, node.lo, node.hi, node.enum_name, node.values))
    if node.default is not None:
        words.append(f"= {render(node.default)}")
    return " ".join(words)


@render.register
def _(node: ast.ParamDecl) -> str:
    if node.kind is None:
        return node.name
    return f"{node.name}: {_kind(node.kind, node.lo, node.hi, node.type_name, ())}"


@render.register
def _(node: ast.Signature) -> str:
    if not node.params:
        return node.name
    return f"{node.name}({', '.join(map(render, node.params))})"


@render.register
def _(node: ast.Binding) -> str:
    cond = "" if node.cond is None else f" if {render(node.cond)}"
    return f"{node.var} in {_source(node.source)}{cond}"


def _kind(kind: str, lo, hi, name: str | None, values: tuple[str, ...]) -> str:
    if kind == "int" and lo is not None:
        return f"int in {_sub(lo, SUM)}..{_sub(hi, SUM)}"
    if kind == "enum":
        return f"enum({', '.join(values)})"
    if kind == "named":
        return name
    return kind
