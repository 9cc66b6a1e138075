"""Expressions to Python expressions over the state (``s``, ``pre``, ``t``, ``pt``).

A node that needs statements (an aggregate's loops, a test of a costly operand against
a set) becomes a generated function of the variables it reads; a derived expression
becomes one function, called with its arguments. Reads of static properties and
per-type slot numbers go through numpy tables.
"""

from __future__ import annotations

from dataclasses import replace

from . import ir
from .codegen_facts import HEAD, Scope, free_vars
from .codegen_text import comment, dtype_of, indent, literal, safe, var_name
from .interpret import PROBABILITY_FAULT
from .types import FLOAT, INT


class ExpressionCode:
    """Expressions of the task being compiled; needs StaticFacts and Emitter."""

    def x(self, e: ir.Expr, sc: Scope) -> str:
        rule = self.RULES.get(type(e))
        if rule is None:
            raise TypeError(f"no code generation rule for IR node {type(e).__name__}")
        return rule(self, e, sc)

    def x_float(self, e: ir.Expr, sc) -> str:
        """`float(e)` as the interpreter computes it; a float constant needs no call."""
        if isinstance(e, ir.Const) and isinstance(e.value, float):
            return literal(e.value)
        return f"float({self.x(e, sc)})"

    def x_prob(self, e: ir.Expr, sc) -> str:
        """A probability: a constant was checked before planning; one that reads the
        state is checked where it is computed (a fault with its span, as interpret.py)."""
        if isinstance(e, ir.Const):
            return self.x_float(e, sc)
        fid = self.fault(PROBABILITY_FAULT, e.span)
        return f"{self.use('checked_prob')}({self.x_float(e, sc)}, f, {fid})"

    def x_const(self, e: ir.Const, sc):
        return literal(e.value, e.span)

    def x_list(self, e: ir.ListConst, sc):
        values = list(e.values)
        name = f"LIST_{self.fresh()}"
        return self.tables.add(name, values, dtype_of(values), self.where(e.span),
                               key=("list", tuple(values), dtype_of(values)))

    def x_var(self, e: ir.Var, sc):
        return var_name(e)

    def x_time(self, e, sc):
        return sc.T

    def x_pre(self, e: ir.Pre, sc):
        return self.x(e.inner, replace(sc, pre=True))

    def x_prop(self, e: ir.Prop, sc):
        if not e.state:
            if isinstance(e.obj, ir.Const):
                return literal(self.task.objects[e.obj.value].values[e.prop], e.span)
            return f"{self.static_table(e.type_name, e.prop)}[{self.x(e.obj, sc)}]"
        read = f"{sc.S}[{self.slot_of(e, sc)}]"
        return f"({read} != 0)" if e.ty.kind == "bool" else read

    def slot_of(self, target: ir.Prop, sc) -> str:
        if isinstance(target.obj, ir.Const):
            return str(self.layout.slot(target.obj.value, target.prop))
        return f"{self.slot_table(target.type_name, target.prop)}[{self.x(target.obj, sc)}]"

    def x_unary(self, e: ir.Unary, sc):
        inner = self.x(e.operand, sc)
        return f"(not {inner})" if e.op == "not" else f"(-{inner})"

    def x_bin(self, e: ir.Bin, sc):
        a, b = self.x(e.left, sc), self.x(e.right, sc)
        if e.op in ("+", "-", "*"):
            return f"({a} {e.op} {b})"
        if e.op == "**":
            if e.ty == INT:                       # the checker made the exponent a constant >= 0
                return f"{self.use('ipow')}({a}, {b})"
            fid = self.fault("** has no real value here, or overflows", e.span)
            return f"{self.use('fpow')}({a}, {b}, f, {fid})"
        if self.nonzero(e.right, sc):
            return f"({a} {e.op} {b})"
        helper = {"/": "div", "//": "floordiv", "%": "mod"}[e.op]
        return f"{self.use(helper)}({a}, {b}, f, {self.fault('division by zero', e.span)})"

    def x_logic(self, e: ir.Logic, sc):
        a, b = self.x(e.left, sc), self.x(e.right, sc)
        if e.op == "implies":
            return f"((not {a}) or {b})"
        return f"({a} {e.op} {b})"

    def x_cmp(self, e: ir.Cmp, sc):
        return f"({self.x(e.left, sc)} {e.op} {self.x(e.right, sc)})"

    def x_inrange(self, e: ir.InRange, sc):
        text = f"({self.x(e.lo, sc)} <= {self.x(e.operand, sc)} <= {self.x(e.hi, sc)})"
        return f"(not {text})" if e.negate else text

    def x_inset(self, e: ir.InSet, sc):
        if _simple(e.operand):                   # cheap to read once per item
            v = self.x(e.operand, sc)
            text = "(" + " or ".join(f"{v} == {self.x(i, sc)}" for i in e.items) + ")"
            return f"(not {text})" if e.negate else text
        return self.helper_call(e, sc, "inset", self._inset_body)

    def _inset_body(self, e: ir.InSet, sc) -> list[str]:
        tests = " or ".join(f"x == {self.x(i, sc)}" for i in e.items)
        return [f"x = {self.x(e.operand, sc)}",
                f"return not ({tests})" if e.negate else f"return {tests}"]

    def x_cond(self, e: ir.Cond, sc):
        return f"({self.x(e.then, sc)} if {self.x(e.cond, sc)} else {self.x(e.other, sc)})"

    def x_func(self, e: ir.Func, sc):
        args = [self.x(a, sc) for a in e.args]
        if e.name == "abs":
            return f"abs({args[0]})"
        if e.name in ("min", "max"):
            out = args[0]
            for a in args[1:]:                    # Python's rule: keep the first of equals
                out = f"{self.use(e.name + '2')}({out}, {a})"
            return out
        if e.name == "float":
            return f"float({args[0]})"
        if not self.func_may_fault(e, sc):
            if e.name in ("floor", "ceil", "round", "int"):
                return args[0]                    # of an int: the int itself
            return f"math.{e.name}({args[0]})"
        fid = self.fault(_FUNC_FAULTS[e.name], e.span)
        return f"{self.use(e.name + '_')}({args[0]}, f, {fid})"

    def x_index(self, e: ir.Index, sc):
        base, i = self.x(e.base, sc), self.x(e.index, sc)
        if self.index_in_range(e, sc):
            return f"{base}[{i}]"
        fid = self.fault("list index out of range", e.span)
        return f"{self.use('index')}({base}, {i}, f, {fid})"

    def x_call(self, e: ir.Call, sc):
        name = self.derived_function(e.name)
        args = "".join(f", {self.x(a, sc)}" for a in e.args)
        return f"{name}({sc.call}{args})"

    def derived_function(self, name: str) -> str:
        if name in self.derived_names:
            return self.derived_names[name]
        d = self.task.derived[name]
        fname = f"d_{len(self.derived_names)}_{safe(name)}"
        self.derived_names[name] = fname
        if isinstance(d.body, ir.Agg):              # the loop itself, not a call of it
            self.check_loops(d.body.gens, d.body.span)
            body = self._agg_body(d.body, Scope())
        else:
            body = [f"return {self.x(d.body, Scope())}"]
        self.function(fname, HEAD + [var_name(v) for v in d.params], body,
                      self.where(d.span, _derived_head(d)))
        return fname

    # ------------------------------------------------------------ aggregates

    def helper_call(self, e, sc: Scope, prefix: str, body_of) -> str:
        """A node that needs statements becomes a function of the variables it reads."""
        free = sorted(free_vars(e).values(), key=lambda v: v.vid)
        key = (id(e), tuple(sc.bounds.get(v.vid) for v in free))
        if key not in self.helpers:
            name = f"{prefix}_{self.fresh()}"
            self.helpers[key] = (name, e)            # keep `e` alive: the key holds its id
            inner = Scope(bounds={v.vid: sc.bounds[v.vid] for v in free if v.vid in sc.bounds})
            self.function(name, HEAD + [var_name(v) for v in free], body_of(e, inner),
                          self.where(e.span))
        args = "".join(f", {var_name(v)}" for v in free)
        return f"{self.helpers[key][0]}({sc.call}{args})"

    def x_agg(self, e: ir.Agg, sc):
        self.check_loops(e.gens, e.span)
        return self.helper_call(e, sc, f"agg_{e.kind}", self._agg_body)

    def _agg_body(self, e: ir.Agg, sc: Scope) -> list[str]:
        """Loops over the generators; early exit only where Python would stop too."""
        outer, depth, lines = sc, 0, []
        for var, src in e.gens:
            lines.append("    " * depth + f"for {var_name(var)} in {self.source(src, sc)}:")
            sc, depth = sc.bind(var, src), depth + 1
        if e.cond is not None:
            lines.append("    " * depth + f"if {self.x(e.cond, sc)}:")
            depth += 1
        # Python evaluates every filter before the first body: where a filter (or an
        # inner loop bound) may fault, all/any must keep looping after they know.
        filters = [e.cond] + [x for _, s in e.gens[1:] for x in (s.lo, s.hi)]
        may_stop = not any(self.can_fault(x) for x in filters)
        init, body, final = _AGG_PARTS[e.kind](self, e, sc, outer, may_stop)
        return init + lines + indent(body, depth) + final

    def source(self, src: ir.Source, sc: Scope) -> str:
        if src.type_name:
            return self.objects_table(src.type_name)
        return f"range({self.x(src.lo, sc)}, {self.x(src.hi, sc)} + 1)"

    # One rule per IR node family (the functions above, looked up by x).
    RULES = {
        ir.Const: x_const, ir.ListConst: x_list, ir.Var: x_var,
        ir.Prop: x_prop, ir.Time: x_time, ir.Pre: x_pre,
        ir.Unary: x_unary, ir.Bin: x_bin, ir.Logic: x_logic,
        ir.Cmp: x_cmp, ir.InRange: x_inrange, ir.InSet: x_inset,
        ir.Cond: x_cond, ir.Func: x_func, ir.Index: x_index,
        ir.Agg: x_agg, ir.Call: x_call,
    }

    # ------------------------------------------------------------ tables

    def objects_table(self, type_name: str) -> str:
        objs = self.task.objects_of(type_name)
        tid = self._type_ids()[type_name]
        return self.tables.add(f"OBJS_{tid}_{safe(type_name)}", [o.index for o in objs],
                               "int64", comment(f"objects of type {type_name}, in order"),
                               key=("objs", type_name))

    def slot_table(self, type_name: str, prop: str) -> str:
        pid = self._prop_ids()[(type_name, prop)]
        values = [self.layout.slot(o.index, prop) if o.type_name == type_name else -1
                  for o in self.task.objects]
        return self.tables.add(f"SLOT_{pid}_{safe(type_name)}_{safe(prop)}", values, "int64",
                               comment(f"state slot of {type_name}.{prop} by object (-1: none)"),
                               key=("slot", type_name, prop))

    def static_table(self, type_name: str, prop: str) -> str:
        pid = self._prop_ids()[(type_name, prop)]
        objs = self.task.objects
        values = [o.values[prop] if o.type_name == type_name else None for o in objs]
        present = [v for v in values if v is not None]
        dtype = dtype_of(present) if present else "int64"
        zero = {"bool_": False, "int64": 0, "float64": 0.0}[dtype]
        values = [zero if v is None else (float(v) if dtype == "float64" else v) for v in values]
        return self.tables.add(f"SV_{pid}_{safe(type_name)}_{safe(prop)}", values, dtype,
                               comment(f"static {type_name}.{prop} by object"),
                               key=("static", type_name, prop))

    def _type_ids(self):
        return {t: i for i, t in enumerate(self.task.types)}

    def _prop_ids(self):
        """A number per (type, property): table names stay unique whatever the names."""
        pairs = [(t, p.name) for t, decl in self.task.types.items() for p in decl.props]
        return {pair: i for i, pair in enumerate(pairs)}


