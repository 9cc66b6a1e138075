"""HSVI: heuristic search value iteration over a flat POMDP, with both bounds.

Smith & Simmons, "Heuristic search value iteration for POMDPs" (UAI 2004) and
"Point-based POMDP algorithms: improved analysis and implementation" (UAI 2005). The
value at every belief is kept between two bounds:

- a lower bound: alpha vectors, each the exact value of a conditional plan (its action
  and, per observation, the vector to continue with), starting from the blind plans
  (one action forever). Following the best plan at the start belief earns the lower
  bound in expectation, so the policy this returns is worth what it says.
- an upper bound: the fully observable (MDP) values at the corners of the belief
  simplex, tightened by points (belief, value) through the sawtooth interpolation.

A trial walks down from the start belief, taking the action the upper bound likes best
and the observation whose successor has the largest weighted excess gap, until the gap
there is below ``epsilon * gamma^-depth``; on the way back every belief on the path gets
a backup of both bounds. The gap at the start belief is a certificate: the optimum lies
between the two numbers.

Beliefs are sparse (the states they allow), so a task's states may number hundreds of
thousands when its beliefs stay narrow. Where what the robot sees of the state (its
visible slots) is known after every step, as RockSample's cell is, every belief lies
in one observable class, and a vector needs values for that class's states only: the
lower bound keeps its vectors per class (the mixed observability of Ong et al.,
"Planning under uncertainty for robotic tasks with mixed observability", 2010), a
vector of RockSample(11,11) 2,048 values rather than 270,336.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .flat_build import SparseModel, from_flat, observable_classes, one_class
from .graph import PolicyGraph
from .pbvi import require_solvable

MAX_STATES = 1_000_000                # what the solver takes
EXPORT_STATES = 100_000               # what the interpreter enumerates (a task whose
                                      # effects draw random numbers)
MAX_DEPTH = 500
DEFAULT_TIME_LIMIT = 120.0            # seconds, when the caller gives none
# Bytes the bounds may take (vectors and points); the trials stop there, the bounds so
# far kept. A model without observable classes has vectors as long as its states.
MEMORY_BUDGET = 4 << 30


class _Full(Exception):
    """The bounds would outgrow the memory budget."""


@dataclass
class HSVIResult:
    lower: float                      # at the start belief: the policy's value
    upper: float                      # at the start belief: no policy does better
    graph: PolicyGraph                # flat actions and observations; one periodic layer
    trials: int
    backups: int
    vectors: int
    points: int
    seconds: float
    converged: bool                   # the gap closed to ``target_gap``
    timed_out: bool
    history: list = field(default_factory=list)   # (trial, lower, upper, seconds)
    out_of_memory: bool = False       # stopped at the memory budget

    @property
    def gap(self) -> float:
        return self.upper - self.lower


class _Flat:
    """The model as numba-friendly arrays (a SparseModel) and its observable classes."""

    def __init__(self, model, hidden_slots=None):
        sm = model if isinstance(model, SparseModel) else from_flat(model)
        require_solvable(sm, MAX_STATES, "HSVI")
        if not np.isfinite(sm.R).all():
            raise ValueError("HSVI needs finite rewards; the model has a reward of "
                             f"{sm.R[~np.isfinite(sm.R)].flat[0]}")
        self.ptr, self.col, self.val = sm.ptr, sm.col, sm.val
        self.O = np.ascontiguousarray(sm.obs)                    # [nnz, Z]
        self.R = np.ascontiguousarray(sm.R)                      # [A, S]
        self.gamma = sm.gamma
        self.S, self.A, self.Z = sm.shape
        self.start_idx, self.start_p = sm.start_idx, sm.start_p
        self.classes = (one_class(*sm.shape) if hidden_slots is None
                        else observable_classes(sm, hidden_slots))


# ---------------------------------------------------------------- kernels


@njit(cache=True)
def _mdp_values(ptr, col, val, R, gamma, S, A, tol):
    """The fully observable optimum per state: an upper bound at the corners."""
    V = np.zeros(S)
    for _ in range(100_000):
        delta = 0.0
        for s in range(S):
            best = -np.inf
            for a in range(A):
                q = R[a, s]
                r = a * S + s
                for j in range(ptr[r], ptr[r + 1]):
                    q += gamma * val[j] * V[col[j]]
                if q > best:
                    best = q
            d = abs(best - V[s])
            if d > delta:
                delta = d
            V[s] = best
        if delta < tol:
            break
    return V


@njit(cache=True)
def _blind_values(ptr, col, val, R, gamma, S, A, tol):
    """The value of one action forever, per action and state: plans of the lower bound."""
    V = np.zeros((A, S))
    for a in range(A):
        for _ in range(100_000):
            delta = 0.0
            for s in range(S):
                q = R[a, s]
                r = a * S + s
                for j in range(ptr[r], ptr[r + 1]):
                    q += gamma * val[j] * V[a, col[j]]
                d = abs(q - V[a, s])
                if d > delta:
                    delta = d
                V[a, s] = q
            if delta < tol:
                break
    return V


@njit(cache=True)
def _after(ptr, col, val, O, S, Z, b_idx, b_p, a, acc, slot, touched):
    """The joint distribution of (next state, observation) after action a from belief
    b, sparse: (states, mass[state, symbol]). ``acc`` [S, Z], ``slot``, ``touched`` [S]
    are scratch (slot all -1 on entry and on return)."""
    n = 0
    for i in range(b_idx.shape[0]):
        r = a * S + b_idx[i]
        for j in range(ptr[r], ptr[r + 1]):
            t = col[j]
            if slot[t] < 0:
                slot[t] = n
                touched[n] = t
                acc[n] = 0.0
                n += 1
            q = b_p[i] * val[j]
            for o in range(Z):
                acc[slot[t], o] += q * O[j, o]
    idx = touched[:n].copy()
    mass = acc[:n].copy()
    for i in range(n):
        slot[idx[i]] = -1
    return idx, mass


@njit(cache=True)
def _lower_at(pool, vec_off, vec_link, first, local, idx, w):
    """max_k alpha_k . w over the vectors of one class (``first``: its latest vector,
    ``vec_link``: the one before each); w need not be normalised. A vector of the class
    holds its states' values contiguously from ``vec_off[k]``, in ``local`` order."""
    best, arg = -np.inf, -1
    k = first
    while k >= 0:
        off = vec_off[k]
        v = 0.0
        for i in range(idx.shape[0]):
            v += pool[off + local[idx[i]]] * w[i]
        if v > best:
            best, arg = v, k
        k = vec_link[k]
    return best, arg


