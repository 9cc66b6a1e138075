"""Belief tracking during execution: a weighted particle set updated by what is seen.

Each step moves every particle with the Model's ``step`` and weights it by
``obs_likelihood`` of the observation actually seen (a bootstrap particle filter; for a
deterministic task whose prior was enumerated, the exact belief). When no particle
explains an observation, the belief is rebuilt by drawing fresh particles from the
initial belief and replaying the whole history; only when that fails too is the
history declared impossible under the model.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .particles import initial_particles, merge_identical
from .planner import planner_for


class ImpossibleHistory(RuntimeError):
    """No state of the model explains the actions and observations so far."""


class ParticleBelief:
    def __init__(self, model, n: int, seed: int):
        self.model, self.n, self.seed = model, n, seed
        self.states, self.weights = initial_particles(model, n, seed)
        self.history: list[tuple[int, int]] = []
        self.rebuilds = 0
        self._passes = planner_for(model)

    # ------------------------------------------------------------ updating

    def update(self, action: int, obs: int) -> bool:
        """Condition on (action, obs). Returns False when the observation was a surprise:
        no particle predicted it, so the belief had to be rebuilt from the history."""
        depth = len(self.history)
        self.history.append((int(action), int(obs)))
        after, w = self._advance(self.states, self.weights, action, obs, depth)
        if w.sum() > 0:
            self.states, self.weights = after, w / w.sum()
            self._resample_if_degenerate()
            return True
        self._rebuild()
        return False

    def _advance(self, states, weights, action, obs, depth):
        after, w, fault = self._passes.filter_step(
            states, weights, int(action), int(obs), self._stream(), depth,
            self.model.n_uniforms)
        if fault < 0:
            from ipu.compiler.model import ModelFault
            raise ModelFault(self.model.fault(fault), int(fault))
        return after, w

    def _stream(self) -> int:
        return self.seed * 7_919 + self.rebuilds

    def _rebuild(self, rounds: int = 20) -> None:
        """Fresh particles from the initial belief, replayed through the history."""
        for _ in range(rounds):
            self.rebuilds += 1
            S = self.model.sample_initial(self.n, self._stream())
            W = np.full(self.n, 1.0 / self.n)
            for depth, (a, o) in enumerate(self.history):
                S, W = self._advance(S, W, a, o, depth)
                if W.sum() <= 0:
                    break
            if W.sum() > 0:
                self.states, self.weights = S, W / W.sum()
                self._resample_if_degenerate()
                return
        steps = ", ".join(f"{self.model.describe_action(a)} → {self.model.describe_obs(o)}"
                          for a, o in self.history[-3:])
        raise ImpossibleHistory(
            f"no state of the model explains what was seen ({len(self.history)} steps; "
            f"last: {steps}); {rounds * self.n:,} fresh particles tried")

    def _resample_if_degenerate(self) -> None:
        """Systematic resampling when the effective sample size drops below half the
        particles (never for an enumerated deterministic belief: it stays exact)."""
        if self.model.n_uniforms == 0:
            self._merge_duplicates()
            return
        w = self.weights
        if 1.0 / float(np.sum(w * w)) >= 0.5 * self.n:
            return
        rng = np.random.default_rng([self.seed, len(self.history), self.rebuilds])
        picks = np.searchsorted(np.cumsum(w), (rng.random() + np.arange(self.n)) / self.n)
        picks = np.minimum(picks, len(w) - 1)
        self.states = np.ascontiguousarray(self.states[picks])
        self.weights = np.full(self.n, 1.0 / self.n)

    def _merge_duplicates(self) -> None:
        keep = self.weights > 0
        self.states, self.weights = merge_identical(self.states[keep], self.weights[keep])

    # ------------------------------------------------------------ reading

    def legal(self, action: int) -> bool:
        """Is the action legal in every state the belief holds possible?"""
        return bool(self._passes._legal_all(self.states[self.weights > 0], int(action)))

    def particles(self):
        return self.states[self.weights > 0], self.weights[self.weights > 0]

    def marginals(self, slots=None) -> dict:
        """Slot name -> {value: probability} for the hidden slots (or those given)."""
        slots = self.model.hidden_slots if slots is None else slots
        names = self.model.layout.names
        out = {}
        for slot in slots:
            dist = defaultdict(float)
            for v, w in zip(self.states[:, slot], self.weights):
                if w > 0:
                    dist[int(v)] += float(w)
            out[names[slot]] = {v: round(p, 12) for v, p in sorted(dist.items())}
        return out
