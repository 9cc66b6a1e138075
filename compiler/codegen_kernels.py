"""The kernels of docs/internals.md ("The compiled Model") and the assembled module:
one step function per action schema, the dispatching kernels on top, the state tables,
and the fixed helpers and kernels of codegen_prelude.
"""

from __future__ import annotations

from . import ir
from .codegen_channels import channel_exprs
from .codegen_emit import CODEGEN_VERSION, Generated
from .codegen_facts import Scope
from .codegen_prelude import FIXED_KERNELS, PRELUDE
from .codegen_text import comment, indent, kernel_source, literal, safe, var_name
from .errors import CheckError, DomainError
from .interpret import is_noisy
from .layout import Layout

INT32 = (-(2 ** 31), 2 ** 31 - 1)


class KernelCode:
    """Kernels of the task being compiled; needs every other part of Codegen."""

    # ------------------------------------------------------------ action schemas

    def params_scope(self, schema) -> Scope:
        """The scope of a schema's expressions: its parameters with their bounds."""
        sc = Scope()
        for var, src in schema.params:
            sc = sc.bind(var, src)
        return sc

    def bind_args(self, schema) -> list[str]:
        """Lines binding a schema's parameters to the ground action's arguments."""
        lines = []
        for j, (var, _) in enumerate(schema.params):
            arg = f"ARGS[a, {j}]"
            lines.append(f"{var_name(var)} = {f'({arg} != 0)' if var.ty.kind == 'bool' else arg}")
        return lines

    def step_function(self, sid: int, schema, rule_names) -> str:
        name = f"step_{sid}_{safe(schema.name)}"
        sc = self.params_scope(schema)
        fault_ret = "return 0, 0.0, np.int64(f[FAULT])"
        body = ["# `s` is the next state being built (the caller's `out`), `pre` the state",
                "# before the action; faults go to the status slot of `s`.",
                "f = s"] + self.bind_args(schema)
        body += ["t = np.int64(pre[T])", "pt = t", "iu = 0"]
        body += self.block(schema.effects, sc, fault_ret)
        body += self.settle_lines(schema, rule_names, fault_ret)
        body += ["# counters", "s[T] = pre[T] + 1", "t = t + 1"]
        if schema.oracle is not None:
            body.append("s[Q] = pre[Q] - 1")
        body += self.observe_lines(schema, sc)
        body += self.outcome_lines(schema, sc)
        body += ["if f[FAULT] < 0:", f"    {fault_ret}", "s[ST] = status",
                 "return obs, reward, status"]
        self.function(name, ["pre", "a", "s", "u"], body, self.where(schema.span))
        return name

    def outcome_lines(self, schema, sc: Scope) -> list[str]:
        task = self.task
        lines = ["# reward and status", "reward = 0.0"]
        if schema.reward is not None:
            lines.append(f"reward += {self.x_float(schema.reward, sc)}")
        if schema.cost is not None:
            lines.append(f"reward -= {self.x_float(schema.cost, sc)}")
        if task.reward_step is not None:
            lines.append(f"reward += {self.x_float(task.reward_step, sc)}")
        lines.append("status = 0")
        branches = []
        if task.risk:
            risk = " or ".join(self.x(r, sc) for r in task.risk)
            branches.append((risk, [f"reward = reward + {literal(task.reward_risk)}",
                                    "status = 2"]))
        if task.goal is not None:
            branches.append((self.x(task.goal, sc),
                             [f"reward = reward + {literal(task.reward_goal)}", "status = 1"]))
        if task.horizon is not None:
            branches.append((f"s[T] >= {task.horizon}", ["status = 3"]))
        for j, (cond, then) in enumerate(branches):
            lines += [f"{'if' if j == 0 else 'elif'} {cond}:"] + indent(then)
        return lines

    # ------------------------------------------------------------ the kernels

    def run(self) -> Generated:
        self.check_state()
        if not self.task.ground_actions:
            raise CheckError("the task has no action that can ever be taken, so there is "
                             "nothing to compile", None, "declare an action without a "
                             "precondition that is always false")
        rule_names = [self.rule_function(i, r) for i, r in enumerate(self.task.settle)]
        schemas = list(self.task.actions.values())
        steps = [self.step_function(i, s, rule_names) for i, s in enumerate(schemas)]
        kernels = [self.k_legal(schemas), self.k_step(steps), self.k_likelihood(schemas),
                   self.k_constraint(), self.k_predicate("goal"), self.k_predicate("risk"),
                   self.k_properties(), self.k_after(schemas), self.k_start(),
                   *FIXED_KERNELS]
        return Generated(self.assemble(kernels), self.faults, self.n_uniforms(schemas))

    def k_legal(self, schemas) -> str:
        body = ["if s[ST] != 0:", "    return False", "pre = s", "t = np.int64(s[T])",
                "pt = t", "sid = SCHEMA[a]"]
        faults = False
        for sid, schema in enumerate(schemas):
            branch = [f"# {self.where(schema.span)}"] + self.bind_args(schema)
            if schema.oracle is not None:
                branch += ["if s[Q] <= 0:", "    return False"]
            when = "True" if schema.when is None else self.x(schema.when, self.params_scope(schema))
            faults = faults or self.can_fault(schema.when)
            body += [f"if sid == {sid}:"] + indent(branch + [f"return {when}"])
        body.append("return False")
        return self._fault_kernel("legal", ["s", "a"], body, faults, "s", K_LEGAL_DOC) + \
            "\n\n\n" + _legal_all(faults)

    def k_step(self, steps) -> str:
        body = ["for i in range(SIZE):       # (a loop: numba compiles out[:] = s slowly)",
                "    out[i] = s[i]", "out[FAULT] = 0      # collects the first fault of the step",
                "if u.shape[0] < N_UNIFORMS:", "    out[FAULT] = -1",
                "    return 0, 0.0, np.int64(-1)", "sid = SCHEMA[a]"]
        for sid, name in enumerate(steps[:-1]):
            body += [f"if sid == {sid}:", f"    return {name}(s, a, out, u)"]
        body.append(f"return {steps[-1]}(s, a, out, u)")
        return kernel_source("step", ["s", "a", "out", "u"], body, K_STEP_DOC)

    def k_likelihood(self, schemas) -> str:
        body = ["pre = s", "s = s_next", "t = np.int64(s_next[T])", "pt = np.int64(pre[T])",
                "sid = SCHEMA[a]"]
        faults = False
        for sid, schema in enumerate(schemas):
            sig = self.alphabet.signature_of(schema.name)
            faults = faults or any(self.can_fault(x) for c in self.channels_of(schema)
                                   for x in channel_exprs(c, schema.oracle))
            branch = [f"# {self.where(schema.span)}"] + self.bind_args(schema) + [
                f"if o < {sig.offset} or o >= {sig.offset + sig.size}:", "    return 0.0"]
            body += [f"if sid == {sid}:"] + indent(branch + self.likelihood_lines(schema))
        body.append("return 0.0")
        return self._fault_kernel("obs_likelihood", ["s", "a", "s_next", "o"], body, faults,
                                  "s_next", K_LIKELIHOOD_DOC, "float(f[FAULT])")

    def k_constraint(self) -> str:
        body, faults = ["pre = s", "pt = np.int64(s[T])", "terminal = s[ST] != 0"], False
        for c in self.task.constraints:
            test = f"not {self.x(c.expr, Scope())}"
            faults = faults or self.can_fault(c.expr)
            if c.scope == "end":
                test = f"terminal and {test}"
            elif c.scope == "window":
                test = f"{c.window[0]} <= t <= {c.window[1]} and {test}"
            body += [f"# {self.where(c.span, 'constraint ' + c.name)} ({c.scope})",
                     f"if {test}:", "    return False"]
        body.append("return True")
        return self._predicate_kernel("constraint", ["s", "t"], body, faults, K_CONSTRAINT_DOC)

    def k_predicate(self, which: str) -> str:
        exprs = [self.task.goal] if which == "goal" and self.task.goal is not None else \
            list(self.task.risk) if which == "risk" else []
        test = " or ".join(self.x(e, Scope()) for e in exprs) or "False"
        body = ["pre = s", "t = np.int64(s[T])", "pt = t", f"return {test}"]
        faults = any(self.can_fault(e) for e in exprs)
        return self._predicate_kernel(which, ["s"], body, faults,
                                      f"Whether the {which} holds in state s (no pre(): pre = s).")

    def k_start(self) -> str:
        exprs = list(self.task.start)
        test = " and ".join(f"({self.x(e, Scope())})" for e in exprs) or "True"
        body = ["pre = s", "t = np.int64(s[T])", "pt = t", f"return {test}"]
        faults = any(self.can_fault(e) for e in exprs)
        return self._predicate_kernel("starts", ["s"], body, faults, K_START_DOC)

    def k_properties(self) -> str:
        body, faults = ["t = np.int64(s[T])", "pt = np.int64(pre[T])"], False
        for k, prop in enumerate(self.task.properties):
            if prop.expr is None or prop.kind == "after":
                continue          # after_value evaluates those; the rest have no formula
            faults = faults or self.can_fault(prop.expr)
            body += [f"# {self.where(prop.span, 'property ' + prop.name)} ({prop.kind})",
                     f"if k == {k}:", f"    return {self.x(prop.expr, Scope())}"]
        body.append("return False")
        return self._fault_kernel("property_value", ["s", "pre", "k"], body, faults, "s",
                                  K_PROPERTY_DOC, "False")

    def k_after(self, schemas) -> str:
        body = ["t = np.int64(s[T])", "pt = np.int64(pre[T])", "sid = SCHEMA[a]"]
        faults = False
        sid_of = {schema.name: sid for sid, schema in enumerate(schemas)}
        for k, prop in enumerate(self.task.properties):
            if prop.kind != "after":
                continue
            schema = self.task.actions[prop.action]
            faults = faults or self.can_fault(prop.expr)
            test = self.x(prop.expr, self.params_scope(schema))
            body += [f"# {self.where(prop.span, 'property ' + prop.name)} (after "
                     f"{prop.action})", f"if k == {k}:",
                     f"    if sid != {sid_of[prop.action]}:", "        return True"]
            body += indent(self.bind_args(schema) + self.bind_observed(prop, schema) +
                           [f"return {test}"])
        body.append("return True")
        return self._fault_kernel("after_value", ["pre", "a", "s", "o", "k"], body, faults,
                                  "s", K_AFTER_DOC, "False")

    def _predicate_kernel(self, name, params, body, faults, doc) -> str:
        return self._fault_kernel(name, params, body, faults, "s", doc, "False")

    def _fault_kernel(self, name, params, body, faults, state, doc, on_fault="False") -> str:
        """A kernel whose expressions need a fault register. When none of them can
        fault, the input state stands in for it (never written); else a core `NAME_f`
        takes the register and the kernel allocates one (a fault gives `on_fault`)."""
        if not faults:
            return kernel_source(name, params, [f"f = {state}      # nothing here can fault"] + body,
                           doc)
        self.function(f"{name}_f", params + ["f"], body, f"{name} with the fault register f")
        call = f"{name}_f({', '.join(params)}, f)"
        wrapper = ["f = np.zeros(SIZE, np.int32)", f"r = {call}",
                   "if f[FAULT] < 0:", f"    return {on_fault}", "return r"]
        return kernel_source(name, params, wrapper, doc)

    def n_uniforms(self, schemas) -> int:
        """The most uniforms one step can consume (an upper bound over all paths)."""
        best = 0
        for schema in schemas:
            rules = [r for r in self.task.settle if r.after is None or schema.name in r.after]
            settle = self.task.settle_rounds * sum(self.draws(r.effects) for r in rules)
            obs = sum((c.availability is not None) + is_noisy(c, schema.oracle)
                      for c in self.channels_of(schema))
            best = max(best, self.draws(schema.effects) + settle + obs)
        return best

    def check_state(self):
        """Every slot value, the clock and the question budget must fit int32."""
        for o in self.task.objects:
            for prop, (lo, hi) in o.domains.items():
                if not (INT32[0] <= lo and hi <= INT32[1]):
                    decl = self.task.types[o.type_name].prop(prop)
                    raise DomainError(f"the domain {lo}..{hi} of {o.name}.{prop} does not fit "
                                      "a 32-bit state slot", (decl and decl.span) or o.span,
                                      "narrow the range")
        for what, value in (("horizon", self.task.horizon), ("question budget",
                                                              self.task.questions)):
            if value is not None and value >= INT32[1]:
                raise DomainError(f"the {what} {value} does not fit a 32-bit state slot", None)

    # ------------------------------------------------------------ assembly

    def state_tables(self):
        lay, task = self.layout, self.task
        doms = [task.objects[o].domains[p] for o, p in lay.slots]
        self.tables.add("LO", [d[0] for d in doms] or [0], "int64", "lowest value per slot")
        self.tables.add("HI", [d[1] for d in doms] or [0], "int64", "highest value per slot")
        self.tables.add("SCHEMA", [self.schema_ids[g.schema] for g in task.ground_actions],
                        "int64", "action schema of each ground action")
        width = max([len(g.args) for g in task.ground_actions] + [1])
        self.tables.add("ARGS", [list(g.args) + [0] * (width - len(g.args))
                                 for g in task.ground_actions], "int64",
                        "arguments of each ground action (objects, ints, enum indices)")
        values, cum, lens = prior_tables(task, lay)
        self.tables.add("PRIOR_VALUES", values, "int32", "initial belief: values per slot")
        self.tables.add("PRIOR_CUM", cum, "float64", "... their cumulative probabilities")
        self.tables.add("PRIOR_LEN", lens, "int64", "... and how many there are")

    def assemble(self, kernels) -> str:
        self.state_tables()
        lay, task = self.layout, self.task
        head = [f"# Generated by the ipu compiler (codegen {CODEGEN_VERSION}) from "
                f"{comment(task.file)}",
                f"# task {comment(task.name)}. Do not edit: `ipu compile` rewrites this file.",
                "# Kernels: legal, step, obs_likelihood, constraint, goal, risk, sample_initial,",
                "# starts, property_value, after_value (docs/internals.md, \"The compiled",
                "# Model\"); batch: step_many, step_each, sample_many, starts_many, legal_all.",
                "# Every other function is a piece of the task.",
                "import math", "", "import numpy as np", "from numba import njit", "",
                "# Compiled once and cached beside this file. Division by zero and the like",
                "# are guarded by the generated code (faults), so numba's raising checks are off.",
                "jit = njit(cache=True, error_model=\"numpy\")",
                "# The pieces are called from kernels only: no Python or C wrappers, and no",
                "# cache files of their own (a cached kernel holds the code of its pieces).",
                "# Both make compiling faster; the pieces cannot be called from Python.",
                "inner = njit(error_model=\"numpy\", no_cpython_wrapper=True, "
                "no_cfunc_wrapper=True)", "",
                "# state layout: one int32 slot per in-state property, then the counters",
                *[f"#   {i:3d} {comment(n)}" for i, n in enumerate(lay.names)],
                f"SIZE = {lay.size}", f"N_SLOTS = {len(lay.slots)}",
                f"T, Q, ST = {lay.t}, {lay.questions}, {lay.status}"
                "          # time step, questions left, status",
                f"FAULT = ST      # the status slot of the fault register records faults",
                f"N_ACTIONS = {len(task.ground_actions)}",
                f"N_UNIFORMS = {self.n_uniforms(list(task.actions.values()))}",
                f"QUESTIONS = {task.questions}", ""]
        prelude = [PRELUDE[name] for name in PRELUDE if name in self.used]
        parts = ["\n".join(head), "\n\n".join(self.tables.blocks),
                 "# ---------------------------------------------------------------- helpers",
                 "\n\n\n".join(prelude),
                 "# ---------------------------------------------------------------- the task",
                 "\n\n\n".join(self.functions),
                 "# ---------------------------------------------------------------- kernels",
                 "\n\n\n".join(kernels)]
        return "\n\n\n".join(parts) + "\n"


