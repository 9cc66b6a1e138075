"""The compiled half of the online planner: a belief-tree search from the particles
of the current belief (PO-UCT, the search of POMCP), through a task's kernel table.

Each simulation draws a start state from the particles, walks down the tree choosing
actions by UCB1 among those legal in its state, and below the tree's frontier plays
the default policy (a uniformly random legal action that is not a question) to the
search depth; the discounted return is backed up along the walked path. A
simulation's random numbers are a function of (seed, simulation, depth), so the same
number of simulations gives the same tree on any machine; the host runs them in
batches and checks its clock between batches (runtime/online.py).

The tree is plain arrays: per node its visits, and per (node, action) the visits and
the mean return; children are found by (node, action, observation) in a typed dict.
When the node arrays are full, simulations go on without adding nodes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ipu.runtime.kernel_table import legal, step
from ipu.runtime.rng import uniform

RUNNING = 0
_PICK = 1_000_003           # the draw index of a default-policy action (apart from step's)
_START = 2_000_003          # the depth index of a simulation's start particle


@njit(cache=True)
def _draw(u, seed, sim, depth):
    for j in range(u.shape[0]):
        u[j] = uniform(seed, sim, depth, j)


@njit(cache=True)
def _greedy_options(kernels, s, is_oracle, u, out, options):
    """The legal actions (not questions) of best immediate reward in ``s``, into
    ``options``; their number. ``u`` holds the step's random numbers."""
    n, best = 0, -np.inf
    for a in range(is_oracle.shape[0]):
        if is_oracle[a] or not legal(kernels, s, a):
            continue
        _, r, status = step(kernels, s, a, out, u)
        if status < 0:
            continue
        if r > best + 1e-12:
            best, n = r, 0
        if r >= best - 1e-12:
            options[n] = a
            n += 1
    return n


@njit(cache=True)
def default_return(kernels, s, depth, max_depth, gamma, seed, sim, is_oracle, u, out,
                   options, greedy, order):
    """(discounted return, fault) of the default policy from ``s`` at ``depth``: the
    first legal action of ``order`` when it is not empty (a priority list), else a
    uniformly random legal action that is not a question, or with ``greedy`` one of
    those of best immediate reward in ``s`` (ties at random). The state ``s`` is played
    on (changed)."""
    total, g = 0.0, 1.0
    n_actions = is_oracle.shape[0]
    for d in range(depth, max_depth):
        _draw(u, seed, sim, d)
        n = 0
        for a in order:
            if legal(kernels, s, a):
                options[0] = a
                n = 1
                break
        if n > 0:
            pass
        elif greedy:
            n = _greedy_options(kernels, s, is_oracle, u, out, options)
        else:
            for a in range(n_actions):
                if not is_oracle[a] and legal(kernels, s, a):
                    options[n] = a
                    n += 1
        if n == 0:
            break
        a = options[min(int(uniform(seed, sim, d, _PICK) * n), n - 1)]
        _, r, status = step(kernels, s, a, out, u)
        if status < 0:
            return total, status
        total += g * r
        g *= gamma
        s[:] = out
        if status != RUNNING:
            break
    return total, 0


@njit(cache=True)
def _start(cum, seed, sim):
    """The index of a simulation's start particle, drawn by the particles' weights."""
    x = uniform(seed, sim, _START, 0) * cum[-1]
    i = np.searchsorted(cum, x, side="right")
    return min(i, cum.shape[0] - 1)


@njit(cache=True)
def _ucb_action(kernels, s, node, root_legal, visits, na, q, c):
    """The action UCB1 picks at ``node`` for state ``s`` (an untried one first); -1
    when none is legal."""
    best, best_a = -np.inf, -1
    log_n = np.log(visits[node] + 1.0)
    for a in range(na.shape[1]):
        if node == 0 and not root_legal[a]:
            continue
        if not legal(kernels, s, a):
            continue
        if na[node, a] == 0:
            return a
        score = q[node, a] + c * np.sqrt(log_n / na[node, a])
        if score > best:
            best, best_a = score, a
    return best_a


