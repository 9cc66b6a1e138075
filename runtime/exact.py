"""Exact planning for tasks that are deterministic given their hidden values.

When every transition and observation is a function of the full state (box stacking
with a truthful user), a belief is just the set of initial configurations still
consistent with what was seen, each state moving deterministically. The optimal
expected discounted reward is then a finite search over (belief, time), memoised on
the belief's states. It certifies PGI on small tasks. Tasks whose steps draw random
numbers go to runtime/exact_stochastic.py instead; `solve_exact` picks the solver.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np


class NotDeterministic(ValueError):
    pass


class ExactRefused(ValueError):
    """A task the exact solver will not take; ``hint`` says what to do instead."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.hint = hint


class TooBig(ExactRefused, MemoryError):
    """Past a size limit (a MemoryError too, for callers that caught that before)."""


@dataclass
class ExactResult:
    value: float
    policy: dict = field(repr=False)         # belief key -> (action, {obs: child key})
    root: tuple = ()
    beliefs: int = 0
    values: dict = field(default_factory=dict, repr=False)    # belief key -> its value
    chances: dict = field(default_factory=dict, repr=False)   # belief key -> {obs: P(obs)}


def slot_choices(prior_values, prior_cum, prior_len) -> list[list[tuple[int, float]]]:
    """Per state slot, its (value, probability) pairs of positive probability."""
    choices = []
    for slot in range(prior_len.shape[0]):
        n = int(prior_len[slot])
        probs = np.diff(np.concatenate([[0.0], prior_cum[slot, :n]]))
        choices.append([(int(prior_values[slot, i]), float(probs[i])) for i in range(n)
                        if probs[i] > 0])
    return choices


def initial_support(prior_values, prior_cum, prior_len, template,
                    starts=None) -> list[tuple[np.ndarray, float]]:
    """Every initial state with positive probability, from the Model's prior tables;
    with ``starts`` (a Model's), only those meeting the start conditions, their
    probabilities renormalised."""
    out = []
    for combo in itertools.product(*slot_choices(prior_values, prior_cum, prior_len)):
        s = template.copy()
        p = 1.0
        for slot, (v, q) in enumerate(combo):
            s[slot] = v
            p *= q
        if starts is None or starts(s):
            out.append((s, p))
    if starts is not None:
        total = sum(p for _, p in out)
        out = [(s, p / total) for s, p in out]
    return out


class ExactSolver:
    """Memoised expectimax over beliefs: V(b) = max_a sum_o P(o|b,a) (r + gamma V(b_o))."""

    def __init__(self, model, max_beliefs: int = 2_000_000):
        if model.n_uniforms:
            raise NotDeterministic("the exact solver needs a task whose steps draw no random "
                                   "numbers (a deterministic model)")
        self.m, self.k = model, model.kernels
        self.gamma = float(model.discount)
        self.memo: dict = {}
        self.max_beliefs = max_beliefs
        self._u = np.zeros(1)
        self._out = np.empty(model.state_size, np.int32)

    def solve(self) -> ExactResult:
        support = initial_support(*self.m.prior_tables(), self.m.sample_initial(1, 0)[0],
                                  self.m.starts)
        total = sum(p for _, p in support)
        belief = tuple(sorted((s.tobytes(), p / total) for s, p in support))
        value = self.value(belief)
        policy = {key: (a, kids) for key, (v, a, kids, _) in self.memo.items()}
        return ExactResult(value, policy, belief, len(self.memo),
                           {key: v for key, (v, *_) in self.memo.items()},
                           {key: chances for key, (*_, chances) in self.memo.items()})

    def value(self, belief) -> float:
        hit = self.memo.get(belief)
        if hit is not None:
            return hit[0]
        if len(self.memo) >= self.max_beliefs:
            raise TooBig(f"more than {self.max_beliefs:,} beliefs; the task is too big "
                         "for the exact solver", "make the task smaller, or plan with "
                         "--solver pgi")
        states = [(np.frombuffer(b, np.int32), p) for b, p in belief]
        best = (0.0, -1, {}, {})
        for a in range(self.m.n_actions):
            if not all(self.k.legal(s, a) for s, _ in states):
                continue
            q, kids, chances = self._q(states, a)
            if best[1] < 0 or q > best[0] + 1e-12:
                best = (q, a, kids, chances)
        self.memo[belief] = best
        return best[0]

    def _q(self, states, a):
        groups: dict[int, list] = {}
        q = 0.0
        for s, p in states:
            obs, r, status = self.k.step(s, a, self._out, self._u)
            if status < 0:
                raise RuntimeError(self.m.fault_message(status))
            q += p * r
            if status == 0:
                groups.setdefault(int(obs), []).append((self._out.tobytes(), p))
        kids, chances = {}, {}
        for obs, members in groups.items():
            mass = sum(p for _, p in members)
            child = tuple(sorted((b, p / mass) for b, p in members))
            q += self.gamma * mass * self.value(child)
            kids[obs], chances[obs] = child, mass
        return q, kids, chances


MAX_DEPTH = 1_000             # steps searched in a task without a horizon


