"""Perseus: randomized point-based value iteration over a flat POMDP.

Spaan & Vlassis, "Perseus: Randomized point-based value iteration for POMDPs", JAIR
24 (2005). A fixed belief set is gathered by random walks from the start belief; each
stage backs up randomly chosen beliefs until every belief of the set has improved (or
kept) its value, so one stage costs far fewer backups than beliefs. Stages repeat until
the Bellman residual on the belief set is below ``epsilon``. The start is the value of
the blind policies (repeat one action forever), a lower bound, so every vector is the
value of a real conditional plan.

>>> from ipu.runtime.pbvi import solve_perseus, evaluate_alpha_policy
>>> result = solve_perseus(flat, rng=np.random.default_rng(0))     # flat: a FlatModel
>>> result.value                                                   # at the start belief
>>> evaluate_alpha_policy(flat, result.policy, episodes=2000, rng=np.random.default_rng(1))

Each vector remembers its plan: its action and, per observation, the vector of the
previous stage to continue with. Following those plans from the start (``mode="plan"``)
earns ``result.value`` in expectation. Acting greedily on the final vectors
(``mode="greedy"``) can do worse off the belief set: Perseus keeps only vectors that are
best somewhere on it (RockSample(4,4): 18.0 by plan, about 16 greedily).

Transitions stay sparse; observations, rewards and the per-stage projections
G[a, o, s, k] are dense, which suits the small models ``ipu export`` produces (up to a
few thousand states).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

MAX_STATES = 5000


@dataclass(frozen=True)
class AlphaPolicy:
    """Alpha vectors with their actions, and the plan graph behind them.

    ``nodes[k]`` is the plan node of vector k. A node has an action and, per
    observation, a next node (``plan_next``); the blind plans loop on themselves.
    """

    alphas: np.ndarray                # [K, S]
    actions: np.ndarray               # [K] action indices
    nodes: np.ndarray                 # [K] node of each vector
    plan_action: np.ndarray           # [N] action of each node
    plan_next: np.ndarray             # [N, n_obs] next node per observation

    def value(self, belief: np.ndarray) -> float:
        return float(np.max(self.alphas @ belief))

    def action(self, belief: np.ndarray) -> int:
        return int(self.actions[np.argmax(self.alphas @ belief)])


@dataclass
class PerseusResult:
    value: float                      # at the start belief
    policy: AlphaPolicy
    stages: int
    converged: bool
    residual: float                   # max over the belief set of what one backup gains
    backups: int
    n_beliefs: int
    seconds: float
    history: list = field(default_factory=list)   # value at the start after each stage


class _Sparse:
    """One action's T[s, s'] as sorted nonzeros; every row has at least one."""

    def __init__(self, rows, cols, vals, S: int):
        order = np.lexsort((cols, rows))
        self.rows, self.cols, self.vals = rows[order], cols[order], vals[order]
        self.starts = np.searchsorted(self.rows, np.arange(S + 1))
        if np.any(np.diff(self.starts) == 0):
            raise ValueError("a transition row is empty (it must sum to 1)")
        self.by_col = np.argsort(self.cols, kind="stable")
        self.ucols, self.col_starts = np.unique(self.cols[self.by_col], return_index=True)
        self.S = S
        # for sampling: row + cumulative probability within the row, increasing
        sizes = np.diff(self.starts)
        total = np.cumsum(self.vals)
        first = self.starts[:-1]
        within = total - np.repeat(total[first] - self.vals[first], sizes)
        self.keys = self.rows + within / np.repeat(within[self.starts[1:] - 1], sizes)

    def right(self, X: np.ndarray) -> np.ndarray:
        """T @ X for X [S, K]."""
        return np.add.reduceat(self.vals[:, None] * X[self.cols], self.starts[:-1], axis=0)

    def left(self, B: np.ndarray) -> np.ndarray:
        """B @ T for beliefs B [n, S]."""
        Y = (B[:, self.rows] * self.vals)[:, self.by_col]
        out = np.zeros((len(B), self.S))
        out[:, self.ucols] = np.add.reduceat(Y, self.col_starts, axis=1)
        return out

    def sample(self, rng, states: np.ndarray) -> np.ndarray:
        """One next state per given state."""
        k = np.searchsorted(self.keys, states + rng.random(len(states)), side="right")
        return self.cols[np.minimum(k, self.starts[states + 1] - 1)]

    def row(self, s: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.starts[s], self.starts[s + 1]
        return self.cols[lo:hi], self.vals[lo:hi]


def require_solvable(flat, max_states: int, solver: str) -> None:
    """ValueError unless a point-based solver can take the flat model: at most
    ``max_states`` states, and a discount below 1 (else its values need not be finite)."""
    S = flat.shape[0]
    if S > max_states:
        raise ValueError(f"{S:,} states is too many for this {solver} solver "
                         f"(limit {max_states:,})")
    if not 0 < flat.discount < 1:
        raise ValueError(f"{solver} needs a discount below 1, not {flat.discount}")


@dataclass(frozen=True)
class _Model:
    """What the solver needs of a FlatModel: sparse T per action, dense O and R."""

    T: tuple                          # _Sparse per action
    O: np.ndarray                     # [A, S, n_obs]
    R: np.ndarray                     # [A, S]
    start: np.ndarray
    gamma: float

    @classmethod
    def of(cls, flat, max_states: int = MAX_STATES) -> "_Model":
        require_solvable(flat, max_states, "Perseus")
        S, A, _ = flat.shape
        a, s, t = np.asarray(flat.T_index).T
        p = np.asarray(flat.T_prob, float)
        T = tuple(_Sparse(s[a == k], t[a == k], p[a == k], S) for k in range(A))
        return cls(T, np.asarray(flat.O, float), np.asarray(flat.R, float),
                   np.asarray(flat.start, float), float(flat.discount))

    def update(self, b: np.ndarray, a: int, o: int) -> tuple[np.ndarray, float]:
        """The next belief after (a, o) and the probability of o."""
        nxt = self.T[a].left(b[None, :])[0] * self.O[a, :, o]
        p = nxt.sum()
        return (nxt / p if p > 0 else nxt), float(p)


# ---------------------------------------------------------------- beliefs


def collect_beliefs(d: _Model, n: int, rng: np.random.Generator,
                    depth: int | None = None) -> np.ndarray:
    """Up to ``n`` distinct beliefs met by random walks (random actions) from the start.

    A walk restarts at the start belief after ``depth`` steps (default 1 / (1 - γ)), so
    the set stays near the beliefs a good policy meets early, where values count most.
    """
    depth = depth or int(round(1 / (1 - d.gamma)))
    A, S = d.R.shape
    seen, beliefs = set(), []

    def add(b):
        key = tuple(np.round(b, 9))
        if key not in seen:
            seen.add(key)
            beliefs.append(b)

    add(d.start)
    tries = 0
    while len(beliefs) < n and tries < 20 * n:
        b, s = d.start, rng.choice(S, p=d.start)
        for _ in range(depth):
            a = int(rng.integers(A))
            cols, vals = d.T[a].row(s)
            s = int(cols[_sample(rng, vals)])
            o = _sample(rng, d.O[a, s])
            b, _ = d.update(b, a, o)
            add(b)
            tries += 1
            if len(beliefs) >= n:
                break
    return np.array(beliefs)


def _sample(rng, p) -> int:
    return min(int(np.searchsorted(np.cumsum(p), rng.random() * p.sum(), side="right")),
               len(p) - 1)


# ---------------------------------------------------------------- backups


def blind_policies(d: _Model, tolerance: float = 1e-9) -> np.ndarray:
    """The value of repeating one action forever, per action: a lower bound."""
    V = np.zeros_like(d.R)
    for _ in range(100_000):
        nxt = d.R + d.gamma * np.array([T.right(v[:, None])[:, 0] for T, v in zip(d.T, V)])
        if np.max(np.abs(nxt - V)) < tolerance:
            return nxt
        V = nxt
    return V


def projections(d: _Model, V: np.ndarray) -> np.ndarray:
    """G[s, a, o, k] = Σ_s' T[a, s, s'] · O[a, s', o] · V[k, s']: fixed during a stage.

    States first, so the rows of a belief's support are one contiguous block.
    """
    A, S, n_obs = d.O.shape
    G = np.empty((S, A, n_obs, len(V)))
    for a in range(A):
        for o in range(n_obs):
            G[:, a, o, :] = d.T[a].right(d.O[a, :, o, None] * V.T)
    return G


def backup(d: _Model, G: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """The best new vector at belief b, its action, and per observation the index of
    the vector it continues with."""
    S, A, n_obs, K = G.shape
    sup = np.flatnonzero(b)                                   # beliefs are mostly sparse
    scores = (b[sup] @ G[sup].reshape(len(sup), -1)).reshape(A, n_obs, K)
    best = np.argmax(scores, axis=2)                          # [A, n_obs]
    chosen = G[:, np.arange(A)[:, None], np.arange(n_obs)[None, :], best]   # [S, A, n_obs]
    alphas = d.R + d.gamma * chosen.sum(axis=2).T
    a = int(np.argmax(alphas @ b))
    return alphas[a], a, best[a]


def support_groups(B: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Beliefs grouped by their support: (belief indices, support states) per group."""
    groups: dict[bytes, list[int]] = {}
    nonzero = B > 0
    for i, row in enumerate(nonzero):
        groups.setdefault(np.packbits(row).tobytes(), []).append(i)
    return [(np.array(rows), np.flatnonzero(nonzero[rows[0]])) for rows in groups.values()]


