"""The flat model of a compiled task, enumerated by its own kernels.

`ipu export`'s enumeration (compiler/export.py) walks every outcome of every step with
the reference interpreter: exact for any task, and about a millisecond per state. A
task whose effects draw no random numbers (its randomness is all in what it observes:
RockSample's sensor, a user's answers) needs none of that walk: one call of the compiled
``step`` gives the next state and the reward, and ``obs_likelihood`` gives every
symbol's probability. The breadth-first search over the reachable states then runs in
numba through the kernel table (runtime/kernel_table.py), a few microseconds a state, so
that RockSample(11,11)'s quarter of a million states take seconds.

The result is a ``SparseModel``: transitions in CSR rows per (action, state), and an
observation distribution per transition (not per next state, so nothing is split when
an observation reads the state before the step). Terminal states and illegal actions
loop back as in the export: reward 0, and the export's illegal penalty.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.typed import Dict

from ipu.compiler.reference import effects_draw

from .kernel_table import kernel_table, legal, obs_likelihood, step

LEGAL, ILLEGAL, TERMINAL = 0, 1, 2
_OK, _TOO_MANY, _FAULT = 0, 1, 2
# (state, action) rows the search may make: each takes about 40 + 16 * symbols bytes
# while it runs (twice that while its arrays double)
MAX_ROWS = 20_000_000


@dataclass
class SparseModel:
    """A POMDP as arrays: T in CSR rows (row a * S + s), per transition entry the
    observation distribution on arriving by it; R per action and state."""

    ptr: np.ndarray                   # int64 [A * S + 1]
    col: np.ndarray                   # int64 [nnz]: next state
    val: np.ndarray                   # float64 [nnz]: its probability
    obs: np.ndarray                   # float64 [nnz, Z]: P(o | s, a, next state)
    R: np.ndarray                     # float64 [A, S]
    gamma: float
    start_idx: np.ndarray             # int64: the start belief's support
    start_p: np.ndarray
    states: np.ndarray | None = None  # int32 [S, slots]: the task state of each (or None)

    @property
    def S(self) -> int:
        return self.R.shape[1]

    @property
    def A(self) -> int:
        return self.R.shape[0]

    @property
    def Z(self) -> int:
        return self.obs.shape[1]

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.S, self.A, self.Z

    @property
    def discount(self) -> float:
        return self.gamma


def from_flat(flat) -> SparseModel:
    """The SparseModel of an exported FlatModel (its O per next state copied onto every
    transition entry that arrives there)."""
    S, A, Z = flat.shape
    a, s, t = np.asarray(flat.T_index, np.int64).T
    p = np.asarray(flat.T_prob, np.float64)
    order = np.lexsort((t, s, a))
    a, s, t, p = a[order], s[order], t[order], p[order]
    ptr = np.searchsorted(a * S + s, np.arange(A * S + 1)).astype(np.int64)
    obs = np.ascontiguousarray(np.asarray(flat.O, np.float64)[a, t])
    start = np.asarray(flat.start, np.float64)
    start_idx = np.flatnonzero(start > 0).astype(np.int64)
    states = None
    if flat.sources and len(flat.sources) == S:
        states = np.array(flat.sources, np.int32)
    return SparseModel(ptr, t.astype(np.int64), p, obs, np.ascontiguousarray(flat.R, float),
                       float(flat.discount), start_idx,
                       start[start_idx] / start[start_idx].sum(), states)


# ---------------------------------------------------------------- the compiled search


@njit(cache=True)
def _hash(s):
    h = np.uint64(0x9E3779B97F4A7C15)
    for v in s:
        h = (h ^ np.uint64(np.uint32(v))) * np.uint64(0x100000001B3)
        h ^= h >> np.uint64(29)
    return np.int64(h)


@njit(cache=True)
def _grow2(a):
    out = np.empty((2 * a.shape[0], a.shape[1]), a.dtype)
    out[:a.shape[0]] = a
    return out


@njit(cache=True)
def _grow1(a):
    out = np.empty(2 * a.shape[0], a.dtype)
    out[:a.shape[0]] = a
    return out


@njit(cache=True)
def _explore(kernels, start, n_actions, sym_lo, sym_n, z_max, n_uniforms, t_slot,
             keep_t, status_slot, limit):
    """Breadth-first search from the start states. Per (state, action) row: the next
    state, the reward, the kind (LEGAL, ILLEGAL, TERMINAL) and the probability of each
    of the action's own symbols. Returns (code, states, nxt, reward, kind, sym_p, n,
    fault): code _TOO_MANY past ``limit`` states, _FAULT with the kernel's status."""
    L = start.shape[1]
    states = np.empty((max(1024, 2 * start.shape[0]), L), np.int32)
    index = Dict.empty(key_type=types.int64, value_type=types.int64)
    cap = states.shape[0] * n_actions
    nxt = np.empty(cap, np.int64)
    reward = np.zeros(cap)
    kind = np.zeros(cap, np.int8)
    sym_p = np.zeros((cap, z_max))
    u = np.zeros(max(1, n_uniforms))
    out = np.empty(L, np.int32)
    n = 0
    for i in range(start.shape[0]):
        states[n] = start[i]
        index[_hash(start[i])] = n
        n += 1
    head = 0
    while head < n:
        s = states[head]
        while (head + 1) * n_actions > nxt.shape[0]:
            nxt, reward, kind, sym_p = (_grow1(nxt), _grow1(reward), _grow1(kind),
                                        _grow2(sym_p))
        for a in range(n_actions):
            r = head * n_actions + a
            reward[r] = 0.0
            sym_p[r] = 0.0
            if s[status_slot] != 0:
                kind[r], nxt[r] = TERMINAL, head
                continue
            if not legal(kernels, s, a):
                kind[r], nxt[r] = ILLEGAL, head
                continue
            out[:] = s
            _, rew, status = step(kernels, s, a, out, u)
            if status < 0:
                return _FAULT, states[:n], nxt, reward, kind, sym_p, head, status
            for k in range(sym_n[a]):
                q = obs_likelihood(kernels, s, a, out, sym_lo[a] + k)
                if q < 0:
                    return _FAULT, states[:n], nxt, reward, kind, sym_p, head, int(q)
                sym_p[r, k] = q
            if not keep_t:
                out[t_slot] = 0
            h = _hash(out)
            j = -1
            if h in index:
                j = index[h]
                for x in range(L):
                    if states[j, x] != out[x]:       # a 64-bit collision: give up
                        return _FAULT, states[:n], nxt, reward, kind, sym_p, head, 0
            else:
                if n >= limit:
                    return _TOO_MANY, states[:n], nxt, reward, kind, sym_p, head, 0
                if n == states.shape[0]:
                    states = _grow2(states)
                states[n] = out
                index[h] = n
                j = n
                n += 1
            kind[r], nxt[r], reward[r] = LEGAL, j, rew
        head += 1
    return _OK, states[:n], nxt, reward, kind, sym_p, n, 0


