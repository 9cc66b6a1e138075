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

The search is branch and bound: an action's outcomes are bounded by their values were
the hidden values known (``full_information_value``, an exhaustive search over single
states, memoised apart, far smaller than the belief search: 42,184 states against
2,662,123 beliefs for box stacking's 10 boxes, of which the bounded search values
30,786), actions are tried best bound first and those whose bound cannot beat the
best value found are not searched. Every memoised value stays exact.

Like runtime/passes.py these functions take the task's kernel table and are compiled
once for all tasks (``runtime/precompile.py`` compiles them at install).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.typed import Dict

from .kernel_table import legal, step

RUNNING = 0
ABORTED = -1                  # more beliefs than allowed: the search stopped
FAULT = -2                    # a kernel reported a model fault (its status returned)
TOO_DEEP = -3                 # a belief deeper than max_depth steps from the start
KEY = types.UniTuple(types.int64, 2)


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
            for j in range(members.shape[1]):      # indexing, not views: no refcounts
                slot = members[m, j]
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
def _sort_each_class(order, sig, cls_start):
    """Sort ``order`` (member indices) by ``sig`` within each class's range, in place:
    an insertion sort, since classes hold a handful of members."""
    for c in range(cls_start.shape[0] - 1):
        for x in range(cls_start[c] + 1, cls_start[c + 1]):
            y = x
            while y > cls_start[c] and sig[order[y - 1]] > sig[order[y]]:
                order[y - 1], order[y] = order[y], order[y - 1]
                y -= 1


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
    _sort_each_class(order, sig, cls_start)
    key1, key2 = np.uint64(k), np.uint64(k) * np.uint64(0x2545F4914F6CDD1D)
    salt1, salt2 = np.uint64(0x632BE59BD9B4E019), np.uint64(0x8CB92BA72F3D8DD7)
    for i in range(k):
        h1, h2 = np.uint64(1), np.uint64(2)
        for f in range(free.shape[0]):
            v = states[i, free[f]]
            h1, h2 = _absorb(h1, v, salt1), _absorb(h2, v, salt2)
        for j in range(n_members):
            for t in range(members.shape[1]):
                slot = members[order[j], t]
                if slot >= 0:
                    v = states[i, slot]
                    h1, h2 = _absorb(h1, v, salt1), _absorb(h2, v, salt2)
        key1 += _mix(h1 ^ wbits[ids[i]])
        key2 += _mix(h2 ^ (wbits[ids[i]] * np.uint64(0xFF51AFD7ED558CCD)))
    return (np.int64(key1), np.int64(key2))


@njit(cache=True, inline="always")
def _mirrored(a, act_member, swap_to, rep):
    """Action a is worth the same action on an earlier, interchangeable member."""
    m = act_member[a]
    return m >= 0 and rep[m] != m and swap_to[a, rep[m]] >= 0


@njit(cache=True, inline="always")
def _legal_everywhere(kernels, states, k, a):
    for i in range(k):
        if not legal(kernels, states[i], a):
            return False
    return True


@njit(cache=True, inline="always")
def _state_key(state, free, members, cls_start, sig, order):
    """The key of one state modulo swaps (its weight left out: the full-information value
    does not depend on it): the state read with each class's members sorted by a hash
    of their values. Members with equal hashes have equal values, so this is a
    canonical form. ``sig`` and ``order`` are scratch, one entry per member."""
    n_members = members.shape[0]
    for m in range(n_members):
        h = np.uint64(0x51AF)
        for t in range(members.shape[1]):
            slot = members[m, t]
            if slot >= 0:
                h = _absorb(h, state[slot], np.uint64(0x9E3779B97F4A7C15))
        sig[m] = h
        order[m] = m
    _sort_each_class(order, sig, cls_start)
    salt1, salt2 = np.uint64(0x632BE59BD9B4E019), np.uint64(0x8CB92BA72F3D8DD7)
    h1, h2 = np.uint64(5), np.uint64(6)
    for f in range(free.shape[0]):
        v = state[free[f]]
        h1, h2 = _absorb(h1, v, salt1), _absorb(h2, v, salt2)
    for j in range(n_members):
        for t in range(members.shape[1]):
            slot = members[order[j], t]
            if slot >= 0:
                v = state[slot]
                h1, h2 = _absorb(h1, v, salt1), _absorb(h2, v, salt2)
    return (np.int64(_mix(h1)), np.int64(_mix(h2 ^ np.uint64(0xFF51AFD7ED558CCD))))