def backed_up_values(d: _Model, G: np.ndarray, B: np.ndarray, groups=None) -> np.ndarray:
    """max_a [R(b, a) + γ Σ_o max_k b·G[:, a, o, k]] for every belief of B at once."""
    S, A, n_obs, K = G.shape
    out = np.empty(len(B))
    for rows, sup in groups or support_groups(B):
        scores = (B[np.ix_(rows, sup)] @ G[sup].reshape(len(sup), -1)).reshape(-1, A, n_obs, K)
        q = B[rows] @ d.R.T + d.gamma * scores.max(axis=3).sum(axis=2)
        out[rows] = q.max(axis=1)
    return out


class _Plans:
    """The growing plan graph: node → (action, next node per observation)."""

    def __init__(self, n_actions: int, n_obs: int):
        self.action = list(range(n_actions))                  # the blind plans first
        self.next = [[a] * n_obs for a in range(n_actions)]

    def add(self, a: int, successors) -> int:
        self.action.append(a)
        self.next.append(list(successors))
        return len(self.action) - 1


def solve_perseus(flat, n_beliefs: int = 1000, epsilon: float = 1e-3,
                  max_stages: int = 5000, rng: np.random.Generator | None = None,
                  time_limit: float | None = None, beliefs: np.ndarray | None = None
                  ) -> PerseusResult:
    """Perseus until the Bellman residual on the belief set is below ``epsilon``.

    The residual (the most any belief could still gain from one full backup) is only
    computed when a stage gains less than ``epsilon``: a stage alone can gain nothing
    by chance, when its first random belief is one the current vectors already suit.
    """
    t0 = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(0)
    d = _Model.of(flat)
    B = beliefs if beliefs is not None else collect_beliefs(d, n_beliefs, rng)
    V = blind_policies(d)
    plans = _Plans(*d.R.shape[:1], d.O.shape[2])
    nodes = np.arange(len(V))
    values = np.max(B @ V.T, axis=1)
    groups = support_groups(B)
    history, backups, converged, residual, stage = [], 0, False, np.inf, 0
    while stage < max_stages:
        G = projections(d, V)
        V_new, nodes_new, new_values, n = _stage(d, G, B, V, nodes, values, plans, rng)
        backups += n
        gain = float(np.max(new_values - values))
        if gain < epsilon:
            residual = float(np.max(backed_up_values(d, G, B, groups) - values))
            if residual < epsilon:
                converged = True
                break
        V, nodes, values = V_new, nodes_new, new_values
        stage += 1
        history.append(float(np.max(V @ d.start)))
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
    policy = AlphaPolicy(V, np.array(plans.action)[nodes], nodes, np.array(plans.action),
                         np.array(plans.next, dtype=np.int64))
    return PerseusResult(policy.value(d.start), policy, stage, converged, residual,
                         backups, len(B), time.perf_counter() - t0, history)


