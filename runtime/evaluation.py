"""The value a plan reports: one its policy can earn.

PGI's own figure is measured on the particles and random numbers the search fitted the
graph to, so on a stochastic task it is biased upward (a policy fitted to noise looks
better on that noise). The reported value is instead the final graph's value computed
exactly (the flat model's evaluation, or every initial state of a deterministic task
with its probability), or its mean over fresh episodes with fresh random numbers, with
the standard error of that mean. The fitted figure stays a labelled diagnostic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .particles import initial_particles, support_size
from .bound_passes import passes_for
from .simulate import oracle_mask, raise_faults

FRESH_SEED = 7_777_777           # apart from planning's and simulate's default streams


@dataclass(frozen=True)
class PlanValue:
    value: float
    stderr: float                # 0 when exact
    method: str                  # "exact" | "fresh episodes"
    episodes: int                # fresh episodes (0 when exact)
    constraint_rate: float       # share of episodes (or probability) meeting every constraint
    fitted: float                # what the search itself measured

    def as_dict(self) -> dict:
        return {"value": self.value, "stderr": self.stderr, "method": self.method,
                "episodes": self.episodes, "constraint_rate": self.constraint_rate,
                "fitted": self.fitted}


def plan_value(model, result, settings, episodes: int | None = None) -> PlanValue:
    """The honest value of ``result.graph`` (a runtime.pgi.PlanResult)."""
    if result.evaluation == "exact":               # the flat model's exact evaluation
        return PlanValue(result.value, 0.0, "exact", 0, float("nan"), result.value)
    if model.n_uniforms == 0 and support_size(model) <= settings.particles:
        S0, W0 = initial_particles(model, settings.particles, settings.seed)
        value, _, kept = _weighted_episodes(model, result.graph, S0, W0, settings.seed)
        return PlanValue(value, 0.0, "exact", 0, kept, result.value)
    n = episodes or max(2000, settings.particles)
    # Fresh random numbers; the initial states in their exact proportions where the
    # prior is small enough (stratified: no sampling error from the start), else sampled.
    S0, W0 = initial_particles(model, n, settings.seed + FRESH_SEED)
    value, stderr, kept = _weighted_episodes(model, result.graph, S0, W0,
                                             settings.seed + FRESH_SEED)
    return PlanValue(value, stderr, "fresh episodes", len(W0), kept, result.value)


def _weighted_episodes(model, graph, S0, W0, seed: int) -> tuple[float, float, float]:
    """Weighted mean discounted reward of one episode per particle, the standard error
    of that mean (as for independent draws: an upper bound for stratified copies), and
    the weighted share of episodes that kept every constraint."""
    limit = model.horizon or 1000
    disc, _, final, kept, _ = passes_for(model).episodes(
        np.ascontiguousarray(S0), graph.action, graph.next, graph.periodic,
        float(model.discount), seed, model.n_uniforms, oracle_mask(model), limit)
    raise_faults(model, final)
    W = np.asarray(W0) / np.sum(W0)
    mean = float(np.dot(W, disc))
    stderr = float(np.sqrt(np.sum(W * W * (disc - mean) ** 2)))
    return mean, stderr, min(1.0, float(np.dot(W, kept)))


def interval_text(v: PlanValue) -> str:
    if v.method == "exact":
        return f"{v.value:.4f} (exact)"
    return (f"{v.value:.4f} ± {1.96 * v.stderr:.4f} (95%, {v.episodes} fresh episodes; "
            f"standard error {v.stderr:.4f})")


