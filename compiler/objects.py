"""Objects: expand generated groups, resolve values, domains and priors per object."""

from __future__ import annotations

import math
from dataclasses import is_dataclass, replace

from ipu.dsl.errors import TaskError
from ipu.dsl.source import Span

from . import ir, text
from .declare import PropDraft
from .errors import (CheckError, Diagnostics, DomainError, GroundingError, PriorError,
                     UnknownNameError)
from .symbols import Ctx, Symbols, suggest
from .typecheck import Typer, properties_hint
from .types import BOOL, FLOAT, INT

PRIOR_TOLERANCE = 1e-9
MAX_OBJECTS = 10_000
MAX_PRIOR = 100_000                    # values of one uniform prior
INT32 = (-2**31, 2**31 - 1)


def build_objects(spec, sym: Symbols, drafts, diag: Diagnostics) -> dict:
    """First pass: names and static values. Returns what ``resolve_domains`` needs:
    the unresolved in-state values of each object, by object index."""
    typer, pending = Typer(sym), {}
    for group, entry in (spec.objects or {}).items():
        parsed = {}                    # id(raw value) -> AST, alive while spec is
        try:
            for i, name in _instances(str(group), entry, typer):
                decl, raw = _object(name, i, entry, sym, drafts, typer, parsed)
                pending[decl.index] = raw
                sym.add_object(decl)
        except CheckError as err:
            diag.error(err)
        except Exception as err:
            _reraise_positioned(err, diag)
    return pending


def _expression(raw, span):
    """A value from the file, or a default already parsed (`fixed: bool = false`)."""
    return raw if is_dataclass(raw) else text.expression(raw, span)


def _reraise_positioned(err, diag):
    if hasattr(err, "span") and hasattr(err, "message"):
        diag.error(err)
    else:
        raise err


def _instances(group, entry, typer):
    ctx = Ctx(f"the condition of objects '{group}'", state=False, time=False)
    if entry.if_ is not None:
        if not typer.constant(text.expression(entry.if_, entry.span), ctx, BOOL, ctx.where):
            return []
    ctx = replace(ctx, where=f"the count of objects '{group}'")
    if entry.type not in typer.sym.types:
        raise UnknownNameError(f"unknown type '{entry.type}' for objects '{group}'",
                               text.span_of(entry.type, entry.span),
                               suggest(str(entry.type), typer.sym.types))
    if entry.count is None:
        return [(0, group)]
    count = typer.constant(text.expression(entry.count, entry.span), ctx, INT, ctx.where)
    if count < 0:
        raise DomainError(f"count of '{group}' is {count}; it cannot be negative",
                          text.span_of(entry.count, entry.span))
    if count + len(typer.sym.objects) > MAX_OBJECTS:
        raise GroundingError(f"count of '{group}' is {count:,}; a task has at most "
                             f"{MAX_OBJECTS:,} objects", text.span_of(entry.count, entry.span),
                             "planning needs far fewer; check the count")
    return [(i, f"{group}_{i + 1}") for i in range(count)]


def _object(name, i, entry, sym, drafts, typer, parsed) -> ir.ObjectDecl:
    tname = str(entry.type)
    tdrafts: dict[str, PropDraft] = drafts[tname]
    given = dict(entry.properties or {})
    for key in given:
        if key not in tdrafts:
            raise UnknownNameError(f"unknown property '{key}' of type {tname}",
                                   text.span_of(key, entry.span),
                                   suggest(str(key), tdrafts) or
                                   properties_hint(tname, list(tdrafts)))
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
            values[pname] = _value(typer, raw, draft, ctx, entry, parsed, name)
    decl = ir.ObjectDecl(len(sym.objects), len(sym.objects_of(tname)), name, tname, values,
                         {}, {}, entry.span)
    return decl, raw_priors


def _value(typer, raw, draft, ctx, entry, parsed, name):
    # The objects of a group share their text: parse it once, not once per object.
    if id(raw) not in parsed:
        parsed[id(raw)] = _expression(raw, entry.span)
    return typer.constant(parsed[id(raw)], ctx, draft.decl.ty, f"'{draft.decl.name}' of '{name}'")


