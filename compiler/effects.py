"""Typing of effect statements (action effects and settle rules)."""

from __future__ import annotations

import math
from dataclasses import replace

from ipu.dsl import ast

from . import ir, text
from .errors import CheckError, DomainError, EffectError, TypeMismatchError, UnknownNameError
from .symbols import Ctx, suggest
from .typecheck import Typer, a_type
from .types import FLOAT, INT


class EffectTyper:
    def __init__(self, typer: Typer):
        self.typer = typer

    def block(self, items, ctx: Ctx, fallback_span=None) -> tuple[ir.Stmt, ...]:
        """A YAML list of effect items: strings or structured mappings."""
        if items is None:
            return ()
        if not isinstance(items, list):
            items = [items]
        return tuple(self.item(item, ctx, fallback_span) for item in items)

    def item(self, item, ctx, fallback_span) -> ir.Stmt:
        if isinstance(item, str):
            return self.stmt(text.statement(item, fallback_span), ctx)
        span = getattr(item, "span", fallback_span)
        if getattr(item, "every", None) is not None:
            b = text.binding(item.every, span)
            return self._every(b.var, b.source, b.cond, item.do, ctx, span, structured=True)
        if getattr(item, "one_of", None) is not None:
            branches = tuple((self._prob(br.p, ctx, span), self.block(br.do, ctx, span))
                             for br in item.one_of)
            check_probabilities([p for p, _ in branches], "'one of'", span)
            return ir.OneOf(span, branches)
        # if / elif ... / else is an if whose else holds the next if
        other = self.block(getattr(item, "else_", None), ctx, span)
        for branch in reversed(getattr(item, "elif_", None) or []):
            where = getattr(branch, "span", span)
            cond = self.typer.boolean(text.expression(branch.if_, where), ctx,
                                      "the condition of 'elif'")
            other = (ir.If(where, cond, self.block(branch.then, ctx, where), other),)
        cond = self.typer.boolean(text.expression(item.if_, span), ctx, "the condition of 'if'")
        return ir.If(span, cond, self.block(item.then, ctx, span), other)

    def _prob(self, value, ctx, span):
        return self.typer.expr(text.expression(value, span), ctx, FLOAT, "a probability")

    def stmt(self, node, ctx: Ctx) -> ir.Stmt:
        method = getattr(self, "visit_" + type(node).__name__, None)
        if method is None:
            raise CheckError(f"{type(node).__name__} is not an effect", node.span)
        return method(node, ctx)

    def target(self, node, ctx) -> ir.Prop:
        if not isinstance(node, ast.Attr):
            raise EffectError("only object properties can be assigned (obj.prop = ...)",
                              node.span, "parameters and names are constants")
        prop = self.typer.expr(node, ctx)
        if isinstance(prop, ir.Const) or not isinstance(prop, ir.Prop):
            prop = self._unfolded(node, ctx)
        decl = self.typer.sym.types[prop.type_name].prop(prop.prop)
        if not decl.dynamic:
            raise EffectError(f"cannot assign '{prop.prop}' of type {prop.type_name}: it is "
                              "static, and static properties never change", node.span,
                              f"declare '{prop.prop}' under dynamic: if actions change it")
        return prop

    def _unfolded(self, node, ctx):
        """A property of a constant object folds to its value; assignments need the slot."""
        self.typer.expr(node, ctx)          # unknown properties, non-objects: their errors
        base = self.typer.expr(node.obj, ctx)
        decl = self.typer.sym.types[base.ty.name].prop(node.name)
        return ir.Prop(decl.ty, node.span, base, base.ty.name, decl.name, decl.in_state)

    def visit_Assign(self, n, ctx):
        target = self.target(n.target, ctx)
        value = self.typer.expr(n.value, ctx, target.ty if target.ty.kind == "enum" else None)
        if target.ty == INT and value.ty == FLOAT:
            raise TypeMismatchError(f"'{target.prop}' is an int, but this value is a float",
                                    n.value.span, "use floor(), ceil() or round()")
        if value.ty != target.ty and not (target.ty == FLOAT and value.ty == INT):
            raise TypeMismatchError(f"'{target.prop}' is {a_type(target.ty)}, but this value is "
                                    f"{a_type(value.ty)}", n.value.span,
                                    self.typer.mismatch_hint(target.ty, value.ty))
        value = self.typer.coerce(value, target.ty, n.value)
        self._check_constant(target, value, n.value.span)
        return ir.Assign(n.span, target, value)

    def _check_constant(self, target: ir.Prop, value: ir.Expr, span) -> None:
        """A constant written outside every object's domain is a mistake we can see now."""
        if not isinstance(value, ir.Const) or target.ty.kind != "int":
            return
        dom = self.typer.sym.domain(target.type_name, target.prop)
        if dom is not None and not dom[0] <= value.value <= dom[1]:
            raise DomainError(f"{target.prop} = {value.value} is outside its domain "
                              f"{dom[0]}..{dom[1]}", span, "widen the domain or change the value")

    def visit_Resample(self, n, ctx):
        target = self.target(n.target, ctx)
        dist, what, where = n.dist, f"'{target.prop} ~ {{...}}'", n.span
        if n.named is not None:
            dist, where = self._named(n.named)
            what = f"distribution '{n.named.id}'"
        if dist is None:
            return ir.Resample(n.span, target, None)
        pairs = []
        for value, prob in dist:
            v = self.typer.constant(value, ctx, target.ty, f"a value of '{target.prop}'")
            self._check_constant(target, ir.Const(target.ty, None, int(v)), value.span)
            pairs.append((int(v), self.typer.expr(prob, ctx, FLOAT, "a probability")))
        check_probabilities([p for _, p in pairs], what, where)
        return ir.Resample(n.span, target, tuple(pairs))

    def _named(self, name):
        """The (value, probability) expressions of a distribution of `distributions:`
        (typed where it is drawn, as if written there) and the table's place."""
        table = self.typer.sym.distributions
        if name.id not in table:
            raise UnknownNameError(f"no distribution named '{name.id}'", name.span,
                                   suggest(name.id, table) or
                                   "declare it under distributions: {NAME: {value: "
                                   "probability, ...}}, or write `~ uniform` or `~ {...}`")
        key = next(k for k in table if k == name.id)
        where = text.span_of(key, name.span)
        return tuple((text.expression(v, where), text.expression(p, where))
                     for v, p in table[name.id].items()), where

    def visit_Every(self, n, ctx):
        return self._every(n.var, n.source, n.cond, n.body, ctx, n.span)

    def _every(self, var, source, cond, body, ctx, span, structured=False):
        v, src = self.typer.generator(var, source, ctx, span)
        inner = ctx.with_var(v)
        c = self.typer.boolean(cond, inner, "the filter of 'every'") if cond is not None else None
        stmts = self.block(body, inner, span) if structured else \
            tuple(self.stmt(s, inner) for s in _as_tuple(body))
        return ir.Every(span, v, src, c, stmts)

    def visit_If(self, n, ctx):
        cond = self.typer.boolean(n.cond, ctx, "the condition of 'if'")
        then = tuple(self.stmt(s, ctx) for s in _as_tuple(n.then))
        other = tuple(self.stmt(s, ctx) for s in _as_tuple(n.other))
        return ir.If(n.span, cond, then, other)

    def visit_OneOf(self, n, ctx):
        branches = tuple((self.typer.expr(p, ctx, FLOAT, "a probability"),
                          tuple(self.stmt(s, ctx) for s in _as_tuple(body)))
                         for p, body in n.branches)
        check_probabilities([p for p, _ in branches], "'one of'", n.span)
        return ir.OneOf(n.span, branches)


