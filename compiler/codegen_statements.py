"""Effects (assignments, resampling, if, one of, every) and settle rules to statements
that write the next state ``s``, in program order, drawing uniforms ``u[iu]`` in the
order interpret.py draws them.
"""

from __future__ import annotations

from . import ir
from .codegen_facts import HEAD, Scope
from .codegen_text import indent, literal, pick_chain, safe, var_name


class StatementCode:
    """Statements of the task being compiled; needs ExpressionCode, StaticFacts, Emitter."""

    def block(self, stmts, sc: Scope, ret: str) -> list[str]:
        """Effects in program order; after one that may fault, leave with `ret`."""
        lines = []
        for st in stmts:
            lines.append(f"# {self.where(st.span)}")
            lines += self.stmt(st, sc, ret)
            if self.stmt_can_fault(st, sc):
                lines += ["if f[FAULT] < 0:", f"    {ret}"]
        return lines

    def stmt(self, st: ir.Stmt, sc: Scope, ret: str) -> list[str]:
        if isinstance(st, ir.Assign):
            return self.write(st.target, self.x(st.value, sc), st.value, sc, st)
        if isinstance(st, ir.Resample):
            return self.resample(st, sc)
        if isinstance(st, ir.If):
            then = self.block(st.then, sc, ret) or ["pass"]
            lines = [f"if {self.x(st.cond, sc)}:"] + indent(then)
            other = self.block(st.other, sc, ret)
            return lines + (["else:"] + indent(other) if other else [])
        if isinstance(st, ir.OneOf):
            return self.one_of(st, sc, ret)
        if isinstance(st, ir.Every):
            self.check_loops(((st.var, st.source),), st.span)
            inner = sc.bind(st.var, st.source)
            body = self.block(st.body, inner, ret) or ["pass"]
            if st.cond is not None:
                body = [f"if {self.x(st.cond, inner)}:"] + indent(body)
            return [f"for {var_name(st.var)} in {self.source(st.source, sc)}:"] + indent(body)
        raise TypeError(f"no code generation rule for statement {type(st).__name__}")

    def write(self, target: ir.Prop, value: str, value_ir, sc, st) -> list[str]:
        slot = self.slot_of(target, sc)
        lo, hi = self.target_domain(target)
        if value_ir is not None and self.within(value_ir, lo, hi, sc):
            return [f"s[{slot}] = {value}"]
        fid = self.fault(f"a value outside the domain of {target.type_name}.{target.prop}",
                         st.span)
        return [f"{self.use('put')}(s, {slot}, {value}, f, {fid})"]

    def stmt_can_fault(self, st: ir.Stmt, sc: Scope) -> bool:
        if isinstance(st, ir.Assign):
            lo, hi = self.target_domain(st.target)
            return (self.can_fault(st.value) or self.can_fault(st.target.obj)
                    or not self.within(st.value, lo, hi, sc))
        if isinstance(st, ir.Resample):
            if st.dist is None:
                return self.can_fault(st.target.obj)
            lo, hi = self.target_domain(st.target)
            return (self.can_fault(st.target.obj) or any(self.can_fault(p) for _, p in st.dist)
                    or not all(lo <= v <= hi for v, _ in st.dist))
        if isinstance(st, ir.If):
            return self.can_fault(st.cond) or any(self.stmt_can_fault(s, sc)
                                                  for s in st.then + st.other)
        if isinstance(st, ir.OneOf):
            return any(self.can_fault(p) for p, _ in st.branches) or any(
                self.stmt_can_fault(s, sc) for _, body in st.branches for s in body)
        if isinstance(st, ir.Every):
            inner = sc.bind(st.var, st.source)
            return (self.can_fault(st.source.lo) or self.can_fault(st.source.hi)
                    or self.can_fault(st.cond)
                    or any(self.stmt_can_fault(s, inner) for s in st.body))
        return True

    def resample(self, st: ir.Resample, sc: Scope) -> list[str]:
        k = self.fresh()
        if isinstance(st.target.obj, ir.Const):
            slot, lines = self.slot_of(st.target, sc), []
        else:
            slot = f"slot{k}"
            lines = [f"{slot} = {self.slot_of(st.target, sc)}"]
        if st.dist is None:
            # Uniform over the object's own domain, 1/n per value as interpret.py draws.
            if isinstance(st.target.obj, ir.Const):
                lo, hi = self.target_domain(st.target)
                value = f"{literal(lo)} + {self.use('pick_uniform')}({hi - lo + 1}, x)"
            else:
                value = (f"LO[{slot}] + {self.use('pick_uniform')}"
                         f"(HI[{slot}] - LO[{slot}] + 1, x)")
            return lines + ["x = u[iu]", "iu += 1", f"s[{slot}] = {value}"]
        lines += [f"p{k}_{j} = {self.x_prob(p, sc)}" for j, (_, p) in enumerate(st.dist)]
        lines += ["x = u[iu]", "iu += 1"]
        lines += pick_chain([f"p{k}_{j}" for j in range(len(st.dist))], f"c{k}",
                             [[f"w{k} = {literal(v)}"] for v, _ in st.dist])
        lo, hi = self.target_domain(st.target)
        if all(lo <= v <= hi for v, _ in st.dist):
            return lines + [f"s[{slot}] = w{k}"]
        fid = self.fault(f"a value outside the domain of {st.target.type_name}."
                         f"{st.target.prop}", st.span)
        return lines + [f"{self.use('put')}(s, {slot}, w{k}, f, {fid})"]

    def one_of(self, st: ir.OneOf, sc: Scope, ret: str) -> list[str]:
        k = self.fresh()
        lines = [f"p{k}_{j} = {self.x_prob(p, sc)}" for j, (p, _) in enumerate(st.branches)]
        lines += ["x = u[iu]", "iu += 1"]
        bodies = [self.block(body, sc, ret) or ["pass"] for _, body in st.branches]
        return lines + pick_chain([f"p{k}_{j}" for j in range(len(st.branches))], f"c{k}",
                                   bodies)

    # ------------------------------------------------------------ settle rules

    def rule_function(self, i: int, rule: ir.SettleRule) -> str:
        name = f"rule_{i}_{safe(rule.name)}"
        ret = "return True, iu"
        if rule.loop is None:
            body = [f"if not {self.x(rule.when, Scope())}:", "    return False, iu"]
            body += self.block(rule.effects, Scope(), ret) + [ret]
        else:
            var, src = rule.loop
            self.check_loops((rule.loop,), rule.span)
            inner = Scope().bind(var, src)
            fire = [f"if {self.x(rule.when, inner)}:"]
            fire += indent(self.block(rule.effects, inner, ret) + [ret])
            if self.can_fault(rule.when):
                fire += ["if f[FAULT] < 0:", "    return False, iu"]
            body = [f"for {var_name(var)} in {self.source(src, Scope())}:"] + indent(fire)
            body.append("return False, iu")
        self.function(name, HEAD + ["u", "iu"], body,
                      self.where(rule.span, f"settle rule {rule.name}"))
        return name

    def settle_lines(self, schema: ir.ActionSchema, rule_names, fault_ret) -> list[str]:
        rules = [(r, n) for r, n in zip(self.task.settle, rule_names)
                 if r.after is None or schema.name in r.after]
        if not rules:
            return []
        lines = [f"# settle: at most {self.task.settle_rounds} round(s)",
                 f"for _ in range({self.task.settle_rounds}):", "    fired = False"]
        for rule, name in rules:
            lines += indent([f"hit, iu = {name}(s, pre, t, pt, f, u, iu)",
                             "if f[FAULT] < 0:", f"    {fault_ret}"])
            lines += indent(["if hit:", "    break" if rule.stop else "    fired = True"])
        return lines + indent(["if not fired:", "    break"])

    def draws(self, stmts) -> int:
        """The most uniforms the statements can consume (the longest branch counts)."""
        total = 0
        for st in stmts:
            if isinstance(st, ir.Resample):
                total += 1
            elif isinstance(st, ir.If):
                total += max(self.draws(st.then), self.draws(st.other))
            elif isinstance(st, ir.OneOf):
                total += 1 + max(self.draws(b) for _, b in st.branches)
            elif isinstance(st, ir.Every):
                src = st.source
                n = len(self.task.objects_of(src.type_name)) if src.type_name else \
                    max(0, src.bound[1] - src.bound[0] + 1)
                total += n * self.draws(st.body)
        return total


__all__ = ["StatementCode"]
