"""The names an expression may use: the task-wide symbol table (``Symbols``: parameters,
enums, types, objects, derived expressions) and where one expression stands (``Ctx``).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field, replace

from ipu.dsl import ast

from . import ir
from .bounds import Bounds
from .evaluate import Env, NotConstant
from .types import Ty


@dataclass(frozen=True)
class Ctx:
    """What an expression may use where it stands.

    ``where`` names the place for messages ("a precondition"); ``state``: may read
    dynamic or hidden properties; ``pre``: may use pre(); ``time``: may use t;
    ``self_obj``: bare names are this object's static properties (domain bounds);
    ``extra``: constants such as the index ``i`` of a generated object.
    """

    where: str
    state: bool = True
    pre: bool = False
    time: bool = True
    vars: dict = field(default_factory=dict)
    self_obj: ir.ObjectDecl | None = None
    extra: dict = field(default_factory=dict)

    def with_var(self, var: ir.Var) -> "Ctx":
        return replace(self, vars={**self.vars, var.name: var})


@dataclass
class DerivedSig:
    name: str
    params: tuple[ir.Var, ...]
    body: ast.Node
    span: object
    uses: set = field(default_factory=set)     # "state", "pre", "time"


class Symbols:
    """Task-wide names: parameters, enums, types, objects, derived expressions."""

    def __init__(self, params, enums, types):
        self.params: dict[str, ir.Param] = params
        self.enums: dict[str, tuple[str, ...]] = enums
        self.types: dict[str, ir.TypeDecl] = types
        self.objects: list[ir.ObjectDecl] = []
        self.by_name: dict[str, ir.ObjectDecl] = {}
        self.derived_sigs: dict[str, DerivedSig] = {}
        self.derived: dict[str, ir.Derived] = {}
        self.distributions: dict = {}            # name -> {value text: probability text}
        self.horizon: int | None = None
        self.objects_ready = False         # derived expressions need every object
        self.broken: set[str] = set()          # declarations that failed (no cascades)
        self._of_type: dict[str, list[int]] = {}
        self._next_vid = 0

    def new_var(self, name: str, ty: Ty, span) -> ir.Var:
        self._next_vid += 1
        return ir.Var(ty, span, self._next_vid, name)

    def add_object(self, decl: ir.ObjectDecl) -> None:
        self.objects.append(decl)
        self.by_name[decl.name] = decl
        self._of_type.setdefault(decl.type_name, []).append(decl.index)

    def objects_of(self, type_name: str) -> list[int]:
        return list(self._of_type.get(type_name, ()))

    def static_value(self, index: int, prop: str):
        values = self.objects[index].values
        if prop not in values:
            raise NotConstant(prop)
        return values[prop]

    def env(self) -> Env:
        return Env(self.static_value, self.objects_of, self.derived)

    def domain(self, type_name: str, prop: str):
        spans = [o.domains.get(prop) for o in self.objects if o.type_name == type_name]
        spans = [s for s in spans if s is not None]
        if not spans:
            return None
        return (min(s[0] for s in spans), max(s[1] for s in spans))

    def bounds(self) -> Bounds:
        return Bounds(self.domain, self.horizon, lambda t: len(self.objects_of(t)), self.derived)

    def enum_types_of(self, value: str) -> list[str]:
        return [name for name, values in self.enums.items() if value in values]

    def visible_names(self, ctx: Ctx) -> list[str]:
        names = list(ctx.vars) + list(ctx.extra) + list(self.params) + list(self.by_name)
        names += list(self.derived_sigs) + ["t"]
        names += [v for values in self.enums.values() for v in values]
        if ctx.self_obj is not None:
            names += [p.name for p in self.types[ctx.self_obj.type_name].props]
        return names


def suggest(name: str, candidates) -> str | None:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


__all__ = ["Ctx", "DerivedSig", "Symbols", "suggest"]
