"""Flat export: enumerate a small task's reachable states and write Cassandra's .pomdp.

>>> from ipu.app.exports import write_pomdp
>>> from ipu.compiler.export import enumerate_model
>>> flat = enumerate_model(task)                   # task: a checked TaskIR
>>> write_pomdp(flat, "tiger.pomdp")

The reachable space is found by breadth-first search with the reference interpreter
from every state in the support of the initial belief; each step's outcomes are
enumerated exactly by a depth-first walk over choice scripts. What the flat format
cannot say is translated as follows (and written into the file's header):

- terminal states (goal, risk, horizon) are absorbing: every action loops, reward 0;
- an illegal action (precondition false, no question left) loops with a penalty, by
  default low enough that it is never better than a legal one (``illegal_penalty``);
- the time step ``t`` is left out of the state when nothing reads it and there is no
  horizon (otherwise every step would make a new state);
- where the observation after ``a`` depends on the previous state as well as on the
  next one (``pre()`` in a channel), the next state is split into copies, one per
  observation distribution, so that O(o | a, s') is exact;
- symbols of different actions with the same name (``heard=left``) are one symbol;
- R(s, a) is the expected immediate reward; constraints are not exported.
"""

from __future__ import annotations

import math
import re
from collections import deque
from dataclasses import dataclass, fields, is_dataclass

import numpy as np

from . import ir
from .errors import GroundingError
from .evaluate import EvalError
from .interpret import Enumeration, Interpreter, StepResult
from .layout import RUNNING, STATUS_NAMES
from .observations import symbol_names

DEFAULT_MAX_STATES = 10_000
_ROUND = 12                          # digits that make two distributions "the same"


@dataclass(frozen=True)
class FlatModel:
    """A POMDP as plain arrays. Transitions are sparse: one row per nonzero."""

    states: tuple[str, ...]
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    discount: float
    start: np.ndarray                 # [S] initial belief
    T_index: np.ndarray               # int64 [nnz, 3]: action, state, next state
    T_prob: np.ndarray                # [nnz]
    O: np.ndarray                     # [A, S, n_obs]: P(o | a, next state)
    R: np.ndarray                     # [A, S]: expected immediate reward
    notes: tuple[str, ...] = ()       # what the header comment says
    descriptions: tuple[str, ...] = ()   # per state, for people
    sources: tuple[tuple[int, ...], ...] = ()   # per state, its interpreter state

    @property
    def shape(self) -> tuple[int, int, int]:
        return len(self.states), len(self.actions), len(self.observations)

    def transitions(self) -> np.ndarray:
        """Dense T[a, s, s'] (small models only)."""
        S, A, _ = self.shape
        T = np.zeros((A, S, S))
        a, s, t = self.T_index.T
        np.add.at(T, (a, s, t), self.T_prob)
        return T


# ---------------------------------------------------------------- enumeration


class _Script(Enumeration):
    """Enumeration that skips impossible branches and remembers the possible ones."""

    def __init__(self, script):
        super().__init__(script)
        self.options = []

    def choose(self, probs):
        k = len(self.made)
        possible = [j for j, p in enumerate(probs) if p > 0] or [0]
        i = self.script[k] if k < len(self.script) else possible[0]
        self.made.append((i, len(probs)))
        self.options.append(possible)
        self.prob *= probs[i]
        return i


def step_with(interp: Interpreter, s, a: int, draws) -> StepResult:
    """``Interpreter.step`` with a given draws object (the interpreter makes its own).

    Mirrors ``Interpreter.step`` line by line; tests compare the two on random draws.
    """
    task, lay = interp.task, interp.layout
    action = task.ground_actions[a]
    schema = task.actions[action.schema]
    cur = list(s)
    env = lambda: interp.bind_args(interp.env(cur, s), action)    # noqa: E731
    interp.run(schema.effects, env, cur, s, draws, action)
    interp.settle(schema.name, cur, s, draws)
    cur[lay.t] = s[lay.t] + 1
    if schema.oracle is not None:
        cur[lay.questions] = s[lay.questions] - 1
    obs = interp.observe(schema, action, cur, s, draws)
    reward, status = interp.outcome(schema, action, cur, s)
    cur[lay.status] = status
    return StepResult(cur, obs, reward, status)