class CompiledExactSolver:
    """ExactSolver's search in numba (runtime/exact_search.py) for a compiled Model: the
    same values; ``result.policy`` holds the beliefs the optimal policy reaches."""

    def __init__(self, model, max_beliefs: int = 20_000_000):
        if model.n_uniforms:
            raise NotDeterministic("the exact solver needs a task whose steps draw no random "
                                   "numbers (a deterministic model)")
        from numba import types
        from numba.typed import Dict

        from .planner import planner_for
        self.m, self.max_beliefs = model, max_beliefs
        self.table = planner_for(model).kernel_table
        self.memo = Dict.empty(types.UniTuple(types.int64, 2), types.UniTuple(types.float64, 2))

    def solve(self) -> ExactResult:
        from . import exact_search
        support = initial_support(*self.m.prior_tables(), self.m.sample_initial(1, 0)[0],
                                  self.m.starts)
        states = np.ascontiguousarray([s for s, _ in support], np.int32)
        weights = np.array([p for _, p in support], np.float64)
        weights /= weights.sum()
        depth = self.m.horizon + 1 if self.m.horizon else MAX_DEPTH
        value, status, fault = exact_search.solve(
            self.table, states, weights, float(self.m.discount), self.m.n_actions,
            self.max_beliefs, depth, self.memo)
        if status == exact_search.TOO_DEEP:
            raise TooBig(f"a belief more than {depth} steps from the start; the exact "
                         "solver searches tasks whose trials end", "give the task a "
                         "horizon, or plan with --solver pgi")
        if status == exact_search.ABORTED:
            raise TooBig(f"more than {self.max_beliefs:,} beliefs; the task is too big "
                         "for the exact solver", "make the task smaller, or plan with "
                         "--solver pgi")
        if status == exact_search.FAULT:
            raise RuntimeError(self.m.fault_message(fault))
        return self._policy(states, weights, value)

    def _policy(self, states, weights, value) -> ExactResult:
        """The beliefs reached under the optimal policy, in ExactSolver's terms."""
        from .exact_search import decision
        root = (tuple(range(len(states))), states.tobytes())
        policy, values, chances = {}, {}, {}
        todo = [(np.arange(len(states)), states)]
        u = np.zeros((len(states), max(1, self.m.n_uniforms)))
        while todo:
            ids, s = todo.pop()
            key = (tuple(ids.tolist()), s.tobytes())
            if key in policy:
                continue
            v, a = decision(self.memo, ids, s)
            values[key], kids, chance = float(v), {}, {}
            if a >= 0:
                nxt, obs, _, status = self.m.step_batch(s, int(a), u[:len(s)])
                mass = weights[ids].sum()
                for o in np.unique(obs):
                    group = obs == o
                    chance[int(o)] = float(weights[ids[group]].sum() / mass)
                    run = group & (status == 0)
                    if run.any():
                        child = (ids[run], np.ascontiguousarray(nxt[run]))
                        kids[int(o)] = (tuple(child[0].tolist()), child[1].tobytes())
                        todo.append(child)
            policy[key] = (int(a), kids)
            chances[key] = chance
        return ExactResult(value, policy, root, len(self.memo), values, chances)


def solve_exact(model) -> ExactResult:
    """The optimal policy: memoised search for a deterministic task (compiled in numba
    for a compiled Model), else the layered search over enumerated outcomes (which
    needs a horizon)."""
    if not model.n_uniforms:
        if _is_compiled(model):
            return CompiledExactSolver(model).solve()
        return ExactSolver(model).solve()
    from .exact_stochastic import StochasticExactSolver
    return StochasticExactSolver(model).solve()


def _is_compiled(model) -> bool:
    import sys
    name = getattr(model.kernels, "__name__", None)
    return name is not None and name in sys.modules


def exact_graph(result: ExactResult, model, max_width: int = 10_000):
    """The optimal policy as a layered graph: layer t holds the beliefs reachable at t."""
    from .graph import PolicyGraph
    layers = [[result.root]]
    while True:
        following, seen = [], set()
        for key in layers[-1]:
            _, kids = result.policy[key]
            for child in kids.values():
                if child not in seen and result.policy[child][0] >= 0:
                    seen.add(child)
                    following.append(child)
        if not following:
            break
        layers.append(following)
    width = max(len(layer) for layer in layers)
    if width > max_width:
        raise TooBig(f"the optimal policy has {width:,} beliefs at one time step, more "
                     f"than a graph of width {max_width:,}", "make the task smaller, or "
                     "plan with --solver pgi")
    N = len(layers)
    action = np.zeros((N, width), np.int32)
    nxt = np.zeros((N, width, model.n_obs), np.int32)
    value, reach = np.zeros((N, width)), np.zeros((N, width))
    reach[0, 0] = 1.0
    for t, layer in enumerate(layers):
        index_next = {key: i for i, key in enumerate(layers[t + 1])} if t + 1 < N else {}
        for i, key in enumerate(layer):
            a, kids = result.policy[key]
            action[t, i] = max(a, 0)
            value[t, i] = result.values.get(key, 0.0)
            chances = result.chances.get(key, {})
            for obs, child in kids.items():
                nxt[t, i, obs] = j = index_next.get(child, 0)
                if child in index_next:
                    # as PGI's reach: the discounted chance of visiting the node, which
                    # the executor needs to be positive to follow an edge without replanning
                    reach[t + 1, j] += reach[t, i] * model.discount * chances.get(obs, 0.0)
    return PolicyGraph(action, nxt, value, reach, False)
