"""Declarations: parameters (with overrides), enums, object types, derived heads."""

from __future__ import annotations

import math

from dataclasses import dataclass

from ipu.dsl import ast
from ipu.dsl.errors import TaskError

from . import ir, text
from .errors import (CheckError, Diagnostics, DomainError, ParameterError, TypeMismatchError,
                     UnknownNameError)
from .symbols import Ctx, DerivedSig, Symbols, suggest
from .typecheck import Typer, a_type
from .types import BOOL, FLOAT, INT, Ty, enum

SECTIONS = {"static": (False, "observable"), "hidden": (False, "hidden"),
            "unobservable": (False, "unobservable"), "dynamic": (True, "observable")}


# ---------------------------------------------------------------- parameters


def declare_params(spec, overrides: dict, diag: Diagnostics) -> dict[str, ir.Param]:
    """Parameters in declaration order; defaults may use earlier parameters."""
    params: dict[str, ir.Param] = {}
    for name, entry in (spec.params or {}).items():
        try:
            params[name] = _declare_param(name, entry, params, overrides)
        except TaskError as err:
            diag.error(err)
    for name, (raw, span) in overrides.items():
        if name not in (spec.params or {}):
            diag.error(ParameterError(f"unknown parameter '{name}'", span,
                                      suggest(name, list(params)) or
                                      f"parameters: {', '.join(params) or 'none'}"))
    return params


def _declare_param(name, entry, earlier, overrides) -> ir.Param:
    typer = Typer(Symbols(earlier, {}, {}))
    kind, default, doc, values, rng = _param_fields(entry)
    ty = _param_type(name, kind, default, values)
    if name in overrides:
        raw, span = overrides[name]
        value = parse_override(name, raw, ty, values, span)
    elif default is None:
        raise ParameterError(f"parameter '{name}' has no default", text.span_of(name),
                             f"add `default: ...`, or set it with -p {name}=...")
    else:
        node = text.expression(default, getattr(entry, "span", None))
        value = _param_value(typer, node, ty, values, name)
    span = overrides.get(name, (None, None))[1] or text.span_of(default, text.span_of(name))
    if ty == FLOAT:
        _check_workable(name, float(value), span)
    if rng is not None:
        _check_range(name, value, ty, rng, typer, overrides.get(name, (None, None))[1] or
                     text.span_of(default, text.span_of(rng)))
    return ir.Param(name, ty, value, doc or "", text.span_of(name))


# Float parameters feed rewards, probabilities and discounts. Beyond these magnitudes
# sums of discounted rewards overflow, and subnormal probabilities slow every floating
# point operation of planning by orders of magnitude; no real task needs either.
WORKABLE = (1e-12, 1e12)


def _check_workable(name: str, value: float, span) -> None:
    lo, hi = WORKABLE
    if not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' = {value} is not a finite number", span,
                             "give a finite number, e.g. -p {name}=1.5".replace("{name}", name))
    if value != 0 and not lo <= abs(value) <= hi:
        raise ParameterError(f"parameter '{name}' = {value:g} is outside the numbers planning "
                             f"works with: 0, or a magnitude from {lo:g} to {hi:g}", span,
                             "rewards, costs and probabilities of real tasks fit in that range")


def _param_fields(entry):
    if isinstance(entry, (str, int, float, bool)) or entry is None:
        return None, entry, "", None, None
    return entry.type, entry.default, entry.doc, entry.values, entry.range


def _param_type(name, kind, default, values) -> Ty:
    if values:
        return enum(f"param {name}")
    if kind is None:
        if isinstance(default, bool):
            return BOOL
        if isinstance(default, int):
            return INT
        if isinstance(default, float):
            return FLOAT
        return FLOAT if default is not None and "." in str(default) else INT
    table = {"int": INT, "float": FLOAT, "bool": BOOL}
    if str(kind) not in table:
        raise UnknownNameError(f"unknown parameter type '{kind}'", text.span_of(kind),
                               suggest(str(kind), table) or "use int, float, bool or values: [...]")
    return table[str(kind)]


def _param_value(typer, node, ty, values, name):
    if values:
        if not isinstance(node, ast.Name) or node.id not in values:
            raise UnknownNameError(f"default of parameter '{name}' must be one of "
                                   f"{', '.join(values)}", node.span)
        return list(values).index(node.id)
    return typer.constant(node, Ctx(f"the default of parameter '{name}'"), ty,
                          f"the default of parameter '{name}'")


