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
pure function of those coordinates, so a run is reproducible from its seed.

The task's kernels (``step``, ``legal``, ``legal_all`` of its compiled module) are
arguments, so numba compiles the loop for each task's own kernels and inlines them:
the planning passes' address table (runtime/kernel_table.py) would compile once for all
tasks, but a call through it costs a hundred nanoseconds or more, several times a
whole step of a small task, and this loop is all steps. The price is one compilation
per task and process, at the first reset. (Not cached: numba keys its cache on the
argument types, and a function argument's type is that one function object, new in
every process.) A reset is a step in which every environment restarts.

A legal mask is a pure function of the state, and in a task with many actions and
costly preconditions (box stacking's) it costs far more than the step itself, while
episodes keep meeting the same states: masks are memoised by state in a table of
fixed size (``new_memo``), filled until half full. A look-up is a hash and a probe
into a table that leaves the core's caches, a hundred nanoseconds or more, which is
more than a cheap mask costs (tiger's three actions): ``MemoTrial`` times steps with
the memo and without, and keeps the faster (the masks are the same either way).

The loop runs on one core: a step of an environment costs well under a microsecond to
a few (the legal mask dominates), and on a machine whose cores are busy (a learner
beside the environment, other jobs) numba's threads spent more waiting for each other
than they saved (ten times slower on two shared cores).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numba import njit

from ipu.runtime.rng import splitmix, uniform

RUNNING, GOAL, RISK, HORIZON = 0, 1, 2, 3
# The most a memo of legal masks takes: small enough to stay in a core's cache, where a
# look-up costs less than a mask of a few actions (one of megabytes cost more, in misses).
MEMO_BYTES = 1 << 19


def new_memo(state_size: int, n_actions: int, max_bytes: int = MEMO_BYTES):
    """An empty memo of legal masks: (states, masks, used, filled: rows in use), its
    rows a power of two that fits in ``max_bytes``."""
    rows = 1 << 14
    while rows > 16 and rows * (4 * state_size + n_actions + 1) > max_bytes:
        rows //= 2
    return (np.zeros((rows, state_size), np.int32), np.zeros((rows, n_actions), np.bool_),
            np.zeros(rows, np.bool_), np.zeros(1, np.int64))


class MemoTrial:
    """Whether the next step should use the memo of masks: the first ``warm`` steps do
    (filling it), the next ``trial`` steps do and the ``trial`` after them don't, each
    timed; from then on, whichever had the smaller median time."""

    def __init__(self, warm: int = 8, trial: int = 8):
        self.warm, self.trial = warm, trial
        self.steps, self.times = 0, ([], [])     # seconds with the memo, without
        self.choice: bool | None = None

    def use(self) -> bool:
        if self.choice is not None:
            return self.choice
        return self.steps < self.warm + self.trial

    def timed(self, run) -> None:
        """Run one step (``run(use_memo)``), timing it while the trial lasts."""
        use = self.use()
        if self.choice is not None:
            run(use)
            return
        start = time.perf_counter()
        run(use)
        if self.steps >= self.warm:
            self.times[0 if use else 1].append(time.perf_counter() - start)
        self.steps += 1
        if self.steps == self.warm + 2 * self.trial:
            with_memo, without = (statistics.median(ts) for ts in self.times)
            self.choice = with_memo < without


@njit(cache=True, inline="always")
def _copy(target, source):
    # a loop: numba compiles ``target[:] = source`` to something far slower
    for k in range(target.shape[0]):
        target[k] = source[k]


@njit(cache=True, inline="always")
def _same(a, b):
    for k in range(a.shape[0]):
        if a[k] != b[k]:
            return False
    return True


@njit(cache=True, inline="always")
def _memo_row(memo_states, memo_used, s):
    """The memo row that holds s, else the free row where it belongs (linear probing;
    the memo is never more than half full, so there is one)."""
    h = np.uint64(0)
    for k in range(s.shape[0]):
        h = splitmix(h ^ np.uint64(np.int64(s[k]) & 0xFFFFFFFF))
    last = memo_used.shape[0] - 1
    row = np.int64(h >> np.uint64(33)) & last        # a signed index: numba's fast path
    while memo_used[row] and not _same(memo_states[row], s):
        row = (row + 1) & last
    return row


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


@njit(inline="always")
def _fill_mask(legal_all, s, mask_row, memo, use_memo):
    """The legal mask of s into mask_row; a fault code (negative) or 0."""
    if use_memo:
        return _remembered_mask(legal_all, s, mask_row, memo[0], memo[1], memo[2], memo[3])
    return legal_all(s, mask_row)


@njit
def _remembered_mask(legal_all, s, mask_row, memo_states, memo_masks, memo_used, filled):
    # not inlined: inlined, the memo's code slowed the loop even where it was not used
    row = _memo_row(memo_states, memo_used, s)
    if memo_used[row]:
        _copy(mask_row, memo_masks[row])
        return 0
    code = legal_all(s, mask_row)
    if code == 0 and 2 * (filled[0] + 1) <= memo_used.shape[0]:
        _copy(memo_states[row], s)
        _copy(memo_masks[row], mask_row)
        memo_used[row] = True
        filled[0] += 1
    return code


@njit
def step_envs(step, legal, legal_all, states, actions, ended, with_masks, old_mask, memo,
              use_memo, pool, rows, seed, draws, steps, limit, n_uniforms, illegal_reward,
              nothing, obs, reward, terminated, truncated, illegal, mask, faults):
    """Advance every environment by one step (see the module's docstring). Outputs:
    ``obs``, ``reward``, ``terminated``, ``truncated``, ``illegal`` (the action was not
    legal), ``mask`` (the new legal masks) and ``faults`` (a model fault's negative
    status, else 0); ``ended``, ``states``, ``draws`` and ``steps`` are updated in
    place. With ``with_masks``, ``old_mask`` is the mask the previous call returned
    (the legality of each action, without asking the kernels again) and ``mask`` gets
    the new ones (through ``memo``, from ``new_memo``, when ``use_memo``); without, the
    masks are empty arrays and only the action taken is checked."""
    n, width = states.shape
    u, out = np.empty(max(n_uniforms, 1)), np.empty(width, np.int32)
    for i in range(n):
        s = states[i]
        if ended[i]:                       # the episode ended last step: start anew
            _copy(s, pool[rows[i]])
            steps[i] = 0
            ended[i] = False
            obs[i] = nothing
            if with_masks:
                faults[i] = _fill_mask(legal_all, s, mask[i], memo, use_memo)
            continue
        a = actions[i]
        allowed = old_mask[i, a] if with_masks else legal(s, a)
        if not allowed:
            # the model says nothing of an illegal action: the episode ends there,
            # the state as it was
            obs[i], reward[i], terminated[i], illegal[i] = nothing, illegal_reward, True, True
            ended[i] = True
            continue
        for j in range(u.shape[0]):
            u[j] = uniform(seed, i, draws[i], j)
        draws[i] += 1
        o, r, status = step(s, a, out, u)
        if status < 0:
            faults[i] = status
            ended[i] = True
            continue
        _copy(s, out)
        steps[i] += 1
        obs[i], reward[i] = o, r
        terminated[i] = status == GOAL or status == RISK
        truncated[i] = status == HORIZON or (status == RUNNING and steps[i] >= limit)
        ended[i] = terminated[i] or truncated[i]
        if with_masks and not ended[i]:
            faults[i] = _fill_mask(legal_all, s, mask[i], memo, use_memo)