@njit(cache=True)
def full_information_value(kernels, state, gamma, n_actions, limit, max_depth, known,
                           free, members, cls_start, act_member, swap_to):
    """V*(state): the optimal value of ``state`` when its hidden values are known (a
    belief of that one state), filling ``known`` (its key modulo swaps -> value) with
    every state the search reaches; returns (value, status). An exhaustive depth-first
    search like ``solve``'s, simpler because a single state has one outcome per action."""
    S = state.shape[0]
    D = max_depth + 1
    rows = np.empty((D + 1, 1, S), np.int32)
    action = np.full(D, -1, np.int64)
    best = np.zeros(D)
    have = np.zeros(D, np.bool_)            # an action of frame d has been valued
    reward = np.zeros(D)                    # the reward of the step into frame d + 1
    keys = np.empty((D, 2), np.int64)
    rep = np.empty((D, members.shape[0]), np.int64)
    ids = np.zeros(1, np.int64)
    no_weight = np.zeros(1, np.uint64)
    sig = np.empty(members.shape[0], np.uint64)
    by_sig = np.empty(members.shape[0], np.int64)
    u = np.zeros(1)
    rows[0, 0] = state
    d = 0
    entering, value = True, 0.0
    while True:
        if entering:
            entering = False
            k = _state_key(rows[d, 0], free, members, cls_start, sig, by_sig)
            if k in known:
                value = known[k]
                d -= 1
                if d < 0:
                    return value, RUNNING
                q = reward[d] + gamma * value
                if not have[d] or q > best[d]:
                    best[d], have[d] = q, True
            elif len(known) >= limit:
                return 0.0, ABORTED
            else:
                keys[d, 0], keys[d, 1] = k
                sig_all = _signatures(rows[d], ids, no_weight, members)
                representatives(rows[d], ids, no_weight, members, cls_start, sig_all, rep[d])
                action[d], best[d], have[d] = -1, 0.0, False
        a = action[d] + 1
        while a < n_actions and (_mirrored(a, act_member, swap_to, rep[d]) or
                                 not legal(kernels, rows[d, 0], a)):
            a += 1
        if a == n_actions:
            value = best[d]
            known[(keys[d, 0], keys[d, 1])] = value
            d -= 1
            if d < 0:
                return value, RUNNING
            q = reward[d] + gamma * value
            if not have[d] or q > best[d]:
                best[d], have[d] = q, True
            continue
        action[d] = a
        o, r, status = step(kernels, rows[d, 0], a, rows[d + 1, 0], u)
        if status < 0:
            return 0.0, FAULT
        if status != RUNNING:
            if not have[d] or r > best[d]:
                best[d], have[d] = r, True
            continue
        if d + 1 >= D:
            return 0.0, TOO_DEEP
        reward[d] = r
        d += 1
        entering = True


@njit(cache=True, inline="always")
def _known_value(kernels, state, gamma, n_actions, limit, max_depth, known, free,
                 members, cls_start, act_member, swap_to, sig, by_sig):
    """V*(state) from ``known``, searched on a miss; +inf when that search cannot
    finish (too deep, too big, a fault on a branch the belief may never take): an
    infinite bound prunes nothing, so the belief search stays exact."""
    k = _state_key(state, free, members, cls_start, sig, by_sig)
    if k in known:
        return known[k]
    value, status = full_information_value(kernels, state, gamma, n_actions,
                                           limit, max_depth, known, free, members,
                                           cls_start, act_member, swap_to)
    return value if status == RUNNING else np.inf


@njit(cache=True, inline="always")
def _step_all(kernels, rows, ids, k, w0, a, outs, obs, running, u):
    """Action a in each of the first k states: outcomes, observations and whether each
    goes on; returns (the weighted reward summed, a fault's status or RUNNING)."""
    total = 0.0
    for i in range(k):
        o, r, status = step(kernels, rows[i], a, outs[i], u)
        if status < 0:
            return 0.0, status
        total += w0[ids[i]] * r
        obs[i] = o
        running[i] = status == RUNNING
    return total, RUNNING


