"""The exact solver's search compiled: memoised expectimax over the beliefs of a task
that is deterministic given its hidden values, called through the task's kernel table.

runtime/exact.py's ``ExactSolver`` is the readable reference (any Model, also the
interpreter's); this is the same recursion in numba for compiled models, tens of times
faster, so that the exact optimum is a practical planner for small tasks and a
reference for PGI one size further. A belief is a set of the prior's initial states
(their ids, in increasing order) with the states they have reached: in a deterministic
task every particle moves one way, so that is all a belief is. It is memoised under a
128-bit hash of (ids, states); the value of a belief is the value of its states with
their prior weights renormalised.

Like runtime/passes.py these functions take the task's kernel table and are compiled
once for all tasks (``runtime/planner.py`` compiles them at install).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kernel_table import legal, step

RUNNING = 0
ABORTED = -1                  # more beliefs than allowed: the search stopped
FAULT = -2                    # a kernel reported a model fault (its status returned)
TOO_DEEP = -3                 # a belief deeper than max_depth steps from the start


@njit(cache=True)
def _mix(x):
    """splitmix64's finaliser: every input bit reaches every output bit."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True)
def _absorb(h, v, salt):
    return _mix(h ^ (np.uint64(np.uint32(v)) + salt))


@njit(cache=True)
def belief_key(states, ids, wbits, free, members, cls_start):
    """The memo key of the belief of ``states`` (row i weighs ``wbits[ids[i]]``, the bits
    of its prior weight):
    two 64-bit hashes of the multiset of (state, weight), each state read with the
    interchangeable objects of every class put in one order. The order sorts a class's
    members by a hash of their values over the whole belief, so beliefs that differ by
    a swap of interchangeable objects mostly share a key; ties are broken by object
    index, which may leave two such beliefs apart (the search is slower, not wrong)."""
    k = ids.shape[0]
    n_members = members.shape[0]
    sig = np.zeros(n_members, np.uint64)
    for m in range(n_members):
        for i in range(k):
            h = np.uint64(0x51AF)
            for slot in members[m]:
                if slot >= 0:
                    h = _absorb(h, states[i, slot], np.uint64(0x9E3779B97F4A7C15))
            sig[m] += _mix(h ^ wbits[ids[i]])
    order = np.arange(n_members)
    for c in range(cls_start.shape[0] - 1):
        for x in range(cls_start[c] + 1, cls_start[c + 1]):        # insertion sort
            y = x
            while y > cls_start[c] and sig[order[y - 1]] > sig[order[y]]:
                order[y - 1], order[y] = order[y], order[y - 1]
                y -= 1
    key1, key2 = np.uint64(k), np.uint64(k) * np.uint64(0x2545F4914F6CDD1D)
    salt1, salt2 = np.uint64(0x632BE59BD9B4E019), np.uint64(0x8CB92BA72F3D8DD7)
    for i in range(k):
        s = states[i]
        h1, h2 = np.uint64(1), np.uint64(2)
        for slot in free:
            h1, h2 = _absorb(h1, s[slot], salt1), _absorb(h2, s[slot], salt2)
        for j in range(n_members):
            for slot in members[order[j]]:
                if slot >= 0:
                    h1, h2 = _absorb(h1, s[slot], salt1), _absorb(h2, s[slot], salt2)
        key1 += _mix(h1 ^ wbits[ids[i]])
        key2 += _mix(h2 ^ (wbits[ids[i]] * np.uint64(0xFF51AFD7ED558CCD)))
    return (np.int64(key1), np.int64(key2))


@njit(cache=True)
def _legal_everywhere(kernels, states, k, a):
    for i in range(k):
        if not legal(kernels, states[i], a):
            return False
    return True