def outcomes(interp: Interpreter, s, a: int):
    """Every outcome of one step with its probability: (StepResult, p), p > 0."""
    stack = [()]
    while stack:
        script = stack.pop()
        draws = _Script(script)
        yield step_with(interp, s, a, draws), draws.prob
        for k in range(len(script), len(draws.made)):
            prefix = tuple(i for i, _ in draws.made[:k])
            stack.extend(prefix + (j,) for j in draws.options[k] if j != draws.made[k][0])


def initial_states(interp: Interpreter, conditioned: bool = True) -> dict[tuple, float]:
    """The support of the initial belief with probabilities: the product of the
    priors, conditioned on the task's start conditions (unless ``conditioned`` is
    False)."""
    lay, task = interp.layout, interp.task
    support = {(): 1.0}
    for obj, prop in lay.slots:
        prior = [(v, p) for v, p in task.objects[obj].priors[prop] if p > 0]
        support = {key + (v,): q * p for key, q in support.items() for v, p in prior}
    tail = [0] * (lay.size - len(lay.slots))
    tail[lay.questions - len(lay.slots)] = task.questions
    states = {key + tuple(tail): p for key, p in support.items()}
    if conditioned and task.start:
        states = {s: p for s, p in states.items() if interp.starts(list(s))}
        total = sum(states.values())
        states = {s: p / total for s, p in states.items()}
    return states


@dataclass
class _Graph:
    """The reachable interpreter states and, per (state, action), what can follow."""

    states: list[tuple]
    start: dict[int, float]
    edges: dict                       # (i, a) -> (reward, [(j, p, {flat obs: p})])
    illegal: set                      # (i, a) pairs whose precondition fails


def _explore(interp: Interpreter, limit: int, sym_to_obs: list[int]) -> _Graph:
    lay = interp.layout
    keep_t = _needs_time(interp.task)
    index: dict[tuple, int] = {}
    states: list[tuple] = []
    queue: deque[int] = deque()

    def visit(s: tuple) -> int:
        if s not in index:
            if len(states) >= limit:
                raise _too_many(interp.task, limit, len(states) - len(queue))
            index[s] = len(states)
            states.append(s)
            queue.append(index[s])
        return index[s]

    start = {visit(s): p for s, p in initial_states(interp).items()}
    edges, illegal = {}, set()
    while queue:
        i = queue.popleft()
        s = states[i]
        if s[lay.status] != RUNNING:
            continue
        for a in range(len(interp.task.ground_actions)):
            if not _legal(interp, s, a):
                illegal.add((i, a))
                continue
            reward, nxt = 0.0, {}
            for res, p in _outcomes_checked(interp, s, a):
                s2 = list(res.state)
                if not keep_t:
                    s2[lay.t] = 0
                j = visit(tuple(s2))
                reward += p * res.reward
                mass, obs = nxt.setdefault(j, [0.0, {}])
                nxt[j][0] = mass + p
                o = sym_to_obs[res.obs]
                obs[o] = obs.get(o, 0.0) + p
            edges[(i, a)] = (reward, [(j, m, {o: q / m for o, q in d.items()})
                                      for j, (m, d) in nxt.items()])
    return _Graph(states, start, edges, illegal)


def _legal(interp, s, a) -> bool:
    try:
        return interp.legal(s, a)
    except EvalError as err:
        raise _fault(interp, s, a, err) from None


def _outcomes_checked(interp, s, a):
    try:
        results = list(outcomes(interp, s, a))
    except EvalError as err:
        raise _fault(interp, s, a, err) from None
    total = sum(p for _, p in results)
    if abs(total - 1.0) > 1e-9:
        raise GroundingError(f"the outcomes of {interp.task.ground_actions[a].name} in "
                             f"state {describe(interp, s)} have total probability {total:g}",
                             interp.task.actions[interp.task.ground_actions[a].schema].span,
                             "the probabilities of a `one of` or a distribution must sum to 1")
    return results