@njit(cache=True, inline="always")
def _outcome_values(kernels, outs, ids, running, k, w0, gamma, n_actions, limit, max_depth,
                    known, free, members, cls_start, act_member, swap_to, fiv):
    """fiv[i] = V*(outcome i) (0 for a state whose trial ended); returns the sum of
    w_i fiv[i]. A state of weight 0 adds nothing, even an infinite bound."""
    total = 0.0
    sig = np.empty(members.shape[0], np.uint64)
    by_sig = np.empty(members.shape[0], np.int64)
    for i in range(k):
        fiv[i] = 0.0
        if running[i] and w0[ids[i]] > 0:
            fiv[i] = _known_value(kernels, outs[i], gamma, n_actions, limit, max_depth,
                                  known, free, members, cls_start, act_member, swap_to, sig,
                                  by_sig)
            total += w0[ids[i]] * fiv[i]
    return total


@njit(cache=True)
def _upper_q(kernels, rows, ids, k, w0, mass, a, gamma, n_actions, limit, max_depth, known,
             free, members, cls_start, act_member, swap_to, outs, obs, running, fiv, u):
    """An admissible bound on Q(b, a): sum_i w_i (r_i + gamma V*(s_i')) / mass, the value
    of acting with every hidden value revealed after a (revealing never hurts: the
    belief's value is convex). Returns (bound, status)."""
    rewards, status = _step_all(kernels, rows, ids, k, w0, a, outs, obs, running, u)
    if status < 0:
        return 0.0, status
    later = _outcome_values(kernels, outs, ids, running, k, w0, gamma, n_actions, limit,
                            max_depth, known, free, members, cls_start, act_member, swap_to,
                            fiv)
    return (rewards + gamma * later) / mass, RUNNING


@njit(cache=True)
def _legal_actions(kernels, rows, k, n_actions, act_member, swap_to, rep, ranked):
    """The actions to search at a belief without pruning, into ``ranked`` by index: those
    legal in all its states and not mirroring an earlier member's. Returns how many."""
    n = 0
    for a in range(n_actions):
        if not _mirrored(a, act_member, swap_to, rep) and _legal_everywhere(kernels, rows, k,
                                                                            a):
            ranked[n] = a
            n += 1
    return n


@njit(cache=True, inline="always")
def _exact_key(state):
    """Two hashes of a state as it is: a row of Q* values is not invariant under swaps
    (Q*(swapped s, a) is Q*(s, the swapped a)), so rows are keyed without them."""
    h1, h2 = np.uint64(7), np.uint64(8)
    for j in range(state.shape[0]):
        h1 = _absorb(h1, state[j], np.uint64(0x632BE59BD9B4E019))
        h2 = _absorb(h2, state[j], np.uint64(0x8CB92BA72F3D8DD7))
    return (np.int64(h1), np.int64(h2))


@njit(cache=True)
def _qstar_row(kernels, state, gamma, n_actions, limit, max_depth, known, free, members,
               cls_start, act_member, swap_to, out, u, row):
    """row[a] = Q*(state, a) = r + gamma V*(outcome), the value of a with the hidden values
    known; -inf where a is not legal, +inf where it faults (the belief search meets the
    fault itself if it ever takes a there)."""
    sig = np.empty(members.shape[0], np.uint64)
    by_sig = np.empty(members.shape[0], np.int64)
    for a in range(n_actions):
        if not legal(kernels, state, a):
            row[a] = -np.inf
            continue
        o, r, status = step(kernels, state, a, out, u)
        if status < 0:
            row[a] = np.inf
        elif status == RUNNING:
            row[a] = r + gamma * _known_value(kernels, out, gamma, n_actions, limit,
                                              max_depth, known, free, members, cls_start,
                                              act_member, swap_to, sig, by_sig)
        else:
            row[a] = r
    return row


