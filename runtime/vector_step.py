"""Many episodes of one task stepped at once, each restarting on the step after it
ends: the compiled loop under ipu.gym's vector environment.

Every environment i holds a true state (a row of ``states``). One call of
``step_envs`` advances all of them: an environment whose episode ended on the previous
call starts again from the next unused row of ``pool`` (initial states the model's own
sampler drew, conditioned on the start conditions; the caller keeps the pool full
enough for every environment to restart at once) and ignores its action; the others
take their action, or end their episode with ``illegal_reward`` when the action is not
legal. Then, when masks are asked for, the legal mask of every environment is
written, all False for an episode that has just ended (it restarts next time whatever
the action).

The random numbers of environment i's k-th step are ``rng.uniform(seed, i, k, j)``, a
pure function of those coordinates, so a run is reproducible from its seed whatever the
thread schedule. The task's kernels are called through its kernel table
(runtime/kernel_table.py), so the loop is compiled once for every task and cached.

The loop runs on one core: a step of an environment costs well under a microsecond to
a few (the legal mask dominates), and on a machine whose cores are busy (a learner
beside the environment, other jobs) numba's threads spent more waiting for each other
than they saved (ten times slower on two shared cores).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ipu.runtime.kernel_table import legal, step
from ipu.runtime.rng import uniform

RUNNING, GOAL, RISK, HORIZON = 0, 1, 2, 3


@njit(cache=True)
def pool_rows(ended, pool_next):
    """The pool row each restarting environment takes (-1: it does not restart), rows
    handed out in environment order from ``pool_next``, and the next unused row."""
    rows = np.full(ended.shape[0], -1, np.int64)
    row = pool_next
    for i in range(ended.shape[0]):
        if ended[i]:
            rows[i] = row
            row += 1
    return rows, row


@njit(cache=True, inline="always")
def _fill_mask(kernels, s, mask_row):
    for a in range(mask_row.shape[0]):
        mask_row[a] = legal(kernels, s, a)


@njit(cache=True)
def step_envs(kernels, states, actions, ended, with_masks, old_mask, pool, rows, seed,
              draws, steps, limit, n_uniforms, illegal_reward, nothing,
              obs, reward, terminated, truncated, illegal, mask, faults):
    """Advance every environment by one step (see the module's docstring). Outputs:
    ``obs``, ``reward``, ``terminated``, ``truncated``, ``illegal`` (the action was not
    legal), ``mask`` (the new legal masks) and ``faults`` (a model fault's negative
    status, else 0); ``ended``, ``states``, ``draws`` and ``steps`` are updated in
    place. With ``with_masks``, ``old_mask`` is the mask the previous call returned
    (the legality of each action, without asking the kernels again) and ``mask`` gets
    the new ones; without, the masks are empty arrays and only the action taken is
    checked."""
    n, width = states.shape
    u, out = np.empty(max(n_uniforms, 1)), np.empty(width, np.int32)
    for i in range(n):
        s = states[i]
        if ended[i]:                       # the episode ended last step: start anew
            s[:] = pool[rows[i]]
            steps[i] = 0
            ended[i] = False
            obs[i] = nothing
            if with_masks:
                _fill_mask(kernels, s, mask[i])
            continue
        a = actions[i]
        allowed = old_mask[i, a] if with_masks else legal(kernels, s, a)
        if not allowed:
            # the model says nothing of an illegal action: the episode ends there,
            # the state as it was
            obs[i], reward[i], terminated[i], illegal[i] = nothing, illegal_reward, True, True
            ended[i] = True
            continue
        for j in range(u.shape[0]):
            u[j] = uniform(seed, i, draws[i], j)
        draws[i] += 1
        o, r, status = step(kernels, s, a, out, u)
        if status < 0:
            faults[i] = status
            ended[i] = True
            continue
        s[:] = out
        steps[i] += 1
        obs[i], reward[i] = o, r
        terminated[i] = status == GOAL or status == RISK
        truncated[i] = status == HORIZON or (status == RUNNING and steps[i] >= limit)
        ended[i] = terminated[i] or truncated[i]
        if with_masks and not ended[i]:
            _fill_mask(kernels, s, mask[i])


@njit(cache=True)
def legal_masks(kernels, states, mask):
    """The legal mask of every state (all False in a state that is not running)."""
    for i in range(states.shape[0]):
        _fill_mask(kernels, states[i], mask[i])
