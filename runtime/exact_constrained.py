"""The exact constrained optimum of a task that is deterministic given its hidden values.

The objective is the thesis' lexicographic one (§3.3.1), taken exactly: first the
probability that every constraint holds at every step of the trial (and, when the
task has a goal, that the goal is reached), then the expected discounted reward among
the policies that reach that probability. Both are sums over the belief's states, so
the pair obeys a Bellman equation ordered lexicographically: a policy that gives up
some probability of keeping the constraints on one branch for reward loses it at the
root, so every branch's choice must be best by probability first, and by reward among
those.

A belief is the set of initial states still consistent with what was seen, each with
the state it has reached and whether it has kept the constraints so far: a state that
broke one still earns reward but adds nothing to the probability. The search is
memoised on (time, belief), like runtime/exact.py's reference search, in Python: it is
for small tasks and for certifying the constrained planner, and refuses beyond
``max_beliefs``.
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass

import numpy as np

from .exact_result import ExactResult, NotDeterministic, TooBig
from .prior import initial_support

RUNNING, GOAL = 0, 1
TIE = 1e-9                    # probabilities this close are equal: reward decides
MAX_DEPTH = 1_000             # steps searched in a task without a horizon


@dataclass
class ConstrainedResult(ExactResult):
    kept: float = 0.0         # the optimum's probability of keeping the constraints


class ConstrainedExactSolver:
    """V(b) = lexicographic max over actions a legal in every state of b of
    (P(kept), reward): sum over the outcomes of b under a of the immediate part plus
    the discounted (reward) or plain (probability) value of each observation's child."""

    def __init__(self, model, max_beliefs: int = 200_000, time_limit: float | None = None):
        if model.n_uniforms:
            raise NotDeterministic("the exact constrained solver needs a task whose steps "
                                   "draw no random numbers (a deterministic model)")
        self.m, self.k = model, model.kernels
        self.gamma = float(model.discount)
        self.has_goal = bool(getattr(model, "has_goal", True))
        self.depth = model.horizon + 1 if model.horizon else MAX_DEPTH
        self.max_beliefs, self.time_limit = max_beliefs, time_limit
        self.memo: dict = {}

    def solve(self) -> ConstrainedResult:
        self.started = clock.perf_counter()
        support = initial_support(*self.m.prior_tables(), self.m.sample_initial(1, 0)[0],
                                  self.m.starts)
        total = sum(p for _, p in support)
        root = (0, tuple(sorted((s.tobytes(), bool(self.k.constraint(s, 0)), p / total)
                                for s, p in support)))
        kept, value = self.value(root)
        entries = self.memo.items()
        return ConstrainedResult(value, {key: (e[2], e[3]) for key, e in entries}, root,
                                 len(self.memo), {key: e[1] for key, e in entries},
                                 {key: e[4] for key, e in entries}, kept=kept)

    def value(self, key) -> tuple[float, float]:
        """(probability of keeping the constraints, expected discounted reward) of the
        best policy from the belief ``key`` = (time, members)."""
        hit = self.memo.get(key)
        if hit is not None:
            return hit[0], hit[1]
        self._check_limits(key[0])
        t, members = key
        S = np.stack([np.frombuffer(b, np.int32) for b, _, _ in members])
        ok = np.array([k for _, k, _ in members], np.bool_)
        p = np.array([w for _, _, w in members])
        legal = np.logical_and.reduce([self.m.legal_mask(s) for s in S])
        best = None
        for a in np.flatnonzero(legal):
            kept, value, kids, chances = self._q(t, S, ok, p, int(a))
            if best is None or _better(kept, value, best[0], best[1]):
                best = (kept, value, int(a), kids, chances)
        if best is None:          # no action legal everywhere: the trial is stuck here
            best = (0.0, 0.0, -1, {}, {})
        self.memo[key] = best
        return best[0], best[1]

    def _q(self, t, S, ok, p, a):
        after, obs, reward, status = self.m.step_batch(S, a, np.zeros((len(S), 1)))
        if (status < 0).any():
            raise self.m.fault_error(int(status[status < 0][0]))
        still = ok & np.array([bool(self.k.constraint(s, t + 1)) for s in after])
        ended = status != RUNNING
        done = (status == GOAL) if self.has_goal else ended
        kept, value = float(p[ended & still & done].sum()), float(p @ reward)
        kids, chances = {}, {}
        for o in np.unique(obs[~ended]):
            group = np.flatnonzero(~ended & (obs == o))
            mass = float(p[group].sum())
            child = (t + 1, tuple(sorted((after[i].tobytes(), bool(still[i]), p[i] / mass)
                                         for i in group)))
            child_kept, child_value = self.value(child)
            kept += mass * child_kept
            value += self.gamma * mass * child_value
            kids[int(o)], chances[int(o)] = child, mass
        return kept, value, kids, chances

    def _check_limits(self, t: int) -> None:
        if len(self.memo) >= self.max_beliefs:
            raise TooBig(f"more than {self.max_beliefs:,} beliefs; the task is too big for "
                         "the exact constrained solver", "plan with --solver cpgi")
        if t >= self.depth:
            raise TooBig(f"a belief more than {self.depth} steps from the start; the exact "
                         "constrained solver searches tasks whose trials end",
                         "give the task a horizon, or plan with --solver cpgi")
        if self.time_limit is not None and \
                clock.perf_counter() - self.started > self.time_limit:
            raise TooBig(f"the search took more than {self.time_limit:g} s",
                         "plan with --solver cpgi")


def _better(kept, value, best_kept, best_value) -> bool:
    if kept > best_kept + TIE:
        return True
    return kept >= best_kept - TIE and value > best_value + 1e-12
