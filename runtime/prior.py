"""The prior's support: every initial state of positive probability, from a Model's
prior tables. The exact solvers, the flat model's builder and the particle sampler all
start from it."""

from __future__ import annotations

import itertools

import numpy as np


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