# ---------------------------------------------------------------- from a Model


class CannotBuild(Exception):
    """The task's steps draw random numbers in their effects (use the export)."""


def build(model, limit: int) -> SparseModel:
    """The SparseModel of a compiled model whose effects draw nothing. Raises
    CannotBuild when they do, and GroundingError past ``limit`` states (or MAX_ROWS
    state-action pairs) or on a fault."""
    from ipu.compiler.errors import GroundingError
    from ipu.compiler.export import _needs_time, _too_many, illegal_penalty

    from .prior import initial_support
    task = model.task
    if effects_draw(task):
        raise CannotBuild(f"the effects of task '{task.name}' draw random numbers")
    lay = model.layout
    limit = min(limit, MAX_ROWS // max(1, model.n_actions))
    keep_t = _needs_time(task)
    support = initial_support(*model.prior_tables(), model.sample_initial(1, 0)[0],
                              model.starts)
    start = np.array([s for s, _ in support], np.int32)
    if not keep_t:
        start[:, lay.t] = 0
    p0 = np.array([p for _, p in support])
    if len(start) > limit:
        raise _too_many(task, limit, 0)
    sigs = [model.alphabet.signature_of(g.schema) for g in task.ground_actions]
    sym_lo = np.array([g.offset for g in sigs], np.int64)
    sym_n = np.array([g.size for g in sigs], np.int64)
    code, states, nxt, reward, kind, sym_p, n, fault = _explore(
        kernel_table(model.kernels), np.ascontiguousarray(start), model.n_actions, sym_lo,
        sym_n, int(sym_n.max()), max(1, model.n_uniforms), lay.t, keep_t, lay.status, limit)
    if code == _TOO_MANY:
        raise _too_many(task, limit, n)
    if code == _FAULT:
        state = model.describe_state(states[min(n, len(states) - 1)])
        why = model.fault_message(fault) if fault < 0 else "two states share a 64-bit hash"
        raise GroundingError(f"enumerating the states of task '{task.name}' stopped at "
                             f"{state}: {why}", None, "`ipu test` finds where the model faults")
    A, S = model.n_actions, n
    nxt, reward, kind, sym_p = nxt[:S * A], reward[:S * A], kind[:S * A], sym_p[:S * A]
    merged = list(dict.fromkeys(model.obs_names))
    sym_to_obs = np.array([merged.index(name) for name in model.obs_names], np.int64)
    obs = np.zeros((S * A, len(merged)))
    acts = np.tile(np.arange(A), S)
    for a in range(A):
        rows = acts == a
        own = sym_to_obs[sym_lo[a]:sym_lo[a] + sym_n[a]]
        stepped, looped = rows & (kind == LEGAL), rows & (kind != LEGAL)
        for k, o in enumerate(own):
            obs[stepped, o] += sym_p[stepped, k]
            obs[looped, o] += 1.0 / len(own)
    total = obs.sum(axis=1)
    if np.abs(total - 1).max() > 1e-9:
        bad = int(np.argmax(np.abs(total - 1)))
        raise GroundingError(f"the observations of {model.action_names[bad % A]} in state "
                             f"{model.describe_state(states[bad // A])} have total "
                             f"probability {total[bad]:g}", None,
                             "the probabilities of a channel's values must sum to 1")
    legal_rewards = reward[kind == LEGAL]
    penalty = illegal_penalty(float(min(legal_rewards.min(initial=0), 0)),
                              float(max(legal_rewards.max(initial=0), 0)), task, S)
    reward = np.where(kind == ILLEGAL, penalty, reward)
    # rows of the CSR are a * S + s; the search made them s * A + a
    order = np.arange(S * A).reshape(S, A).T.ravel()
    return SparseModel(np.arange(S * A + 1, dtype=np.int64), nxt[order].astype(np.int64),
                       np.ones(S * A), np.ascontiguousarray(obs[order]),
                       np.ascontiguousarray(reward.reshape(S, A).T), float(task.discount),
                       np.arange(len(start), dtype=np.int64), p0 / p0.sum(), states)


# ---------------------------------------------------------------- mixed observability


@dataclass
class Classes:
    """The states grouped by what the robot sees of them (all but the hidden slots),
    when that grouping is known at every step: the class after a step is one for each
    (class before, action, observation). Then every belief lies in one class, and a
    value function needs entries for that class's states only."""

    of: np.ndarray                    # int64 [S]: class of each state
    local: np.ndarray                 # int64 [S]: its index within the class
    ptr: np.ndarray                   # int64 [C + 1]: class c's states are members[ptr[c]:ptr[c+1]]
    members: np.ndarray               # int64 [S]
    after: np.ndarray                 # int64 [C, A, Z]: the class after (action, symbol), -1 never

    @property
    def count(self) -> int:
        return len(self.ptr) - 1


def one_class(S: int, A: int, Z: int) -> Classes:
    """Every state in one class: the plain POMDP."""
    idx = np.arange(S, dtype=np.int64)
    return Classes(np.zeros(S, np.int64), idx, np.array([0, S], np.int64), idx,
                   np.zeros((1, A, Z), np.int64))


def observable_classes(sm: SparseModel, hidden_slots) -> Classes:
    """The classes by visible slots when every step keeps them known (and the start
    belief lies in one class); else one class."""
    S, A, Z = sm.shape
    if sm.states is None or not len(hidden_slots):
        return one_class(S, A, Z)
    visible = np.setdiff1d(np.arange(sm.states.shape[1]), hidden_slots)
    _, of = np.unique(sm.states[:, visible], axis=0, return_inverse=True)
    of = of.astype(np.int64).ravel()
    C = int(of.max()) + 1
    if len(np.unique(of[sm.start_idx])) != 1 or C == 1:
        return one_class(S, A, Z)
    rows = np.repeat(np.arange(A * S, dtype=np.int64), np.diff(sm.ptr))
    entry, o = np.nonzero(sm.obs > 0)
    key = (of[rows[entry] % S] * A + rows[entry] // S) * Z + o
    target = of[sm.col[entry]]
    order = np.lexsort((target, key))
    key, target = key[order], target[order]
    same = key[1:] == key[:-1]
    if np.any(same & (target[1:] != target[:-1])):
        return one_class(S, A, Z)
    after = -np.ones(C * A * Z, np.int64)
    after[key] = target
    members = np.argsort(of, kind="stable").astype(np.int64)
    ptr = np.searchsorted(of[members], np.arange(C + 1)).astype(np.int64)
    local = np.empty(S, np.int64)
    local[members] = np.arange(S) - ptr[of[members]]
    return Classes(of, local, ptr, members, after.reshape(C, A, Z))