@njit(cache=True)
def simulate_batch(kernels, S, cum, root_legal, is_oracle, n_obs, gamma, seed, n_u,
                   first_sim, n_sims, max_depth, rollout_depth, greedy, order, c, visits,
                   na, q, children, size, fault):
    """Run simulations ``first_sim`` .. ``first_sim + n_sims - 1`` into the tree
    (``visits``, ``na``, ``q``, ``children``; ``size[0]`` nodes in use). A model fault
    met stops the batch with its status in ``fault[0]``. Returns the simulations run."""
    D = S.shape[1]
    n_actions = na.shape[1]
    capacity = na.shape[0]
    cur, out = np.empty(D, np.int32), np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    options = np.empty(n_actions, np.int64)
    path_node = np.empty(max_depth, np.int64)
    path_a = np.empty(max_depth, np.int64)
    path_r = np.empty(max_depth)
    for k in range(n_sims):
        sim = first_sim + k
        cur[:] = S[_start(cum, seed, sim)]
        node, depth, leaf = 0, 0, 0.0
        while depth < max_depth:
            a = _ucb_action(kernels, cur, node, root_legal, visits, na, q, c)
            if a < 0:
                break
            _draw(u, seed, sim, depth)
            obs, r, status = step(kernels, cur, a, out, u)
            if status < 0:
                fault[0] = status
                return k
            path_node[depth], path_a[depth], path_r[depth] = node, a, r
            depth += 1
            cur[:] = out
            if status != RUNNING:
                break
            key = (node * n_actions + a) * n_obs + obs
            if key in children:
                node = children[key]
                continue
            if size[0] < capacity:
                children[key] = size[0]
                size[0] += 1
            leaf, status = default_return(kernels, cur, depth,
                                          min(max_depth, depth + rollout_depth), gamma, seed,
                                          sim, is_oracle, u, out, options, greedy, order)
            if status < 0:
                fault[0] = status
                return k
            break
        # Bellman backups along the path: a step's target is its reward plus the best
        # mean of the node it led to (the leaf's default return at the frontier), so the
        # exploration below a node does not drag its value down as plain returns would
        g = leaf
        for j in range(depth - 1, -1, -1):
            if j < depth - 1:
                g = _best(na, q, path_node[j + 1])
            g = path_r[j] + gamma * g
            n, a = path_node[j], path_a[j]
            visits[n] += 1
            na[n, a] += 1
            q[n, a] += (g - q[n, a]) / na[n, a]
    return n_sims


@njit(cache=True)
def _best(na, q, node):
    """The best mean return among the actions tried at ``node``."""
    best = -np.inf
    for a in range(na.shape[1]):
        if na[node, a] > 0 and q[node, a] > best:
            best = q[node, a]
    return best


@njit(cache=True)
def default_spread(kernels, S, cum, is_oracle, gamma, seed, n_u, sims, max_depth, greedy,
                   order):
    """(lowest, highest) return of the default policy over ``sims`` start particles:
    the scale of the task's returns, which sets UCB1's exploration constant."""
    D = S.shape[1]
    cur, out = np.empty(D, np.int32), np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    options = np.empty(is_oracle.shape[0], np.int64)
    lo, hi = np.inf, -np.inf
    for sim in range(sims):
        cur[:] = S[_start(cum, seed, sim)]
        g, status = default_return(kernels, cur, 0, max_depth, gamma, seed, sim, is_oracle,
                                   u, out, options, greedy, order)
        if status < 0:
            return 0.0, 0.0
        lo, hi = min(lo, g), max(hi, g)
    return lo, hi


@njit(cache=True)
def blind_values(kernels, S, cum, is_oracle, gamma, seed, n_u, sims, max_depth, greedy):
    """Per action, the mean return over ``sims`` start particles of taking it at every
    step while it is legal (the default policy's rule when it is not); -inf for
    questions. The best of them is a blind policy: its value is a lower bound."""
    n_actions = is_oracle.shape[0]
    D = S.shape[1]
    cur, out = np.empty(D, np.int32), np.empty(D, np.int32)
    u = np.empty(max(n_u, 1))
    options = np.empty(n_actions, np.int64)
    values = np.full(n_actions, -np.inf)
    one = np.empty(1, np.int64)
    for a in range(n_actions):
        if is_oracle[a]:
            continue
        one[0] = a
        total = 0.0
        for sim in range(sims):
            cur[:] = S[_start(cum, seed, sim)]
            g, status = default_return(kernels, cur, 0, max_depth, gamma, seed, sim,
                                       is_oracle, u, out, options, greedy, one)
            if status < 0:
                return values
            total += g
        values[a] = total / sims
    return values