@njit(cache=True)
def solve(kernels, states, w0, gamma, n_actions, limit, max_depth, memo, free, members,
          cls_start):
    """The optimal value of the belief of all ``states`` (weights ``w0``), filling
    ``memo`` (a belief's key -> (value, action)); returns (value, status, fault).
    ``free``, ``members`` and ``cls_start`` say how states are read for the key
    (belief_key): the slots outside any class, each member's slots, and where each
    class of interchangeable objects starts in ``members``.

    V(b) = max over the actions legal in every state of b of
    sum_o P(o | b, a) (r + gamma V(b_o)), searched depth first. numba cannot cache a
    recursive function, so the recursion is a loop over frames, one per depth; frame d
    holds its belief (the first n[d] rows of ids/beliefs), the action being tried,
    where the grouping of its outcomes by observation has got to, and sums so far."""
    P, S = states.shape
    D = max_depth + 1
    ids = np.empty((D, P), np.int64)
    beliefs = np.empty((D, P, S), np.int32)
    outs = np.empty((D, P, S), np.int32)
    obs = np.empty((D, P), np.int64)
    running = np.zeros((D, P), np.bool_)
    order = np.empty((D, P), np.int64)
    n = np.zeros(D, np.int64)
    mass = np.zeros(D)
    action = np.zeros(D, np.int64)
    group = np.zeros(D, np.int64)          # the next outcome of order[d] to group
    q = np.zeros(D)
    best = np.zeros(D)
    best_a = np.zeros(D, np.int64)
    pending = np.zeros(D)                  # P(o | b, a) of the child being searched
    keys = np.empty((D, 2), np.int64)
    u = np.zeros(1)
    wbits = w0.view(np.uint64)

    for i in range(P):
        ids[0, i] = i
    beliefs[0] = states
    n[0], mass[0] = P, w0.sum()
    d = 0
    entering = True
    returned = 0.0
    while True:
        if entering:
            k = belief_key(beliefs[d, :n[d]], ids[d, :n[d]], wbits, free, members, cls_start)
            if k in memo:
                returned = memo[k][0]
                entering = False
                d -= 1
                if d < 0:
                    return returned, RUNNING, 0
                q[d] += gamma * pending[d] * returned
                continue
            if len(memo) >= limit:
                return 0.0, ABORTED, 0
            keys[d, 0], keys[d, 1] = k
            best[d], best_a[d], action[d] = 0.0, -1, -1
            group[d] = n[d]                 # no action under way: take the next one
        entering = False
        k_d = n[d]
        if group[d] >= k_d:
            # the action under way (if any) is fully valued: keep the better one
            if action[d] >= 0 and (best_a[d] < 0 or q[d] > best[d] + 1e-12):
                best[d], best_a[d] = q[d], action[d]
            a = action[d] + 1
            while a < n_actions and not _legal_everywhere(kernels, beliefs[d], k_d, a):
                a += 1
            if a == n_actions:
                memo[(keys[d, 0], keys[d, 1])] = (best[d], np.float64(best_a[d]))
                returned = best[d]
                d -= 1
                if d < 0:
                    return returned, RUNNING, 0
                q[d] += gamma * pending[d] * returned
                continue
            action[d] = a
            total = 0.0
            for i in range(k_d):
                o, r, status = step(kernels, beliefs[d, i], a, outs[d, i], u)
                if status < 0:
                    return 0.0, FAULT, status
                total += w0[ids[d, i]] * r
                obs[d, i] = o
                running[d, i] = status == RUNNING
            q[d] = total / mass[d]
            order[d, :k_d] = np.argsort(obs[d, :k_d], kind="mergesort")  # ids stay sorted
            group[d] = 0
        # the next group of outcomes with one observation that goes on: a child
        start = group[d]
        found = False
        while start < k_d and not found:
            o = obs[d, order[d, start]]
            end = start
            m = 0
            while end < k_d and obs[d, order[d, end]] == o:
                m += running[d, order[d, end]]
                end += 1
            if m > 0:
                found = True
                if d + 1 >= D:
                    return 0.0, TOO_DEEP, 0
                c = 0
                child_mass = 0.0
                for j in range(start, end):
                    i = order[d, j]
                    if running[d, i]:
                        ids[d + 1, c] = ids[d, i]
                        beliefs[d + 1, c] = outs[d, i]
                        child_mass += w0[ids[d, i]]
                        c += 1
                n[d + 1], mass[d + 1] = c, child_mass
                pending[d] = child_mass / mass[d]
            start = end
        group[d] = start
        if found:
            d += 1
            entering = True
