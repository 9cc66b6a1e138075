"""Action schemas, oracle questions, observation channels and settle rules."""

from __future__ import annotations

import math
from dataclasses import replace

from ipu.dsl import ast
from ipu.dsl.errors import TaskError

from . import ir, text
from .declare import head_name, param_type
from .effects import EffectTyper, check_probabilities, effect_ctx
from .errors import CheckError, Diagnostics, DomainError, TypeMismatchError, UnknownNameError
from .symbols import Ctx, suggest
from .typecheck import Typer, a_type, hidden_read
from .types import BOOL, FLOAT, INT, Ty


MAX_SYMBOLS = 100_000                  # values of one observation channel


def declare_actions(spec, typer: Typer, diag: Diagnostics) -> dict[str, ir.ActionSchema]:
    actions = {}
    for head, body in (spec.actions or {}).items():
        try:
            schema = _action(head, body, typer)
        except TaskError as err:
            diag.error(err)
            typer.sym.broken.add(head_name(head))
            continue
        if schema.name in actions:
            diag.error(CheckError(f"action '{schema.name}' is declared twice", schema.span))
        actions[schema.name] = schema
    return actions


def _action(head, body, typer: Typer) -> ir.ActionSchema:
    sig = text.signature(head)
    params = tuple(_action_param(p, typer) for p in sig.params)
    names = {var.name: var for var, _ in params}
    span = getattr(body, "span", None) or sig.span
    when = None
    if body.when is not None:
        when = typer.boolean(text.expression(body.when, span),
                             Ctx(f"the precondition of {sig.name}", vars=names))
    ctx = effect_ctx(f"an effect of {sig.name}", names)
    effects = EffectTyper(typer).block(body.do, ctx, span)
    oracle = _oracle(body, typer, ctx, sig.name, span) if body.oracle is not None else None
    if oracle is not None and body.observe is not None:
        first = next(iter(body.observe))
        raise CheckError(f"{sig.name} is a question: what it observes is the answer, so its "
                         "observe: would never be used", text.span_of(first, span),
                         "remove observe:, or make it an ordinary action without oracle:")
    observe = None
    if body.observe is not None:
        observe = channels(body.observe, typer, replace(ctx, where=f"an observation of {sig.name}"))
    cost = _number(body.cost, typer, ctx, span, f"the cost of {sig.name}")
    reward = _number(body.reward, typer, ctx, span, f"the reward of {sig.name}")
    return ir.ActionSchema(sig.name, params, when, effects, observe, cost, reward, oracle,
                           sig.span, str(body.doc or ""))


def _action_param(p, typer: Typer):
    sym = typer.sym
    if p.kind == "int" and p.lo is not None:
        ctx = Ctx(f"the range of parameter '{p.name}'", state=False, time=False)
        lo, hi = typer.constant(p.lo, ctx, INT), typer.constant(p.hi, ctx, INT)
        if lo > hi:
            raise DomainError(f"empty range {lo}..{hi} for parameter '{p.name}'", p.span,
                              "the lower bound is above the upper bound")
        src = ir.Source(lo=ir.Const(INT, p.span, lo), hi=ir.Const(INT, p.span, hi),
                        bound=(lo, hi))
        return sym.new_var(p.name, INT, p.span), src
    if p.kind == "int":
        raise DomainError(f"parameter '{p.name}' needs a range: {p.name}: int in lo..hi", p.span,
                          "actions are grounded, so every parameter must be finite")
    if p.kind is None:
        raise TypeMismatchError(f"action parameter '{p.name}' needs a type", p.span,
                                f"write {p.name}: TYPE (an object type, an enum, bool, or "
                                "int in lo..hi)")
    ty = param_type(p, sym)
    if ty == FLOAT:
        raise TypeMismatchError(f"parameter '{p.name}' cannot be a float", p.span,
                                "actions are grounded, so every parameter takes finitely many "
                                "values: use int in lo..hi, bool, an enum or an object type")
    if ty.kind == "obj":
        return sym.new_var(p.name, ty, p.span), ir.Source(type_name=ty.name)
    if ty == BOOL:
        return sym.new_var(p.name, BOOL, p.span), ir.Source(
            lo=ir.Const(INT, p.span, 0), hi=ir.Const(INT, p.span, 1), bound=(0, 1))
    n = len(sym.enums[ty.name])
    return sym.new_var(p.name, ty, p.span), ir.Source(
        lo=ir.Const(INT, p.span, 0), hi=ir.Const(INT, p.span, n - 1), bound=(0, n - 1))