def _fault(interp, s, a, err: EvalError) -> GroundingError:
    name = interp.task.ground_actions[a].name
    return GroundingError(f"{name} in reachable state {describe(interp, s)}: {err.message}",
                          err.span, err.hint)


def _too_many(task: ir.TaskIR, limit: int, expanded: int) -> GroundingError:
    estimate = task.stats.get("state_space_log10")
    bound = f"; `ipu check` bounds the state space by 10^{estimate}" if estimate else ""
    return GroundingError(
        f"the reachable state space of task '{task.name}' has more than {limit:,} states "
        f"(found {limit:,} after expanding {expanded:,}){bound}", None,
        "raise the limit with --max-states N, or make the task smaller "
        "(fewer objects, a shorter horizon)")


def _needs_time(task: ir.TaskIR) -> bool:
    """Whether t must stay in the state: a horizon, or anything that reads t."""
    if task.horizon is not None:
        return True
    parts = (list(task.actions.values()), task.settle, task.observe, task.goal,
             task.risk, task.reward_step, list(task.derived.values()))
    if _reads_time(parts):
        raise GroundingError(f"task '{task.name}' reads the time t but has no horizon, so "
                             "its state space is infinite", None,
                             "give the task a horizon to export it")
    return False


def _reads_time(node) -> bool:
    if isinstance(node, ir.Time):
        return True
    if isinstance(node, (list, tuple)):
        return any(_reads_time(n) for n in node)
    if is_dataclass(node) and not isinstance(node, type):
        return any(_reads_time(getattr(node, f.name)) for f in fields(node))
    return False


def describe(interp: Interpreter, s) -> str:
    """`tiger.door=left, t=0, questions_left=0, status=running`."""
    return ", ".join(f"{name}={_value_text(interp, k, v)}"
                     for k, (name, v) in enumerate(zip(interp.layout.names, s)))


def _value_text(interp, slot: int, v: int) -> str:
    lay, task = interp.layout, interp.task
    if slot == lay.status:
        return STATUS_NAMES[v] if 0 <= v < len(STATUS_NAMES) else str(v)
    if slot >= len(lay.slots):
        return str(v)
    obj, prop = lay.slots[slot]
    ty = task.types[task.objects[obj].type_name].prop(prop).ty
    if ty.kind == "enum":
        return task.enums[ty.name][v]
    if ty.kind == "bool":
        return "true" if v else "false"
    return str(v)


# ---------------------------------------------------------------- the flat model


def enumerate_model(task: ir.TaskIR, limit: int = DEFAULT_MAX_STATES,
                    illegal_penalty: float | None = None) -> FlatModel:
    """The flat POMDP of a small task (raises GroundingError beyond ``limit`` states).

    ``illegal_penalty`` is the reward of an illegal action (a self-loop). By default it
    is ⌊(lo − γ·hi) / (1 − γ)⌋ − 1, where [lo, hi] spans the legal rewards and 0: then
    an illegal action is worse than any legal one whatever follows, so the flat model's
    optimal policies are the task's (the horizon H replaces 1 / (1 − γ) when γ = 1).
    """
    interp = Interpreter(task)
    names = symbol_names(task, interp.alphabet)
    obs_names = list(dict.fromkeys(names))                 # same name, one symbol
    sym_to_obs = [obs_names.index(n) for n in names]
    g = _explore(interp, limit, sym_to_obs)
    variants = _split(g, len(task.ground_actions))
    base = np.concatenate([[0], np.cumsum([len(v) for v in variants])]).astype(int)
    if base[-1] > limit:
        raise GroundingError(f"splitting states by their observation distribution gives "
                             f"{base[-1]:,} states (limit {limit:,})", None,
                             "raise the limit with --max-states N")
    penalty = _default_penalty(g, task) if illegal_penalty is None else float(illegal_penalty)
    index, prob, R = _transitions(g, variants, base, len(task.ground_actions), penalty)
    start = np.zeros(base[-1])
    for i, p in g.start.items():
        start[base[i]] += p
    return FlatModel(
        states=tuple(_state_names(interp, g.states, variants)),
        actions=tuple(_unique([_identifier(a.name) for a in task.ground_actions])),
        observations=tuple(_unique([_identifier(n) for n in obs_names])),
        discount=task.discount, start=start, T_index=index, T_prob=prob,
        O=_observations(variants, base, interp, sym_to_obs, len(obs_names)), R=R,
        notes=tuple(_notes(task, g, variants, penalty)),
        descriptions=tuple(describe(interp, s) + (f" (copy {k + 1} of {len(vs)})"
                                                  if len(vs) > 1 else "")
                           for s, vs in zip(g.states, variants) for k in range(len(vs))),
        sources=tuple(s for s, vs in zip(g.states, variants) for _ in vs))


