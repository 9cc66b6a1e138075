"""Typing of expressions: AST (with names) to typed IR (with everything resolved)."""

from __future__ import annotations

import math
from dataclasses import replace

from ipu.dsl import ast

from . import ir
from .errors import (ArityError, CascadeError, CheckError, DerivedRecursionError, DomainError,
                     TypeMismatchError, UnknownNameError)
from .evaluate import EvalError, NotConstant, evaluate
from .symbols import Ctx, Symbols, suggest
from .types import BOOL, FLOAT, INT, Ty, enum, join_numeric, list_of, obj

BUILTINS = {"abs", "min", "max", "sqrt", "exp", "log", "floor", "ceil", "round", "int",
            "float", "len", "pre"}
AGGREGATES = {"all", "any", "exists", "count", "sum", "min", "max", "argmin", "argmax"}
ORDERING = ("<", "<=", ">", ">=")
MAX_LOOP = 100_000            # values one loop (or nested loops) may run over


class Typer:
    """Turns expression ASTs into typed IR, folding what is constant."""

    def __init__(self, symbols: Symbols):
        self.sym = symbols
        self._typing_derived: list[str] = []

    # ------------------------------------------------------------ entry points

    def expr(self, node: ast.Node, ctx: Ctx, expect: Ty | None = None,
             what: str | None = None) -> ir.Expr:
        """Type ``node``; with ``expect``, convert to that type (``what`` names the value
        in the message when it has the wrong type)."""
        if expect is not None and expect.kind == "enum":
            self._enum_value_name(node, ctx, expect)
        out = self._visit(node, ctx)
        if expect is not None:
            out = self._expect(out, expect, node, what)
        return self.settle_enum(out)

    def _expect(self, out: ir.Expr, ty: Ty, node, what: str | None) -> ir.Expr:
        try:
            return self.coerce(out, ty, node)
        except TypeMismatchError as err:
            if what is None or out.ty.kind == "enumlit":
                raise
            raise TypeMismatchError(f"{what} must be {a_type(ty)}, but this is "
                                    f"{a_type(out.ty)}", err.span, err.hint) from None

    def boolean(self, node: ast.Node, ctx: Ctx, what: str | None = None) -> ir.Expr:
        """A condition; ``what`` names it in the message when it is not ``ctx.where``."""
        out = self.expr(node, ctx)
        if out.ty != BOOL:
            raise TypeMismatchError(f"{what or ctx.where} must be true or false, but this is "
                                    f"{a_type(out.ty)}", node.span, "compare it, e.g. `x > 0`")
        return out

    def constant(self, node: ast.Node, ctx: Ctx, expect: Ty | None = None,
                 what: str | None = None):
        out = self.expr(node, replace(ctx, state=False, time=False), expect, what)
        if not isinstance(out, (ir.Const, ir.ListConst)):
            raise CheckError(f"{ctx.where} must be known before planning (a constant "
                             "expression of parameters and static properties)", node.span)
        return out.value if isinstance(out, ir.Const) else out.values

    # ------------------------------------------------------------ helpers

    def fold(self, e: ir.Expr) -> ir.Expr:
        if isinstance(e, (ir.Const, ir.ListConst)) or e.ty.kind == "enumlit":
            return e
        try:
            value = evaluate(e, self.sym.env())
        except NotConstant:
            return e
        except EvalError as err:
            raise DomainError(err.message, err.span or e.span, err.hint) from None
        except (KeyError, IndexError):
            return e
        except (OverflowError, ValueError) as err:     # e.g. int(1e308 * 10), float(2**2000)
            raise DomainError(f"cannot compute this value: {err}", e.span,
                              "keep numbers within about ±1.8e308") from None
        if isinstance(value, complex):
            raise DomainError("this has no real value (a negative number to a fractional "
                              "power)", e.span, "use abs() or a whole-number exponent")
        if e.ty.kind == "list":
            return ir.ListConst(e.ty, e.span, tuple(value))
        return ir.Const(e.ty, e.span, value)

    def coerce(self, e: ir.Expr, ty: Ty, node) -> ir.Expr:
        if e.ty == ty:
            return e
        if e.ty.kind == "enumlit" and ty.kind == "enum":
            values = self.sym.enums[ty.name]
            if e.value not in values:
                raise UnknownNameError(
                    f"'{e.value}' is not a value of enum {ty.name}", e.span,
                    suggest(e.value, values) or f"the values are {', '.join(values)}")
            return ir.Const(ty, e.span, values.index(e.value))
        if ty == FLOAT and e.ty == INT:
            return self.fold(ir.Func(FLOAT, e.span, "float", (e,)))
        raise TypeMismatchError(f"expected {a_type(ty)}, but this is {a_type(e.ty)}", e.span)

    def _enum_value_name(self, node, ctx: Ctx, ty: Ty) -> None:
        """Where an enum value is expected, an unknown bare name is a misspelt value."""
        if isinstance(node, ast.Name) and not self.resolves(node.id, ctx):
            values = self.sym.enums[ty.name]
            raise UnknownNameError(f"'{node.id}' is not a value of enum {ty.name}", node.span,
                                   suggest(node.id, values) or
                                   f"the values are {', '.join(values)}")

    def resolves(self, name: str, ctx: Ctx) -> bool:
        """Whether visit_Name knows ``name`` here (without raising for it)."""
        sym = self.sym
        if ctx.self_obj is not None and sym.types[ctx.self_obj.type_name].prop(name):
            return True
        return (name in ctx.vars or name in ctx.extra or name in sym.params or name == "t"
                or name in sym.derived_sigs or name in sym.by_name or name in sym.types
                or bool(sym.enum_types_of(name)))

    def _visit_beside(self, node, other, ctx: Ctx) -> ir.Expr:
        """An operand compared with ``other``: an unknown name beside an enum is a
        misspelt value of that enum, and is reported as such."""
        if isinstance(node, ast.Name) and not self.resolves(node.id, ctx):
            peer = self.settle_enum(self._visit(other, ctx))
            if peer.ty.kind == "enum":
                self._enum_value_name(node, ctx, peer.ty)
        return self._visit(node, ctx)

    def settle_enum(self, e: ir.Expr) -> ir.Expr:
        """A bare enum value with no context: fine when exactly one enum has it."""
        if e.ty.kind != "enumlit":
            return e
        owners = self.sym.enum_types_of(e.value)
        if len(owners) > 1:
            raise TypeMismatchError(f"'{e.value}' is a value of several enums "
                                    f"({', '.join(owners)})", e.span,
                                    f"write it as {owners[0]}.{e.value}")
        return self.coerce(e, enum(owners[0]), None)

    def _visit(self, node, ctx: Ctx) -> ir.Expr:
        method = getattr(self, "visit_" + type(node).__name__, None)
        if method is None:
            raise CheckError(f"{type(node).__name__} is not an expression", node.span)
        return method(node, ctx)

    # ------------------------------------------------------------ atoms

    def visit_Num(self, n, ctx):
        return ir.Const(INT if isinstance(n.value, int) else FLOAT, n.span, n.value)

    def visit_Bool(self, n, ctx):
        return ir.Const(BOOL, n.span, bool(n.value))

    def visit_Name(self, n, ctx):
        name = n.id
        if name in ctx.vars:
            var = ctx.vars[name]
            return replace(var, span=n.span)
        if name in ctx.extra:
            return replace(ctx.extra[name], span=n.span)
        if ctx.self_obj is not None:
            found = self._self_prop(name, ctx, n)
            if found is not None:
                return found
        if name in self.sym.params:
            p = self.sym.params[name]
            return ir.Const(p.ty, n.span, p.value)
        if name in self.sym.derived_sigs:
            return self._call_derived(name, (), n, ctx)
        if name in self.sym.by_name:
            o = self.sym.by_name[name]
            return ir.Const(obj(o.type_name), n.span, o.index)
        if name == "t":
            if not ctx.time:
                raise CheckError(f"t (the time step) cannot be used in {ctx.where}", n.span,
                                 "t changes while the task runs; here only parameters and "
                                 "static properties are known")
            return ir.Time(INT, n.span)
        if self.sym.enum_types_of(name):
            return ir.Const(Ty("enumlit", name), n.span, name)
        if name in self.sym.broken:
            raise CascadeError(f"'{name}' has an error in its declaration", n.span)
        if name in self.sym.types:
            raise TypeMismatchError(f"'{name}' is a type, not a value", n.span,
                                    f"loop over its objects: `... for x in {name}`")
        known = [v for v in self.sym.visible_names(ctx) if v not in self._typing_derived]
        raise UnknownNameError(f"unknown name '{name}'", n.span, self._property_of_var(name, ctx)
                               or suggest(name, known) or _in_scope(ctx))

    def _property_of_var(self, name: str, ctx: Ctx) -> str | None:
        """`fixed` where `b.fixed` was meant."""
        for var in ctx.vars.values():
            if var.ty.kind == "obj" and self.sym.types[var.ty.name].prop(name) is not None:
                return f"did you mean '{var.name}.{name}'?"
        return None

    def _self_prop(self, name, ctx, n):
        decl = self.sym.types[ctx.self_obj.type_name].prop(name)
        if decl is None:
            return None
        if decl.in_state or name not in ctx.self_obj.values:
            raise CheckError(f"'{name}' is not a static observable property, so it cannot "
                             f"be used in {ctx.where}", n.span)
        return ir.Const(decl.ty, n.span, ctx.self_obj.values[name])

    def visit_Attr(self, n, ctx):
        if isinstance(n.obj, ast.Name) and n.obj.id in self.sym.enums and n.obj.id not in ctx.vars:
            lit = ir.Const(Ty("enumlit", n.name), n.span, n.name)
            return self.coerce(lit, enum(n.obj.id), n)
        base = self._visit(n.obj, ctx)
        if base.ty.kind != "obj":
            raise TypeMismatchError(f"'.{n.name}' needs an object, but this is {a_type(base.ty)}",
                                    n.obj.span)
        decl = self.sym.types[base.ty.name].prop(n.name)
        if decl is None:
            names = [p.name for p in self.sym.types[base.ty.name].props]
            owners = [t for t, d in self.sym.types.items() if d.prop(n.name) is not None]
            hint = suggest(n.name, names) or properties_hint(base.ty.name, names)
            if owners and not suggest(n.name, names):
                hint = f"'{n.name}' is a property of type {owners[0]}; {hint}"
            raise UnknownNameError(f"unknown property '{n.name}' of type {base.ty.name}",
                                   n.name_span or n.span, hint)
        if decl.in_state and not ctx.state:
            raise CheckError(f"{decl.name} is {'dynamic' if decl.dynamic else decl.observability}"
                             f", so it cannot be used in {ctx.where}", n.span,
                             "only parameters and static observable properties are known here")
        return self.fold(ir.Prop(decl.ty, n.span, base, base.ty.name, decl.name, decl.in_state))

    def visit_ListLit(self, n, ctx):
        items = [self.settle_enum(self._visit(i, ctx)) for i in n.items]
        if not items:
            raise TypeMismatchError("an empty list has no type", n.span)
        ty = items[0].ty
        if any(i.ty.numeric for i in items) and all(i.ty.numeric for i in items):
            ty = FLOAT if any(i.ty == FLOAT for i in items) else INT
        items = [self.coerce(i, ty, n) for i in items]
        if not all(isinstance(i, ir.Const) for i in items):
            raise CheckError("list items must be constants", n.span)
        return ir.ListConst(list_of(ty), n.span, tuple(i.value for i in items))

    def visit_TupleLit(self, n, ctx):
        raise TypeMismatchError("a tuple can only stand after `in`", n.span,
                                "write `x in (a, b)` or use a list [a, b]")

    def visit_Range(self, n, ctx):
        raise TypeMismatchError("a range lo..hi can only stand after `in` or in a loop", n.span)

    def visit_Index(self, n, ctx):
        base = self._visit(n.base, ctx)
        if base.ty.kind != "list":
            raise TypeMismatchError(f"only lists can be indexed, not {a_type(base.ty)}",
                                    n.base.span)
        index = self.coerce(self._visit(n.index, ctx), INT, n)
        return self.fold(ir.Index(base.ty.elem, n.span, base, index))

    # ------------------------------------------------------------ operators

    def visit_Unary(self, n, ctx):
        x = self.settle_enum(self._visit(n.operand, ctx))
        if n.op == "not":
            if x.ty != BOOL:
                raise TypeMismatchError(f"'not' needs true or false, but this is {a_type(x.ty)}",
                                        n.span)
            return self.fold(ir.Unary(BOOL, n.span, "not", x))
        self._need_number(x, n.op, n.operand)
        return x if n.op == "+" else self.fold(ir.Unary(x.ty, n.span, "-", x))

    def _need_number(self, x: ir.Expr, op: str, node):
        if not x.ty.numeric:
            hint = "count true things with count(...) or `1 if c else 0`" if x.ty == BOOL else \
                self.mismatch_hint(x.ty, INT)
            raise TypeMismatchError(f"'{op}' needs numbers, but this is {a_type(x.ty)}", node.span,
                                    hint)

    def visit_BinOp(self, n, ctx):
        a = self.settle_enum(self._visit(n.left, ctx))
        b = self.settle_enum(self._visit(n.right, ctx))
        self._need_number(a, n.op, n.left)
        self._need_number(b, n.op, n.right)
        if n.op in ("/", "//", "%") and isinstance(b, ir.Const) and b.value == 0:
            raise DomainError("division by zero", n.right.span,
                              "the divisor is the constant 0")
        ty = FLOAT if n.op == "/" else join_numeric(a.ty, b.ty)
        if n.op == "**" and ty == INT and not (isinstance(b, ir.Const) and b.value >= 0):
            ty = FLOAT
        if n.op == "**" and ty == INT and isinstance(a, ir.Const) and isinstance(b, ir.Const):
            _check_power(a.value, b.value, n.span)
        return self.fold(ir.Bin(ty, n.span, n.op, a, b))

    def visit_BoolOp(self, n, ctx):
        a, b = self._visit(n.left, ctx), self._visit(n.right, ctx)
        for side, node in ((a, n.left), (b, n.right)):
            if side.ty != BOOL:
                raise TypeMismatchError(f"'{n.op}' needs true or false, but this is "
                                        f"{a_type(side.ty)}", node.span)
        return self.fold(ir.Logic(BOOL, n.span, n.op, a, b))

    def visit_IfElse(self, n, ctx):
        cond = self.boolean(n.cond, ctx, "the condition of `x if condition else y`")
        a, b = self._visit(n.then, ctx), self._visit(n.other, ctx)
        a, b = self._unify(a, b, n)
        if isinstance(cond, ir.Const):
            return a if cond.value else b
        return self.fold(ir.Cond(a.ty, n.span, cond, a, b))

    def _unify(self, a, b, n, verb="combine"):
        if a.ty.kind == "enumlit" and b.ty.kind == "enum":
            return self.coerce(a, b.ty, n), b
        if b.ty.kind == "enumlit" and a.ty.kind == "enum":
            return a, self.coerce(b, a.ty, n)
        a, b = self.settle_enum(a), self.settle_enum(b)
        if a.ty.numeric and b.ty.numeric:
            ty = join_numeric(a.ty, b.ty)
            return self.coerce(a, ty, n), self.coerce(b, ty, n)
        if a.ty != b.ty:
            raise TypeMismatchError(f"cannot {verb} {a.ty} {'with' if verb == 'compare' else 'and'}"
                                    f" {b.ty}", n.span, self.mismatch_hint(a.ty, b.ty))
        return a, b

    def mismatch_hint(self, a: Ty, b: Ty) -> str | None:
        enums = [t for t in (a, b) if t.kind == "enum"]
        if enums and {a.kind, b.kind} & {"int", "float"}:
            values = self.sym.enums[enums[0].name]
            return f"enum values are names, not numbers: {', '.join(values)}"
        if {a.kind, b.kind} & {"obj"} and a.kind != b.kind:
            return "an object is not a value: use one of its properties, as in obj.prop"
        return None

    def visit_Compare(self, n, ctx):
        terms = [n.first, *n.rest]
        parts = []
        left = self._visit_beside(n.first, n.rest[0], ctx)
        for op, node, before in zip(n.ops, n.rest, terms):
            if op in ("in", "not in"):
                parts.append(self._membership(left, op, node, ctx, n))
                left = None
                continue
            if left is None:
                raise TypeMismatchError("`in` must end a comparison chain", node.span,
                                        "write two comparisons joined by `and`")
            right = self._visit_beside(node, before, ctx)
            a, b = self._unify(left, right, n, "compare")
            if op in ORDERING and not a.ty.numeric:
                raise TypeMismatchError(f"'{op}' compares numbers, not {a_type(a.ty)}", n.span)
            parts.append(self.fold(ir.Cmp(BOOL, n.span, op, a, b)))
            left = right
        if left is None and len(parts) < len(n.ops):
            raise TypeMismatchError("`in` must end a comparison chain", terms[-1].span)
        out = parts[0]
        for p in parts[1:]:
            out = self.fold(ir.Logic(BOOL, n.span, "and", out, p))
        return out

    def _membership(self, left, op, node, ctx, n):
        negate = op == "not in"
        if isinstance(node, ast.Range):
            x = self.coerce(self.settle_enum(left), INT, n)
            lo, hi = (self.coerce(self._visit(v, ctx), INT, node) for v in (node.lo, node.hi))
            return self.fold(ir.InRange(BOOL, n.span, x, lo, hi, negate))
        if isinstance(node, (ast.TupleLit, ast.ListLit)):
            items = [self._visit(i, ctx) for i in node.items]
            if left.ty.kind == "enumlit" and items and items[0].ty.kind == "enum":
                left = self.coerce(left, items[0].ty, n)
            left = self.settle_enum(left)
            items = tuple(self._unify(left, i, n, "compare")[1] for i in items)
            return self.fold(ir.InSet(BOOL, n.span, left, items, negate))
        raise TypeMismatchError("`in` needs a range lo..hi or a tuple (a, b, ...)", node.span)

    # ------------------------------------------------------------ calls

    def visit_Call(self, n, ctx):
        if n.func == "pre":
            return self._pre(n, ctx)
        if n.func in self.sym.derived_sigs:
            return self._call_derived(n.func, n.args, n, ctx)
        if n.kwargs:
            raise ArityError(f"{n.func}() takes no keyword arguments", n.span)
        if n.func in BUILTINS:
            args = [self.settle_enum(self._visit(a, ctx)) for a in n.args]
            return self._builtin(n, args)
        if n.func in self.sym.broken:
            raise CascadeError(f"'{n.func}' has an error in its declaration", n.span)
        if n.func in AGGREGATES:
            raise TypeMismatchError(f"{n.func}() needs a generator: "
                                    f"{n.func}(x.prop for x in type)", n.span)
        raise UnknownNameError(f"unknown function '{n.func}'", n.span,
                               suggest(n.func, BUILTINS | set(self.sym.derived_sigs)))

    def _pre(self, n, ctx):
        if not ctx.pre:
            raise CheckError(f"pre() cannot be used in {ctx.where}", n.span,
                             "pre(x) is the value before the action; it exists only in effects, "
                             "observations, rewards, goal and risk")
        if len(n.args) != 1:
            raise ArityError(f"pre() takes 1 argument, not {len(n.args)}", n.span)
        inner = self._visit(n.args[0], ctx)
        if isinstance(inner, ir.Const):
            return inner
        return ir.Pre(inner.ty, n.span, inner)

    def _builtin(self, n, args):
        arity = {"min": None, "max": None}.get(n.func, 1)
        if arity is None and len(args) < 2:
            raise ArityError(f"{n.func}() of values takes at least 2 arguments", n.span,
                             f"for a set, write {n.func}(x.p for x in type)")
        if arity == 1 and len(args) != 1:
            raise ArityError(f"{n.func}() takes 1 argument, not {len(args)}", n.span)
        if n.func == "len":
            if args[0].ty.kind != "list":
                raise TypeMismatchError("len() needs a list", n.span)
            return ir.Const(INT, n.span, len(args[0].values))
        for a, node in zip(args, n.args):
            self._need_number(a, n.func + "()", node)
        ty = {"sqrt": FLOAT, "exp": FLOAT, "log": FLOAT, "float": FLOAT, "floor": INT,
              "ceil": INT, "round": INT, "int": INT}.get(n.func)
        if ty is None:
            ty = args[0].ty
            for a in args[1:]:
                ty = join_numeric(ty, a.ty)
            args = [self.coerce(a, ty, n) for a in args]
        return self.fold(ir.Func(ty, n.span, n.func, tuple(args)))

    def _call_derived(self, name, arg_nodes, n, ctx):
        if not self.sym.objects_ready:
            raise CheckError(f"derived expression '{name}' cannot be used in {ctx.where}: "
                             "the objects do not exist yet when it is computed", n.span,
                             "use parameters here (derived expressions are for formulas "
                             "about objects)")
        d = self.derive(name, n.span)
        sig = self.sym.derived_sigs[name]
        if len(arg_nodes) != len(d.params):
            raise ArityError(f"{name} takes {len(d.params)} argument"
                             f"{'s' if len(d.params) != 1 else ''}, not {len(arg_nodes)}",
                             n.span, f"declared as {_head(name, d.params)} at {sig.span}")
        for use, allowed in (("state", ctx.state), ("pre", ctx.pre), ("time", ctx.time)):
            if use in sig.uses and not allowed:
                what = {"state": "the state", "pre": "pre()", "time": "t"}[use]
                raise CheckError(f"{name} reads {what}, which {ctx.where} cannot use", n.span)
        args = []
        for var, node in zip(d.params, arg_nodes):
            args.append(self.coerce(self._visit(node, ctx), var.ty, node))
        return self.fold(ir.Call(d.body.ty, n.span, name, tuple(args)))

    def derive(self, name: str, at=None) -> ir.Derived:
        """Type a derived expression on first use (and detect recursion).

        ``at`` is the span of the use; a recursive use is reported there."""
        if name in self.sym.derived:
            return self.sym.derived[name]
        sig = self.sym.derived_sigs[name]
        if name in self._typing_derived:
            cycle = " → ".join(self._typing_derived[self._typing_derived.index(name):] + [name])
            raise DerivedRecursionError(f"derived expression '{name}' depends on itself "
                                        f"({cycle})", at or sig.span,
                                        "derived expressions cannot be recursive; "
                                        f"'{name}' is declared at {sig.span}")
        self._typing_derived.append(name)
        try:
            ctx = Ctx(f"derived '{name}'", pre=True,
                      vars={v.name: v for v in sig.params})
            body = self.expr(sig.body, ctx)
        finally:
            self._typing_derived.pop()
        sig.uses = _uses(body, self.sym)
        d = ir.Derived(name, sig.params, body, sig.span)
        self.sym.derived[name] = d
        return d

    # ------------------------------------------------------------ aggregates

    def visit_Comprehension(self, n, ctx):
        kind = "any" if n.func == "exists" else n.func
        if kind not in AGGREGATES:
            raise UnknownNameError(f"unknown aggregate '{n.func}'", n.span,
                                   suggest(n.func, AGGREGATES) or
                                   "aggregates: " + ", ".join(sorted(AGGREGATES)))
        gens, inner, size = [], ctx, 1
        for g in n.gens:
            var, src = self.generator(g.var, g.source, inner, g.span)
            gens.append((var, src))
            inner = inner.with_var(var)
            size *= len(self.sym.objects_of(src.type_name)) if src.type_name else \
                max(src.bound[1] - src.bound[0] + 1, 0)
        if size > MAX_LOOP:
            raise DomainError(f"these loops may run over {size:,} combinations "
                              f"(limit {MAX_LOOP:,})", n.span, "loop over fewer values")
        cond = self.boolean(n.cond, inner, f"the filter after 'if' in {n.func}()") \
            if n.cond is not None else None
        body = self._agg_body(kind, n, inner)
        default = self._agg_default(kind, n, ctx, body, gens, cond)
        return self.fold(ir.Agg(self._agg_type(kind, body, gens), n.span, kind,
                                tuple(gens), cond, body, default))

    def generator(self, name, source, ctx, span):
        if isinstance(source, ast.Name) and source.id in self.sym.types:
            return self.sym.new_var(name, obj(source.id), span), ir.Source(type_name=source.id)
        if isinstance(source, ast.Name) and source.id in self.sym.enums:
            size = len(self.sym.enums[source.id])
            lo, hi = ir.Const(INT, span, 0), ir.Const(INT, span, size - 1)
            var = self.sym.new_var(name, enum(source.id), span)
            return var, ir.Source(lo=lo, hi=hi, bound=(0, size - 1))
        if isinstance(source, ast.Range):
            lo = self.coerce(self._visit(source.lo, ctx), INT, source)
            hi = self.coerce(self._visit(source.hi, ctx), INT, source)
            bounds = self.sym.bounds()
            blo, bhi = bounds.of(lo), bounds.of(hi)
            if blo is None or bhi is None:
                raise DomainError("the bounds of this range are not known before planning",
                                  source.span, "bound it by parameters or property domains")
            if bhi[1] - blo[0] + 1 > MAX_LOOP:
                raise DomainError(f"this loop may run over {bhi[1] - blo[0] + 1:,} values "
                                  f"(limit {MAX_LOOP:,})", source.span,
                                  "narrow the range; every step of planning runs the loop")
            return self.sym.new_var(name, INT, span), ir.Source(lo=lo, hi=hi,
                                                                bound=(blo[0], bhi[1]))
        if isinstance(source, ast.Name):
            raise UnknownNameError(f"unknown type '{source.id}'", source.span,
                                   suggest(source.id, list(self.sym.types) + list(self.sym.enums)))
        raise TypeMismatchError("a loop runs over a type, an enum or a range lo..hi", source.span)

    def _agg_body(self, kind, n, ctx):
        if kind == "count" and isinstance(n.body, ast.Name) and n.body.id in ctx.vars:
            return None
        if kind in ("count", "all", "any"):
            body = self.settle_enum(self._visit(n.body, ctx))
            if body.ty != BOOL:
                g = n.gens[0]
                src = g.source.id if isinstance(g.source, ast.Name) else "lo..hi"
                hint = f"count with a filter: count({g.var} for {g.var} in {src} if condition)" \
                    if kind == "count" else "compare it, e.g. `x > 0`"
                raise TypeMismatchError(f"{n.func}() needs a condition (true or false) before "
                                        f"'for', but this is {a_type(body.ty)}", n.body.span, hint)
            return body
        body = self.settle_enum(self._visit(n.body, ctx))
        if not body.ty.numeric:
            hint = "count true things with count(x for x in T if condition)" \
                if body.ty == BOOL else None
            raise TypeMismatchError(f"{kind}() needs numbers, but this is {a_type(body.ty)}",
                                    n.body.span, hint)
        return body

    def _agg_default(self, kind, n, ctx, body, gens, cond):
        if n.default is None:
            if kind in ("min", "max", "argmin", "argmax") and (cond is not None or
                                                              not self._nonempty(gens)):
                raise DomainError(f"{kind}() over a set that may be empty needs a default",
                                  n.span, f"add one: {kind}(..., default=0)")
            return None
        if kind not in ("min", "max", "argmin", "argmax"):
            raise ArityError(f"{kind}() takes no default", n.default.span)
        want = body.ty if kind in ("min", "max") else gens[0][0].ty
        return self.coerce(self._visit(n.default, ctx), want, n)

    def _nonempty(self, gens) -> bool:
        for _, src in gens:
            if src.type_name and not self.sym.objects_of(src.type_name):
                return False
            if not src.type_name and (src.bound is None or src.bound[0] > src.bound[1]):
                return False
            if not src.type_name and not (isinstance(src.lo, ir.Const) and
                                          isinstance(src.hi, ir.Const)):
                return False
        return True

    @staticmethod
    def _agg_type(kind, body, gens):
        if kind in ("all", "any"):
            return BOOL
        if kind == "count":
            return INT
        if kind in ("argmin", "argmax"):
            return gens[0][0].ty
        return body.ty


