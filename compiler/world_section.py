"""The `world:` section: how a task maps to a physical world.

Bodies are the objects of the types the section names, with sizes and masses given by
expressions over their properties (hidden ones included: the world is the truth); each
action that moves something is one arm motion; each dynamic property the world decides
is read back from the settled poses. Everything is checked here, with spans, like any
other section; the runtime evaluates the result with ``compiler.world_state``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

from ipu.dsl import ast
from ipu.dsl.errors import TaskError

from . import ir, text
from .errors import CheckError, Diagnostics, DomainError, TypeMismatchError, UnknownNameError
from .evaluate import Env, EvalError, evaluate
from .symbols import Ctx, suggest
from .typecheck import Typer, a_type
from .types import FLOAT, INT

FACTS = ("tower_level", "left_edge", "fell_from")
MAX_COMBINATIONS = 256        # hidden-value combinations tried per body at check time
# What a physical world can simulate or a robot hold: beyond these, metres overflow in
# the physics (a unit of 1e308) or vanish below its tolerances (a unit of 1e-300).
UNIT_RANGE = (1e-4, 10.0)     # metres per length unit
MAX_FRICTION = 100.0
BODY_METRES = (1e-4, 100.0)   # a body's width and height, m
MAX_MASS = 10_000.0           # kg of a shell or a point mass


def declare_world(spec, typer: Typer, actions: dict, diag: Diagnostics) -> ir.WorldBinding | None:
    """Check ``spec.world`` against the declared types and actions (None when absent)."""
    world = spec.world
    if world is None:
        return None
    span = world.span
    unit = _constant(world.unit, typer, span, "the world's unit", diag, positive=True,
                     least=UNIT_RANGE[0], most=UNIT_RANGE[1])
    friction = _constant(world.friction, typer, span, "the world's friction", diag,
                         most=MAX_FRICTION)
    elasticity = _constant(world.elasticity, typer, span, "the world's elasticity", diag,
                           most=1.0)
    bodies, seen, failed = [], {}, False
    for head, body in world.bodies.items():
        try:
            binding = _body(head, body, typer, span)
        except TaskError as err:
            diag.error(err)
            failed = True
            continue
        if binding.type_name in seen:
            diag.error(CheckError(f"type {binding.type_name} is bound to bodies twice",
                                  text.span_of(head, span),
                                  f"the first binding is at line {seen[binding.type_name].line}"))
            continue
        seen[binding.type_name] = text.span_of(head, span)
        bodies.append(binding)
    motions = _motions(world, typer, actions, span, diag)
    if not world.bodies:
        diag.error(CheckError("the world has no bodies", span,
                              "bind a type, e.g. bodies: {b in box: {width: b.length, ...}}"))
    binding = ir.WorldBinding(unit or 0.05, friction, elasticity, tuple(bodies), motions, span)
    if not failed:                 # else the failed type would be reported again here
        _check_motion_targets(binding, diag)
    for b in bodies:
        _check_values(b, typer, diag, unit or 0.05)
    return binding


def _constant(value, typer, span, what, diag, positive=False, least=None, most=None):
    if value is None:
        return None
    try:
        v = float(typer.constant(text.expression(value, span),
                                 Ctx(what, state=False, time=False), FLOAT, what))
    except TaskError as err:
        diag.error(err)
        return None
    low_ok = v > 0 if positive else v >= 0
    if least is not None:
        low_ok = low_ok and v >= least
    if not math.isfinite(v) or not low_ok or (most is not None and v > most):
        bound = ("a positive number" if positive and not v > 0
                 else f"a number in {least:g}..{most:g}" if least is not None
                 else f"a number in 0..{most:g}" if most is not None
                 else "a positive number" if positive else "a number, 0 or more")
        hint = ("the unit is metres per length unit, e.g. 0.05" if positive else
                f"friction is a coefficient: 0.6 for cardboard on cardboard"
                if "friction" in what else None)
        diag.error(DomainError(f"{what} must be {bound}, not {v:g}",
                               text.span_of(value, span), hint))
        return None
    return v


# ------------------------------------------------------------ bodies


def _body(head, body, typer: Typer, span) -> ir.BodyBinding:
    at = text.span_of(head, span)
    b = text.binding(head, span)
    if not (isinstance(b.source, ast.Name) and b.source.id in typer.sym.types):
        name = getattr(b.source, "id", None)
        raise UnknownNameError(f"bodies are objects of a type, and '{name or b.source}' is "
                               "not a type", b.source.span,
                               suggest(str(name), typer.sym.types) if name else
                               "write the key as `b in TYPE`")
    type_name = b.source.id
    var, _ = typer.generator(b.var, b.source, Ctx("a world body"), b.span)
    ctx = Ctx(f"the world body {head}", pre=False, time=False, vars={var.name: var})
    cond = None
    if b.cond is not None:
        cond = typer.boolean(b.cond, replace(ctx, state=False), "the filter of a world body")
    where = getattr(body, "span", None) or at

    def number(key, value, ty=FLOAT):
        if value is None:
            return None
        what = f"the {key} of a {type_name} body"
        out = typer.expr(text.expression(value, where), replace(ctx, where=what))
        if not out.ty.numeric:
            raise TypeMismatchError(f"{what} must be a number, but this is {a_type(out.ty)}",
                                    text.span_of(value, where))
        return typer.coerce(out, ty, None)

    facts = tuple(typer.sym.new_var(f, INT, at) for f in FACTS)
    read = _reads(body.read, type_name, typer, ctx, facts, where)
    fixed = typer.boolean(text.expression(body.fixed, where), ctx, f"fixed of a {type_name} body")
    return ir.BodyBinding(
        var, type_name, cond, number("width", body.width), number("height", body.height),
        number("shell mass", body.shell_mass), number("point mass", body.point_mass),
        number("point x", body.point_x), number("point y", body.point_y), fixed,
        number("level", body.level, INT), number("x", body.x), read, facts, at)


def _reads(mapping, type_name, typer: Typer, ctx: Ctx, facts, where):
    decl = typer.sym.types[type_name]
    ctx = replace(ctx, where=f"the read-back of a {type_name} body",
                  vars={**ctx.vars, **{v.name: v for v in facts}})
    out = []
    for prop, value in (mapping or {}).items():
        p = decl.prop(str(prop))
        if p is None or not p.dynamic:
            names = [q.name for q in decl.props if q.dynamic]
            raise UnknownNameError(
                f"'{prop}' is not a dynamic property of type {type_name}, so it cannot be "
                "read back from the world", text.span_of(prop, where),
                suggest(str(prop), names) or f"dynamic properties of {type_name}: "
                + (", ".join(names) or "none"))
        expr = typer.expr(text.expression(value, where), ctx, p.ty, f"{type_name}.{prop}")
        out.append((p.name, expr))
    return tuple(out)


def _check_values(b: ir.BodyBinding, typer: Typer, diag, unit: float) -> None:
    """Evaluate sizes and masses for every body and every hidden value it may take, so
    that a zero width, a negative mass or a body no world can hold (``unit`` metres per
    length unit) is found now, at its line, not in physics."""
    sym = typer.sym
    for o in sym.objects_of(b.type_name):
        decl = sym.objects[o]
        for env in _object_envs(decl, sym, b.var):
            try:
                if b.cond is not None and not evaluate(b.cond, env):
                    break
                _check_one(b, decl.name, env, unit)
            except TaskError as err:
                diag.error(err)
                return
            except EvalError as err:
                diag.error(CheckError(f"body {decl.name}: {err.message}", err.span or b.span))
                return


def _check_one(b: ir.BodyBinding, name: str, env: Env, unit: float) -> None:
    values = {}
    for key in ("width", "height", "shell_mass", "point_mass"):
        expr = getattr(b, key)
        v = float(evaluate(expr, env))
        values[key] = v
        low_ok = v > 0 if key in ("width", "height") else v >= 0
        if not (math.isfinite(v) and low_ok):
            need = "positive" if key in ("width", "height") else "0 or more"
            raise DomainError(f"body {name}: its {key.replace('_', ' ')} is {v:g}, "
                              f"which must be {need}", expr.span,
                              "a body needs a positive size and no negative mass")
        _check_physical(key, v, name, expr, unit)
    if values["shell_mass"] + values["point_mass"] <= 0:
        raise DomainError(f"body {name} has no mass (shell_mass and point_mass are both 0)",
                          b.point_mass.span, "give the body a shell mass or a point mass")
    for key, size in (("point_x", "width"), ("point_y", "height")):
        expr = getattr(b, key)
        if expr is not None:
            v = float(evaluate(expr, env))
            if not 0 <= v <= values[size]:
                raise DomainError(f"body {name}: {key} is {v:g}, outside the body "
                                  f"(0..{values[size]:g})", expr.span,
                                  f"{key} is measured from the body's "
                                  f"{'left edge' if key == 'point_x' else 'bottom'}")


def _check_physical(key: str, v: float, name: str, expr, unit: float) -> None:
    """A size (in units) or mass a physical world can hold."""
    what = key.replace("_", " ")
    if key in ("width", "height"):
        low, high = BODY_METRES
        if not low <= v * unit <= high:
            raise DomainError(f"body {name}: its {what} is {v:g} units, {v * unit:g} m at "
                              f"the world's unit of {unit:g} m, outside {low:g}..{high:g} m",
                              expr.span, "a body of the world is between a tenth of a "
                              "millimetre and 100 m; check the size and world.unit")
    elif v > MAX_MASS:
        raise DomainError(f"body {name}: its {what} is {v:g} kg, over {MAX_MASS:g} kg",
                          expr.span, "masses are in kilograms")


def _object_envs(decl: ir.ObjectDecl, sym, var: ir.Var):
    """Environments binding ``var`` to the object, one per combination of the values its
    hidden properties may take (the initial values of its observable ones)."""
    hidden = sorted(decl.priors)
    choices = [[v for v, p in decl.priors[k] if p > 0] for k in hidden]
    for combo in itertools.islice(itertools.product(*choices), MAX_COMBINATIONS):
        chosen = dict(zip(hidden, combo))

        def state(o, p, chosen=chosen):
            if o == decl.index and p in chosen:
                return chosen[p]
            other = sym.objects[o]
            return other.values[p] if p in other.values else other.priors[p][0][0]
        env = Env(sym.static_value, sym.objects_of, sym.derived, state, state, 0, 0)
        yield env.bind(var, decl.index)


# ------------------------------------------------------------ arm motions


def _motions(world, typer: Typer, actions: dict, span, diag) -> dict[str, ir.ArmMotion]:
    motions = {}
    for name, entry in world.actions.items():
        try:
            motions[str(name)] = _motion(name, entry, typer, actions, span)
        except TaskError as err:
            diag.error(err)
    for name, schema in actions.items():
        if schema.oracle is None and name not in motions and name not in world.actions:
            diag.error(CheckError(
                f"world.actions gives no arm motion for action '{name}'",
                text.span_of(next(iter(world.actions), None), span) if world.actions else span,
                f"add `{name}: {{put: BODY, x: X}}`, `{name}: {{store: BODY}}` or "
                f"`{name}: none` under world.actions"))
    return motions


def _motion(key, entry, typer: Typer, actions: dict, span) -> ir.ArmMotion:
    at, name = text.span_of(key, span), str(key)
    if name not in actions:
        if name in typer.sym.broken:
            raise CheckError(f"action '{name}' has an error in its declaration", at)
        raise UnknownNameError(f"unknown action '{name}'", at, suggest(name, actions))
    schema = actions[name]
    if schema.oracle is not None:
        raise CheckError(f"'{name}' is a question: the user answers it and the arm does not "
                         "move", at, f"remove {name} from world.actions")
    if isinstance(entry, str):
        if entry != "none":
            raise CheckError(f"unknown arm motion '{entry}'", text.span_of(entry, at),
                             "write {put: BODY, x: X}, {store: BODY} or none")
        return ir.ArmMotion(name, "none", None, None, at)
    where = entry.span or at
    if (entry.put is None) == (entry.store is None):
        raise CheckError(f"the arm motion of '{name}' needs exactly one of put: or store:",
                         where, "e.g. {put: b, x: x} or {store: b}")
    if entry.put is not None and entry.x is None:
        raise CheckError(f"'put' needs x: the left edge where the body goes", where,
                         "e.g. {put: b, x: x}")
    if entry.store is not None and entry.x is not None:
        raise CheckError("'store' takes no x: a stored body goes to its own storage place",
                         text.span_of(entry.x, where), "remove x")
    ctx = Ctx(f"the arm motion of {name}", pre=False, time=False,
              vars={v.name: v for v, _ in schema.params})
    raw = entry.put if entry.put is not None else entry.store
    body = typer.expr(text.expression(raw, where), ctx)
    if body.ty.kind != "obj":
        raise TypeMismatchError(f"the arm moves an object, but this is {a_type(body.ty)}",
                                text.span_of(raw, where), "name an object, e.g. put: b")
    x = None
    if entry.x is not None:
        x = typer.expr(text.expression(entry.x, where), ctx)
        if not x.ty.numeric:
            raise TypeMismatchError(f"x must be a number, but this is {a_type(x.ty)}",
                                    text.span_of(entry.x, where))
        x = typer.coerce(x, FLOAT, None)
    primitive = "put" if entry.put is not None else "store"
    return ir.ArmMotion(name, primitive, body, x, at)


def _check_motion_targets(world: ir.WorldBinding, diag: Diagnostics) -> None:
    """An arm motion must move a body, not an object of an unbound type."""
    bound = {b.type_name for b in world.bodies}
    for m in world.motions.values():
        if m.body is not None and m.body.ty.name not in bound:
            diag.error(CheckError(f"the arm motion of '{m.action}' moves a {m.body.ty.name}, "
                                  "which is not a body", m.body.span,
                                  f"bind type {m.body.ty.name} under world.bodies"))