def _simple(e: ir.Expr) -> bool:
    """A variable, constant, time or property read of one: no call, no loop, no fault."""
    if isinstance(e, ir.Prop):
        return _simple(e.obj)
    return isinstance(e, (ir.Var, ir.Const, ir.Time))


def _derived_head(d: ir.Derived) -> str:
    params = ", ".join(v.name for v in d.params)
    return f"derived {d.name}({params})" if d.params else f"derived {d.name}"


def _agg_count(gen, e, sc, outer, may_stop):
    body = ["n += 1"] if e.body is None else [f"if {gen.x(e.body, sc)}:", "    n += 1"]
    return ["n = 0"], body, ["return n"]


def _agg_sum(gen, e, sc, outer, may_stop):
    zero = "0.0" if e.ty == FLOAT else "0"
    return [f"acc = {zero}"], [f"acc += {gen.x(e.body, sc)}"], ["return acc"]


def _agg_all_any(gen, e, sc, outer, may_stop):
    decided, undecided = ("False", "True") if e.kind == "all" else ("True", "False")
    test = f"not {gen.x(e.body, sc)}" if e.kind == "all" else gen.x(e.body, sc)
    if may_stop:
        return [], [f"if {test}:", f"    return {decided}"], [f"return {undecided}"]
    return ([f"res = {undecided}"], [f"if res == {undecided} and {test}:",
                                     f"    res = {decided}"], ["return res"])


