"""What code generation knows before planning: which variables an expression reads,
the static bounds of integer expressions, and which constructs may fault. These decide
where the generated code may leave out a check (a divisor known not to be 0, a value
known to lie in its domain), so they must be conservative.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

from . import ir
from .bounds import Bounds
from .codegen_text import INT64
from .errors import CheckError
from .types import INT

MAX_LOOP = 10_000_000          # iterations of one aggregate or `every` loop nest


def _kids(e: ir.Expr):
    """Direct sub-expressions of a node other than an aggregate."""
    for f in fields(e):
        v = getattr(e, f.name)
        if isinstance(v, ir.Expr):
            yield v
        elif isinstance(v, tuple):
            yield from (i for i in v if isinstance(i, ir.Expr))


def free_vars(e: ir.Expr | None, bound: frozenset = frozenset()) -> dict[int, ir.Var]:
    """Variables an expression reads from outside (not bound by its own loops)."""
    if e is None:
        return {}
    if isinstance(e, ir.Var):
        return {} if e.vid in bound else {e.vid: e}
    out: dict[int, ir.Var] = {}
    if isinstance(e, ir.Agg):
        inner = set(bound)
        for var, src in e.gens:
            out |= free_vars(src.lo, frozenset(inner)) | free_vars(src.hi, frozenset(inner))
            inner.add(var.vid)
        out |= free_vars(e.cond, frozenset(inner)) | free_vars(e.body, frozenset(inner))
        return out | free_vars(e.default, bound)
    for k in _kids(e):
        out |= free_vars(k, bound)
    return out


@dataclass(frozen=True)
class Scope:
    """Where an expression is compiled: against `s` or (inside pre()) `pre`, and the
    static bounds of the integer variables in scope (for dropping needless checks)."""

    pre: bool = False
    bounds: dict = field(default_factory=dict)

    @property
    def S(self) -> str:
        return "pre" if self.pre else "s"

    @property
    def T(self) -> str:
        return "pt" if self.pre else "t"

    @property
    def call(self) -> str:
        """The leading arguments of every generated function."""
        return "pre, pre, pt, pt, f" if self.pre else "s, pre, t, pt, f"

    def bind(self, var: ir.Var, src: ir.Source) -> "Scope":
        if src.type_name or src.bound is None:
            return self
        return replace(self, bounds={**self.bounds, var.vid: src.bound})


# The leading parameters of every generated function of the task (Scope.call passes them).
HEAD = ["s", "pre", "t", "pt", "f"]


class StaticFacts:
    """Static facts of the task being compiled: reads ``self.task`` and keeps a memo of
    derived expressions that may fault (both set up by codegen_emit.Emitter)."""

    def domain(self, type_name: str, prop: str):
        spans = [o.domains[prop] for o in self.task.objects
                 if o.type_name == type_name and prop in o.domains]
        return (min(s[0] for s in spans), max(s[1] for s in spans)) if spans else None

    def interval(self, e: ir.Expr, sc: Scope | None = None):
        """Static integer bounds of `e` given the variable bounds in scope (or None)."""
        b = Bounds(self.domain, self.task.horizon,
                   lambda t: len(self.task.objects_of(t)), self.task.derived)
        b.var_bounds = dict(sc.bounds) if sc else {}
        try:
            return b.of(e)
        except (KeyError, TypeError, ValueError):
            return None

    def within(self, e: ir.Expr, lo: int, hi: int, sc: Scope | None) -> bool:
        iv = self.interval(e, sc)
        return iv is not None and lo <= iv[0] and iv[1] <= hi

    def nonzero(self, e: ir.Expr, sc: Scope | None) -> bool:
        if isinstance(e, ir.Const):
            return e.value != 0
        iv = self.interval(e, sc)
        return iv is not None and (iv[0] > 0 or iv[1] < 0)

    def can_fault(self, e: ir.Expr | None) -> bool:
        """Whether evaluating `e` may record a fault (conservative: no variable bounds)."""
        if e is None or isinstance(e, (ir.Const, ir.ListConst, ir.Var, ir.Time)):
            return False
        if isinstance(e, ir.Bin):
            if e.op in ("/", "//", "%") and not self.nonzero(e.right, None):
                return True
            if e.op == "**" and e.ty != INT:
                return True
        elif isinstance(e, ir.Func) and self.func_may_fault(e, None):
            return True
        elif isinstance(e, ir.Index) and not self.index_in_range(e, None):
            return True
        elif isinstance(e, ir.Agg):
            parts = [e.cond, e.body, e.default] + [x for _, s in e.gens for x in (s.lo, s.hi)]
            return self.agg_may_be_empty(e) or any(self.can_fault(p) for p in parts)
        elif isinstance(e, ir.Call):
            if e.name not in self._can_fault_derived:
                self._can_fault_derived[e.name] = False       # no recursion in derived
                self._can_fault_derived[e.name] = self.can_fault(self.task.derived[e.name].body)
            if self._can_fault_derived[e.name]:
                return True
        return any(self.can_fault(k) for k in _kids(e))

    def func_may_fault(self, e: ir.Func, sc) -> bool:
        """Whether a built-in function may have no value for its argument here."""
        if e.name in ("abs", "min", "max", "float"):
            return False
        arg = e.args[0]
        if e.name in ("floor", "ceil", "round", "int"):
            return arg.ty != INT
        if e.name == "sqrt":
            return not (arg.ty == INT and self.within(arg, 0, INT64[1], sc))
        if e.name == "log":
            return not (arg.ty == INT and self.within(arg, 1, INT64[1], sc))
        return not (arg.ty == INT and self.within(arg, INT64[0], 709, sc))      # exp

    def index_in_range(self, e: ir.Index, sc) -> bool:
        """Whether the index is known to lie inside a constant list."""
        if not isinstance(e.base, ir.ListConst):
            return False
        return self.within(e.index, 0, len(e.base.values) - 1, sc)

    def agg_may_be_empty(self, e: ir.Agg) -> bool:
        """Whether a min/max/argmin/argmax without a default may see no value."""
        if e.kind not in ("min", "max", "argmin", "argmax") or e.default is not None:
            return False
        if e.cond is not None:
            return True
        for _, src in e.gens:
            if src.type_name:
                if not self.task.objects_of(src.type_name):
                    return True
            elif not (isinstance(src.lo, ir.Const) and isinstance(src.hi, ir.Const)
                      and src.lo.value <= src.hi.value):
                return True
        return False

    def check_loops(self, gens, span):
        """Refuse loop nests the kernels cannot run: unbounded, or beyond MAX_LOOP."""
        total = 1
        for var, src in gens:
            if src.type_name:
                total *= len(self.task.objects_of(src.type_name))
                continue
            if src.bound is None:
                raise CheckError(f"the range of '{var.name}' has no bounds known before "
                                 "planning, so the kernels cannot loop over it", span,
                                 "bound it by parameters or property domains")
            total *= max(0, src.bound[1] - src.bound[0] + 1)
        if total > MAX_LOOP:
            raise CheckError(f"this loop runs over up to {total:,} values (limit "
                             f"{MAX_LOOP:,})", span, "narrow the ranges it loops over")

    def target_domain(self, target: ir.Prop):
        """The domain every object the target may name shares."""
        if isinstance(target.obj, ir.Const):
            return self.task.objects[target.obj.value].domains[target.prop]
        doms = [o.domains[target.prop] for o in self.task.objects
                if o.type_name == target.type_name]
        if not doms:                     # a type without objects: the code never runs
            return 0, 0
        return max(d[0] for d in doms), min(d[1] for d in doms)


__all__ = ["MAX_LOOP", "HEAD", "Scope", "StaticFacts", "free_vars"]
