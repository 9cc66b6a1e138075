"""The semantic check: a loaded task file (TaskSpec) to a typed, resolved TaskIR.

Each pass is a function of the task so far; errors are collected per pass so that a
person sees every mistake of one kind at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass, replace

from ipu.dsl import ast
from ipu.dsl.errors import TaskError

from . import ir, text
from .actions import channels, declare_actions, declare_settle
from .declare import declare_derived, declare_enums, declare_params, declare_types
from .errors import (CheckError, ConstraintError, Diagnostics, DomainError, GroundingError,
                     UnknownNameError)
from .ground import (MAX_GROUND_ACTIONS, MAX_STATE_SLOTS, ground_actions, hidden_configs,
                     state_slots, state_space_log10)
from .objects import build_objects, resolve_domains
from .observations import build_alphabet
from .lint import task_warnings
from .symbols import Ctx, Symbols, suggest
from .typecheck import Typer, children, hidden_read, properties_hint
from .world_section import declare_world
from .types import BOOL, FLOAT, INT, obj


MAX_COUNTER = 2**31 - 1                 # t and the questions left are int32 state slots


@dataclass
class CheckOptions:
    """Parameter overrides (name -> (text, span)) and limits."""

    overrides: dict = field(default_factory=dict)
    prefs: object = None                   # a loaded PrefsSpec, or None
    max_actions: int = MAX_GROUND_ACTIONS


def check_task(spec, options: CheckOptions | None = None) -> ir.TaskIR:
    """Check a loaded task and return its typed IR (raises TaskError / TaskErrors)."""
    options = options or CheckOptions()
    overrides = dict(options.overrides)
    if options.prefs is not None:
        overrides = {**_prefs_params(options.prefs), **overrides}
    diag = Diagnostics()
    _refuse_plugins(spec)
    params = declare_params(spec, overrides, diag)
    diag.raise_if_any()
    enums = declare_enums(spec, params, diag)
    types, drafts = declare_types(spec, enums, diag)
    diag.raise_if_any()
    sym = Symbols(params, enums, types)
    sym.distributions = dict(spec.distributions)
    if "uniform" in sym.distributions:
        key = next(k for k in sym.distributions if k == "uniform")
        raise CheckError("a distribution cannot be called 'uniform': `x ~ uniform` is the "
                         "uniform draw over x's domain", text.span_of(key, spec.span),
                         "give it another name")
    typer = Typer(sym)
    _check_requires(spec, typer, diag)
    diag.raise_if_any()
    declare_derived(spec, sym, diag)
    pending = build_objects(spec, sym, drafts, diag)
    diag.raise_if_any()
    sym.objects_ready = True
    resolve_domains(sym, drafts, pending, diag)
    diag.raise_if_any()
    horizon, discount, questions = _counters(spec, typer, diag)
    sym.horizon = horizon
    diag.raise_if_any()
    _type_all_derived(sym, typer, diag)
    actions = declare_actions(spec, typer, diag)
    _check_legality_is_seen(actions, sym, diag)
    rounds, settle = declare_settle(spec, typer, actions, diag)
    default_obs = _default_observe(spec, typer, diag)
    goal, risk, rewards = _outcomes(spec, typer, diag)
    start = _start(spec, typer, diag)
    constraints = _constraints(spec, options.prefs, typer, diag)
    properties = _properties(spec, typer, actions, default_obs, diag)
    world = declare_world(spec, typer, actions, diag)
    diag.raise_if_any()
    grounded = ground_actions(actions, sym, options.max_actions)
    task = ir.TaskIR(
        name=str(spec.task), file=_file_of(spec), doc=str(spec.doc or ""), params=params,
        enums=enums, types=types, objects=sym.objects, derived=sym.derived, actions=actions,
        ground_actions=grounded, settle_rounds=rounds, settle=settle, observe=default_obs,
        goal=goal, risk=risk, reward_goal=rewards[0], reward_risk=rewards[1],
        reward_step=rewards[2], discount=discount, horizon=horizon, questions=questions,
        constraints=constraints, world=world, properties=properties, start=start,
        imported=tuple(getattr(spec, "_imported", ())))
    _summarize(task, sym, spec)
    _check_start_is_possible(task, spec)
    task.warnings = diag.warnings + _warnings(task, spec)
    return task


def _refuse_plugins(spec) -> None:
    """Plugins (numba functions named by import path) are not implemented; saying so
    beats ignoring a declared one."""
    for name in spec.plugins or {}:
        raise CheckError(f"plugin '{name}': plugins are not available in this version of ipu",
                         text.span_of(name, spec.span),
                         "write the rule in the task language (settle rules, derived "
                         "expressions); box stacking needs no plugin")


def _file_of(spec) -> str:
    span = getattr(spec, "span", None)
    return span.file if span else "<input>"


def _prefs_params(prefs) -> dict:
    return {str(k): (str(v), text.span_of(v, getattr(prefs, "span", None)))
            for k, v in (prefs.params or {}).items()}


def _check_requires(spec, typer: Typer, diag):
    for req in spec.requires or []:
        try:
            ok = typer.constant(text.expression(req.check, req.span),
                                Ctx("a requirement", state=False, time=False), BOOL)
        except TaskError as err:
            diag.error(err)
            continue
        if not ok:
            diag.error(CheckError(str(req.message or "requirement does not hold"),
                                  text.span_of(req.check, req.span),
                                  _requirement_hint(req, typer.sym)))


def _requirement_hint(req, sym) -> str:
    """Which parameter values broke a requirement, so the fix is plain."""
    names = sorted({n.id for n in _names(text.expression(req.check, req.span))} & set(sym.params),
                   key=list(sym.params).index)
    values = ", ".join(f"{n} = {_shown(sym.params[n], sym)}" for n in names)
    head = f"the check is false with {values}; " if values else ""
    return head + "change the parameters with -p name=value"


def _names(node):
    if isinstance(node, ast.Name):
        yield node
    if is_dataclass(node):
        for f in fields(node):
            value = getattr(node, f.name)
            for v in value if isinstance(value, tuple) else (value,):
                if is_dataclass(v):
                    yield from _names(v)


def _shown(p: ir.Param, sym) -> str:
    if p.ty.kind == "enum":
        return sym.enums[p.ty.name][p.value]
    if isinstance(p.value, bool):
        return "true" if p.value else "false"
    return f"{p.value:g}" if isinstance(p.value, float) else str(p.value)


def _counters(spec, typer: Typer, diag):
    ctx = Ctx("", state=False, time=False)
    horizon = discount = None
    questions = 0
    try:
        if spec.horizon is not None:
            horizon = typer.constant(text.expression(spec.horizon, spec.span),
                                     replace(ctx, where="the horizon"), INT, "the horizon")
            if not 0 <= horizon <= MAX_COUNTER:
                raise DomainError(f"the horizon must be in 0..{MAX_COUNTER:,}, not {horizon:,}",
                                  text.span_of(spec.horizon, spec.span),
                                  "the horizon is the most actions of one trial; 0 for none")
            # 0 is no horizon, so a parameter can choose between a limit and none
            # (tasks/tiger.yaml keeps its infinite default and takes -p horizon=H).
            horizon = horizon or None
        raw = spec.discount if spec.discount is not None else 1.0
        discount = float(typer.constant(text.expression(raw, spec.span),
                                        replace(ctx, where="the discount"), FLOAT,
                                        "the discount"))
        if not 0 < discount <= 1:
            raise DomainError(f"the discount must be in (0, 1], not {discount:g}",
                              text.span_of(raw, spec.span),
                              "it weighs a reward one step later, e.g. 0.95; 1 for no discount")
        if spec.questions is not None:
            questions = typer.constant(text.expression(spec.questions, spec.span),
                                       replace(ctx, where="the question budget"), INT,
                                       "the question budget")
            if not 0 <= questions <= MAX_COUNTER:
                raise DomainError(f"the question budget must be in 0..{MAX_COUNTER:,}, not "
                                  f"{questions:,}", text.span_of(spec.questions, spec.span))
    except TaskError as err:
        diag.error(err)
    return horizon, discount, questions


def _type_all_derived(sym: Symbols, typer: Typer, diag):
    """Type every derived expression, used or not, so mistakes in them surface."""
    for name in sym.derived_sigs:
        try:
            typer.derive(name)
        except TaskError as err:
            diag.error(err)


def _default_observe(spec, typer, diag):
    if spec.observe is None:
        return ()
    try:
        return channels(spec.observe, typer, Ctx("an observation", pre=True))
    except TaskError as err:
        diag.error(err)
        return ()


def _outcomes(spec, typer: Typer, diag):
    goal, risks = None, []
    ctx = Ctx("the goal", pre=True)
    try:
        if spec.goal is not None:
            goal = typer.boolean(text.expression(spec.goal, spec.span), ctx)
    except TaskError as err:
        diag.error(err)
    raw_risks = spec.risk if isinstance(spec.risk, list) else [spec.risk] if spec.risk else []
    for r in raw_risks:
        try:
            risks.append(typer.boolean(text.expression(r, spec.span), replace(ctx, where="risk")))
        except TaskError as err:
            diag.error(err)
    rewards = _rewards(spec, typer, diag)
    return goal, tuple(risks), rewards


def _start(spec, typer: Typer, diag) -> tuple:
    raw = spec.start if isinstance(spec.start, list) else [spec.start] if spec.start else []
    out = []
    for cond in raw:
        try:
            out.append(typer.boolean(text.expression(cond, spec.span),
                                     Ctx("the start condition")))
        except TaskError as err:
            diag.error(err)
    return tuple(out)


# The most initial configurations the checker enumerates to prove that the start
# conditions leave one (beyond it, sampling finds out, and says so).
START_ENUMERATION = 20_000


def _check_start_is_possible(task: ir.TaskIR, spec) -> None:
    """A start condition no initial state meets is refused here, when the product of
    the priors is small enough to walk; the count of those that meet it is kept."""
    if not task.start or task.stats["hidden_configs"] > START_ENUMERATION:
        return
    from .export import initial_states
    from .interpret import Interpreter
    interp = Interpreter(task)
    kept = sum(1 for s in initial_states(interp, conditioned=False) if interp.starts(list(s)))
    task.stats["start_configs"] = kept
    if kept == 0:
        raise CheckError(
            f"no initial state meets the start condition: none of the "
            f"{task.stats['hidden_configs']:,} configurations the priors allow satisfies it",
            task.start[0].span, "the priors give probability 0 to every state the start "
            "condition allows; widen a prior or loosen the condition")


def _properties(spec, typer: Typer, actions: dict, default_obs, diag) -> list[ir.PropertyCheck]:
    out = []
    for name, prop in spec.properties.items():
        raw, ctx, action, expr = prop.formula, Ctx(f"property '{name}'", pre=True), None, None
        observed = ()
        try:
            if prop.action is not None:
                action = _property_action(prop.action, actions, prop.kind)
                names = {var.name: var for var, _ in action.params}
                if prop.kind == "after":
                    observed = _observed_vars(action, default_obs, names, typer)
                    names |= {v.name: v for v in observed if v is not None}
                ctx = replace(ctx, vars=names)
            if raw is not None:
                expr = typer.boolean(text.expression(raw, spec.span), ctx)
        except TaskError as err:
            diag.error(err)
            continue
        where = raw if raw is not None else prop.action
        out.append(ir.PropertyCheck(str(name), prop.kind, expr, str(prop.doc or ""),
                                    text.span_of(where, spec.span),
                                    action.name if action else None, observed))
    return out


def _observed_vars(action, default_obs, taken: dict, typer: Typer) -> tuple:
    """The action's observation channels as variables of an `after` property (each
    bound to the value seen; None for a channel it cannot name: an oracle's answer, a
    name the file already gives to a parameter, object, derived value or enum value,
    so that adding a channel never changes what a property means)."""
    if action.oracle is not None:
        return ()
    sym = typer.sym
    known = set(taken) | set(sym.params) | set(sym.by_name) | set(sym.derived_sigs) | \
        {v for values in sym.enums.values() for v in values}
    chans = action.observe if action.observe is not None else default_obs
    return tuple(sym.new_var(c.name, c.ty, c.span)
                 if c.name.isidentifier() and c.name not in known else None for c in chans)


def _property_action(name, actions: dict, kind: str):
    if str(name) not in actions:
        raise CheckError(f"{kind}: names no action '{name}'", text.span_of(name),
                         "actions: " + ", ".join(actions))
    return actions[str(name)]


def _rewards(spec, typer, diag):
    reward = spec.reward
    goal_r = risk_r = 0.0
    step = None
    if reward is None:
        return goal_r, risk_r, step
    ctx = Ctx("a reward", state=False, time=False)
    try:
        if reward.goal is not None:
            goal_r = float(typer.constant(text.expression(reward.goal, reward.span), ctx, FLOAT,
                                          "the goal reward"))
        if reward.risk is not None:
            risk_r = float(typer.constant(text.expression(reward.risk, reward.span), ctx, FLOAT,
                                          "the risk reward"))
        if reward.step is not None:
            step = typer.expr(text.expression(reward.step, reward.span),
                              Ctx("the step reward", pre=True), FLOAT, "the step reward")
        for what, value, raw in (("goal", goal_r, reward.goal), ("risk", risk_r, reward.risk)):
            if not math.isfinite(value):
                raise DomainError(f"the {what} reward must be a finite number, not {value}",
                                  text.span_of(raw, reward.span))
    except TaskError as err:
        diag.error(err)
    return goal_r, risk_r, step


# ---------------------------------------------------------------- constraints


def _constraints(spec, prefs, typer: Typer, diag) -> list[ir.Constraint]:
    entries = list(spec.constraints or []) + list(getattr(prefs, "constraints", None) or [])
    out, named = [], {}
    for i, c in enumerate(entries):
        try:
            _name_once(i, c, named)
            out.append(_constraint(i, c, typer))
        except TaskError as err:
            diag.error(err)
    return out


def _name_once(i: int, c, named: dict) -> None:
    """A constraint's name says which one a message, a plan's summary or a trial's
    record means, so two constraints (of the task and its preferences) never share one.
    ``named``: name -> (index, span) of the first constraint with it."""
    if c.name is None:
        return
    here = text.span_of(c.name, c.span)
    first, where = named.setdefault(str(c.name), (i, here))
    if first != i:
        raise ConstraintError(f"two constraints are named '{c.name}': here and at {where}",
                              here, "give each constraint a name of its own")


def _constraint(i, c, typer: Typer) -> ir.Constraint:
    name = str(c.name or f"constraint {i + 1}")
    ctx = Ctx(f"the constraint '{name}'", pre=False)
    if getattr(c, "holds", None) is not None:
        expr = typer.boolean(text.expression(c.holds, c.span), ctx)
    else:
        expr = _thesis_form(c, typer, ctx)
    if not _reads_dynamic(expr, typer.sym):
        where = getattr(c, "holds", None) if getattr(c, "holds", None) is not None else c.require
        raise ConstraintError(f"the constraint '{name}' reads no dynamic property, so no "
                              "action can change whether it holds",
                              text.span_of(where, c.span), _dynamic_hint(typer.sym))
    scope, window = _scope(c, typer, name)
    return ir.Constraint(name, expr, scope, window, c.span)


def _dynamic_hint(sym) -> str:
    dynamic = [f"{t}.{p.name}" for t, d in sym.types.items() for p in d.props if p.dynamic]
    if not dynamic:
        return "this task has no dynamic properties to constrain"
    return f"constrain a dynamic property, such as {', '.join(dynamic[:3])}"


def _thesis_form(c, typer: Typer, ctx: Ctx) -> ir.Expr:
    """`for: all|exists, type: T, where: {static: value}, require: "dyn op value"`."""
    span = c.span
    var_name = "__obj"
    tname = str(c.type)
    if tname not in typer.sym.types:
        raise UnknownNameError(f"unknown type '{tname}' in constraint",
                               text.span_of(c.type, span), suggest(tname, typer.sym.types))
    var = typer.sym.new_var(var_name, obj(tname), span)
    inner = ctx.with_var(var)
    selectors = []
    decl_type = typer.sym.types[tname]
    for prop, value in (c.where or {}).items():
        decl = decl_type.prop(str(prop))
        if decl is not None and decl.in_state:
            static = [p.name for p in decl_type.props if not p.in_state]
            raise ConstraintError(f"'{prop}' is not a static observable property; a "
                                  "constraint selects its objects by static properties",
                                  text.span_of(prop, span),
                                  f"the static properties of type {tname} are "
                                  f"{', '.join(static) or 'none'}")
        node = ast.Compare(ast.Attr(ast.Name(var_name, span=text.span_of(prop, span)), str(prop),
                                    span=text.span_of(prop, span)),
                           ("==",), (text.expression(value, span),),
                           span=text.span_of(prop, span))
        selectors.append(typer.boolean(node, inner))
    node = text.expression(c.require, span)
    _known_properties(node, decl_type, typer, inner)
    require = typer.boolean(_implicit(node, var_name, decl_type), inner)
    sel = None
    for s in selectors:
        sel = s if sel is None else ir.Logic(BOOL, span, "and", sel, s)
    kind = "any" if str(c.for_) == "exists" else "all"
    if sel is not None and kind == "all":
        body = ir.Logic(BOOL, span, "implies", sel, require)
    elif sel is not None:
        body = ir.Logic(BOOL, span, "and", sel, require)
    else:
        body = require
    return ir.Agg(BOOL, span, kind, ((var, ir.Source(type_name=tname)),), None, body, None)


def _known_properties(node, decl_type, typer: Typer, ctx: Ctx) -> None:
    """In `require: levle != 1` an unknown bare name is a misspelt property."""
    names = [p.name for p in decl_type.props]
    for n in _names(node):
        if decl_type.prop(n.id) is None and not typer.resolves(n.id, ctx):
            raise UnknownNameError(f"unknown property '{n.id}' of type {decl_type.name}", n.span,
                                   suggest(n.id, names) or properties_hint(decl_type.name, names))


def _implicit(node, var_name, decl_type):
    """In `require: level != 1`, bare property names belong to the chosen object."""
    if isinstance(node, ast.Name) and decl_type.prop(node.id) is not None:
        return ast.Attr(ast.Name(var_name, span=node.span), node.id, span=node.span)
    if not is_dataclass(node):
        return node
    changes = {}
    for f in fields(node):
        value = getattr(node, f.name)
        if is_dataclass(value):
            changes[f.name] = _implicit(value, var_name, decl_type)
        elif isinstance(value, tuple):
            changes[f.name] = tuple(_implicit(v, var_name, decl_type) if is_dataclass(v) else v
                                    for v in value)
    return replace(node, **changes)


def _scope(c, typer: Typer, name):
    raw = c.scope if c.scope is not None else "always"
    word = str(raw).strip()
    if word in ("always", "end"):
        return word, None
    node = text.expression(raw, c.span)
    if (isinstance(node, ast.Compare) and node.ops == ("in",) and isinstance(node.first, ast.Name)
            and node.first.id == "t" and isinstance(node.rest[0], ast.Range)):
        ctx = Ctx(f"the time window of '{name}'", state=False, time=False)
        lo = typer.constant(node.rest[0].lo, ctx, INT)
        hi = typer.constant(node.rest[0].hi, ctx, INT)
        if lo > hi:
            raise DomainError(f"empty time window {lo}..{hi} for constraint '{name}'", node.span)
        return "window", (lo, hi)
    raise ConstraintError(f"unknown scope '{word}' for constraint '{name}'",
                          text.span_of(raw, c.span), "use always, end or `t in a..b`")


def _check_legality_is_seen(actions, sym, diag) -> None:
    """A precondition the robot cannot evaluate is a model no robot can follow: the
    executor must know which actions it may take."""
    for schema in actions.values():
        hidden = hidden_read(schema.when, sym) if schema.when is not None else None
        if hidden is not None:
            diag.error(CheckError(
                f"the precondition of {schema.name} reads {hidden.prop}, a hidden property: "
                "the robot cannot know whether the action is legal", hidden.span,
                "a precondition may read only what the robot sees; put the hidden part in "
                "the effects (`if ...`) or make the property observable"))


def _reads_dynamic(expr, sym) -> bool:
    if isinstance(expr, ir.Prop) and expr.state:
        decl = sym.types[expr.type_name].prop(expr.prop)
        return decl.dynamic
    if isinstance(expr, (ir.Time,)):
        return True
    if isinstance(expr, ir.Call):
        return _reads_dynamic(sym.derived[expr.name].body, sym)
    return any(_reads_dynamic(c, sym) for c in children(expr))


# ---------------------------------------------------------------- summary


def _summarize(task: ir.TaskIR, sym: Symbols, spec):
    slots = state_slots(sym)
    if slots > MAX_STATE_SLOTS:
        raise GroundingError(f"the state would need {slots:,} slots (limit {MAX_STATE_SLOTS:,})",
                             getattr(spec, "span", None), "use fewer objects")
    log10, biggest = state_space_log10(sym, task.horizon, task.questions)
    task.stats = {
        "n_objects": len(task.objects), "n_types": len(task.types),
        "n_actions": len(task.ground_actions), "n_schemas": len(task.actions),
        "n_obs": n_observations(task), "state_size": slots,
        "hidden_configs": hidden_configs(sym), "state_space_log10": round(log10, 2),
        "state_space_biggest_factor": biggest,
    }


def n_observations(task: ir.TaskIR) -> int:
    return build_alphabet(task).size


def _warnings(task: ir.TaskIR, spec) -> list:
    return task_warnings(task, spec)