@njit(cache=True)
def rows_follow_swaps(act_member, swap_to, cls_start):
    """Whether a row of Q* values can be shared by states that differ by a swap of
    members: Q*(swapped s, swapped a) = Q*(s, a) needs every action's swapped action,
    which the tables give when no action takes several members and every member
    action has its counterpart on each member of its class."""
    for a in range(act_member.shape[0]):
        m = act_member[a]
        if m == -2:
            return False
        if m >= 0:
            c = 0
            while cls_start[c + 1] <= m:
                c += 1
            for other in range(cls_start[c], cls_start[c + 1]):
                if swap_to[a, other] < 0:
                    return False
    return True


@njit(cache=True)
def _canonical(state, free, members, cls_start, sig, by_sig, canon, place):
    """canon: ``state`` with each class's members sorted by a hash of their values (the
    state _state_key reads); place[m]: the position member m takes there. Returns the
    key of canon."""
    key = _state_key(state, free, members, cls_start, sig, by_sig)
    canon[:] = state
    for j in range(members.shape[0]):
        place[by_sig[j]] = j
        for t in range(members.shape[1]):
            slot = members[j, t]
            if slot >= 0:
                canon[slot] = state[members[by_sig[j], t]]
    return key


@njit(cache=True)
def _rows_of(kernels, rows, k, gamma, n_actions, limit, max_depth, known, free, members,
             cls_start, act_member, swap_to, row_of, qstar, n_rows, row_idx, place,
             by_swaps, out, u):
    """row_idx[i]: the row of qstar holding Q*(s, .) for the belief's state i, or, with
    ``by_swaps``, for that state with its members sorted (``_canonical``; place[i, m]:
    where member m went), so that states differing by a swap share a row. A belief's
    states recur in many beliefs: each is stepped with every action once, not once per
    belief. Returns (qstar, grown when full, and its rows in use); past MAX_QSTAR values
    it starts afresh (earlier beliefs' rows are not needed again: their bounds are
    taken)."""
    sig = np.empty(members.shape[0], np.uint64)
    by_sig = np.empty(members.shape[0], np.int64)
    canon = np.empty(rows.shape[1], np.int32)
    if (n_rows + k) * n_actions > MAX_QSTAR and n_rows > 0:
        row_of.clear()
        n_rows = 0
    for i in range(k):
        if by_swaps:
            key = _canonical(rows[i], free, members, cls_start, sig, by_sig, canon, place[i])
        else:
            key = _exact_key(rows[i])
            canon[:] = rows[i]
        if key in row_of:
            row_idx[i] = row_of[key]
            continue
        if n_rows == qstar.shape[0]:
            grown = np.empty((2 * qstar.shape[0], n_actions))
            grown[:n_rows] = qstar[:n_rows]
            qstar = grown
        _qstar_row(kernels, canon, gamma, n_actions, limit, max_depth, known, free, members,
                   cls_start, act_member, swap_to, out, u, qstar[n_rows])
        row_of[key] = n_rows
        row_idx[i] = n_rows
        n_rows += 1
    return qstar, n_rows


@njit(cache=True)
def _rank_by_bound(qstar, row_idx, place, by_swaps, ids, k, w0, mass, n_actions,
                   act_member, swap_to, rep, bound, ranked):
    """The actions to search at a belief, into ``ranked``: those legal in all its states
    (Q* finite in every row) and not mirroring an earlier member's, by decreasing bound
    (ties by index). bound[a] = sum_i w_i Q*(s_i, a) / mass: the value of acting with
    every hidden value revealed after a, never below Q(b, a) (revealing never hurts: a
    belief's value is convex). Returns how many."""
    n = 0
    for a in range(n_actions):
        if _mirrored(a, act_member, swap_to, rep):
            continue
        m = act_member[a]
        total = 0.0
        everywhere = True
        for i in range(k):
            # in a sorted row, a's member sits where the sort put it
            a_i = swap_to[a, place[i, m]] if by_swaps and m >= 0 else a
            v = qstar[row_idx[i], a_i]
            if v == -np.inf:
                everywhere = False
                break
            if w0[ids[i]] > 0:
                total += w0[ids[i]] * v
        if everywhere:
            bound[a] = total / mass
            ranked[n] = a
            n += 1
    if n > 1:
        by_bound = np.argsort(-bound[ranked[:n]], kind="mergesort")
        ranked[:n] = ranked[:n][by_bound]
    return n


