"""Evaluation of typed IR expressions in plain Python.

This is the semantics every back end must match: the checker uses it to fold
constants (parameters, static properties, object counts), and the reference
interpreter uses it on states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from . import ir


class EvalError(Exception):
    """A fault while evaluating (division by zero, index out of range, empty max)."""

    def __init__(self, message: str, span=None, hint: str | None = None):
        super().__init__(message)
        self.message, self.span, self.hint = message, span, hint


@dataclass
class Env:
    """What an expression may read.

    ``static(obj, prop)`` gives static observable values; ``state`` and ``pre_state``
    read state properties (None where the context has no state, e.g. at check time).
    ``objects_of(type_name)`` lists global object indices in declaration order.
    """

    static: Callable[[int, str], object]
    objects_of: Callable[[str], list[int]]
    derived: dict[str, ir.Derived] = field(default_factory=dict)
    state: Callable[[int, str], object] | None = None
    pre_state: Callable[[int, str], object] | None = None
    t: int | None = None
    pre_t: int | None = None
    vars: dict[int, object] = field(default_factory=dict)

    def bind(self, var: ir.Var, value) -> "Env":
        return Env(self.static, self.objects_of, self.derived, self.state,
                   self.pre_state, self.t, self.pre_t, {**self.vars, var.vid: value})

    def before(self) -> "Env":
        return Env(self.static, self.objects_of, self.derived, self.pre_state,
                   self.pre_state, self.pre_t, self.pre_t, self.vars)


class NotConstant(Exception):
    """The expression reads the state or time, so it has no value at check time."""


def evaluate(expr: ir.Expr, env: Env):
    method = _DISPATCH.get(type(expr))
    if method is None:
        raise TypeError(f"no evaluation rule for IR node {type(expr).__name__}")
    return method(expr, env)


def _const(e: ir.Const, env: Env):
    return e.value


def _list(e: ir.ListConst, env: Env):
    return e.values


def _var(e: ir.Var, env: Env):
    if e.vid not in env.vars:
        raise NotConstant(e.name)
    return env.vars[e.vid]


def _prop(e: ir.Prop, env: Env):
    obj = evaluate(e.obj, env)
    if not e.state:
        return env.static(obj, e.prop)
    if env.state is None:
        raise NotConstant(e.prop)
    return env.state(obj, e.prop)


def _time(e: ir.Time, env: Env):
    if env.t is None:
        raise NotConstant("t")
    return env.t


def _pre(e: ir.Pre, env: Env):
    if env.pre_state is None and env.state is not None:
        raise EvalError("pre() has no earlier state here", e.span)
    return evaluate(e.inner, env.before() if env.state is not None else env)


def _unary(e: ir.Unary, env: Env):
    v = evaluate(e.operand, env)
    return (not v) if e.op == "not" else -v


def _bin(e: ir.Bin, env: Env):
    a, b = evaluate(e.left, env), evaluate(e.right, env)
    return arithmetic(e.op, a, b, e.span)


def arithmetic(op: str, a, b, span=None):
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op in ("/", "//", "%") and b == 0:
        raise EvalError("division by zero", span, "guard the divisor, e.g. `x / d if d != 0 else 0`")
    if op == "/":
        return a / b
    if op == "//":
        return a // b
    if op == "%":
        return a % b
    if op == "**":
        try:
            result = a ** b
        except (OverflowError, ZeroDivisionError) as exc:
            raise EvalError(f"cannot compute {a} ** {b}: {exc}", span) from None
        if isinstance(result, complex):
            raise EvalError(f"{a} ** {b} is not a real number", span)
        return result
    raise TypeError(op)


def _logic(e: ir.Logic, env: Env):
    a = bool(evaluate(e.left, env))
    if e.op == "and":
        return a and bool(evaluate(e.right, env))
    if e.op == "or":
        return a or bool(evaluate(e.right, env))
    return (not a) or bool(evaluate(e.right, env))


def compare(op: str, a, b) -> bool:
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b, "!=": a != b}[op]


def _cmp(e: ir.Cmp, env: Env):
    return compare(e.op, evaluate(e.left, env), evaluate(e.right, env))


def _inrange(e: ir.InRange, env: Env):
    v = evaluate(e.operand, env)
    inside = evaluate(e.lo, env) <= v <= evaluate(e.hi, env)
    return inside != e.negate


def _inset(e: ir.InSet, env: Env):
    v = evaluate(e.operand, env)
    inside = any(v == evaluate(item, env) for item in e.items)
    return inside != e.negate


def _cond(e: ir.Cond, env: Env):
    return evaluate(e.then if evaluate(e.cond, env) else e.other, env)


def _func(e: ir.Func, env: Env):
    args = [evaluate(a, env) for a in e.args]
    return builtin(e.name, args, e.span)


def builtin(name: str, args: list, span=None):
    x = args[0]
    if name == "abs":
        return abs(x)
    if name == "min":
        return min(args)
    if name == "max":
        return max(args)
    if name in ("int", "floor", "ceil", "round") and not math.isfinite(x):
        raise EvalError(f"{name}({x}) has no integer value", span)
    if name == "int":
        return int(math.trunc(x))
    if name == "float":
        return float(x)
    if name in ("sqrt", "log") and (x < 0 or (name == "log" and x == 0)):
        raise EvalError(f"{name}({x}) is undefined", span)
    try:
        if name == "sqrt":
            return math.sqrt(x)
        if name == "exp":
            return math.exp(x)
        if name == "log":
            return math.log(x)
        if name == "floor":
            return int(math.floor(x))
        if name == "ceil":
            return int(math.ceil(x))
        if name == "round":          # half up, the same in every back end
            return int(math.floor(x + 0.5))
    except (OverflowError, ValueError) as exc:
        raise EvalError(f"cannot compute {name}({x}): {exc}", span) from None
    raise TypeError(name)


def _index(e: ir.Index, env: Env):
    values, i = evaluate(e.base, env), evaluate(e.index, env)
    if not 0 <= i < len(values):
        raise EvalError(f"index {i} is out of range for a list of {len(values)}", e.span)
    return values[i]


def source_values(src: ir.Source, env: Env) -> list:
    if src.type_name:
        return env.objects_of(src.type_name)
    return list(range(evaluate(src.lo, env), evaluate(src.hi, env) + 1))


def bindings(gens, env: Env):
    """Every environment the generators produce, in order (nested loops)."""
    if not gens:
        yield env
        return
    (var, src), rest = gens[0], gens[1:]
    for value in source_values(src, env):
        yield from bindings(rest, env.bind(var, value))


def _agg(e: ir.Agg, env: Env):
    chosen = [b for b in bindings(e.gens, env) if e.cond is None or evaluate(e.cond, b)]
    if e.kind == "count":
        return sum(1 for b in chosen if e.body is None or evaluate(e.body, b))
    if e.kind == "all":
        return all(evaluate(e.body, b) for b in chosen)
    if e.kind == "any":
        return any(evaluate(e.body, b) for b in chosen)
    if e.kind == "sum":
        return sum((evaluate(e.body, b) for b in chosen), 0)
    if not chosen:
        if e.default is None:
            raise EvalError(f"{e.kind}() over an empty set", e.span, "add `default=...`")
        return evaluate(e.default, env)
    values = [evaluate(e.body, b) for b in chosen]
    if e.kind == "min":
        return min(values)
    if e.kind == "max":
        return max(values)
    best = values.index(min(values) if e.kind == "argmin" else max(values))
    return chosen[best].vars[e.gens[0][0].vid]


def _call(e: ir.Call, env: Env):
    d = env.derived[e.name]
    inner = env
    for var, arg in zip(d.params, e.args):
        inner = inner.bind(var, evaluate(arg, env))
    return evaluate(d.body, inner)


_DISPATCH = {
    ir.Const: _const, ir.ListConst: _list, ir.Var: _var, ir.Prop: _prop, ir.Time: _time,
    ir.Pre: _pre, ir.Unary: _unary, ir.Bin: _bin, ir.Logic: _logic, ir.Cmp: _cmp,
    ir.InRange: _inrange, ir.InSet: _inset, ir.Cond: _cond, ir.Func: _func,
    ir.Index: _index, ir.Agg: _agg, ir.Call: _call,
}