@njit(cache=True)
def _upper_at(corner, pt_ptr, pt_idx, pt_p, pt_gain, head, link, idx, p, dense):
    """The sawtooth upper bound at the normalised belief (idx, p). A point helps only
    when its support lies inside the belief's, so only the points whose first support
    state the belief allows are looked at (``head[s]``: the latest such point of state
    s, ``link[k]``: the one before it). ``dense``: scratch of size S, zero on entry and
    on return."""
    base = 0.0
    for i in range(idx.shape[0]):
        dense[idx[i]] = p[i]
        base += corner[idx[i]] * p[i]
    best = base
    for i in range(idx.shape[0]):
        k = head[idx[i]]
        while k >= 0:
            ratio = np.inf
            for j in range(pt_ptr[k], pt_ptr[k + 1]):
                r = dense[pt_idx[j]] / pt_p[j]
                if r < ratio:
                    ratio = r
                    if ratio == 0.0:
                        break
            if ratio > 0.0 and ratio < np.inf:
                v = base + ratio * pt_gain[k]
                if v < best:
                    best = v
            k = link[k]
    for i in range(idx.shape[0]):
        dense[idx[i]] = 0.0
    return best


@njit(cache=True)
def _observed(idx, mass, o):
    """The next states seen with symbol o and their (unnormalised) weights."""
    n = 0
    for i in range(idx.shape[0]):
        if mass[i, o] > 0:
            n += 1
    out_idx = np.empty(n, np.int64)
    out_w = np.empty(n)
    n = 0
    for i in range(idx.shape[0]):
        if mass[i, o] > 0:
            out_idx[n] = idx[i]
            out_w[n] = mass[i, o]
            n += 1
    return out_idx, out_w