def _transitions(g: _Graph, variants, base, n_actions: int, penalty: float):
    """T as (index rows, probabilities) and R, over the copies of every state."""
    rows, probs = [], []
    R = np.zeros((n_actions, base[-1]))
    for i, vs in enumerate(variants):
        for here in range(base[i], base[i] + len(vs)):
            for a in range(n_actions):
                edge = g.edges.get((i, a))
                if edge is None:               # terminal or illegal: a self-loop
                    rows.append((a, here, here))
                    probs.append(1.0)
                    R[a, here] = penalty if (i, a) in g.illegal else 0.0
                    continue
                R[a, here] = edge[0]
                for j, p, dist in edge[1]:
                    rows.append((a, here, base[j] + _variant_of(variants[j], a, dist)))
                    probs.append(p)
    return np.array(rows, dtype=np.int64).reshape(-1, 3), np.array(probs, dtype=float), R


def _observations(variants, base, interp, sym_to_obs, n_obs: int) -> np.ndarray:
    """O[a, copy, o]: the copy's distribution on arriving by a; where a never leads
    there (only seen after a self-loop), uniform over a's own symbols."""
    task = interp.task
    O = np.zeros((len(task.ground_actions), base[-1], n_obs))
    for a, action in enumerate(task.ground_actions):
        sig = interp.alphabet.signature_of(action.schema)
        own = sorted({sym_to_obs[o] for o in range(sig.offset, sig.offset + sig.size)})
        for i, vs in enumerate(variants):
            for k, variant in enumerate(vs):
                dist = variant.get(a) or {o: 1.0 / len(own) for o in own}
                for o, p in dist.items():
                    O[a, base[i] + k, o] += p
    return O


def _key(dist: dict) -> tuple:
    return tuple(sorted((o, round(p, _ROUND)) for o, p in dist.items() if p > 0))


def _split(g: _Graph, n_actions: int) -> list[list[dict]]:
    """Per state, its copies: copy k holds, per action, the k-th observation distribution
    seen on arriving there by that action (one copy unless pre() makes several)."""
    seen = [[[] for _ in range(n_actions)] for _ in g.states]
    for (_, a), (_, nxt) in g.edges.items():
        for j, _, dist in nxt:
            if _key(dist) not in [_key(d) for d in seen[j][a]]:
                seen[j][a].append(dist)
    variants = []
    for per_action in seen:
        n = max([1] + [len(d) for d in per_action])
        # an action with fewer distributions than copies repeats its first one there
        variants.append([{a: d[k if k < len(d) else 0] for a, d in enumerate(per_action) if d}
                         for k in range(n)])
    return variants


def _variant_of(vs: list[dict], a: int, dist: dict) -> int:
    key = _key(dist)
    return next(k for k, v in enumerate(vs) if a in v and _key(v[a]) == key)


def _default_penalty(g: _Graph, task: ir.TaskIR) -> float:
    rewards = [r for r, _ in g.edges.values()] + [0.0]
    return illegal_penalty(min(rewards), max(rewards), task, len(g.states))


def illegal_penalty(lo: float, hi: float, task: ir.TaskIR, n_states: int) -> float:
    """The reward of an illegal action's self-loop when legal rewards span [lo, hi]
    (0 included): low enough that it is never better than a legal action."""
    gamma = task.discount
    if gamma < 1:
        bound = (lo - gamma * hi) / (1 - gamma)
    else:
        bound = (task.horizon or n_states) * (lo - hi)
    return float(math.floor(round(bound, 6)) - 1)