def resolve_domains(sym: Symbols, drafts, pending: dict, diag: Diagnostics) -> None:
    """Second pass: per-object domains (they may use static properties) and priors."""
    typer, reported = Typer(sym), set()
    for index, decl in enumerate(sym.objects):
        raw_priors = pending[index]
        try:
            domains = _domains(decl, drafts[decl.type_name], sym, typer)
            live = replace(decl, domains=domains)
            priors = {p: _prior(live, p, raw, sym, typer) for p, raw in raw_priors.items()}
            _check_values(live, drafts[decl.type_name])
        except TaskError as err:
            # The objects of a group (and of a type) share their text: one report each.
            if err.span is None or err.span not in reported:
                diag.error(err)
            reported.add(err.span)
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
            span = _joined(draft.lo.span, draft.hi.span)
            if lo > hi:
                raise DomainError(f"empty range {lo}..{hi} for '{pname}' of '{decl.name}'",
                                  span, "the lower bound is above the upper bound, so no value "
                                  "fits")
            if draft.decl.in_state and not (INT32[0] <= lo and hi <= INT32[1]):
                raise DomainError(f"the range {lo}..{hi} of '{pname}' of '{decl.name}' does not "
                                  "fit a state slot", span,
                                  "state values are 32-bit integers: -2**31..2**31-1")
            domains[pname] = (lo, hi)
    return domains


def _joined(first: Span, last: Span) -> Span:
    return Span(first.file, first.line, first.col, last.end_line, last.end_col)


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
        if n > MAX_PRIOR:
            raise DomainError(f"'{pname}' of '{decl.name}' has {n:,} possible values, too many "
                              f"for a uniform prior (limit {MAX_PRIOR:,})",
                              sym.types[decl.type_name].prop(pname).span,
                              "narrow its range, or give the object a known value")
        return tuple((v, 1.0 / n) for v in range(lo, hi + 1))
    if isinstance(value, dict):
        return _explicit_prior(decl, pname, value, draft_ty, ctx, typer)
    known = typer.constant(_expression(value, decl.span), ctx, draft_ty,
                           f"'{pname}' of '{decl.name}'")
    _in_domain(decl, pname, int(known), text.span_of(value, decl.span))
    return ((int(known), 1.0),)


def _explicit_prior(decl, pname, mapping, ty, ctx, typer):
    pairs, total = [], 0.0
    for key, prob in mapping.items():
        v = int(typer.constant(text.expression(key, decl.span), ctx, ty,
                               f"a value of the prior of '{pname}'"))
        _in_domain(decl, pname, v, text.span_of(key, decl.span))
        p = float(typer.constant(text.expression(prob, decl.span), ctx, FLOAT,
                                 f"the probability of {pname} = {key}"))
        if not math.isfinite(p) or p < 0:
            raise PriorError(f"probability {p} of {pname} = {key} for '{decl.name}' must be "
                             "a number >= 0", text.span_of(prob, decl.span))
        pairs.append((v, p))
        total += p
    if abs(total - 1.0) > PRIOR_TOLERANCE:
        raise PriorError(f"the prior of '{pname}' for '{decl.name}' sums to {total:g}, not 1",
                         _mapping_span(mapping, decl.span),
                         "make the probabilities add up to 1")
    return tuple(sorted((v, p) for v, p in pairs if p > 0))


def _mapping_span(mapping, fallback):
    """From the first key to the last value (validation keeps keys located, not dicts)."""
    if getattr(mapping, "span", None):
        return mapping.span
    first = text.span_of(next(iter(mapping), None))
    last = text.span_of(list(mapping.values())[-1] if mapping else None) or first
    return _joined(first, last) if first and last else fallback


def _in_domain(decl, pname, v, span):
    lo, hi = decl.domains[pname]
    if not lo <= v <= hi:
        raise DomainError(f"{pname} = {v} is outside the domain {lo}..{hi} of '{decl.name}'",
                          span)