@njit(cache=True)
def _expand(ptr, col, val, O, R, gamma, S, A, Z, b_idx, b_p, c, after_cls, pool, vec_off,
            vec_link, cls_head, local, corner, pt_ptr, pt_idx, pt_p, pt_gain, head, link,
            acc, slot, touched, dense, with_lower):
    """Per action the backed-up lower and upper bounds at b (in class c); per (action,
    observation) its probability, the best vector for the successor, and the
    successor's bounds."""
    q_low = np.zeros(A)
    q_up = np.zeros(A)
    prob = np.zeros((A, Z))
    arg = np.zeros((A, Z), np.int64)
    low = np.zeros((A, Z))
    up = np.zeros((A, Z))
    for a in range(A):
        r = 0.0
        for i in range(b_idx.shape[0]):
            r += b_p[i] * R[a, b_idx[i]]
        q_low[a] = r
        q_up[a] = r
        idx, mass = _after(ptr, col, val, O, S, Z, b_idx, b_p, a, acc, slot, touched)
        for o in range(Z):
            nxt = after_cls[c, a, o]
            if nxt >= 0:
                # a symbol b does not see continues with the blind plan of the class it
                # leads to (vector nxt * A + a): valid there, and it adds no nodes
                arg[a, o] = nxt * A + a
            po = 0.0
            for i in range(idx.shape[0]):
                po += mass[i, o]
            prob[a, o] = po
            if po <= 1e-15:
                continue
            o_idx, w = _observed(idx, mass, o)
            if with_lower:
                v, k = _lower_at(pool, vec_off, vec_link, cls_head[nxt], local, o_idx, w)
                arg[a, o] = k
                low[a, o] = v / po
                q_low[a] += gamma * v
            u = _upper_at(corner, pt_ptr, pt_idx, pt_p, pt_gain, head, link, o_idx,
                          w / po, dense)
            up[a, o] = u
            q_up[a] += gamma * po * u
    return q_low, q_up, prob, arg, low, up


@njit(cache=True)
def _successor(ptr, col, val, O, S, Z, b_idx, b_p, a, o, acc, slot, touched):
    idx, mass = _after(ptr, col, val, O, S, Z, b_idx, b_p, a, acc, slot, touched)
    o_idx, w = _observed(idx, mass, o)
    return o_idx, w / w.sum()


@njit(cache=True)
def _new_alpha(ptr, col, val, O, R, gamma, S, Z, a, arg_a, members, lo, hi, local, pool,
               vec_off, off):
    """pool[off + i] for the i-th state s of the class (members[lo:hi]):
    R[a, s] + gamma * sum_s' T(s, a, s') sum_o O(o | s, a, s') alpha_{arg[o]}(s')."""
    for m in range(lo, hi):
        s = members[m]
        v = R[a, s]
        r = a * S + s
        for j in range(ptr[r], ptr[r + 1]):
            t = col[j]
            f = 0.0
            for o in range(Z):
                q = O[j, o]
                if q > 0:
                    f += q * pool[vec_off[arg_a[o]] + local[t]]
            v += gamma * val[j] * f
        pool[off + m - lo] = v


# ---------------------------------------------------------------- the solver


