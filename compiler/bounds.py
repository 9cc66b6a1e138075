"""Static bounds of integer expressions (interval arithmetic over the IR).

Loops, observation alphabets and state slots must be finite before planning starts;
these bounds are how the checker knows. ``None`` means unbounded (or not an integer).
"""

from __future__ import annotations

from typing import Callable

from . import ir

Interval = tuple[int, int] | None


class Bounds:
    """``domain(type_name, prop)`` gives the union of that property's object domains."""

    def __init__(self, domain: Callable[[str, str], Interval], horizon: int | None,
                 n_objects: Callable[[str], int], derived: dict[str, ir.Derived]):
        self.domain, self.horizon, self.n_objects, self.derived = domain, horizon, n_objects, derived
        self.var_bounds: dict[int, Interval] = {}

    def of(self, e: ir.Expr) -> Interval:
        if e.ty.kind == "bool":
            return (0, 1)
        if e.ty.kind == "enum" and isinstance(e, ir.Prop):
            return self.domain(e.type_name, e.prop)
        method = getattr(self, "_" + type(e).__name__.lower(), None)
        return method(e) if method else None

    def _const(self, e: ir.Const):
        return (int(e.value), int(e.value)) if isinstance(e.value, (int, bool)) else None

    def _prop(self, e: ir.Prop):
        return self.domain(e.type_name, e.prop)

    def _var(self, e: ir.Var):
        return self.var_bounds.get(e.vid)

    def _time(self, e: ir.Time):
        return (0, self.horizon) if self.horizon is not None else None

    def _pre(self, e: ir.Pre):
        return self.of(e.inner)

    def _unary(self, e: ir.Unary):
        b = self.of(e.operand)
        return (-b[1], -b[0]) if b else None

    def _cond(self, e: ir.Cond):
        return union(self.of(e.then), self.of(e.other))

    def _bin(self, e: ir.Bin):
        a, b = self.of(e.left), self.of(e.right)
        if a is None or b is None:
            return None
        if e.op in ("+", "-", "*"):
            if e.op == "-":
                b = (-b[1], -b[0])
            op = (lambda x, y: x * y) if e.op == "*" else (lambda x, y: x + y)
            corners = [op(x, y) for x in a for y in b]
            return (min(corners), max(corners))
        if e.op == "//" and b[0] > 0:
            corners = [x // y for x in a for y in b]
            return (min(corners), max(corners))
        if e.op == "%" and b[0] > 0:
            return (0, b[1] - 1)
        return None

    def _func(self, e: ir.Func):
        parts = [self.of(a) for a in e.args]
        if any(p is None for p in parts):
            return None
        if e.name == "abs":
            lo, hi = parts[0]
            return (0 if lo <= 0 <= hi else min(abs(lo), abs(hi)), max(abs(lo), abs(hi)))
        if e.name in ("min", "max"):
            pick = min if e.name == "min" else max
            return (pick(p[0] for p in parts), pick(p[1] for p in parts))
        return None

    def _index(self, e: ir.Index):
        if isinstance(e.base, ir.ListConst) and e.base.values:
            values = [int(v) for v in e.base.values]
            return (min(values), max(values))
        return None

    def _agg(self, e: ir.Agg):
        for var, src in e.gens:
            self.var_bounds[var.vid] = src.bound
        size = 1
        for _, src in e.gens:
            size *= self.n_objects(src.type_name) if src.type_name else _width(src.bound)
        if e.kind == "count":
            return (0, size)
        body = self.of(e.body) if e.body is not None else None
        if body is None:
            return None
        if e.kind == "sum":
            return (min(0, body[0] * size), max(0, body[1] * size))
        if e.kind in ("min", "max"):
            return union(body, self.of(e.default)) if e.default is not None else body
        return None

    def _call(self, e: ir.Call):
        d = self.derived.get(e.name)
        if d is None:
            return None
        for var, arg in zip(d.params, e.args):
            self.var_bounds[var.vid] = self.of(arg)
        return self.of(d.body)


def union(a: Interval, b: Interval) -> Interval:
    if a is None or b is None:
        return None
    return (min(a[0], b[0]), max(a[1], b[1]))


def _width(bound: Interval) -> int:
    return 0 if bound is None else max(bound[1] - bound[0] + 1, 0)