@njit(cache=True)
def action_bounds(kernels, states, w0, gamma, n_actions, limit, max_depth, known, free,
                  members, cls_start, act_member, swap_to):
    """The bound on Q(b, a) of every action legal in all ``states`` (weights ``w0``), -inf
    for the others, mirrored ones included: what ``CompiledExactSolver`` needs to skip,
    when it reads the optimal policy, the actions the search proved worse."""
    k, S = states.shape
    ids = np.arange(k)
    outs = np.empty((k, S), np.int32)
    obs = np.empty(k, np.int64)
    running = np.zeros(k, np.bool_)
    fiv = np.zeros(k)
    u = np.zeros(1)
    bound = np.full(n_actions, -np.inf)
    mass = w0.sum()
    for a in range(n_actions):
        if _legal_everywhere(kernels, states, k, a):
            bound[a], status = _upper_q(kernels, states, ids, k, w0, mass, a, gamma,
                                        n_actions, limit, max_depth, known, free, members,
                                        cls_start, act_member, swap_to, outs, obs, running,
                                        fiv, u)
            if status < 0:
                bound[a] = np.inf
    return bound


TIE = 1e-12                   # an action must be better by more than this to be taken
MAX_QSTAR = 1 << 25           # values in the table of Q* rows (256 MiB)