def _notes(task, g: _Graph, variants, penalty) -> list[str]:
    n_split = sum(1 for v in variants if len(v) > 1)
    terminal = sum(1 for s in g.states if s[-1] != RUNNING)
    params = ", ".join(f"{p.name}={_param_text(task, p)}" for p in task.params.values())
    notes = [f"Exported by ipu from {task.file} (task {task.name}).",
             f"Parameters: {params or 'none'}.",
             f"{len(g.states):,} states reachable from the support of the initial belief "
             "(the product of the priors).",
             f"Terminal states (goal, risk, horizon; {terminal:,} here) are absorbing: every "
             "action loops back with reward 0.",
             "R(s, a) is the expected immediate reward of the step."]
    if g.illegal:
        notes.append(f"Illegal actions ({len(g.illegal):,} state-action pairs) loop back with "
                     f"reward {penalty:g}, low enough that they are never better than a legal "
                     "action.")
    if not _needs_time(task):
        notes.append("The time step t is not part of the state (nothing reads it).")
    if n_split:
        notes.append(f"{n_split:,} states are split into copies, one per distribution of the "
                     "observation on arrival (it depends on the previous state through pre()).")
    notes.append("Observations of different actions with the same name are one symbol.")
    if task.constraints:
        notes.append(f"The task's {len(task.constraints)} constraint(s) are not part of this "
                     "format and are left out.")
    return notes


def _param_text(task, p: ir.Param) -> str:
    if p.ty.kind == "enum" and p.ty.name in task.enums:
        return task.enums[p.ty.name][p.value]
    return str(p.value)


# ---------------------------------------------------------------- names


_BAD = re.compile(r"[^A-Za-z0-9_-]")


def _identifier(text: str) -> str:
    """A .pomdp name: a letter, then letters, digits, _ and -. `open(left)` → open-left."""
    text = re.sub(r"(?<![\w])-(\d)", r"m\1", text.strip())      # negative numbers: m2
    text = re.sub(r"\s*[(,=]\s*", "-", text).replace(")", "")
    text = _BAD.sub("_", text.replace(" ", "_").replace(".", "_"))
    return text if text[:1].isalpha() else "x" + text


def _unique(names: list[str]) -> list[str]:
    seen, out = {}, []
    for n in names:
        k = seen.get(n, 0)
        seen[n] = k + 1
        out.append(n if k == 0 else f"{n}_{k + 1}")
    return out


def _state_names(interp, states, variants, longest: int = 48) -> list[str]:
    """Slot-value names of the slots that vary (tiger_door-left); s0, s1... if too long."""
    vary = [k for k in range(interp.layout.size) if len({s[k] for s in states}) > 1]
    names = []
    for s, vs in zip(states, variants):
        base = "__".join(_identifier(f"{interp.layout.names[k]}={_value_text(interp, k, s[k])}")
                         for k in vary) or "s"
        names += [base if len(vs) == 1 else f"{base}__copy{k + 1}" for k in range(len(vs))]
    if max(len(n) for n in names) > longest:
        return [f"s{i}" for i in range(len(names))]
    return _unique(names)


# ---------------------------------------------------------------- the .pomdp format


def _num(x: float) -> str:
    return f"{float(x):.15g}"


def _wrapped(head: str, items, width: int = 100) -> list[str]:
    lines, line = [], head
    for item in items:
        if len(line) + 1 + len(item) > width and line.strip():
            lines.append(line)
            line = " "
        line += " " + item
    return lines + [line]