def parse_override(name, raw: str, ty: Ty, values, span):
    """A value from `-p name=value` or a preference file, checked against the type."""
    word = str(raw).strip()
    try:
        if values:
            if word not in values:
                raise ValueError
            return list(values).index(word)
        if ty == BOOL:
            table = {"true": True, "false": False, "1": True, "0": False, "yes": True, "no": False}
            return table[word.lower()]
        if ty == INT:
            return int(word, 10)
        return float(word)
    except (ValueError, KeyError):
        expected = ", ".join(values) if values else f"an {ty}" if ty == INT else f"a {ty}"
        raise ParameterError(f"parameter '{name}' must be {expected}, not '{word}'", span,
                             f"for example -p {name}={_example(ty, values)}") from None


def _example(ty, values):
    return values[0] if values else {"int": "3", "float": "0.5", "bool": "true"}[ty.kind]


def _check_range(name, value, ty, rng, typer, span):
    node = text.expression(rng)
    if not isinstance(node, ast.Range):
        raise TypeMismatchError(f"the range of parameter '{name}' must be lo..hi", node.span)
    if not ty.numeric:
        raise TypeMismatchError(f"parameter '{name}' is {a_type(ty)}; only int and float "
                                "parameters "
                                "have a range", node.span)
    ctx = Ctx(f"the range of parameter '{name}'")
    lo, hi = (typer.constant(b, ctx, ty, f"a bound of the range of '{name}'")
              for b in (node.lo, node.hi))
    if lo > hi:
        raise DomainError(f"empty range {lo}..{hi} for parameter '{name}'", node.span,
                          "the lower bound must not exceed the upper bound")
    if not lo <= value <= hi:
        raise ParameterError(f"parameter '{name}' = {value} is outside its range {lo}..{hi}",
                             span, f"its range is declared at {node.span}")


# ---------------------------------------------------------------- enums and types


def declare_enums(spec, params, diag: Diagnostics) -> dict[str, tuple[str, ...]]:
    enums = {f"param {n}": tuple(str(v) for v in p_values)
             for n, p_values in _param_enum_values(spec)}
    for name, values in (spec.enums or {}).items():
        values = tuple(str(v) for v in values)
        dup = next((v for v in values if values.count(v) > 1), None)
        if dup:
            diag.error(CheckError(f"enum {name} lists '{dup}' twice", text.span_of(name)))
        if not values:
            diag.error(DomainError(f"enum {name} has no values", text.span_of(name)))
        enums[str(name)] = values
    return enums


def _param_enum_values(spec):
    for name, entry in (spec.params or {}).items():
        values = getattr(entry, "values", None)
        if values:
            yield name, values


@dataclass
class PropDraft:
    """A property as declared on its type; bounds are evaluated per object later."""

    decl: ir.PropDecl
    lo: ast.Node | None
    hi: ast.Node | None
    default: object            # a located YAML value or an AST, or None
    prior: dict | None


def declare_types(spec, enums, diag: Diagnostics):
    """Object types with their properties; inline enums become named enums."""
    types, drafts = {}, {}
    for tname, tspec in (spec.types or {}).items():
        props, tdrafts = [], {}
        for section, (dynamic, observability) in SECTIONS.items():
            for pname, entry in (getattr(tspec, section, None) or {}).items():
                try:
                    draft = _declare_prop(str(tname), pname, entry, dynamic,
                                          observability, enums)
                except TaskError as err:
                    diag.error(err)
                    continue
                if pname in tdrafts:
                    diag.error(CheckError(f"property '{pname}' of type {tname} is declared "
                                          "twice", text.span_of(pname)))
                    continue
                tdrafts[str(pname)] = draft
                props.append(draft.decl)
        types[str(tname)] = ir.TypeDecl(str(tname), tuple(props), getattr(tspec, "span", None),
                                        getattr(tspec, "doc", None) or "")
        drafts[str(tname)] = tdrafts
    return types, drafts


