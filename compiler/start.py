"""Sampling the initial belief of a task with start conditions: the product of the
priors, conditioned on them, by rejection. The first draw is the one a task without
start conditions makes (same random numbers, same states), so adding nothing changes
nothing; further draws take their own streams, so the same seed gives the same states.
"""

from __future__ import annotations

import numpy as np

from .errors import CheckError

# Draws of states before a start condition that none met is called unsatisfiable.
MAX_TRIED = 1_000_000
MIN_BATCH = 1024


def uniforms(seed: int, draw: int, n: int, width: int) -> np.ndarray:
    """The random numbers of the ``draw``-th batch (0: those of the plain prior)."""
    stream = np.random.PCG64(seed if draw == 0 else [seed, draw])
    return np.random.Generator(stream).random((n, width))


def conditioned_sample(n: int, seed: int, width: int, sample, holds, task) -> np.ndarray:
    """n states meeting the task's start conditions: ``sample(u)`` draws one state per
    row of uniforms, ``holds(states)`` says which meet them. The states of each batch
    are kept in order, batch after batch, until there are n."""
    first = sample(uniforms(seed, 0, n, width))
    if not task.start or n == 0:
        return first
    kept, got, tried, draw = [first[holds(first)]], 0, n, 0
    got = len(kept[0])
    while got < n:
        if tried >= MAX_TRIED and got == 0:
            raise CheckError(
                f"no initial state met the start condition in {tried:,} draws from the "
                "priors", task.start[0].span,
                "the condition may be impossible under the priors; ipu check proves it "
                "for tasks with few hidden configurations")
        draw += 1
        batch = sample(uniforms(seed, draw, max(MIN_BATCH, 2 * (n - got)), width))
        kept.append(batch[holds(batch)])
        got += len(kept[-1])
        tried += len(batch)
    return np.concatenate(kept)[:n]