def _number(value, typer, ctx, span, where):
    if value is None:
        return None
    out = typer.expr(text.expression(value, span), replace(ctx, where=where))
    if not out.ty.numeric:
        raise TypeMismatchError(f"{where} must be a number, but this is {a_type(out.ty)}",
                                text.span_of(value, span),
                                "for a number that depends on a condition, write "
                                "`1 if condition else 0`" if out.ty == BOOL else None)
    if isinstance(out, ir.Const) and not math.isfinite(out.value):
        raise DomainError(f"{where} must be a finite number, not {out.value}",
                          text.span_of(value, span))
    return typer.coerce(out, FLOAT, None)


def _oracle(body, typer: Typer, ctx, name, span) -> ir.Oracle:
    """``oracle: obj.prop`` asks for the property's value; any other condition is a
    yes/no question about it ("is the ball under cup c?")."""
    node = text.expression(body.oracle, span)
    if isinstance(node, ast.Attr):
        target = EffectTyper(typer)._unfolded(node, ctx)
        decl = typer.sym.types[target.type_name].prop(target.prop)
        if decl.observability == "observable":
            raise CheckError(f"the oracle of {name} asks for '{target.prop}', which the robot "
                             "can already see", node.span,
                             f"'{target.prop}' is observable; oracle questions are for hidden "
                             "or unobservable properties")
    else:
        target = typer.boolean(node, replace(ctx, where=f"the question of {name}"))
        if hidden_read(target, typer.sym) is None:
            raise CheckError(f"the question of {name} reads nothing hidden, so the robot "
                             "can already tell the answer", node.span,
                             "a yes/no question is about a hidden or unobservable property, "
                             "e.g. `oracle: ball.under == c.id`")
    rel = _probability(body.reliability, typer, span, "reliability")
    avail = _probability(body.availability, typer, span, "availability")
    if avail is not None and avail.value == 1.0:
        # A person who always answers: no "no answer" symbol and no draw, so that a task
        # declaring availability stays deterministic while it is 1 (as reliability 1 does).
        avail = None
    return ir.Oracle(target, rel, avail)


def _probability(value, typer, span, what):
    if value is None:
        return None
    p = typer.constant(text.expression(value, span), Ctx(what, state=False, time=False), FLOAT,
                       what)
    if not isinstance(p, (int, float)) or not 0 <= p <= 1:
        raise DomainError(f"{what} must be a probability in 0..1, not {p}",
                          text.span_of(value, span))
    return ir.Const(FLOAT, text.span_of(value, span), float(p))


# ---------------------------------------------------------------- observations


def channels(mapping, typer: Typer, ctx: Ctx) -> tuple[ir.Channel, ...]:
    out = []
    for name, entry in mapping.items():
        out.append(_channel(name, entry, typer, ctx))
    return tuple(out)


def _channel(name, entry, typer, ctx) -> ir.Channel:
    span, name = text.span_of(name), str(name)
    accuracy = distribution = None
    if isinstance(entry, (str, int, float, bool)):
        expr = typer.expr(text.expression(entry, span), ctx)
    else:
        expr = typer.expr(text.expression(entry.value, span), ctx) \
            if getattr(entry, "value", None) is not None else None
        if getattr(entry, "accuracy", None) is not None:
            accuracy = typer.expr(text.expression(entry.accuracy, span), ctx, FLOAT,
                                  f"the accuracy of observation '{name}'")
            check_probabilities([accuracy], f"the accuracy of observation '{name}'", span,
                                total=False)
        if getattr(entry, "distribution", None) is not None:
            distribution = _distribution(entry.distribution, typer, ctx, span)
            check_probabilities([p for _, p in distribution], f"observation '{name}'", span)
    ty = expr.ty if expr is not None else _dist_type(distribution)
    values = _alphabet(name, expr, ty, typer, distribution, span)
    return ir.Channel(name, ty, expr, values, span, accuracy, distribution)


