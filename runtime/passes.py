"""The numba passes of planning: forward, rollout, node improvement, episodes.

Every pass takes ``kernels``, the task's kernel table (runtime/kernel_table.py), and
calls the task's ``step``, ``legal``, ``constraint`` and ``obs_likelihood`` through it,
so the passes are compiled once for all tasks and cached with the package; they know
nothing about any task but those four kernels.
Objectives: 0 reward; 1 constraint first, reward to break ties (lexicographic, with
the constraint value discounted so that finishing early wins); 2 the thesis' rule
(constraint value alone where some choice has one, else reward).
"""

import numpy as np
from numba import njit, prange

from ipu.runtime.kernel_table import constraint, legal, obs_likelihood, step
from ipu.runtime.rng import uniform

RUNNING, GOAL = 0, 1
REWARD, LEXICOGRAPHIC, THESIS = 0, 1, 2


@njit(cache=True)
def _draw(u, seed, particle, depth):
    for j in range(u.shape[0]):
        u[j] = uniform(seed, particle, depth, j)


@njit(cache=True)
def forward(kernels, S0, W0, action, nxt, periodic, periods, gamma, seed, n_u):
    """Push the particles (weights W0) through the graph; every visit of a node is
    stored with the weight W0 * gamma^t, so a node's belief covers all periods of a
    periodic graph."""
    N, M = action.shape
    B, D = S0.shape
    cap = B * periods
    states = np.zeros((N, cap, D), np.int32)
    node = np.full((N, cap), -1, np.int32)
    weight = np.zeros((N, cap))
    count = np.zeros(N, np.int64)
    cur = S0.copy()
    out = np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    q = np.zeros(B, np.int32)
    alive = np.ones(B, np.bool_)
    disc = np.ones(B)
    t = 0
    for _ in range(periods):
        for l in range(N):
            for i in range(B):
                if not alive[i]:
                    continue
                k = count[l]
                states[l, k] = cur[i]
                node[l, k] = q[i]
                weight[l, k] = disc[i] * W0[i]
                count[l] += 1
                if l == N - 1 and not periodic:
                    alive[i] = False
                    continue
                a = np.int64(action[l, q[i]])
                if not legal(kernels, cur[i], a):
                    alive[i] = False
                    continue
                _draw(u, seed, i, t)
                obs, r, status = step(kernels, cur[i], a, out, u)
                cur[i] = out
                if status != RUNNING:
                    alive[i] = False
                    continue
                q[i] = nxt[l, q[i], obs]
                disc[i] *= gamma
            t += 1
        if not periodic:
            break
    return states, node, weight, count


@njit(cache=True)
def rollout(kernels, action, nxt, layer, q, s, seed, particle, depth,
            gamma, periodic, max_steps, n_u, has_goal):
    """Discounted return of following the graph from node (layer, q) in state s, and
    the particle's constraint value: 1 (times gamma^steps until the goal) when every
    constraint holds on the way and, if the task has a goal, the goal is reached."""
    N = action.shape[0]
    cur = s.copy()
    out = np.empty(s.shape[0], np.int32)
    u = np.empty(max(n_u, 1))
    value, g, ok = 0.0, 1.0, True
    for k in range(max_steps):
        a = np.int64(action[layer, q])
        if not legal(kernels, cur, a):
            return value, 0.0
        _draw(u, seed, particle, depth + k)
        obs, r, status = step(kernels, cur, a, out, u)
        value += g * r
        g *= gamma
        cur[:] = out
        if not constraint(kernels, cur, depth + k + 1):
            ok = False
        if status != RUNNING:
            done = status == GOAL or not has_goal
            return value, (g if ok and done else 0.0)
        layer += 1
        if layer == N:
            if not periodic:
                return value, (0.0 if has_goal or not ok else g)
            layer = 0
        q = nxt[layer - 1 if layer > 0 else N - 1, q, obs]
    return value, (0.0 if has_goal or not ok else g)


@njit(cache=True)
def state_hash(layer, s):
    """64-bit FNV-1a hash of (layer, state)."""
    h = np.uint64(14695981039346656037)
    prime = np.uint64(1099511628211)
    h = (h ^ np.uint64(layer)) * prime
    for x in s:
        h = (h ^ np.uint64(np.uint32(x))) * prime
    return h


