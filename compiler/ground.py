"""Grounding of action schemas and the size estimates reported by `ipu check`."""

from __future__ import annotations

import itertools
import math

from . import ir
from .errors import GroundingError
from .evaluate import Env, EvalError, NotConstant, evaluate
from .symbols import Symbols

MAX_GROUND_ACTIONS = 100_000
MAX_STATE_SLOTS = 100_000


def ground_actions(actions: dict[str, ir.ActionSchema], sym: Symbols,
                   limit: int = MAX_GROUND_ACTIONS) -> list[ir.GroundAction]:
    """Every argument combination whose static part of the precondition can hold.

    Conjuncts of ``when`` that read no state are decided here, once, instead of at
    every step of planning (``not b.fixed`` removes the foundation's actions).
    """
    _refuse_explosion(actions, sym, limit)
    out = []
    for schema in actions.values():
        static = [c for c in _conjuncts(schema.when)]
        for args in _combinations(schema, sym):
            env = _bind(sym.env(), schema, args)
            if all(_may_hold(c, env) for c in static):
                out.append(ir.GroundAction(schema.name, args, _name(schema, args, sym)))
    return out


def _refuse_explosion(actions, sym, limit):
    total, biggest = 0, None
    for schema in actions.values():
        sizes = [(var.name, _size(src, sym)) for var, src in schema.params]
        count = math.prod(n for _, n in sizes) if sizes else 1
        total += count
        for pname, n in sizes:
            if biggest is None or n > biggest[2]:
                biggest = (schema, pname, n)
    if total > limit:
        schema, pname, n = biggest
        raise GroundingError(
            f"grounding would make {total:,} actions (limit {limit:,})", schema.span,
            f"the biggest factor is parameter '{pname}' of {schema.name} with {n:,} values; "
            "narrow its range or raise the limit with --max-actions")


def _size(src: ir.Source, sym: Symbols) -> int:
    """How many values a parameter takes, without listing them (ranges may be huge)."""
    if src.type_name:
        return len(sym.objects_of(src.type_name))
    return max(src.bound[1] - src.bound[0] + 1, 0)


def _values(src: ir.Source, sym: Symbols) -> list[int]:
    if src.type_name:
        return sym.objects_of(src.type_name)
    return list(range(src.bound[0], src.bound[1] + 1))


def _combinations(schema, sym):
    return itertools.product(*(_values(src, sym) for _, src in schema.params))


def _bind(env: Env, schema, args) -> Env:
    for (var, _), value in zip(schema.params, args):
        env = env.bind(var, value)
    return env


def _conjuncts(e):
    if e is None:
        return []
    if isinstance(e, ir.Logic) and e.op == "and":
        return _conjuncts(e.left) + _conjuncts(e.right)
    return [e]


def _may_hold(cond, env) -> bool:
    try:
        return bool(evaluate(cond, env))
    except (NotConstant, EvalError):
        return True


def _name(schema, args, sym: Symbols) -> str:
    parts = []
    for (var, _), value in zip(schema.params, args):
        if var.ty.kind == "obj":
            parts.append(sym.objects[value].name)
        elif var.ty.kind == "enum":
            parts.append(sym.enums[var.ty.name][value])
        elif var.ty.kind == "bool":
            parts.append("true" if value else "false")
        else:
            parts.append(str(value))
    return f"{schema.name}({', '.join(parts)})" if parts else schema.name


# ---------------------------------------------------------------- sizes


def state_slots(sym: Symbols) -> int:
    """Length of the int32 state vector: in-state properties plus t, questions, status."""
    per_type = {t: sum(1 for p in d.props if p.in_state) for t, d in sym.types.items()}
    return sum(per_type[o.type_name] for o in sym.objects) + 3


def hidden_configs(sym: Symbols) -> int:
    """Number of joint values of everything not observable at the start."""
    total = 1
    for o in sym.objects:
        for pname, prior in o.priors.items():
            decl = sym.types[o.type_name].prop(pname)
            if decl.observability != "observable":
                total *= len(prior)
    return total


def state_space_log10(sym: Symbols, horizon, questions) -> tuple[float, str]:
    """log10 of the product of all state slot domains, and the biggest factor."""
    total, biggest = 0.0, ("", 0)
    for o in sym.objects:
        for pname, (lo, hi) in o.domains.items():
            if not sym.types[o.type_name].prop(pname).in_state:
                continue
            n = hi - lo + 1
            total += math.log10(n)
            if n > biggest[1]:
                biggest = (f"{o.name}.{pname}", n)
    total += math.log10((horizon or 1) + 1) + math.log10(questions + 1)
    return total, f"{biggest[0]} ({biggest[1]} values)" if biggest[0] else ""