def _distribution(mapping, typer, ctx, span):
    pairs = []
    for key, prob in mapping.items():
        v = typer.settle_enum(typer.expr(text.expression(key, span),
                                         replace(ctx, state=False,
                                                 where="the values of a distribution")))
        if not isinstance(v, ir.Const):
            raise CheckError("the values of a distribution must be constants",
                             text.span_of(key, span))
        pairs.append((v, typer.expr(text.expression(prob, span), ctx, FLOAT, "a probability")))
    return tuple(pairs)


def _dist_type(distribution):
    return distribution[0][0].ty if distribution else INT


def _alphabet(name, expr, ty, typer, distribution, span) -> tuple[int, ...]:
    if ty.kind == "bool":
        return (0, 1)
    if ty.kind == "enum":
        return tuple(range(len(typer.sym.enums[ty.name])))
    if ty != INT:
        raise TypeMismatchError(f"observation '{name}' must be an int, a bool or an enum, not "
                                f"{a_type(ty)}", expr.span if expr is not None else span,
                                "an observation is one of finitely many symbols")
    if distribution is not None and expr is None:
        return tuple(sorted({int(v.value) for v, _ in distribution}))
    bound = typer.sym.bounds().of(expr)
    if bound is None:
        raise DomainError(f"observation '{name}' has no bounds known before planning",
                          expr.span or span, "an observation is one of finitely many symbols: "
                          "write it with bounded properties, counts or a clamp like min(x, 9)")
    lo, hi = bound
    if hi - lo + 1 > MAX_SYMBOLS:
        raise DomainError(f"observation '{name}' may take {hi - lo + 1:,} values (limit "
                          f"{MAX_SYMBOLS:,})", expr.span or span,
                          "an observation alphabet must be small")
    return tuple(range(lo, hi + 1))


# ---------------------------------------------------------------- settle rules


def declare_settle(spec, typer: Typer, actions, diag: Diagnostics):
    settle = spec.settle
    if settle is None:
        return 1, []
    rounds = 1
    try:
        if settle.max_rounds is not None:
            rounds = typer.constant(text.expression(settle.max_rounds, settle.span),
                                    Ctx("max_rounds", state=False, time=False), INT,
                                    "settle max_rounds")
            if rounds < 1:
                raise DomainError("settle max_rounds must be at least 1",
                                  text.span_of(settle.max_rounds, settle.span))
    except TaskError as err:
        diag.error(err)
    rules = []
    for i, rule in enumerate(settle.rules or []):
        try:
            rules.append(_rule(i, rule, typer, actions))
        except TaskError as err:
            diag.error(err)
    return rounds, rules


def _rule(i, rule, typer: Typer, actions) -> ir.SettleRule:
    span = getattr(rule, "span", None)
    name = str(rule.name or f"rule {i + 1}")
    after = None
    if rule.after is not None:
        after = frozenset(str(a) for a in rule.after)
        for a in rule.after:
            if str(a) not in actions and str(a) not in typer.sym.broken:
                raise UnknownNameError(f"settle rule '{name}' runs after unknown action '{a}'",
                                       text.span_of(a, span), suggest(str(a), actions))
    ctx = effect_ctx(f"the settle rule '{name}'", {})
    loop = loop_filter = None
    if rule.for_ is not None:
        b = text.binding(rule.for_, span)
        var, src = typer.generator(b.var, b.source, ctx, b.span)
        loop, ctx = (var, src), ctx.with_var(var)
        if b.cond is not None:
            loop_filter = typer.boolean(b.cond, ctx, f"the filter of settle rule '{name}'")
    if (rule.when is None) == (rule.unless is None):
        raise CheckError(f"settle rule '{name}' needs exactly one of when: or unless:", span)
    cond = typer.boolean(text.expression(rule.when or rule.unless, span), ctx,
                         f"the condition of settle rule '{name}'")
    if rule.unless is not None:
        cond = typer.fold(ir.Unary(BOOL, cond.span, "not", cond))
    if loop_filter is not None:           # `for: k in ... if f`: only values passing f count
        cond = typer.fold(ir.Logic(BOOL, cond.span, "and", loop_filter, cond))
    effects = EffectTyper(typer).block(rule.do, ctx, span)
    stop = str(rule.then or "continue") == "stop"
    return ir.SettleRule(name, after, loop, cond, effects, stop, span)