def pomdp_text(flat: FlatModel) -> str:
    """Cassandra's .pomdp text of a flat model: names, the start vector, and one T:, O:
    or R: line per nonzero entry."""
    st, ac, ob = flat.states, flat.actions, flat.observations
    out = [f"# {n}" for n in flat.notes]
    if flat.descriptions:
        out.append("# States:")
        out += [f"#   {name}: {d}" for name, d in zip(st, flat.descriptions)]
    out += ["", f"discount: {_num(flat.discount)}", "values: reward"]
    out += _wrapped("states:", st) + _wrapped("actions:", ac) + _wrapped("observations:", ob)
    out += _wrapped("start:", [_num(p) for p in flat.start]) + [""]
    for (a, s, t), p in zip(flat.T_index, flat.T_prob):
        if p != 0:
            out.append(f"T: {ac[a]} : {st[s]} : {st[t]} {_num(p)}")
    out.append("")
    for a, s, o in zip(*np.nonzero(flat.O)):
        out.append(f"O: {ac[a]} : {st[s]} : {ob[o]} {_num(flat.O[a, s, o])}")
    out.append("")
    for a, s in zip(*np.nonzero(flat.R)):
        out.append(f"R: {ac[a]} : {st[s]} : * : * {_num(flat.R[a, s])}")
    return "\n".join(out) + "\n"


def read_pomdp(path) -> FlatModel:
    """Read a .pomdp file: what ipu.app.exports.write_pomdp writes, and the classic
    hand-written ones."""
    with open(path, encoding="utf-8") as f:
        return parse_pomdp(f.read())


class PomdpSyntaxError(ValueError):
    pass


_PREAMBLE = ("discount", "values", "states", "actions", "observations", "start")