def properties_hint(type_name: str, names: list[str]) -> str:
    if len(names) == 1:
        return f"the only property of type {type_name} is {names[0]}"
    return f"the properties of type {type_name} are {', '.join(names) or 'none'}"


def a_type(ty: Ty) -> str:
    """'an int', 'a float', 'an enum color', 'an object of type box'."""
    text = str(ty)
    return text if ty.kind == "enumlit" else f"{'an' if text[0] in 'aeiou' else 'a'} {text}"


def _check_power(base: int, exponent: int, span) -> None:
    """An integer power is computed exactly; refuse one too big to ever be used."""
    if abs(base) > 1 and exponent * math.log2(abs(base)) > 63:
        raise DomainError(f"{base} ** {exponent} is too large", span,
                          "integers go up to 2**63; use a float base (2.0 ** n) for big numbers")


def _in_scope(ctx: Ctx) -> str:
    names = [v for v in ctx.vars if not v.startswith("__")]      # "__obj": the checker's own
    if names:
        return f"the variables here are {', '.join(names)}"
    return "it is not a parameter, object, derived expression or enum value"


def _head(name, params):
    return f"{name}({', '.join(f'{v.name}: {v.ty}' for v in params)})"


def _uses(e, sym: Symbols) -> set:
    """Which contexts an IR expression needs: state, pre(), t."""
    found = set()

    def walk(x):
        if isinstance(x, ir.Prop) and x.state:
            found.add("state")
        elif isinstance(x, ir.Pre):
            found.add("pre")
        elif isinstance(x, ir.Time):
            found.add("time")
        elif isinstance(x, ir.Call):
            found.update(sym.derived_sigs[x.name].uses)
        for child in _children(x):
            walk(child)

    walk(e)
    return found


def _children(x):
    for value in vars(x).values():
        if isinstance(value, ir.Expr):
            yield value
        elif isinstance(value, ir.Source):
            yield from (v for v in (value.lo, value.hi) if v is not None)
        elif isinstance(value, tuple):
            for item in value:
                if isinstance(item, ir.Expr):
                    yield item
                elif isinstance(item, tuple):
                    yield from (i for i in item if isinstance(i, (ir.Expr, ir.Source)))


def children(x):
    """The sub-expressions of an IR node (public for other passes)."""
    for c in _children(x):
        if isinstance(c, ir.Source):
            yield from (v for v in (c.lo, c.hi) if v is not None)
        else:
            yield c


def hidden_read(expr, sym):
    """The first read of a hidden or unobservable property in expr (derived bodies
    included), or None."""
    if isinstance(expr, ir.Prop) and expr.state:
        if sym.types[expr.type_name].prop(expr.prop).observability != "observable":
            return expr
    if isinstance(expr, ir.Call):
        inner = hidden_read(sym.derived[expr.name].body, sym)
        return None if inner is None else replace(inner, span=expr.span)
    for c in children(expr):
        found = hidden_read(c, sym)
        if found is not None:
            return found
    return None
