"""Random walks in numba, for `ipu test` to explore many states before hypothesis
searches and shrinks (runtime/property_search.py).

Walk w starts in S0[w], takes at each step a uniformly drawn legal action with the
random numbers ``rng.uniform(seed, w, step, j)``, and stops where no action is legal,
the task ends or after ``max_steps``. Every state is checked against every property
not yet decided; the walk that first decides one is recorded, so ``replay`` can give
its trace. Like the planning passes, the walker takes the task's kernels as tables of
addresses (runtime/kernel_table.py) and is compiled once for all tasks.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ipu.runtime.kernel_table import after_value, legal, property_value, step
from ipu.runtime.passes import _draw
from ipu.runtime.rng import uniform

KINDS = ("invariant", "never", "reachable", "after", "deterministic", "stochastic")
INVARIANT, NEVER, REACHABLE, AFTER = 0, 1, 2, 3      # the kinds a walk's states decide
ACTION_DRAW = 1_000_003               # the draw index that picks a walk's action


@njit(cache=True)
def _decide(props, s, pre, a, o, kinds, first, w):
    """Record walk w for the properties the state s (from pre by action a observing o;
    a = -1 for an initial state) decides first."""
    for k in range(kinds.shape[0]):
        if first[k] >= 0 or kinds[k] > AFTER:
            continue
        if kinds[k] == AFTER:
            broken = a >= 0 and not after_value(props, pre, a, s, o, k)
        else:
            broken = property_value(props, s, pre, k) != (kinds[k] == INVARIANT)
        if broken:
            first[k] = w


@njit(cache=True)
def _pick(kernels, s, options, seed, w, k):
    """A legal action drawn uniformly, or -1 when none is legal."""
    n = 0
    for a in range(options.shape[0]):
        if legal(kernels, s, a):
            options[n] = a
            n += 1
    if n == 0:
        return -1
    return options[min(int(uniform(seed, w, k, ACTION_DRAW) * n), n - 1)]


@njit(cache=True)
def _walk_step(kernels, s, out, options, u, seed, w, k):
    """Step k of walk w from s, the next state into ``out``: (action, observation,
    status); action -1 when no action is legal. The one place a walk's choices and
    random numbers are drawn, so that a replay is the walk."""
    a = _pick(kernels, s, options, seed, w, k)
    if a < 0:
        return np.int64(-1), np.int64(0), np.int64(0)
    _draw(u, seed, w, k)
    obs, _, status = step(kernels, s, a, out, u)
    return a, obs, status


@njit(cache=True)
def step_of_walk(kernels, s, n_actions, seed, w, k, n_u):
    """``_walk_step`` for Python: (action, observation, status, next state)."""
    out = np.empty_like(s)
    options = np.empty(n_actions, np.int64)
    u = np.empty(max(n_u, 1))
    a, obs, status = _walk_step(kernels, s, out, options, u, seed, w, k)
    return a, obs, status, out


@njit(cache=True)
def random_walks(kernels, props, S0, n_actions, kinds, max_steps, seed, n_u):
    """(first walk deciding each property or -1, states visited, walk of the first
    model fault or -1)."""
    first = np.full(kinds.shape[0], -1, np.int64)
    D = S0.shape[1]
    s, pre, out = np.empty(D, np.int32), np.empty(D, np.int32), np.empty(D, np.int32)
    options = np.empty(n_actions, np.int64)
    u = np.empty(max(n_u, 1))
    visited = 0
    for w in range(S0.shape[0]):
        s[:] = S0[w]
        pre[:] = s
        visited += 1
        _decide(props, s, pre, -1, -1, kinds, first, w)
        for k in range(max_steps):
            a, obs, status = _walk_step(kernels, s, out, options, u, seed, w, k)
            if a < 0:
                break
            if status < 0:
                return first, visited, w
            pre[:] = s
            s[:] = out
            visited += 1
            _decide(props, s, pre, a, obs, kinds, first, w)
            if status != 0:
                break
    return first, visited, -1


@njit(cache=True)
def replay(kernels, start, n_actions, max_steps, seed, w, n_u):
    """Walk w again: its actions, observations and states (a row per step)."""
    D = start.shape[0]
    actions = np.empty(max_steps, np.int64)
    observations = np.empty(max_steps, np.int64)
    states = np.empty((max_steps, D), np.int32)
    s, out = start.copy(), np.empty(D, np.int32)
    options = np.empty(n_actions, np.int64)
    u = np.empty(max(n_u, 1))
    n = 0
    for k in range(max_steps):
        a, obs, status = _walk_step(kernels, s, out, options, u, seed, w, k)
        if a < 0 or status < 0:
            break
        actions[n], observations[n] = a, obs
        states[n] = out
        s[:] = out
        n += 1
        if status != 0:
            break
    return actions[:n], observations[:n], states[:n]
