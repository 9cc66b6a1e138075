"""PGI with exact evaluation, over the flat model of a small stochastic task.

The same graph and the same improvement as runtime/pgi.py, but nothing is sampled:
node beliefs are distributions over the enumerated states (pushed forward exactly),
and the value of a node in a state is its alpha vector, computed by backups through
the graph (iterated until it settles when the graph is periodic). This is the
"exact evaluation per (node, state)" of the design, for tasks whose reachable state
space is small (Tiger, RockSample(4,4)): Monte Carlo rollouts there need thousands of
particles per node to tell a good door from a lucky one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .graph import PolicyGraph
from .pbvi import _Model


@dataclass
class FlatPlan:
    graph: PolicyGraph                # indexed by the flat model's actions and observations
    value: float
    iterations: int
    converged: bool
    plan_s: float
    history: list
    timed_out: bool = False


def plan_flat_pgi(flat, length: int, width: int, iterations: int, seed: int,
                  periodic: bool, epsilon: float = 1e-6, patience: int = 5,
                  progress=None, time_limit: float | None = None) -> FlatPlan:
    from .budgets import out_of_time
    start = time.perf_counter()
    # the graph's alpha vectors are sparse-times-dense products: no Perseus limit, only
    # the flat model's (pgi.EXACT_STATES)
    d = _Model.of(flat, max_states=flat.shape[0])
    S, A, O = flat.shape
    rng = np.random.default_rng(seed)
    action = rng.integers(0, A, size=(length, width)).astype(np.int32)
    nxt = rng.integers(0, width, size=(length, width, O)).astype(np.int32)
    # alpha always holds the current graph's values: evaluated here and after each
    # backward pass (seeding changes beliefs, not the graph)
    alpha = evaluate(d, action, nxt, periodic, np.zeros((length, width, S)))
    best, best_value, history, stall, timed_out = None, -np.inf, [], 0, False
    for it in range(1, iterations + 1):
        beliefs = forward(d, action, nxt, periodic)
        _seed_unused(d, action, beliefs, rng)
        changed = _backward(d, action, nxt, alpha, beliefs, periodic)
        alpha = evaluate(d, action, nxt, periodic, alpha)
        value = float(d.start @ alpha[0, 0])
        history.append((it, value, 0.0, changed))
        if value > best_value + 1e-12:
            best, best_value = (action.copy(), nxt.copy(), alpha.copy()), value
        if progress:
            progress(it, value, 0.0, time.perf_counter() - start)
        gain = value - history[-2][1] if len(history) > 1 else np.inf
        stall = stall + 1 if abs(gain) < epsilon else 0
        if stall >= patience:
            break
        timed_out = it < iterations and out_of_time(time_limit, start)
        if timed_out:
            break
    action, nxt, alpha = best
    visits = forward(d, action, nxt, periodic)
    values = np.array([[beliefs_value(b, alpha[l, q]) for q, b in enumerate(layer)]
                       for l, layer in enumerate(visits)])
    graph = PolicyGraph(action, nxt, values, visits.sum(axis=2), periodic)
    return FlatPlan(graph, best_value, len(history), stall >= patience,
                    time.perf_counter() - start, history, timed_out)


def beliefs_value(b, alpha_q) -> float:
    total = b.sum()
    return float(b @ alpha_q / total) if total > 0 else 0.0


def forward(d: _Model, action, nxt, periodic: bool, mass: float = 1e-9):
    """Per (layer, node) the discounted visit mass over states (unnormalised)."""
    N, M = action.shape
    S = d.start.shape[0]
    beliefs = np.zeros((N, M, S))
    current = np.zeros((M, S))
    current[0] = d.start
    periods = _periods(d.gamma, N) if periodic else 1
    for _ in range(periods):
        for l in range(N):
            beliefs[l] += current
            if l == N - 1 and not periodic:
                break
            following = np.zeros((M, S))
            for q in np.flatnonzero(current.sum(axis=1) > mass):
                a = action[l, q]
                after = d.T[a].left(current[q][None, :])[0]
                for o in range(d.O.shape[2]):
                    bo = after * d.O[a, :, o]
                    if bo.sum() > 0:
                        following[nxt[l, q, o]] += d.gamma * bo
            current = following
    return beliefs


def evaluate(d: _Model, action, nxt, periodic: bool, alpha, tol: float = 1e-9,
             max_sweeps: int = 2000):
    """Alpha vectors of every node: alpha[l, q] = R[a] + gamma * sum_o T_a (O_a,o *
    alpha[l+1, next(o)]); the last layer of a non-periodic graph has no future. A
    periodic graph is solved as one linear system when it is small (nodes x states at
    most DIRECT_UNKNOWNS), else swept until it changes by less than ``tol``."""
    N, M = action.shape
    if periodic and N * M * d.R.shape[1] <= DIRECT_UNKNOWNS:
        return _solve_periodic(d, action, nxt)
    alpha = alpha.copy()
    for _ in range(max_sweeps if periodic else 1):
        delta = 0.0
        for l in range(N - 1, -1, -1):
            succ = (l + 1) % N if (periodic or l + 1 < N) else None
            new = _backup_layer(d, action[l], nxt[l],
                                alpha[succ] if succ is not None else None)
            delta = max(delta, float(np.max(np.abs(new - alpha[l]))))
            alpha[l] = new
        if delta < tol:
            break
    return alpha


DIRECT_UNKNOWNS = 3_000


def _solve_periodic(d: _Model, action, nxt):
    """The exact alpha vectors of a periodic graph: (I - gamma P) v = r over (node,
    state), P the chance of the next (node, state) under the graph."""
    N, M = action.shape
    S = d.R.shape[1]
    n = N * M * S
    P = np.zeros((n, n))
    r = np.zeros(n)
    eye = np.eye(S)
    dense = {int(a): d.T[a].right(eye) for a in np.unique(action)}     # T[a] as [S, S']
    for l in range(N):
        succ = (l + 1) % N
        for q in range(M):
            a = int(action[l, q])
            row = (l * M + q) * S
            r[row:row + S] = d.R[a]
            T = dense[a]
            for o in range(d.O.shape[2]):
                col = (succ * M + int(nxt[l, q, o])) * S
                P[row:row + S, col:col + S] += T * d.O[a, :, o][None, :]
    v = np.linalg.solve(np.eye(n) - d.gamma * P, r)
    return v.reshape(N, M, S)


def _backup_layer(d: _Model, actions, edges, successors):
    """_backup for every node of a layer, the nodes of one action at once."""
    out = d.R[actions].copy()
    if successors is None:
        return out
    for a in np.unique(actions):
        nodes = np.flatnonzero(actions == a)
        # per node and next state, the successors' alphas weighted by P(o | next state)
        future = np.einsum("so,kos->sk", d.O[a], successors[edges[nodes]])
        out[nodes] += d.gamma * d.T[a].right(future).T
    return out


def _backup(d: _Model, a: int, edges, successors):
    value = d.R[a].copy()
    if successors is None:
        return value
    # for each observation, the successor's alpha weighted by P(o | next state)
    future = np.einsum("so,so->s", d.O[a], successors[edges].T)
    return value + d.gamma * d.T[a].right(future[:, None])[:, 0]


def _backward(d: _Model, action, nxt, alpha, beliefs, periodic: bool) -> int:
    """Per node with a belief, the best action and next node per observation."""
    N, M = action.shape
    changed = 0
    for l in range(N - 1, -1, -1):
        succ = (l + 1) % N if (periodic or l + 1 < N) else None
        if periodic:
            # every node's value may pass through every other: evaluate the whole graph
            alpha[:] = evaluate(d, action, nxt, True, alpha)
        elif succ is not None and succ != N - 1:
            # the successors' alphas, fresh: nodes below them may have changed
            after = (succ + 1) % N if (periodic or succ + 1 < N) else None
            alpha[succ] = _backup_layer(d, action[succ], nxt[succ],
                                        alpha[after] if after is not None else None)
        for q in range(M):
            b = beliefs[l, q]
            if b.sum() <= 0:
                continue
            b = b / b.sum()
            a0, e0 = int(action[l, q]), nxt[l, q].copy()
            best = _choose(d, b, a0, e0, alpha[succ] if succ is not None else None)
            for a in range(d.R.shape[0]):
                if a != a0:
                    cand = _choose(d, b, a, e0, alpha[succ] if succ is not None else None)
                    if cand[0] > best[0] + 1e-12:
                        best = cand
            _, a, edges = best
            if a != a0 or not np.array_equal(edges, e0):
                changed += 1
                action[l, q], nxt[l, q] = a, edges
                alpha[l, q] = _backup(d, a, edges, alpha[succ] if succ is not None else None)
    return changed


def _choose(d: _Model, b, a: int, current, successors):
    """(value, a, edges) of action a at belief b with the best successor per
    observation (the current one unless another is strictly better)."""
    value = float(b @ d.R[a])
    if successors is None:
        return value, a, current.copy()
    after = d.T[a].left(b[None, :])[0]
    by_obs = after[None, :] * d.O[a].T                   # [n_obs, S]
    scores = by_obs @ successors.T                       # [n_obs, M]
    edges = current.copy()
    keep = scores[np.arange(len(edges)), current]
    better = scores.max(axis=1) > keep + 1e-12
    edges[better] = np.argmax(scores[better], axis=1)
    return value + d.gamma * float(scores[np.arange(len(edges)), edges].sum()), a, edges


def _seed_unused(d: _Model, action, beliefs, rng) -> None:
    """A node no belief reaches gets one from a sampled history: a node of the layer
    before, a random action, one of its observations by probability."""
    N, M, S = beliefs.shape
    for l in range(1, N):
        sources = [q for q in range(M) if beliefs[l - 1, q].sum() > 0]
        for q in range(M):
            if beliefs[l, q].sum() > 0 or not sources:
                continue
            b = beliefs[l - 1, sources[rng.integers(len(sources))]]
            b = b / b.sum()
            a = int(rng.integers(d.R.shape[0]))
            after = d.T[a].left(b[None, :])[0]
            p = after @ d.O[a]
            if p.sum() <= 0:
                continue
            o = int(rng.choice(len(p), p=p / p.sum()))
            beliefs[l, q] = after * d.O[a, :, o]


def _periods(gamma: float, length: int) -> int:
    horizon = 1000 if gamma >= 1 else int(min(np.ceil(np.log(1e-3) / np.log(gamma)), 1000))
    return max(1, int(np.ceil(horizon / length)))


def to_model_graph(plan: FlatPlan, flat, model) -> PolicyGraph:
    """The flat plan in the Model's own observation symbols (the flat model merges
    symbols with the same name; actions are in the same order)."""
    names = list(model.obs_names)
    merged = list(dict.fromkeys(names))
    sym_to_obs = np.array([merged.index(n) for n in names])
    g = plan.graph
    return PolicyGraph(g.action.copy(), g.next[:, :, sym_to_obs].copy(), g.value.copy(),
                       g.reach.copy(), g.periodic)
