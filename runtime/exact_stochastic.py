"""Exact finite-horizon planning for small tasks whose steps draw random numbers.

Noisy channels, unreliable or unavailable answers and random effects make a step's
outcome a distribution. The reference interpreter enumerates it exactly (a depth-first
walk over its choices, as `ipu export` does), once per state. A belief is then a
distribution over states, and the same memoised expectimax as for deterministic tasks
(runtime/exact.py) gives the optimum:

    V(b) = max over actions legal in every state of b of
           E[r | b, a] + gamma * sum_o P(o | b, a) V(b_o)

Every state carries the time step t, so with a horizon every path through the beliefs
ends; without one it need not, and the task is refused. The result is an
`ExactResult`, which `exact_graph` turns into a layered policy graph.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from .exact_result import ExactRefused, ExactResult, TooBig
from .prior import initial_support

MAX_BELIEFS = 1_000_000     # distinct beliefs over all time steps
MAX_STATES = 100_000        # distinct states whose outcomes are enumerated
_DIGITS = 12                # significant digits of the probabilities in a belief's key


def _belief(weights: dict) -> tuple[float, tuple, tuple]:
    """(mass, key, belief) of unnormalised state weights, both sorted (state bytes, p).

    Beliefs reached along different paths differ in the last bits, so they merge on
    the key's rounded probabilities; the belief keeps the exact ones, so that rounding
    errors do not add up from step to step (they would stop equal beliefs merging).
    """
    mass = sum(weights.values())
    belief = tuple(sorted((k, p / mass) for k, p in weights.items()))
    return mass, tuple((k, float(f"{p:.{_DIGITS}g}")) for k, p in belief), belief


class StochasticExactSolver:
    """Memoised expectimax over beliefs, each step's outcomes enumerated exactly."""

    def __init__(self, model, max_beliefs: int = MAX_BELIEFS, max_states: int = MAX_STATES,
                 time_limit: float | None = None):
        if model.horizon is None:
            raise ExactRefused(
                "the exact solver needs a horizon for a stochastic task; set one",
                "give the task a `horizon:` (for tasks/tiger.yaml: -p horizon=5), or plan "
                "with --solver pgi")
        from ipu.compiler.interpret import Interpreter
        self.m, self.interp = model, Interpreter(model.task)
        self.gamma = float(model.discount)
        self.max_beliefs, self.max_states = max_beliefs, max_states
        self.time_limit = time_limit
        self.deadline = None if time_limit is None else time.monotonic() + time_limit
        self.moves: dict = {}       # state bytes -> {legal action: (reward, {obs: {next: p}})}
        self.memo: dict = {}        # key -> (value, action, {obs: child key}, {obs: P}, key)

    def solve(self) -> ExactResult:
        support = initial_support(*self.m.prior_tables(), self.m.sample_initial(1, 0)[0],
                                  self.m.starts)
        _, root, belief = _belief({s.tobytes(): p for s, p in support})
        # Two frames per time step; Python 3.11 keeps them off the C stack.
        depth = 2 * min(self.m.horizon, self.max_beliefs) + 100
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, depth + limit))
        try:
            value = self.value(root, belief)
        finally:
            sys.setrecursionlimit(limit)
        return ExactResult(value, {k: (e[1], e[2]) for k, e in self.memo.items()}, root,
                           len(self.memo), {k: e[0] for k, e in self.memo.items()},
                           {k: e[3] for k, e in self.memo.items()})

    def value(self, key, belief) -> float:
        hit = self.memo.get(key)
        if hit is not None:
            return hit[0]
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise TooBig(f"the exact solver stopped at its time limit of "
                         f"{self.time_limit:g} s after {len(self.memo):,} beliefs", _SMALLER)
        if len(self.memo) >= self.max_beliefs:
            t = int(np.frombuffer(key[0][0], np.int32)[self.m.layout.t])
            raise TooBig(f"the exact solver stops at {self.max_beliefs:,} beliefs; this task "
                         f"has more (found at time step {t} of {self.m.horizon})", _SMALLER)
        per_state = [(self._moves_of(s), p) for s, p in belief]
        legal = set.intersection(*(set(moves) for moves, _ in per_state))
        best = (0.0, -1, {}, {})    # a belief where no action is legal everywhere is worth 0
        for a in sorted(legal):
            q, kids, chances = self._q(per_state, a)
            if best[1] < 0 or q > best[0] + 1e-12:
                best = (q, a, kids, chances)
        self.memo[key] = best + (key,)
        return best[0]

    def _q(self, per_state, a):
        """Q(b, a), and per observation the next belief's key and its probability."""
        q, by_obs = 0.0, {}
        for moves, p in per_state:
            r, outcomes = moves[a]
            q += p * r
            for obs, nexts in outcomes.items():
                acc = by_obs.setdefault(obs, {})
                for nxt, w in nexts.items():
                    acc[nxt] = acc.get(nxt, 0.0) + p * w
        kids, chances = {}, {}
        for obs, acc in by_obs.items():         # a plain loop: recursion stays in Python
            mass, key, belief = _belief(acc)
            q += self.gamma * mass * self.value(key, belief)
            kids[obs], chances[obs] = self.memo[key][4], mass   # one key object per belief
        return q, kids, chances

    def _moves_of(self, key: bytes) -> dict:
        hit = self.moves.get(key)
        if hit is None:
            if len(self.moves) >= self.max_states:
                raise TooBig(f"the exact solver stops at {self.max_states:,} distinct states "
                             "whose outcomes it enumerates; this task reaches more", _SMALLER)
            hit = self.moves[key] = self._enumerate([int(v) for v in
                                                     np.frombuffer(key, np.int32)])
        return hit

    def _enumerate(self, s: list[int]) -> dict:
        """Per legal action: expected reward and, per observation, the running next
        states with their probabilities (terminal ones end the belief's future)."""
        from ipu.compiler.evaluate import EvalError
        from ipu.compiler.export import outcomes
        moves = {}
        for a in range(self.m.n_actions):
            try:
                if not self.interp.legal(s, a):
                    continue
                results = list(outcomes(self.interp, s, a))
            except EvalError as err:
                raise self._fault(s, a, err) from None
            self._check_total(s, a, sum(p for _, p in results))
            reward, by_obs = 0.0, {}
            for res, p in results:
                reward += p * res.reward
                if res.status == 0:
                    nxt = np.asarray(res.state, np.int32).tobytes()
                    acc = by_obs.setdefault(res.obs, {})
                    acc[nxt] = acc.get(nxt, 0.0) + p
            moves[a] = (reward, by_obs)
        return moves

    def _check_total(self, s, a, total: float) -> None:
        if abs(total - 1.0) > 1e-9:
            from ipu.compiler.errors import GroundingError
            action = self.m.task.ground_actions[a]
            raise GroundingError(f"the outcomes of {action.name} in state "
                                 f"{self.m.describe_state(s)} have total probability "
                                 f"{total:g}", self.m.task.actions[action.schema].span,
                                 "the probabilities of a `one of` or a distribution must sum "
                                 "to 1")

    def _fault(self, s, a, err):
        from ipu.compiler.errors import GroundingError
        return GroundingError(f"{self.m.describe_action(a)} in reachable state "
                              f"{self.m.describe_state(s)}: {err.message}", err.span, err.hint)


_SMALLER = ("make the task smaller (a shorter horizon, fewer objects or values), or plan "
            "with --solver pgi")
