"""The initial belief a planner starts from, as weighted particles."""

from __future__ import annotations

import numpy as np

from .prior import initial_support, slot_choices


def support_size(model) -> int:
    """How many initial states the prior gives positive probability."""
    return int(np.prod([len(c) for c in slot_choices(*model.prior_tables())], dtype=object))


def initial_particles(model, n: int, seed: int, exact: bool = True):
    """(states int32[k, S], weights float64[k]) summing to 1.

    When the prior has at most ``n`` states, every one of them with its exact
    probability: planning then sees the true initial belief instead of a sample of it
    (with 1000 samples of 32 coin configurations, a policy fitted to the sample loses
    about 1% against the true prior; 1000 samples of a uniform prior over three values
    gave 0.302/0.330/0.368). A deterministic task needs each state once; a stochastic
    one gets ``n // k`` copies of each of the k states, sharing its probability, so that
    each copy meets its own random numbers (streams are per particle). Otherwise ``n``
    samples of weight 1/n.
    """
    size = support_size(model) if exact else n + 1
    if size <= n:
        support = initial_support(*model.prior_tables(), model.sample_initial(1, seed)[0],
                                  model.starts)
        states = np.array([s for s, _ in support], np.int32)
        weights = np.array([p for _, p in support])
        weights = weights / weights.sum()
        if model.n_uniforms == 0:
            return states, weights
        copies = n // len(support)
        return (np.ascontiguousarray(np.repeat(states, copies, axis=0)),
                np.repeat(weights / copies, copies))
    return model.sample_initial(n, seed), np.full(n, 1.0 / n)


def merge_identical(S, W):
    """Identical states as one particle carrying their summed weight (exact for a
    deterministic model: equal states have equal futures)."""
    unique, inverse = np.unique(S, axis=0, return_inverse=True)
    merged = np.zeros(unique.shape[0])
    np.add.at(merged, inverse.reshape(-1), W)
    return np.ascontiguousarray(unique, dtype=np.int32), merged