def prior_tables(task: ir.TaskIR, layout: Layout):
    """Values, cumulative probabilities (summed as interpret.pick sums) and counts."""
    priors = [task.objects[o].priors[p] for o, p in layout.slots]
    width = max([len(p) for p in priors] + [1])
    values, cum, lens = [], [], []
    for prior in priors:
        acc, row = 0.0, []
        for _, p in prior:
            acc += p
            row.append(acc)
        values.append([int(v) for v, _ in prior] + [0] * (width - len(prior)))
        cum.append(row + [1.0] * (width - len(prior)))
        lens.append(len(prior))
    return values or [[0]], cum or [[1.0]], lens or [0]


K_START_DOC = """starts(s): whether s meets every start condition (the initial belief is the product
of the priors conditioned on them); False when one faults."""

K_PROPERTY_DOC = """property_value(s, pre, k): the value of the formula of property k (in
the order of the file) in state s, pre() reading pre, the state before the last action
(s itself in an initial state); False when it faults."""


K_AFTER_DOC = """after_value(pre, a, s, o, k): whether the step pre --a--> s, observing o, keeps
property k, an `after` property of one action (its parameters bound to a's arguments, its
channels to the values o encodes); True for steps of other actions, False when it faults."""


def _legal_all(faults: bool) -> str:
    doc = ("legal_all(s, mask): the legal mask of every ground action into `mask`; returns\n"
           "the first fault (-1 - fault_id) of a precondition, or 0.")
    if not faults:
        body = ["for a in range(N_ACTIONS):", "    mask[a] = legal(s, a)", "return 0"]
    else:
        body = ["f = np.zeros(SIZE, np.int32)", "for a in range(N_ACTIONS):",
                "    mask[a] = legal_f(s, a, f)", "    if f[FAULT] < 0:",
                "        mask[a] = False", "        return np.int64(f[FAULT])", "return 0"]
    return kernel_source("legal_all", ["s", "mask"], body, doc)


K_LEGAL_DOC = """\
legal(s, a): s is running, the precondition holds and an oracle action has a question
left. A precondition that faults makes the action illegal (legal_all reports it)."""

K_LIKELIHOOD_DOC = """\
obs_likelihood(s, a, s_next, o): P(o | s, a, s_next); s is needed because channels may
use pre(). A negative value is a model fault -1 - fault_id."""

K_STEP_DOC = """\
step(s, a, out, u) -> (obs, reward, status): the next state into `out` (which must not
be `s`); u: at least N_UNIFORMS uniform numbers in [0, 1). Status 0 running, 1 goal,
2 risk, 3 horizon; negative: a model fault -1 - fault_id (the host decodes it)."""

K_CONSTRAINT_DOC = """\
constraint(s, t): whether every user constraint that applies at time t holds in s
(`end` ones in terminal states)."""


__all__ = ["KernelCode", "prior_tables"]