def _declare_prop(tname, pname, entry, dynamic, observability, enums) -> PropDraft:
    span, pname = text.span_of(pname), str(pname)
    doc, default, prior = "", None, None
    if not isinstance(entry, (str, list)):
        doc, default, prior = entry.doc or "", entry.default, entry.prior
        entry = entry.type
    if isinstance(entry, list):
        texpr = _inline_enum(tname, pname, entry, enums, span)
    else:
        texpr = text.type_expr(entry)
    obs = texpr.observability or observability
    if texpr.observability and not dynamic and observability != "observable":
        obs = texpr.observability
    ty, lo, hi = _prop_type(tname, pname, texpr, enums)
    if (dynamic or obs != "observable") and ty == FLOAT:
        raise TypeMismatchError(f"property '{pname}' of type {tname} is "
                                f"{'dynamic' if dynamic else obs}, so it must be an int in "
                                "lo..hi, a bool or an enum, not a float", texpr.span or span,
                                "floats are only for static observable constants; scale a "
                                "changing quantity to a bounded int, e.g. int in 0..100")
    if (dynamic or obs != "observable") and ty == INT and lo is None:
        raise DomainError(f"property '{pname}' of type {tname} needs a range: int in lo..hi",
                          texpr.span or span, "dynamic and hidden integers live in the state "
                          f"and need bounds, e.g. '{pname}: int in 0..9'")
    if texpr.default is not None and default is None:
        default = texpr.default
    decl = ir.PropDecl(pname, ty, dynamic, obs, span, str(doc))
    return PropDraft(decl, lo, hi, default, prior)


def _inline_enum(tname, pname, values, enums, span):
    if not values:
        raise DomainError(f"property '{pname}' of type {tname} has no values",
                          text.span_of(values, span), "list its values, e.g. [small, large]")
    dup = next((v for i, v in enumerate(values) if v in values[:i]), None)
    if dup is not None:
        raise CheckError(f"value '{dup}' of property '{pname}' is listed twice",
                         text.span_of(dup, span))
    name = pname if pname not in enums else f"{tname}.{pname}"
    enums[name] = tuple(str(v) for v in values)
    return ast.TypeExpr(kind="named", lo=None, hi=None, values=(), enum_name=name,
                        observability=None, default=None, span=text.span_of(values, span))


def _prop_type(tname, pname, texpr, enums):
    if texpr.kind == "int":
        return INT, texpr.lo, texpr.hi
    if texpr.kind in ("float", "bool"):
        return (FLOAT if texpr.kind == "float" else BOOL), None, None
    if texpr.kind == "enum":
        name = pname if pname not in enums else f"{tname}.{pname}"
        enums[name] = tuple(texpr.values)
        return enum(name), None, None
    if texpr.enum_name in enums:
        return enum(texpr.enum_name), None, None
    raise UnknownNameError(f"unknown type '{texpr.enum_name}' for property '{pname}'",
                           texpr.span, suggest(texpr.enum_name, ["int", "float", "bool", *enums])
                           or "use int in lo..hi, bool, float, enum(a, b) or a declared enum")


# ---------------------------------------------------------------- derived heads


def declare_derived(spec, sym: Symbols, diag: Diagnostics) -> None:
    for head, body in (spec.derived or {}).items():
        try:
            sig = text.signature(head)
            params = tuple(sym.new_var(p.name, param_type(p, sym), p.span) for p in sig.params)
            if sig.name in sym.derived_sigs:
                raise CheckError(f"derived expression '{sig.name}' is declared twice", sig.span)
            sym.derived_sigs[sig.name] = DerivedSig(sig.name, params, text.expression(body),
                                                    sig.span)
        except TaskError as err:
            diag.error(err)
            if head_name(head) not in sym.derived_sigs:
                sym.broken.add(head_name(head))


def head_name(head) -> str:
    """The name in a head that may not parse, so later uses are not reported unknown."""
    try:
        return text.signature(head).name
    except TaskError:
        return str(head).split("(")[0].strip()


def param_type(p, sym: Symbols) -> Ty:
    """The type of a signature parameter: an object type, an enum, int or bool."""
    name = p.type_name
    if p.kind == "int" or (p.kind is None and name is None):
        return INT
    if p.kind == "bool":
        return BOOL
    if p.kind == "float":
        return FLOAT
    if name in sym.types:
        return Ty("obj", name)
    if name in sym.enums:
        return enum(name)
    raise UnknownNameError(f"unknown type '{name}' for parameter '{p.name}'", p.span,
                           suggest(str(name), list(sym.types) + list(sym.enums) + ["int", "bool"]))
