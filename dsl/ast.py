"""The syntax tree of task formulas: frozen dataclasses, each with the span it came from.

Nodes are immutable and hashable, so sequences are tuples. Fields hold what the source
said and nothing more: names are not resolved and nothing is typed here (that is the
compiler's job). ``span`` is a keyword argument on every node::

    BinOp("+", Name("x", span=s1), Num(1, span=s2), span=s)

Blocks of statements (the body of ``every``, the branches of ``if`` and ``one of``) are
tuples of statements, because the YAML forms ``{every:, do: [...]}`` give several; the
inline text forms give one-element tuples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .source import Span

# ---------------------------------------------------------------- expressions


@dataclass(frozen=True)
class Num:
    """A number literal: ``int`` for ``12``, ``float`` for ``0.85`` and ``1e-3``.

    Always non-negative from the parser; ``-3`` is ``Unary("-", Num(3))``.
    """

    value: int | float
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Bool:
    value: bool
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Name:
    """A bare identifier: a parameter, enum value, loop variable, ``t``, ``uniform``..."""

    id: str
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Attr:
    """``obj.name``; ``name_span`` covers just the property name, for precise errors."""

    obj: Expr
    name: str
    span: Span = field(kw_only=True)
    name_span: Span | None = field(default=None, kw_only=True)


@dataclass(frozen=True)
class Unary:
    op: str  # "-", "+" or "not"
    operand: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class BinOp:
    op: str  # "+", "-", "*", "/", "//", "%" or "**"
    left: Expr
    right: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class BoolOp:
    op: str  # "and", "or" or "implies"
    left: Expr
    right: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Compare:
    """``first ops[0] rest[0] ops[1] rest[1] ...``; a chain means each pair holds."""

    first: Expr
    ops: tuple[str, ...]  # "<", "<=", ">", ">=", "==", "!=", "in", "not in"
    rest: tuple[Expr, ...]
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class IfElse:
    """``then if cond else other``."""

    cond: Expr
    then: Expr
    other: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Call:
    func: str
    args: tuple[Expr, ...] = ()
    kwargs: tuple[tuple[str, Expr], ...] = ()
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Range:
    """``lo..hi``, inclusive at both ends."""

    lo: Expr
    hi: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Generator:
    """``for var in source`` inside a comprehension."""

    var: str
    source: Name | Range
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Comprehension:
    """``func(body for v in src ... [if cond] [, default=expr])``."""

    func: str
    body: Expr
    gens: tuple[Generator, ...]
    cond: Expr | None = None
    default: Expr | None = None
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class ListLit:
    items: tuple[Expr, ...]
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class TupleLit:
    items: tuple[Expr, ...]  # at least one: ``(a,)``
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Index:
    base: Expr
    index: Expr
    span: Span = field(kw_only=True)


Expr = (
    Num | Bool | Name | Attr | Unary | BinOp | BoolOp | Compare | IfElse | Call
    | Comprehension | Range | ListLit | TupleLit | Index
)


# ---------------------------------------------------------------- statements


@dataclass(frozen=True)
class Assign:
    target: Attr | Name
    value: Expr
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Resample:
    """``target ~ uniform`` (``dist`` is None), ``target ~ {value: prob, ...}``, or
    ``target ~ NAME``, a distribution of the task's ``distributions:`` (``named``)."""

    target: Attr | Name
    dist: tuple[tuple[Expr, Expr], ...] | None
    span: Span = field(kw_only=True)
    named: Name | None = field(default=None, kw_only=True)


@dataclass(frozen=True)
class Every:
    """``every var in source [if cond]: body``; ``cond`` is checked per object."""

    var: str
    source: Name | Range
    cond: Expr | None
    body: tuple[Stmt, ...]
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class If:
    """``if cond: then [else: other]``; ``other`` is ``()`` when there is no else."""

    cond: Expr
    then: tuple[Stmt, ...]
    other: tuple[Stmt, ...] = ()
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class OneOf:
    """One branch drawn with its probability; only the YAML form ``{one of: ...}``."""

    branches: tuple[tuple[Expr, tuple[Stmt, ...]], ...]
    span: Span = field(kw_only=True)


Stmt = Assign | Resample | Every | If | OneOf


# ---------------------------------------------------------------- types and heads


@dataclass(frozen=True)
class TypeExpr:
    """A property type such as ``hidden int in 0..length-1 = 0``.

    ``kind`` is ``int`` (``lo``/``hi`` set when a range is given), ``float``, ``bool``,
    ``enum`` (``values``) or ``named`` (``enum_name``, an enum declared elsewhere).
    """

    kind: str
    lo: Expr | None = None
    hi: Expr | None = None
    values: tuple[str, ...] = ()
    enum_name: str | None = None
    observability: str | None = None  # "observable", "hidden", "unobservable"
    default: Expr | None = None
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class ParamDecl:
    """One parameter of a head: ``b: box``, ``x: int in -r..r``, or a bare ``k``.

    ``kind`` is ``int``, ``float``, ``bool``, ``named`` (``type_name``: an object type
    or an enum, which only the compiler can tell apart) or None when unannotated.
    """

    name: str
    kind: str | None = None
    type_name: str | None = None
    lo: Expr | None = None
    hi: Expr | None = None
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Signature:
    name: str
    params: tuple[ParamDecl, ...] = ()
    span: Span = field(kw_only=True)


@dataclass(frozen=True)
class Binding:
    """A loop head ``var in source [if cond]``."""

    var: str
    source: Name | Range
    cond: Expr | None = None
    span: Span = field(kw_only=True)


Node = Expr | Stmt | Generator | TypeExpr | ParamDecl | Signature | Binding
