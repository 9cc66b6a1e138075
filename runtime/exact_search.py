"""The exact solver's search compiled: memoised expectimax over the beliefs of a task
that is deterministic given its hidden values, called through the task's kernel table.

runtime/exact.py's ``ExactSolver`` is the readable reference (any Model, also the
interpreter's); this is the same recursion in numba for compiled models, tens of times
faster, so that the exact optimum is a practical planner for small tasks and a
reference for PGI several sizes further. A belief is a set of the prior's initial
states (their ids, in increasing order) with the states they have reached: in a
deterministic task every particle moves one way, so that is all a belief is; its value
is that of its states with their prior weights renormalised. It is memoised under a
128-bit hash of the multiset of (state, prior weight), each state read with the
members of every class of interchangeable objects (compiler/symmetry.py) in an order
of their own, so that beliefs differing by a swap of such objects mostly share one
entry (``belief_key``).

Like runtime/passes.py these functions take the task's kernel table and are compiled
once for all tasks (``runtime/precompile.py`` compiles them at install).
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
def _signatures(states, ids, wbits, members):
    """Per member object, a hash of the multiset of (its values, weight) over the belief:
    equal for two members that a swap leaving the belief alone exchanges."""
    sig = np.zeros(members.shape[0], np.uint64)
    for m in range(members.shape[0]):
        for i in range(ids.shape[0]):
            h = np.uint64(0x51AF)
            for slot in members[m]:
                if slot >= 0:
                    h = _absorb(h, states[i, slot], np.uint64(0x9E3779B97F4A7C15))
            sig[m] += _mix(h ^ wbits[ids[i]])
    return sig


@njit(cache=True)
def _plain_hash(states, ids, wbits, slot_of):
    """Two hashes of the multiset of (state, weight), slot j of a state read from slot
    ``slot_of[j]`` (a swap of two objects, or none)."""
    h_sum1, h_sum2 = np.uint64(0), np.uint64(0)
    for i in range(ids.shape[0]):
        h1, h2 = np.uint64(3), np.uint64(4)
        for j in range(slot_of.shape[0]):
            v = states[i, slot_of[j]]
            h1 = _absorb(h1, v, np.uint64(0x632BE59BD9B4E019))
            h2 = _absorb(h2, v, np.uint64(0x8CB92BA72F3D8DD7))
        h_sum1 += _mix(h1 ^ wbits[ids[i]])
        h_sum2 += _mix(h2 ^ (wbits[ids[i]] * np.uint64(0xFF51AFD7ED558CCD)))
    return h_sum1, h_sum2


@njit(cache=True)
def representatives(states, ids, wbits, members, cls_start, sig, rep):
    """rep[m]: the first member of m's class whose swap with m leaves the belief as it
    is (m itself when none does). Taking an action on m is then worth what taking it on
    rep[m] is, and the search values only one of them. ``sig``: the belief's
    _signatures (two members with different ones cannot be swapped)."""
    n_members = members.shape[0]
    if n_members == 0:
        return
    identity = np.arange(states.shape[1])
    plain = (np.uint64(0), np.uint64(0))
    have_plain = False
    for c in range(cls_start.shape[0] - 1):
        for m in range(cls_start[c], cls_start[c + 1]):
            rep[m] = m
            for r in range(cls_start[c], m):
                if rep[r] != r or sig[r] != sig[m]:
                    continue
                if not have_plain:
                    plain = _plain_hash(states, ids, wbits, identity)
                    have_plain = True
                swapped = identity.copy()
                for j in range(members.shape[1]):
                    a, b = members[r, j], members[m, j]
                    if a >= 0:
                        swapped[a], swapped[b] = b, a
                if _plain_hash(states, ids, wbits, swapped) == plain:
                    rep[m] = r
                    break


@njit(cache=True)
def belief_key(states, ids, wbits, free, members, cls_start, sig):
    """The memo key of the belief of ``states`` (row i weighs ``wbits[ids[i]]``, the bits
    of its prior weight):
    two 64-bit hashes of the multiset of (state, weight), each state read with the
    interchangeable objects of every class put in one order. The order sorts a class's
    members by a hash of their values over the whole belief (``sig``, from
    _signatures), so beliefs that differ by
    a swap of interchangeable objects mostly share a key; ties are broken by object
    index, which may leave two such beliefs apart (the search is slower, not wrong)."""
    k = ids.shape[0]
    n_members = members.shape[0]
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
def _mirrored(a, act_member, swap_to, rep):
    """Action a is worth the same action on an earlier, interchangeable member."""
    m = act_member[a]
    return m >= 0 and rep[m] != m and swap_to[a, rep[m]] >= 0


@njit(cache=True)
def _legal_everywhere(kernels, states, k, a):
    for i in range(k):
        if not legal(kernels, states[i], a):
            return False
    return True


@njit(cache=True)
def solve(kernels, states, w0, gamma, n_actions, limit, max_depth, memo, free, members,
          cls_start, act_member, swap_to):
    """The optimal value of the belief of all ``states`` (weights ``w0``), filling
    ``memo`` (a belief's key -> (value, action)); returns (value, status, fault).
    ``free``, ``members`` and ``cls_start`` say how states are read for the key
    (belief_key): the slots outside any class, each member's slots, and where each
    class of interchangeable objects starts in ``members``. ``act_member[a]`` is the
    member action a takes as its one class-member argument (-1: none or several) and
    ``swap_to[a, m]`` the same action on member m (-1: there is none): an action on a
    member whose swap with an earlier one leaves the belief alone is not searched.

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
    rep = np.empty((D, members.shape[0]), np.int64)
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
            # the members' signatures order the key and, on a miss, find the mirrors
            sig = _signatures(beliefs[d, :n[d]], ids[d, :n[d]], wbits, members)
            k = belief_key(beliefs[d, :n[d]], ids[d, :n[d]], wbits, free, members, cls_start,
                           sig)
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
            representatives(beliefs[d, :n[d]], ids[d, :n[d]], wbits, members, cls_start, sig,
                            rep[d])
            best[d], best_a[d], action[d] = 0.0, -1, -1
            group[d] = n[d]                 # no action under way: take the next one
        entering = False
        k_d = n[d]
        if group[d] >= k_d:
            # the action under way (if any) is fully valued: keep the better one
            if action[d] >= 0 and (best_a[d] < 0 or q[d] > best[d] + 1e-12):
                best[d], best_a[d] = q[d], action[d]
            a = action[d] + 1
            while a < n_actions and (_mirrored(a, act_member, swap_to, rep[d]) or
                                     not _legal_everywhere(kernels, beliefs[d], k_d, a)):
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