@njit(cache=True)
def state_key(h, q):
    """The memo key of (layer, node q, state) of a deterministic model, from the hash of
    (layer, state): computed once per state and combined with each node."""
    prime = np.uint64(1099511628211)
    return np.int64(((h ^ np.uint64(q)) * prime) ^ (h >> np.uint64(29)))


@njit(cache=True)
def _better(c1, v1, c2, v2, objective, use_c):
    """Is (c1, v1) a better choice than (c2, v2) under the objective?"""
    eps = 1e-12
    if objective == LEXICOGRAPHIC:
        if c1 > c2 + eps:
            return True
        if c1 < c2 - eps:
            return False
        return v1 > v2 + eps
    if objective == THESIS and use_c:
        return c1 > c2 + eps
    return v1 > v2 + eps


@njit(cache=True)
def improve_node(kernels, states, weight, layer, q, action, nxt,
                 gamma, periodic, max_steps, seed, n_u, n_obs, n_actions, has_goal,
                 objective, memo):
    """Best action and best next node per observation for one node's particles.

    Returns (changed, value, cvalue, runner-up action or -1). The incumbent is
    evaluated with the same random numbers as every candidate, and kept unless a
    candidate is strictly better.
    """
    N, M = action.shape
    n, D = states.shape
    succ = layer + 1 if layer + 1 < N else (0 if periodic else -1)
    out = np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    best_a, best_v, best_c = -1, -1e300, -1.0
    second_a, second_v, second_c = -1, -1e300, -1.0
    best_edges = nxt[layer, q].copy()
    inc_a = action[layer, q]
    obs_k = np.empty(n, np.int64)
    run_k = np.empty(n, np.bool_)
    val_k = np.empty((n, M))
    con_k = np.empty((n, M))
    imm = np.empty(n)
    imm_c = np.empty(n)
    outs = np.empty((n, D), np.int32)
    for pass_ in range(2):               # 0: the incumbent, 1: every other candidate
        for a in range(n_actions):
            if (pass_ == 0) != (a == inc_a):
                continue
            if not _legal_all(kernels, states, a):
                continue
            if n_u > 0:                  # stochastic: every particle's own rollouts
                _futures_parallel(kernels, states, a, layer, succ, action, nxt, gamma,
                                  periodic, max_steps, seed, n_u, has_goal,
                                  imm, obs_k, run_k, imm_c, val_k, con_k)
            else:
                for j in range(n):
                    _first_step(kernels, states, j, a, layer, succ, gamma, has_goal, seed,
                                outs[j], u, imm, obs_k, run_k, imm_c)
                if periodic:
                    _futures_memo(kernels, outs, run_k, imm_c, action, nxt, succ, layer,
                                  gamma, periodic, max_steps, has_goal, memo, val_k, con_k)
                else:
                    _futures_layered(kernels, outs, run_k, imm_c, action, nxt, succ, gamma,
                                     has_goal, memo, val_k, con_k)
            edges, v_sum, c_sum = _choose_edges(weight, obs_k, run_k, val_k,
                                                con_k, imm, imm_c, nxt[layer, q], n_obs,
                                                gamma, objective)
            if best_a < 0 or _better(c_sum, v_sum, best_c, best_v, objective,
                                     c_sum > 0 or best_c > 0):
                if best_a >= 0:
                    second_a, second_v, second_c = best_a, best_v, best_c
                best_a, best_v, best_c = a, v_sum, c_sum
                best_edges[:] = edges
            elif second_a < 0 or _better(c_sum, v_sum, second_c, second_v, objective,
                                         c_sum > 0 or second_c > 0):
                second_a, second_v, second_c = a, v_sum, c_sum
    if best_a < 0:
        return False, 0.0, 0.0, -1
    changed = best_a != inc_a or not np.array_equal(best_edges, nxt[layer, q])
    action[layer, q] = best_a
    nxt[layer, q] = best_edges
    return changed, best_v, best_c, second_a


