"""Objects: expand generated groups, resolve values, domains and priors per object."""

from __future__ import annotations

import math
from dataclasses import replace

from . import ir, text
from .declare import PropDraft
from .errors import CheckError, Diagnostics, DomainError, PriorError, UnknownNameError
from .typecheck import Ctx, Symbols, Typer, suggest
from .types import BOOL, INT

PRIOR_TOLERANCE = 1e-9


def build_objects(spec, sym: Symbols, drafts, diag: Diagnostics) -> dict:
    """First pass: names and static values. Returns what ``resolve_domains`` needs:
    the unresolved in-state values of each object, by object index."""
    typer, pending = Typer(sym), {}
    for group, entry in (spec.objects or {}).items():
        try:
            for i, name in _instances(str(group), entry, typer):
                decl, raw = _object(name, i, entry, sym, drafts, typer)
                pending[decl.index] = raw
                sym.add_object(decl)
        except CheckError as err:
            diag.error(err)
        except Exception as err:
            _reraise_positioned(err, diag)
    return pending


def _reraise_positioned(err, diag):
    if hasattr(err, "span") and hasattr(err, "message"):
        diag.error(err)
    else:
        raise err


def _instances(group, entry, typer):
    ctx = Ctx(f"the objects '{group}'", state=False, time=False)
    if entry.if_ is not None:
        if not typer.constant(text.expression(entry.if_, entry.span), ctx, BOOL):
            return []
    if entry.type not in typer.sym.types:
        raise UnknownNameError(f"unknown type '{entry.type}' for objects '{group}'",
                               text.span_of(entry.type, entry.span),
                               suggest(str(entry.type), typer.sym.types))
    if entry.count is None:
        return [(0, group)]
    count = typer.constant(text.expression(entry.count, entry.span), ctx, INT)
    if count < 0:
        raise DomainError(f"count of '{group}' is {count}; it cannot be negative",
                          text.span_of(entry.count, entry.span))
    return [(i, f"{group}_{i + 1}") for i in range(count)]


def _object(name, i, entry, sym, drafts, typer) -> ir.ObjectDecl:
    tname = str(entry.type)
    tdrafts: dict[str, PropDraft] = drafts[tname]
    given = dict(entry.properties or {})
    for key in given:
        if key not in tdrafts:
            raise UnknownNameError(f"unknown property '{key}' of type {tname}",
                                   text.span_of(key, entry.span),
                                   suggest(str(key), tdrafts) or
                                   f"its properties are {', '.join(tdrafts)}")
    if name in sym.by_name:
        raise CheckError(f"object '{name}' is declared twice", entry.span)
    ctx = Ctx(f"the value of a property of '{name}'", state=False, time=False,
              extra={"i": ir.Const(INT, entry.span, i)})
    values, raw_priors = {}, {}
    for pname, draft in tdrafts.items():
        raw = given.get(pname, draft.default)
        if draft.decl.in_state:
            raw_priors[pname] = (raw, draft.prior, ctx)
        elif raw is None:
            raise CheckError(f"object '{name}' needs a value for '{pname}'", entry.span,
                             f"add `{pname}: ...` or a default on type {tname}")
        else:
            values[pname] = _value(typer, raw, draft, ctx, entry)
    decl = ir.ObjectDecl(len(sym.objects), len(sym.objects_of(tname)), name, tname, values,
                         {}, {}, entry.span)
    return decl, raw_priors


def _value(typer, raw, draft, ctx, entry):
    node = text.expression(raw, entry.span)
    return typer.constant(node, ctx, draft.decl.ty)


def resolve_domains(sym: Symbols, drafts, pending: dict, diag: Diagnostics) -> None:
    """Second pass: per-object domains (they may use static properties) and priors."""
    typer = Typer(sym)
    for index, decl in enumerate(sym.objects):
        raw_priors = pending[index]
        try:
            domains = _domains(decl, drafts[decl.type_name], sym, typer)
            live = replace(decl, domains=domains)
            priors = {p: _prior(live, p, raw, sym, typer) for p, raw in raw_priors.items()}
            _check_values(live, drafts[decl.type_name])
        except CheckError as err:
            diag.error(err)
            domains, priors = {}, {}
        sym.objects[index] = replace(decl, domains=domains, priors=priors)
        sym.by_name[decl.name] = sym.objects[index]


