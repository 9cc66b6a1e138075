"""The reference interpreter behind the Model's Python interface.

Slow, but it lets Python-level code (the exact solver, tests, the export) run on a
task without code generation, and it is what compiled Models are compared with.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from . import ir
from .interpret import Interpreter
from .observations import symbol_names
from .start import conditioned_sample


def prior_tables(task: ir.TaskIR, layout):
    """Per state slot: values, cumulative probabilities and how many there are."""
    width = max((len(task.objects[o].priors[p]) for o, p in layout.slots), default=1)
    n = len(layout.slots)
    values = np.zeros((n, width), np.int32)
    cum = np.ones((n, width))
    length = np.zeros(n, np.int32)
    for slot, (obj, prop) in enumerate(layout.slots):
        prior = task.objects[obj].priors[prop]
        length[slot] = len(prior)
        acc = 0.0
        for i, (v, p) in enumerate(prior):
            acc += p
            values[slot, i] = v
            cum[slot, i] = acc
    return values, cum, length


class ReferenceModel:
    """The Model interface (Python level) over the reference interpreter."""

    def __init__(self, task: ir.TaskIR):
        self.task = task
        self.interp = Interpreter(task)
        self.layout = self.interp.layout
        self.state_size = self.layout.size
        self.n_actions = len(task.ground_actions)
        self.action_names = [a.name for a in task.ground_actions]
        self.n_obs = self.interp.alphabet.size
        self.obs_names = symbol_names(task, self.interp.alphabet)
        self.discount, self.horizon, self.questions = task.discount, task.horizon, task.questions
        self.has_goal = task.goal is not None
        self.is_oracle = np.array([task.actions[a.schema].oracle is not None
                                   for a in task.ground_actions])
        self.n_uniforms = max_draws(task)
        self.kernels = SimpleNamespace(step=self._step, legal=self._legal,
                                       constraint=self._constraint)

    def prior_tables(self):
        return prior_tables(self.task, self.layout)

    def sample_initial(self, n: int, seed: int) -> np.ndarray:
        def sample(u):
            return np.array([self.interp.sample_initial(row) for row in u],
                            np.int32).reshape(len(u), self.state_size)

        def holds(states):
            return np.array([self.starts(s) for s in states], np.bool_)
        return conditioned_sample(n, seed, len(self.layout.slots), sample, holds, self.task)

    def starts(self, s) -> bool:
        return self.interp.starts(list(map(int, s)))

    def _step(self, s, a, out, u):
        r = self.interp.step(list(map(int, s)), int(a), u)
        out[:] = r.state
        return r.obs, r.reward, r.status

    def _legal(self, s, a):
        return self.interp.legal(list(map(int, s)), int(a))

    def _constraint(self, s, t):
        return self.interp.constraint(list(map(int, s)), int(t))

    def fault_message(self, status) -> str:
        return f"model fault {status}"

    def describe_state(self, s) -> str:
        return ", ".join(f"{n}={int(v)}" for n, v in zip(self.layout.names, s))


def max_draws(task: ir.TaskIR) -> int:
    """An upper bound of the random numbers one step consumes (0: deterministic)."""
    from .interpret import is_noisy
    from .observations import build_alphabet
    alphabet = build_alphabet(task)
    worst = 0
    for schema in task.actions.values():
        n = _stmt_draws(schema.effects, task)
        n += max((_stmt_draws(r.effects, task) * _loop_size(r, task) for r in task.settle),
                 default=0) * task.settle_rounds * max(len(task.settle), 1)
        for c in Interpreter(task).channels_of(schema):
            n += (c.availability is not None) + is_noisy(c, schema.oracle)
        worst = max(worst, n)
    return worst


def effects_draw(task: ir.TaskIR) -> bool:
    """Whether any action's effects or settle rules draw random numbers (the channels'
    noise and availability do not count: they only change what is observed)."""
    if any(_stmt_draws(r.effects, task) for r in task.settle):
        return True
    return any(_stmt_draws(s.effects, task) for s in task.actions.values())


def _loop_size(rule, task) -> int:
    return 1


def _stmt_draws(stmts, task) -> int:
    n = 0
    for st in stmts:
        if isinstance(st, (ir.OneOf, ir.Resample)):
            n += 1 + max((_stmt_draws(b, task) for _, b in getattr(st, "branches", ())),
                         default=0)
        elif isinstance(st, ir.If):
            n += max(_stmt_draws(st.then, task), _stmt_draws(st.other, task))
        elif isinstance(st, ir.Every):
            size = (len([o for o in task.objects if o.type_name == st.source.type_name])
                    if st.source.type_name else st.source.bound[1] - st.source.bound[0] + 1)
            n += size * _stmt_draws(st.body, task)
    return n