def _agg_extreme(gen, e, sc, outer, may_stop):
    """min/max/argmin/argmax: Python keeps the first value unless a later one is
    strictly better (min/max); argmin/argmax return the first generator's value there."""
    better = "<" if e.kind in ("min", "argmin") else ">"
    arg = e.kind.startswith("arg")
    zero = "0.0" if e.body.ty == FLOAT else "0"
    init = ["have = False", f"best = {zero}"] + (["arg = 0"] if arg else [])
    body = [f"x = {gen.x(e.body, sc)}", f"if not have or x {better} best:",
            "    best = x", "    have = True"]
    if arg:
        body.append(f"    arg = {var_name(e.gens[0][0])}")
    result = [f"return {'arg' if arg else 'best'}"]
    if e.default is not None:
        return init, body, ["if not have:", f"    return {gen.x(e.default, outer)}"] + result
    if not gen.agg_may_be_empty(e):          # the checker saw it is never empty
        return init, body, result
    fid = gen.fault(f"{e.kind}() over an empty set", e.span)
    return init, body, ["if not have:", "    if f[FAULT] >= 0:", f"        f[FAULT] = -1 - {fid}",
                        "    return 0"] + result


_AGG_PARTS = {"count": _agg_count, "sum": _agg_sum, "all": _agg_all_any, "any": _agg_all_any,
              "min": _agg_extreme, "max": _agg_extreme, "argmin": _agg_extreme,
              "argmax": _agg_extreme}

_FUNC_FAULTS = {
    "sqrt": "sqrt() of a negative number", "log": "log() of a number <= 0",
    "exp": "exp() overflows", "floor": "floor() of an infinite or undefined number",
    "ceil": "ceil() of an infinite or undefined number",
    "round": "round() of an infinite or undefined number",
    "int": "int() of an infinite or undefined number",
}


__all__ = ["ExpressionCode"]