def _stage(d, G, B, V, nodes, values, plans: _Plans, rng, tol: float = 1e-9):
    """One Perseus stage: back up random not-yet-improved beliefs until none is left."""
    new_V, new_nodes = [], []
    new_values = np.full(len(B), -np.inf)
    todo = np.arange(len(B))
    while len(todo):
        i = int(rng.choice(todo))
        alpha, a, succ = backup(d, G, B[i])
        if alpha @ B[i] >= values[i]:
            node = plans.add(a, nodes[succ])
        else:                                  # no better here: keep the old best vector
            k = int(np.argmax(V @ B[i]))
            alpha, node = V[k], nodes[k]
        new_V.append(alpha)
        new_nodes.append(node)
        new_values = np.maximum(new_values, B @ alpha)
        new_values[i] = max(new_values[i], values[i])     # rounding must not keep i
        todo = np.flatnonzero(new_values < values - tol * (1 + np.abs(values)))
    return np.array(new_V), np.array(new_nodes), new_values, len(new_V)


# ---------------------------------------------------------------- evaluation


def evaluate_alpha_policy(flat, policy: AlphaPolicy, episodes: int = 1000,
                          rng: np.random.Generator | None = None, steps: int | None = None,
                          tolerance: float = 1e-2, mode: str = "plan"
                          ) -> tuple[float, float]:
    """Mean discounted return by simulation, and its 95% half-width.

    ``mode="plan"`` follows the plan of the best vector at the start (no beliefs
    needed); its expected return is the solver's value. ``mode="greedy"`` tracks the
    belief and takes the action of the best final vector at every step.
    Episodes run until an absorbing zero-reward state (a terminal one of the export) or
    until the discount makes the rest worth less than ``tolerance``.
    """
    if mode not in ("greedy", "plan"):
        raise ValueError(f"mode must be greedy or plan, not {mode!r}")
    rng = rng if rng is not None else np.random.default_rng(0)
    d = _Model.of(flat)
    if steps is None:
        scale = max(np.abs(d.R).max(), 1e-12) / (1 - d.gamma)
        steps = max(1, int(np.ceil(np.log(tolerance / scale) / np.log(d.gamma))))
    done_state = _absorbing(d)
    s = _sample_rows(rng, np.tile(d.start, (episodes, 1)))
    b = np.tile(d.start, (episodes, 1)) if mode == "greedy" else None
    node = np.full(episodes, policy.nodes[np.argmax(policy.alphas @ d.start)])
    ret = np.zeros(episodes)
    live = ~done_state[s]
    for t in range(steps):
        idx = np.flatnonzero(live)
        if not len(idx):
            break
        if mode == "greedy":
            a = policy.actions[np.argmax(b[idx] @ policy.alphas.T, axis=1)]
        else:
            a = policy.plan_action[node[idx]]
        ret[idx] += d.gamma ** t * d.R[a, s[idx]]
        for act in np.unique(a):
            e = idx[a == act]
            s2 = d.T[act].sample(rng, s[e])
            o = _sample_rows(rng, d.O[act, s2])
            if mode == "greedy":
                nxt = d.T[act].left(b[e]) * d.O[act][:, o].T
                b[e] = nxt / nxt.sum(axis=1, keepdims=True)
            else:
                node[e] = policy.plan_next[node[e], o]
            s[e] = s2
        live[idx] = ~done_state[s[idx]]
    half = 1.96 * ret.std(ddof=1) / np.sqrt(episodes) if episodes > 1 else float("inf")
    return float(ret.mean()), float(half)


def _absorbing(d: _Model) -> np.ndarray:
    """States every action keeps with probability 1 and reward 0 (terminal ones)."""
    stay = np.ones(len(d.start), bool)
    for T in d.T:
        loop = (T.rows == T.cols) & np.isclose(T.vals, 1.0)
        stay &= np.isin(np.arange(len(d.start)), T.rows[loop])
    return stay & np.all(d.R == 0, axis=0)


def _sample_rows(rng, P: np.ndarray) -> np.ndarray:
    c = np.cumsum(P, axis=1)
    u = rng.random(len(P)) * c[:, -1]
    return np.minimum((c <= u[:, None]).sum(axis=1), P.shape[1] - 1)