class _Bounds:
    """The growing lower bound (vectors per class and their plans) and upper bound
    (points)."""

    def __init__(self, m: _Flat, blind: np.ndarray, corner: np.ndarray,
                 budget: int = MEMORY_BUDGET):
        self.m = m
        self.budget = budget
        A, S, Z = m.A, m.S, m.Z
        cl = m.classes
        C = cl.count
        # the blind plans, one vector per (class, action): vector c * A + a
        capacity = max(64, 2 * C * A)
        self.pool = np.zeros(max(2 * S * A, 1 << 16))
        self.used = 0
        self.vec_off = np.zeros(capacity, np.int64)
        self.vec_link = -np.ones(capacity, np.int64)
        self.vec_cls = np.zeros(capacity, np.int64)
        self.cls_head = -np.ones(C, np.int64)
        self.plan_action = np.zeros(capacity, np.int64)
        self.plan_next = np.zeros((capacity, Z), np.int64)
        self.plan_value = np.zeros(capacity)              # at the belief it was made for
        self.K = 0
        for c in range(C):
            states = cl.members[cl.ptr[c]:cl.ptr[c + 1]]
            for a in range(A):
                self._store(c, a, blind[a, states], float(blind[a, states].mean()))
        for c in range(C):
            for a in range(A):
                after = cl.after[c, a]
                self.plan_next[c * A + a] = np.where(after >= 0, after * A + a, c * A + a)
        start_cls = cl.of[m.start_idx[0]]
        self.plan_value[start_cls * A:(start_cls + 1) * A] = blind[:, m.start_idx] @ m.start_p
        self.corner = corner
        # points: arrays with room to grow (the first P, and pt_ptr[P] entries, in use)
        self.pt_ptr = np.zeros(1025, np.int64)
        self.pt_idx = np.zeros(65536, np.int64)
        self.pt_p = np.zeros(65536)
        self.pt_gain = np.zeros(1024)
        self.head = -np.ones(S, np.int64)
        self.link = np.zeros(1024, np.int64)
        self.P = 0
        self.acc = np.zeros((S, Z))
        self.slot = -np.ones(S, np.int64)
        self.touched = np.zeros(S, np.int64)
        self.dense = np.zeros(S)
        self.backups = 0

    def class_of(self, b) -> int:
        return int(self.m.classes.of[b[0][0]])

    def expand(self, b, with_lower=True):
        m, f, cl = self, self.m, self.m.classes
        return _expand(f.ptr, f.col, f.val, f.O, f.R, f.gamma, f.S, f.A, f.Z, b[0], b[1],
                       self.class_of(b), cl.after, m.pool, m.vec_off, m.vec_link,
                       m.cls_head, cl.local, m.corner, m.pt_ptr, m.pt_idx, m.pt_p,
                       m.pt_gain, m.head, m.link, m.acc, m.slot, m.touched, m.dense,
                       with_lower)

    def best(self, b) -> tuple[float, int]:
        """The lower bound at b and the vector that gives it."""
        c = self.class_of(b)
        return _lower_at(self.pool, self.vec_off, self.vec_link, self.cls_head[c],
                         self.m.classes.local, b[0], b[1])

    def lower(self, b) -> float:
        return self.best(b)[0]

    def upper(self, b) -> float:
        return _upper_at(self.corner, self.pt_ptr, self.pt_idx, self.pt_p, self.pt_gain,
                         self.head, self.link, b[0], b[1], self.dense)

    def successor(self, b, a: int, o: int):
        f = self.m
        return _successor(f.ptr, f.col, f.val, f.O, f.S, f.Z, b[0], b[1], a, o, self.acc,
                          self.slot, self.touched)

    def update(self, b) -> tuple[float, float]:
        """Back up both bounds at b; returns (lower, upper) there after the backup."""
        q_low, q_up, _, arg, _, _ = self.expand(b)
        self.backups += 1
        a = int(np.argmax(q_low))
        low, up = self.lower(b), self.upper(b)
        if q_low[a] > low + 1e-12:
            self._add_vector(self.class_of(b), a, arg[a], float(q_low[a]))
            low = q_low[a]
        if q_up.max() < up - 1e-12:
            self._add_point(b, float(q_up.max()))
            up = float(q_up.max())
        return low, up

    def nbytes(self) -> int:
        return (self.pool.nbytes + self.pt_idx.nbytes + self.pt_p.nbytes
                + self.plan_next.nbytes + 5 * self.vec_off.nbytes)

    def _grow(self, name: str) -> None:
        """Double one of the big arrays, unless that passes the memory budget."""
        array = getattr(self, name)
        if self.nbytes() + array.nbytes > self.budget:
            raise _Full(name)
        setattr(self, name, _grown(array))

    def _room(self, size: int) -> int:
        """The offset of ``size`` free entries of the pool (and a free vector slot)."""
        while self.used + size > len(self.pool):
            self._grow("pool")
        if self.K == len(self.vec_off):
            if self.nbytes() + self.plan_next.nbytes + 5 * self.vec_off.nbytes > self.budget:
                raise _Full("vectors")
            for name in ("vec_off", "vec_link", "vec_cls", "plan_action", "plan_next",
                         "plan_value"):
                setattr(self, name, _grown(getattr(self, name)))
        off = self.used
        self.used += size
        return off

    def _store(self, c: int, a: int, values, value: float) -> int:
        off = self._room(len(values))
        self.pool[off:off + len(values)] = values
        return self._link(c, a, off, value)

    def _link(self, c: int, a: int, off: int, value: float) -> int:
        k = self.K
        self.vec_off[k], self.vec_cls[k] = off, c
        self.vec_link[k], self.cls_head[c] = self.cls_head[c], k
        self.plan_action[k], self.plan_value[k] = a, value
        self.K += 1
        return k

    def _add_vector(self, c: int, a: int, successors, value: float) -> None:
        f, cl = self.m, self.m.classes
        lo, hi = int(cl.ptr[c]), int(cl.ptr[c + 1])
        off = self._room(hi - lo)
        _new_alpha(f.ptr, f.col, f.val, f.O, f.R, f.gamma, f.S, f.Z, a,
                   np.ascontiguousarray(successors), cl.members, lo, hi, cl.local,
                   self.pool, self.vec_off, off)
        k = self._link(c, a, off, value)
        self.plan_next[k] = successors

    def _add_point(self, b, value: float) -> None:
        idx, p = b
        P, used = self.P, int(self.pt_ptr[self.P])
        if P + 1 == len(self.pt_gain):
            self.pt_gain = _grown(self.pt_gain)
            self.link = _grown(self.link)
            self.pt_ptr = _grown(self.pt_ptr)
        while used + len(idx) > len(self.pt_idx):
            self._grow("pt_idx")
            self._grow("pt_p")
        self.pt_idx[used:used + len(idx)] = idx
        self.pt_p[used:used + len(idx)] = p
        self.pt_ptr[P + 1] = used + len(idx)
        self.pt_gain[P] = value - float(self.corner[idx] @ p)
        first = int(idx.min())
        self.link[P] = self.head[first]
        self.head[first] = P
        self.P += 1