@njit(cache=True)
def _first_step(kernels, states, j, a, layer, succ, gamma, has_goal, seed, out, u,
                imm, obs_k, run_k, imm_c):
    """Particle j under action a: its reward, observation, whether it goes on to the
    next layer, and its constraint factor so far. True when it goes on (``out`` then
    holds its next state)."""
    _draw(u, seed, j, layer)
    obs, r, status = step(kernels, states[j], a, out, u)
    imm[j] = r
    obs_k[j] = obs
    ok = constraint(kernels, out, layer + 1)
    run_k[j] = status == RUNNING and succ >= 0
    if status != RUNNING:
        done = status == GOAL or not has_goal
        imm_c[j] = gamma if ok and done else 0.0
    elif succ < 0:
        imm_c[j] = 0.0 if has_goal or not ok else gamma
    else:
        imm_c[j] = 1.0 if ok else 0.0
    return run_k[j]


@njit(cache=True, parallel=True)
def _futures_parallel(kernels, states, a, layer, succ, action, nxt, gamma, periodic,
                      max_steps, seed, n_u, has_goal, imm, obs_k, run_k, imm_c, val_k, con_k):
    """The particle loop of ``improve_node`` on all cores, for models without the memo
    (stochastic or periodic): every particle's random numbers are its own, so the
    result does not depend on the thread schedule."""
    n, D = states.shape
    M = action.shape[1]
    for j in prange(n):
        out = np.empty(D, np.int32)
        u = np.empty(max(n_u, 1))
        if _first_step(kernels, states, j, a, layer, succ, gamma, has_goal, seed, out, u,
                       imm, obs_k, run_k, imm_c):
            for q2 in range(M):
                v, c = rollout(kernels, action, nxt, succ, q2, out, seed, j, layer + 1,
                               gamma, periodic, max_steps, n_u, has_goal)
                val_k[j, q2] = v
                con_k[j, q2] = c * gamma * imm_c[j]


@njit(cache=True, parallel=True)
def _futures_memo(kernels, outs, run_k, imm_c, action, nxt, succ, layer, gamma, periodic,
                  max_steps, has_goal, memo, val_k, con_k):
    """The particle loop of ``improve_node`` for deterministic models, on all cores:
    the memo is only read in the parallel loop, and what it lacked is added after. The
    future of (layer, node, state) is the same wherever it is met, since the state
    holds the time, so periodic graphs share the memo too."""
    n = outs.shape[0]
    M = action.shape[1]
    missing = np.zeros((n, M), np.bool_)
    raw_c = np.zeros((n, M))
    for j in prange(n):
        if not run_k[j]:
            continue
        h = state_hash(succ, outs[j])
        for q2 in range(M):
            key = state_key(h, q2)
            if key in memo:
                v, c = memo[key]
            else:
                v, c = rollout(kernels, action, nxt, succ, q2, outs[j], 0, j, layer + 1, gamma,
                               periodic, max_steps, 0, has_goal)
                missing[j, q2] = True
                raw_c[j, q2] = c
            val_k[j, q2] = v
            con_k[j, q2] = c * gamma * imm_c[j]
    for j in range(n):
        h = state_hash(succ, outs[j])
        for q2 in range(M):
            if missing[j, q2]:
                memo[state_key(h, q2)] = (val_k[j, q2], raw_c[j, q2])


@njit(cache=True)
def _futures_layered(kernels, outs, run_k, imm_c, action, nxt, succ, gamma, has_goal, memo,
                     val_k, con_k):
    """The particle loop of ``improve_node`` for a deterministic model and a graph that
    is not periodic: every future comes from ``future``, which memoises each (layer,
    node, state) it passes, so a path is followed once per backward pass however many
    nodes lead into it (one core: the memo grows as it goes)."""
    n, D = outs.shape
    M = action.shape[1]
    path = np.empty((action.shape[0], 3))
    keys = np.empty(action.shape[0], np.int64)
    cur, out = np.empty(D, np.int32), np.empty(D, np.int32)
    for j in range(n):
        if not run_k[j]:
            continue
        h = state_hash(succ, outs[j])
        for q2 in range(M):
            key = state_key(h, q2)
            if key in memo:
                v, c = memo[key]
            else:
                cur[:] = outs[j]
                v, c = future(kernels, action, nxt, succ, q2, cur, out, gamma, has_goal,
                              memo, path, keys)
            val_k[j, q2] = v
            con_k[j, q2] = c * gamma * imm_c[j]