PROBABILITY_TOLERANCE = 1e-9


def check_probabilities(probs: list[ir.Expr], what: str, span, total: bool = True) -> None:
    """Probabilities known before planning must be in 0..1 and (``total``) add up to 1.

    Ones that depend on the state are left to the model's own fault checks."""
    for p in probs:
        if isinstance(p, ir.Const) and not 0 <= p.value <= 1:
            which = what if not total else f"a probability of {what}"
            raise DomainError(f"{which} is {p.value:g}, not a probability in 0..1", p.span,
                              "a probability is a number from 0 to 1")
    if not total or not all(isinstance(p, ir.Const) for p in probs):
        return
    added = math.fsum(p.value for p in probs)
    if abs(added - 1.0) > PROBABILITY_TOLERANCE:
        shown = " + ".join(f"{p.value:g}" for p in probs)
        raise DomainError(f"the probabilities of {what} add up to {added:g}, not 1", span,
                          f"here {shown}; make them add up to 1")


def _as_tuple(x):
    if x is None:
        return ()
    return tuple(x) if isinstance(x, (tuple, list)) else (x,)


def effect_ctx(where: str, params: dict) -> Ctx:
    return Ctx(where, state=True, pre=True, time=True, vars=params)


def assigned_props(stmts) -> set[tuple[str, str]]:
    """(type, property) pairs an effect list may assign, for warnings and analysis."""
    out = set()
    for s in stmts:
        if isinstance(s, (ir.Assign, ir.Resample)):
            out.add((s.target.type_name, s.target.prop))
        for child in _sub_blocks(s):
            out |= assigned_props(child)
    return out


def _sub_blocks(s):
    if isinstance(s, ir.Every):
        yield s.body
    elif isinstance(s, ir.If):
        yield s.then
        yield s.other
    elif isinstance(s, ir.OneOf):
        for _, body in s.branches:
            yield body


__all__ = ["EffectTyper", "effect_ctx", "assigned_props", "check_probabilities", "replace"]