def _grown(array: np.ndarray) -> np.ndarray:
    """The array with twice the room (along its first axis), its contents kept."""
    out = np.zeros((2 * len(array),) + array.shape[1:], array.dtype)
    out[:len(array)] = array
    return out


def solve_hsvi(flat, time_limit: float = 60.0, target_gap: float = 1e-3,
               max_trials: int = 1_000_000, progress=None, hidden_slots=None,
               memory_budget: int = MEMORY_BUDGET) -> HSVIResult:
    """Trials from the start belief until the gap there is below ``target_gap``, the
    time limit has passed (checked between trials) or the bounds would pass
    ``memory_budget`` bytes. ``flat``: a FlatModel or a SparseModel; with the task's
    ``hidden_slots`` the lower bound keeps its vectors per observable class
    (flat_build.observable_classes) when the task allows it."""
    started = time.perf_counter()
    m = _Flat(flat, hidden_slots)
    tol = 1e-6 * (1 - m.gamma)
    corner = _mdp_values(m.ptr, m.col, m.val, m.R, m.gamma, m.S, m.A, tol)
    blind = _blind_values(m.ptr, m.col, m.val, m.R, m.gamma, m.S, m.A, tol)
    bounds = _Bounds(m, blind, corner, memory_budget)
    root = (m.start_idx, m.start_p)
    full = False
    try:
        bounds.update(root)
    except _Full:
        full = True
    low, up = bounds.lower(root), bounds.upper(root)
    history, trials, timed_out = [(0, low, up, time.perf_counter() - started)], 0, False
    while up - low > target_gap and trials < max_trials and not full:
        if time.perf_counter() - started >= time_limit:
            timed_out = True
            break
        epsilon = 0.5 * (up - low)
        try:
            _trial(bounds, root, epsilon, m.gamma)
        except _Full:              # the bounds so far stay valid: stop here
            full = True
        low, up = bounds.lower(root), bounds.upper(root)
        trials += 1
        history.append((trials, low, up, time.perf_counter() - started))
        if progress:
            progress(trials, low, up, time.perf_counter() - started)
    graph = _plan_graph(bounds, root, low)
    return HSVIResult(low, up, graph, trials, bounds.backups, bounds.K, bounds.P,
                      time.perf_counter() - started, up - low <= target_gap, timed_out,
                      history, full)