@njit(cache=True)
def future(kernels, action, nxt, layer, q, cur, out, gamma, has_goal, memo, path, keys):
    """(value, constraint value) of following a graph that is not periodic from node
    (layer, q) in state ``cur`` of a deterministic model: what ``rollout`` returns,
    computed backwards as r + gamma * (the future of the next node), and every (layer,
    node, state) on the way memoised. ``cur`` is overwritten; ``out``, ``path`` and
    ``keys`` are scratch (a state; one row per layer)."""
    N = action.shape[0]
    u = np.empty(1)
    depth = 0
    tail_v, tail_c = 0.0, 0.0
    while True:
        key = state_key(state_hash(layer, cur), q)
        if key in memo:
            tail_v, tail_c = memo[key]
            break
        a = np.int64(action[layer, q])
        if not legal(kernels, cur, a):
            memo[key] = (0.0, 0.0)
            break
        obs, r, status = step(kernels, cur, a, out, u)
        ok = constraint(kernels, out, layer + 1)
        keys[depth] = key
        path[depth, 0] = r
        if status != RUNNING:
            done = status == GOAL or not has_goal
            path[depth, 1] = gamma if ok and done else 0.0
            path[depth, 2] = 0.0          # the future ends here
        elif layer + 1 == N:
            path[depth, 1] = 0.0 if has_goal or not ok else gamma
            path[depth, 2] = 0.0
        else:
            path[depth, 1] = gamma if ok else 0.0
            path[depth, 2] = 1.0          # the future goes on at the next node
        depth += 1
        if path[depth - 1, 2] == 0.0:
            break
        q = nxt[layer, q, obs]
        layer += 1
        cur[:] = out
    for i in range(depth - 1, -1, -1):
        r, factor, goes_on = path[i, 0], path[i, 1], path[i, 2]
        if goes_on > 0.0:
            tail_v, tail_c = r + gamma * tail_v, factor * tail_c
        else:
            tail_v, tail_c = r, factor
        memo[keys[i]] = (tail_v, tail_c)
    return tail_v, tail_c


@njit(cache=True)
def step_all(kernels, states, a, seed, n_u):
    """Every particle stepped once under action a: the next states, observations, and
    whether each is still running."""
    n, D = states.shape
    after = np.empty((n, D), np.int32)
    obs = np.empty(n, np.int64)
    running = np.empty(n, np.bool_)
    u = np.empty(max(n_u, 1))
    for j in range(n):
        _draw(u, seed, j, 0)
        o, r, status = step(kernels, states[j], a, after[j], u)
        obs[j] = o
        running[j] = status == RUNNING
    return after, obs, running


@njit(cache=True)
def _legal_all(kernels, states, a):
    for j in range(states.shape[0]):
        if not legal(kernels, states[j], a):
            return False
    return True


@njit(cache=True)
def _choose_edges(weight, obs_k, run_k, val_k, con_k, imm, imm_c, current, n_obs, gamma,
                  objective):
    """Per observation, the next node with the best weighted future; then the totals."""
    M = val_k.shape[1]
    vs = np.zeros((n_obs, M))
    cs = np.zeros((n_obs, M))
    seen = np.zeros(n_obs, np.bool_)
    v_sum, c_sum = 0.0, 0.0
    for j in range(weight.shape[0]):
        w = weight[j]
        v_sum += w * imm[j]
        if run_k[j]:
            o = obs_k[j]
            seen[o] = True
            for q2 in range(M):
                vs[o, q2] += w * val_k[j, q2]
                cs[o, q2] += w * con_k[j, q2]
        else:
            c_sum += w * imm_c[j]
    edges = current.copy()
    for o in range(n_obs):
        if not seen[o]:
            continue
        use_c = False
        for q2 in range(M):
            if cs[o, q2] > 0:
                use_c = True
        best = current[o]
        for q2 in range(M):
            if _better(cs[o, q2], vs[o, q2], cs[o, best], vs[o, best], objective, use_c):
                best = q2
        edges[o] = best
        v_sum += gamma * vs[o, best]
        c_sum += cs[o, best]
    return edges, v_sum, c_sum


# ---------------------------------------------------------------- belief tracking