class _Reader:
    """Cassandra's grammar, token by token: `:` is a token, `#` starts a comment."""

    def __init__(self, text: str):
        text = re.sub(r"#[^\n]*", "", text)
        self.toks, self.i = re.findall(r":|[^\s:]+", text), 0
        self.discount, self.sign = 1.0, 1.0
        self.names = {}
        self.start = None
        self.T, self.O, self.R = {}, None, None

    def peek(self, k: int = 0):
        return self.toks[self.i + k] if self.i + k < len(self.toks) else None

    def take(self) -> str:
        if self.i >= len(self.toks):
            raise PomdpSyntaxError("unexpected end of file")
        self.i += 1
        return self.toks[self.i - 1]

    def expect(self, tok: str):
        got = self.take()
        if got != tok:
            raise PomdpSyntaxError(f"expected '{tok}', found '{got}' (token {self.i})")

    def numbers(self, n: int) -> np.ndarray:
        try:
            return np.array([float(self.take()) for _ in range(n)])
        except ValueError as err:
            raise PomdpSyntaxError(f"expected a number near token {self.i}: {err}") from None

    def name_list(self) -> list[str]:
        out = []
        while self.peek() is not None and self.peek(1) != ":" and not (
                self.peek() == "start" and self.peek(1) in ("include", "exclude")):
            out.append(self.take())
        if len(out) == 1 and out[0].isdigit():
            return [str(k) for k in range(int(out[0]))]
        return out

    def which(self, kind: str, tok: str) -> list[int]:
        names = self.names[kind]
        if tok == "*":
            return list(range(len(names)))
        if tok in names:
            return [names.index(tok)]
        if tok.isdigit() and int(tok) < len(names):
            return [int(tok)]
        raise PomdpSyntaxError(f"unknown {kind[:-1]} '{tok}'")

    def specs(self, kinds) -> list[list[int]]:
        out = [self.which(kinds[0], self.take())]
        for kind in kinds[1:]:
            if self.peek() != ":":
                break
            self.take()
            out.append(self.which(kind, self.take()))
        return out

    def parse(self) -> FlatModel:
        while self.peek() is not None:
            word = self.take()
            if word == "start" and self.peek() in ("include", "exclude"):
                mode = self.take()
                self.expect(":")
                self.start_set(mode)
                continue
            self.expect(":")
            if word in _PREAMBLE:
                self.preamble(word)
            elif word in ("T", "O", "R"):
                self.allocate()
                getattr(self, f"entry_{word}")()
            else:
                raise PomdpSyntaxError(f"unknown entry '{word}:'")
        return self.model()

    def preamble(self, word: str):
        if word == "discount":
            self.discount = float(self.take())
        elif word == "values":
            self.sign = -1.0 if self.take() == "cost" else 1.0
        elif word == "start":
            S = len(self.names["states"])
            if self.peek() == "uniform":
                self.take()
                self.start = np.full(S, 1.0 / S)
            elif self.peek() in self.names["states"]:
                self.start = np.zeros(S)
                self.start[self.which("states", self.take())] = 1.0
            else:
                self.start = self.numbers(S)
        else:
            self.names[word] = self.name_list()

    def start_set(self, mode: str):
        S = len(self.names["states"])
        chosen = {k for tok in self.name_list() for k in self.which("states", tok)}
        if mode == "exclude":
            chosen = set(range(S)) - chosen
        self.start = np.array([1.0 / len(chosen) if k in chosen else 0.0 for k in range(S)])

    def allocate(self):
        if self.O is None:
            A, S, n_obs = (len(self.names[k]) for k in ("actions", "states", "observations"))
            self.O = np.zeros((A, S, n_obs))
            self.R = np.zeros((A, S, S, n_obs)) if A * S * S * n_obs <= 4_000_000 else {}

    def matrix(self, rows: int, cols: int) -> np.ndarray:
        if self.peek() == "uniform":
            self.take()
            return np.full((rows, cols), 1.0 / cols)
        if self.peek() == "identity":
            self.take()
            return np.eye(rows, cols)
        return self.numbers(rows * cols).reshape(rows, cols)

    def entry_T(self):
        sp = self.specs(("actions", "states", "states"))
        S = len(self.names["states"])
        values = self.matrix(*[(S, S), (1, S), (1, 1)][len(sp) - 1])
        for a in sp[0]:
            for s in (sp[1] if len(sp) > 1 else range(S)):
                for t in (sp[2] if len(sp) > 2 else range(S)):
                    p = values[s if len(sp) == 1 else 0, t if len(sp) < 3 else 0]
                    self.T[(a, s, t)] = p

    def entry_O(self):
        sp = self.specs(("actions", "states", "observations"))
        S, n_obs = len(self.names["states"]), len(self.names["observations"])
        values = self.matrix(*[(S, n_obs), (1, n_obs), (1, 1)][len(sp) - 1])
        for a in sp[0]:
            for s in (sp[1] if len(sp) > 1 else range(S)):
                for o in (sp[2] if len(sp) > 2 else range(n_obs)):
                    self.O[a, s, o] = values[s if len(sp) == 1 else 0, o if len(sp) < 3 else 0]

    def entry_R(self):
        sp = self.specs(("actions", "states", "states", "observations"))
        if len(sp) < 2:
            raise PomdpSyntaxError("an R: entry needs at least an action and a start state")
        S, n_obs = len(self.names["states"]), len(self.names["observations"])
        values = self.matrix(*{2: (S, n_obs), 3: (1, n_obs), 4: (1, 1)}[len(sp)])
        full = sp + [list(range(S)), list(range(n_obs))][len(sp) - 2:]
        if isinstance(self.R, dict):           # too big for R[a, s, s', o]: R[a, s] only
            if len(sp) < 4 or len(full[2]) < S or len(full[3]) < n_obs:
                raise PomdpSyntaxError("R: entries for a given next state or observation "
                                       "are supported for small models only")
            self.R.update({(a, s): values[0, 0] for a in full[0] for s in full[1]})
        else:
            self.R[np.ix_(*full)] = values

    def model(self) -> FlatModel:
        self.allocate()
        st, ac, ob = (tuple(self.names[k]) for k in ("states", "actions", "observations"))
        S, A = len(st), len(ac)
        keys = [k for k, p in self.T.items() if p != 0]
        index = np.array(keys, dtype=np.int64).reshape(-1, 3)
        prob = np.array([self.T[k] for k in keys], dtype=float)
        if isinstance(self.R, dict):
            R = np.zeros((A, S))
            for (a, s), v in self.R.items():
                R[a, s] = v
        else:                                  # expectation over s' and o
            T = np.zeros((A, S, S))
            if len(keys):
                T[index[:, 0], index[:, 1], index[:, 2]] = prob
            R = np.einsum("ast,ato,asto->as", T, self.O, self.R)
        start = self.start if self.start is not None else np.full(S, 1.0 / S)
        return FlatModel(st, ac, ob, self.discount, start, index, prob, self.O,
                         self.sign * R)


def parse_pomdp(text: str) -> FlatModel:
    return _Reader(text).parse()