def _trial(bounds: _Bounds, root, epsilon: float, gamma: float) -> None:
    """One HSVI trial: down by the upper bound's action and the observation of largest
    weighted excess, then both bounds backed up along the path, deepest first."""
    path, b = [], root
    for depth in range(MAX_DEPTH):
        # the stored bounds decide: a backed-up gap that is already small still needs
        # its backup, or the parents never see it
        if bounds.upper(b) - bounds.lower(b) <= epsilon * gamma ** -depth:
            break
        _, q_up, prob, _, _, up = bounds.expand(b, with_lower=False)
        path.append(b)
        a = int(np.argmax(q_up))
        low = np.array([bounds.lower(bounds.successor(b, a, o)) if prob[a, o] > 1e-15
                        else 0.0 for o in range(len(prob[a]))])
        excess = prob[a] * (up[a] - low - epsilon * gamma ** -(depth + 1))
        o = int(np.argmax(excess))
        if excess[o] <= 0:
            break
        b = bounds.successor(b, a, o)
    for b in reversed(path):
        bounds.update(b)


def _plan_graph(bounds: _Bounds, root, value: float) -> PolicyGraph:
    """The plans reachable from the best vector at the start belief, as one periodic
    layer (node 0 the start): a finite-state controller worth ``value``."""
    first = bounds.best(root)[1]
    order, seen = [first], {first: 0}
    for k in order:
        for n in bounds.plan_next[k]:
            if int(n) not in seen:
                seen[int(n)] = len(order)
                order.append(int(n))
    action = np.array([[bounds.plan_action[k] for k in order]], np.int32)
    nxt = np.array([[[seen[int(n)] for n in bounds.plan_next[k]] for k in order]], np.int32)
    values = np.array([[bounds.plan_value[k] for k in order]])
    values[0, 0] = value
    return PolicyGraph(action, nxt, values, np.ones_like(values), periodic=True)


def gap_text(result: HSVIResult) -> str:
    rel = result.gap / abs(result.upper) if result.upper else math.inf
    return (f"{result.lower:.4f} ≤ optimum ≤ {result.upper:.4f} (gap {result.gap:.4g}, "
            f"{100 * rel:.3g}%)")



def plan_hsvi(model, time_limit: float | None = None, seed: int = 0, particles: int = 1000,
              progress=None, max_states: int = MAX_STATES, max_trials: int = 1_000_000):
    """HSVI over the task's flat model: (graph in the model's own symbols, HSVIResult).
    Raises CheckError when the flat model has more than ``max_states`` states."""
    from .flat_pgi import FlatPlan, to_model_graph
    from .reach import measure_reach
    sparse = flat_model_of(model, max_states)
    result = solve_hsvi(sparse, DEFAULT_TIME_LIMIT if time_limit is None else time_limit,
                        max_trials=max_trials, progress=progress,
                        hidden_slots=model.hidden_slots)
    plan = FlatPlan(result.graph, result.lower, result.trials, result.converged,
                    result.seconds, result.history, result.timed_out)
    graph = to_model_graph(plan, None, model)
    S0 = model.sample_initial(particles, seed)
    measure_reach(model, graph, S0, np.full(len(S0), 1.0 / len(S0)), seed)
    return graph, result


def flat_model_of(model, max_states: int = MAX_STATES) -> SparseModel:
    """The task's flat model: enumerated by its compiled kernels when its effects draw
    no random numbers (seconds for 10^5 states), else by the reference interpreter
    (`ipu export`'s enumeration, up to EXPORT_STATES states)."""
    from ipu.compiler.export import enumerate_model
    from ipu.compiler.reference import effects_draw

    from .flat_build import build
    from .bound_passes import is_compiled
    if is_compiled(model) and not effects_draw(model.task):
        return build(model, max_states)
    return from_flat(enumerate_model(model.task, min(max_states, EXPORT_STATES)))


def warm_up() -> None:
    """Solve a two-state model, so that the solver's kernels are compiled (or loaded
    from numba's cache) before a task's first plan needs them."""
    from ipu.compiler.export import FlatModel
    T_index = np.array([[a, s, s] for a in range(2) for s in range(2)], np.int64)
    O = np.array([[[0.85, 0.15], [0.15, 0.85]], [[0.5, 0.5], [0.5, 0.5]]])
    R = np.array([[-1.0, -1.0], [10.0, -100.0]])
    flat = FlatModel(("left", "right"), ("listen", "open"), ("hear_left", "hear_right"), 0.9,
                     np.array([0.5, 0.5]), T_index, np.ones(4), O, R)
    solve_hsvi(flat, time_limit=10.0, target_gap=0.1)