@njit(cache=True)
def filter_step(kernels, states, weights, a, o, seed, depth, n_u):
    """One step of the particle filter: every particle moved under action a (its own
    random numbers), then weighted by the likelihood of the observation o. Returns the
    moved particles, their new (unnormalised) weights and the first fault status met
    (0 when none)."""
    n, D = states.shape
    after = np.empty((n, D), np.int32)
    w = np.zeros(n)
    u = np.empty(max(n_u, 1))
    fault = 0
    for j in range(n):
        if weights[j] <= 0.0:
            after[j] = states[j]
            continue
        if not legal(kernels, states[j], a):
            after[j] = states[j]
            continue
        _draw(u, seed, j, depth)
        _, _, status = step(kernels, states[j], a, after[j], u)
        if status < 0:
            fault = status if fault == 0 else fault
            continue
        p = obs_likelihood(kernels, states[j], a, after[j], o)
        if p < 0:
            fault = int(p) if fault == 0 else fault
            continue
        w[j] = weights[j] * p
    return after, w, fault


@njit(cache=True)
def expected_rewards(kernels, states, weights, n_actions, is_oracle, seed, depth, n_u):
    """Per action, the belief's expected immediate reward; -inf for questions and for
    actions not legal in every particle (the greedy baseline's choice)."""
    n, D = states.shape
    out = np.full(n_actions, -np.inf)
    after = np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    for a in range(n_actions):
        if is_oracle[a] or not _legal_all(kernels, states, a):
            continue
        total = 0.0
        for j in range(n):
            _draw(u, seed, j, depth)
            _, r, _ = step(kernels, states[j], a, after, u)
            total += weights[j] * r
        out[a] = total
    return out


# ---------------------------------------------------------------- episodes

STUCK = -100          # the policy chose an action that is illegal in the true state


@njit(cache=True)
def _episode_records(E):
    """Per episode: discounted reward, actions, final status, constraints kept, questions."""
    return (np.zeros(E), np.zeros(E, np.int64), np.zeros(E, np.int64), np.ones(E, np.bool_),
            np.zeros(E, np.int64))


@njit(cache=True)
def _episode_step(kernels, e, k, s, a, out, u, seed, gamma, g, records, is_oracle):
    """Action a at step k of episode e: the records take its reward, the action, the
    question and the constraint; returns (observation, status, discount after it)."""
    disc, steps, final, kept, asked = records
    _draw(u, seed, e, k)
    obs, r, status = step(kernels, s, a, out, u)
    disc[e] += g * r
    steps[e] += 1
    asked[e] += is_oracle[a]
    s[:] = out
    if not constraint(kernels, s, k + 1):
        kept[e] = False
    if status != RUNNING:
        final[e] = status
    return obs, status, g * gamma


@njit(cache=True)
def episodes(kernels, S0, action, nxt, periodic, gamma, seed, n_u, is_oracle, max_steps):
    """Follow the graph from each initial state: discounted reward, actions, final
    status, whether every constraint held, questions asked."""
    E, D = S0.shape
    N = action.shape[0]
    records = _episode_records(E)
    final = records[2]
    out = np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    for e in range(E):
        s = S0[e].copy()
        layer, q, g = 0, 0, 1.0
        for k in range(max_steps):
            a = np.int64(action[layer, q])
            if not legal(kernels, s, a):
                final[e] = STUCK
                break
            obs, status, g = _episode_step(kernels, e, k, s, a, out, u, seed, gamma, g,
                                           records, is_oracle)
            if status != RUNNING:
                break
            layer += 1
            if layer == N:
                if not periodic:
                    break
                layer = 0
            q = nxt[layer - 1 if layer > 0 else N - 1, q, obs]
    return records


@njit(cache=True)
def random_episodes(kernels, S0, n_actions, is_oracle, gamma, seed, n_u, max_steps):
    """Uniform over the legal actions that are not questions, with no memory (thesis
    §4.3.1.2); runs until a terminal state or max_steps."""
    E, D = S0.shape
    records = _episode_records(E)
    final = records[2]
    out = np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    options = np.empty(n_actions, np.int64)
    for e in range(E):
        s = S0[e].copy()
        g = 1.0
        for k in range(max_steps):
            n = 0
            for a in range(n_actions):
                if not is_oracle[a] and legal(kernels, s, a):
                    options[n] = a
                    n += 1
            if n == 0:
                final[e] = STUCK
                break
            a = options[min(int(uniform(seed, e, k, 1_000_003) * n), n - 1)]
            obs, status, g = _episode_step(kernels, e, k, s, a, out, u, seed, gamma, g,
                                           records, is_oracle)
            if status != RUNNING:
                break
    return records