def _domains(decl, tdrafts, sym, typer) -> dict[str, tuple[int, int]]:
    ctx = Ctx(f"the domain of a property of '{decl.name}'", state=False, time=False,
              self_obj=decl)
    domains = {}
    for pname, draft in tdrafts.items():
        ty = draft.decl.ty
        if ty.kind == "bool":
            domains[pname] = (0, 1)
        elif ty.kind == "enum":
            domains[pname] = (0, len(sym.enums[ty.name]) - 1)
        elif draft.lo is not None:
            lo = typer.constant(draft.lo, ctx, INT)
            hi = typer.constant(draft.hi, ctx, INT)
            if lo > hi:
                raise DomainError(f"empty range {lo}..{hi} for '{pname}' of '{decl.name}'",
                                  draft.lo.span, "the lower bound is above the upper bound")
            domains[pname] = (lo, hi)
    return domains


def _check_values(decl, tdrafts):
    for pname, value in decl.values.items():
        dom = decl.domains.get(pname)
        if dom and isinstance(value, int) and not dom[0] <= value <= dom[1]:
            raise DomainError(f"'{pname}' of '{decl.name}' is {value}, outside "
                              f"{dom[0]}..{dom[1]}", decl.span)


def _prior(decl, pname, raw, sym, typer) -> tuple[tuple[int, float], ...]:
    """The distribution of an in-state property: uniform, known, or explicit."""
    value, type_prior, ctx = raw
    ctx = replace(ctx, self_obj=None)
    lo, hi = decl.domains[pname]
    draft_ty = sym.types[decl.type_name].prop(pname).ty
    if value is None and type_prior is not None:
        value = type_prior
    prop = sym.types[decl.type_name].prop(pname)
    if value is None and prop.dynamic and prop.observability == "observable":
        raise CheckError(f"object '{decl.name}' needs an initial value for '{pname}'",
                         decl.span, f"add `{pname}: ...` or a default on type {decl.type_name}")
    if value is None or (isinstance(value, str) and value.strip() == "uniform"):
        n = hi - lo + 1
        return tuple((v, 1.0 / n) for v in range(lo, hi + 1))
    if isinstance(value, dict):
        return _explicit_prior(decl, pname, value, draft_ty, ctx, typer)
    known = typer.constant(text.expression(value, decl.span), ctx, draft_ty)
    _in_domain(decl, pname, int(known), text.span_of(value, decl.span))
    return ((int(known), 1.0),)


def _explicit_prior(decl, pname, mapping, ty, ctx, typer):
    pairs, total = [], 0.0
    for key, prob in mapping.items():
        v = int(typer.constant(text.expression(key, decl.span), ctx, ty))
        _in_domain(decl, pname, v, text.span_of(key, decl.span))
        p = float(typer.constant(text.expression(prob, decl.span), ctx))
        if not math.isfinite(p) or p < 0:
            raise PriorError(f"probability {p} of {pname} = {key} for '{decl.name}' must be "
                             "a number >= 0", text.span_of(prob, decl.span))
        pairs.append((v, p))
        total += p
    if abs(total - 1.0) > PRIOR_TOLERANCE:
        raise PriorError(f"the prior of '{pname}' for '{decl.name}' sums to {total:g}, not 1",
                         getattr(mapping, "span", decl.span),
                         "make the probabilities add up to 1")
    return tuple(sorted((v, p) for v, p in pairs if p > 0))


def _in_domain(decl, pname, v, span):
    lo, hi = decl.domains[pname]
    if not lo <= v <= hi:
        raise DomainError(f"{pname} = {v} is outside the domain {lo}..{hi} of '{decl.name}'",
                          span)
