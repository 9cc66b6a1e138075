"""The baselines: no plan, a rule applied at every step (``ipu simulate`` runs them).
Each is one small solver; adding another is one class here and a registry line."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..graph import PolicyGraph
from .base import Budget, Solution, Solver


@dataclass
class BaselineSettings:
    seed: int = 0
    particles: int = 1000                   # greedy: the particles of its tracked belief


class Baseline(Solver):
    settings_type = BaselineSettings
    progress_kind = "none"
    kind = "baseline"

    def solve(self, model, settings, budget: Budget, progress=None) -> Solution:
        empty = PolicyGraph(np.zeros((1, 1), np.int32),
                            np.zeros((1, 1, model.n_obs), np.int32),
                            np.zeros((1, 1)), np.zeros((1, 1)))
        return Solution(empty, float("nan"), 0, True,
                        [f"the {self.name} baseline has no graph; ipu simulate runs it"])


class RandomBaseline(Baseline):
    name = "random"
    summary = "a uniformly random useful action at every step, as in the thesis"


class GreedyBaseline(Baseline):
    name = "greedy"
    summary = "the action of best expected immediate reward for the tracked belief"