@njit(cache=True)
def solve(kernels, states, w0, gamma, n_actions, limit, max_depth, memo, known, prune,
          free, members, cls_start, act_member, swap_to):
    """The optimal value of the belief of all ``states`` (weights ``w0``), filling
    ``memo`` (a belief's key -> (value, action)) and, when pruning, ``known`` (a state's
    key -> V*, full_information_value); returns (value, status, fault).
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
    where the grouping of its outcomes by observation has got to, and sums so far.

    With ``prune``, branch and bound: a belief's actions are tried best bound first
    (_rank_by_bound, the value were the hidden values revealed after the action, read
    from each state's row of Q* values, _rows_of), an action
    whose bound is no better than the best value found is not searched, and an action
    under way is dropped as soon as its bound, tightened by the exact values of the
    outcomes searched so far, falls to the best. The memo holds exact values only,
    so a belief's value does not depend on where the search met it."""
    P, S = states.shape
    D = max_depth + 1
    A = n_actions
    ids = np.empty((D, P), np.int64)
    beliefs = np.empty((D, P, S), np.int32)
    outs = np.empty((D, P, S), np.int32)
    obs = np.empty((D, P), np.int64)
    running = np.zeros((D, P), np.bool_)
    order = np.empty((D, P), np.int64)
    fiv = np.zeros((D, P))                 # V* of each outcome of the action under way
    n = np.zeros(D, np.int64)
    mass = np.zeros(D)
    bound = np.zeros((D, A))               # the bound on each action's Q
    ranked = np.zeros((D, A), np.int64)    # the actions to search, in order
    n_ranked = np.zeros(D, np.int64)
    rank = np.zeros(D, np.int64)           # the position in ranked of the action under way
    action = np.zeros(D, np.int64)
    dropped = np.zeros(D, np.bool_)        # the action under way was shown no better
    group = np.zeros(D, np.int64)          # the next outcome of order[d] to group
    q = np.zeros(D)
    upper = np.zeros(D)                    # the bound on q[d], tightened as children return
    best = np.zeros(D)
    best_a = np.zeros(D, np.int64)
    pending = np.zeros(D)                  # P(o | b, a) of the child being searched
    pending_bound = np.zeros(D)            # its part of upper[d] (before gamma)
    keys = np.empty((D, 2), np.int64)
    rep = np.empty((D, members.shape[0]), np.int64)
    u = np.zeros(1)
    wbits = w0.view(np.uint64)
    row_of = Dict.empty(KEY, types.int64)  # a state (_exact_key) -> its row of qstar
    qstar = np.empty((min(1024, max(1, MAX_QSTAR // A)), A))
    n_rows = 0
    row_idx = np.empty(P, np.int64)        # the row of each state of the belief entered
    place = np.zeros((P, members.shape[0]), np.int64)  # ... and where its members went
    by_swaps = rows_follow_swaps(act_member, swap_to, cls_start)

    for i in range(P):
        ids[0, i] = i
    beliefs[0] = states
    n[0], mass[0] = P, w0.sum()
    d = 0
    entering, returning = True, False
    value = 0.0
    while True:
        if entering:
            entering = False
            # the members' signatures order the key and, on a miss, find the mirrors
            sig = _signatures(beliefs[d, :n[d]], ids[d, :n[d]], wbits, members)
            k = belief_key(beliefs[d, :n[d]], ids[d, :n[d]], wbits, free, members, cls_start,
                           sig)
            if k in memo:
                value = memo[k][0]
                returning = True
            else:
                if len(memo) >= limit:
                    return 0.0, ABORTED, 0
                keys[d, 0], keys[d, 1] = k
                representatives(beliefs[d, :n[d]], ids[d, :n[d]], wbits, members, cls_start,
                                sig, rep[d])
                if prune:
                    qstar, n_rows = _rows_of(kernels, beliefs[d], n[d], gamma, A, limit,
                                             max_depth, known, free, members, cls_start,
                                             act_member, swap_to, row_of, qstar, n_rows,
                                             row_idx, place, by_swaps, outs[d, 0], u)
                    n_ranked[d] = _rank_by_bound(qstar, row_idx, place, by_swaps, ids[d], n[d],
                                                 w0, mass[d], A, act_member, swap_to, rep[d],
                                                 bound[d], ranked[d])
                else:
                    n_ranked[d] = _legal_actions(kernels, beliefs[d], n[d], A, act_member,
                                                 swap_to, rep[d], ranked[d])
                best[d], best_a[d], action[d], rank[d] = 0.0, -1, -1, -1
                group[d] = n[d]             # no action under way: take the next one
        if returning:
            returning = False
            d -= 1
            if d < 0:
                return value, RUNNING, 0
            q[d] += gamma * pending[d] * value
            if prune:
                upper[d] -= gamma * (pending_bound[d] - pending[d] * value)
                if best_a[d] >= 0 and upper[d] <= best[d] + TIE:
                    dropped[d] = True
                    group[d] = n[d]
        k_d = n[d]
        if group[d] >= k_d:
            # the action under way (if any) is fully valued: keep the better one
            if action[d] >= 0 and not dropped[d] and (best_a[d] < 0 or q[d] > best[d] + TIE):
                best[d], best_a[d] = q[d], action[d]
            nxt = rank[d] + 1
            if (prune and best_a[d] >= 0 and nxt < n_ranked[d]
                    and bound[d, ranked[d, nxt]] <= best[d] + TIE):
                nxt = n_ranked[d]           # ranked by bound: none of the rest is better
            if nxt == n_ranked[d]:
                memo[(keys[d, 0], keys[d, 1])] = (best[d], np.float64(best_a[d]))
                value = best[d]
                returning = True
                continue
            a = ranked[d, nxt]
            rank[d], action[d], dropped[d] = nxt, a, False
            rewards, status = _step_all(kernels, beliefs[d], ids[d], k_d, w0, a, outs[d],
                                        obs[d], running[d], u)
            if status < 0:
                return 0.0, FAULT, status
            q[d] = rewards / mass[d]
            if prune:
                upper[d] = bound[d, a]
                _outcome_values(kernels, outs[d], ids[d], running[d], k_d, w0, gamma, A,
                                limit, max_depth, known, free, members, cls_start,
                                act_member, swap_to, fiv[d])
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
                child_bound = 0.0
                for j in range(start, end):
                    i = order[d, j]
                    if running[d, i]:
                        ids[d + 1, c] = ids[d, i]
                        beliefs[d + 1, c] = outs[d, i]
                        child_mass += w0[ids[d, i]]
                        child_bound += w0[ids[d, i]] * fiv[d, i]
                        c += 1
                n[d + 1], mass[d + 1] = c, child_mass
                pending[d] = child_mass / mass[d]
                pending_bound[d] = child_bound / mass[d]
            start = end
        group[d] = start
        if found:
            d += 1
            entering = True
