"""Hunting for counterexamples to a task's properties (`ipu test`).

A walk is an initial state (drawn from the prior with a seed) and a list of moves, each
a choice among the legal actions of the state it meets and a seed for the random
numbers of its step. ``explore`` first runs many compiled walks (runtime/fast_walks.py)
and keeps, per property, the first walk that decided it; ``search`` then lets
hypothesis generate walks and, when one breaks a property, shrink it: fewer moves,
earlier choices, seed 0 — so the trace a person reads is short. ``exhaust`` visits
every reachable state of a small task instead (the task's flat model), gives their
number and breadth-first, shortest counterexamples (runtime/exhaustive.py).

Properties (compiler/ir.PropertyCheck): ``invariant``, ``never`` and ``reachable`` are
evaluated by the kernel ``property_value(s, pre, k)``, with pre the state before the
last action; ``after`` by ``after_value(pre, a, s, o, k)`` on every step of its action;
``deterministic`` and ``stochastic`` by taking the action's steps again with other
random numbers (``two_outcomes``), or from the flat model's outcomes.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

import numpy as np

MAX_CHOICE = 1 << 16
MAX_SEED = (1 << 32) - 1


@dataclass
class Step:
    action: int
    obs: int
    state: np.ndarray                  # after the action


@dataclass
class Trace:
    initial: np.ndarray
    steps: list[Step]


@dataclass
class Outcome:
    name: str
    kind: str
    holds: bool | None                 # None: no witness of a reachable one found by walks
    span: object
    trace: Trace | None = None         # the counterexample, or for reachable the witness
    note: str = ""


@dataclass
class Report:
    outcomes: list[Outcome]
    states: int                         # states visited (walks) or reachable (exhaustive)
    examples: int
    exhaustive: bool
    model_problems: list[str] = field(default_factory=list)
    engine_mismatches: list[str] = field(default_factory=list)
    compared: int = 0                   # steps the kernels and the interpreter both took

    @property
    def ok(self) -> bool:
        return (all(o.holds is not False for o in self.outcomes) and not self.model_problems
                and not self.engine_mismatches)


def broken_at(model, k: int, s, pre, a: int = -1, o: int = -1) -> bool:
    """Whether state s, reached from pre by action a observing o (a = -1: s is an
    initial state), breaks property k, or for a reachable one, meets it."""
    kind = model.task.properties[k].kind
    if kind == "after":
        return a >= 0 and not model.kernels.after_value(pre, a, s, o, k)
    return bool(model.kernels.property_value(s, pre, k)) != (kind == "invariant")


# ---------------------------------------------------------------- walks


class Walker:
    """Plays walks on a compiled model and keeps what they visited."""

    def __init__(self, model, max_steps: int, keep: int = 300):
        self.model, self.max_steps, self.keep = model, max_steps, keep
        self.states = self.walks = 0
        self.transitions: list[tuple[np.ndarray, int, np.ndarray]] = []   # for the interpreter
        self._u_width = max(model.n_uniforms, 1)

    def play(self, walk) -> Trace:
        init_seed, moves = walk
        model, k = self.model, self.model.kernels
        s = model.sample_initial(1, init_seed)[0]
        trace = Trace(s, [])
        self.walks += 1
        self.states += 1
        mask = np.zeros(model.n_actions, np.bool_)
        for choice, seed in moves[:self.max_steps]:
            if k.legal_all(s, mask) < 0 or not mask.any():
                break
            legal = np.flatnonzero(mask)
            a = int(legal[choice % len(legal)])
            u = model.uniforms(1, seed, self._u_width)[0]
            out = np.empty_like(s)
            obs, _, status = k.step(s, a, out, u)
            if status < 0:
                raise model.fault_error(status)
            if len(self.transitions) < self.keep:
                self.transitions.append((s.copy(), a, u.copy()))
            trace.steps.append(Step(a, int(obs), out))
            self.states += 1
            s = out
            if status != 0:
                break
        return trace


def visits(trace: Trace):
    """(state, pre, action, observation) of every state of a trace, the initial one
    first (action and observation -1)."""
    yield trace.initial, trace.initial, -1, -1
    pre = trace.initial
    for step in trace.steps:
        yield step.state, pre, step.action, step.obs
        pre = step.state


def walks(max_steps: int):
    """Strategy: walks (initial seed, [(choice, outcome seed)]) of at most max_steps moves."""
    from hypothesis import strategies as st
    moves = st.lists(st.tuples(st.integers(0, MAX_CHOICE), st.integers(0, MAX_SEED)),
                     max_size=max_steps)
    return st.tuples(st.integers(0, MAX_SEED), moves)


def random_walk(draw: random.Random, max_steps: int):
    """A walk of the form ``walks`` draws, drawn without hypothesis."""
    return (draw.randrange(MAX_SEED),
            [(draw.randrange(MAX_CHOICE), draw.randrange(MAX_SEED)) for _ in range(max_steps)])


FAST_CHUNK = 100_000                  # compiled walks per batch of initial states


@dataclass
class FastWalks:
    """What the compiled walks found: per property the trace of the first walk that
    decided it (or None), and the states they visited."""

    traces: list
    states: int
    walks: int


def explore(model, walks: int, seed: int, max_steps: int) -> FastWalks:
    """``walks`` compiled random walks (runtime/fast_walks.py) against every property."""
    from . import fast_walks
    from .kernel_table import property_table
    from .bound_passes import passes_for
    table, props = passes_for(model).kernel_table, property_table(model.kernels)
    kinds = np.array([fast_walks.KINDS.index(p.kind) for p in model.task.properties],
                     np.int64)
    traces, states = [None] * len(kinds), 0
    for chunk, begin in enumerate(range(0, walks, FAST_CHUNK)):
        S0 = model.sample_initial(min(FAST_CHUNK, walks - begin), seed * 7919 + chunk)
        stream = seed * 1_000_003 + chunk
        first, visited, fault = fast_walks.random_walks(
            table, props, S0, model.n_actions, kinds, max_steps, stream, model.n_uniforms)
        states += int(visited)
        if fault >= 0:
            _raise_fault(model, table, S0[fault], max_steps, stream, int(fault))
        for k, w in enumerate(first):
            if w >= 0 and traces[k] is None:
                actions, observations, after = fast_walks.replay(
                    table, S0[w], model.n_actions, max_steps, stream, int(w),
                    model.n_uniforms)
                trace = Trace(S0[w].copy(), [Step(int(a), int(o), st.copy()) for a, o, st
                                             in zip(actions, observations, after)])
                traces[k] = _cut(model, k, trace)
        if all(t is not None for t in traces):
            break
    return FastWalks(traces, states, walks)


def _raise_fault(model, table, start, max_steps, stream, w) -> None:
    """Walk w met a model fault: walk it again up to there and raise it."""
    from . import fast_walks
    actions, _, after = fast_walks.replay(table, start, model.n_actions, max_steps, stream,
                                          w, model.n_uniforms)
    s = after[-1] if len(after) else start
    mask = np.zeros(model.n_actions, np.bool_)
    code = model.kernels.legal_all(s, mask)
    if code < 0:
        raise model.fault_error(code)
    _, _, status, _ = fast_walks.step_of_walk(table, s, model.n_actions, stream, w,
                                              len(actions), model.n_uniforms)
    if status < 0:
        raise model.fault_error(status)


def search(model, examples: int, seed: int, max_steps: int, fast: int = 0,
           progress=None) -> Report:
    """``fast`` compiled random walks first, then random walks driven by hypothesis
    (which shrinks a counterexample) against every property of the model; a property
    only the compiled walks decided keeps their (unshrunk) trace. ``progress(done,
    total)``, when given, is called after each property."""
    from hypothesis import HealthCheck, find, settings
    from hypothesis.errors import NoSuchExample, Unsatisfiable
    quick = explore(model, fast, seed, max_steps) if fast and model.task.properties else \
        FastWalks([None] * len(model.task.properties), 0, 0)
    walker = Walker(model, max_steps)
    rules = settings(max_examples=examples, database=None, deadline=None,
                     suppress_health_check=list(HealthCheck))
    outcomes = []
    total = len(model.task.properties)
    for k, prop in enumerate(model.task.properties):
        if progress is not None and k:
            progress(k, total)
        if prop.kind in OUTCOME_KINDS:
            outcomes.append(_outcomes_by_walks(model, walker, prop, examples, seed + k,
                                               max_steps))
            continue

        def breaks(walk, k=k):
            return any(broken_at(model, k, *visit) for visit in visits(walker.play(walk)))
        try:
            found = find(walks(max_steps), breaks, settings=rules,
                         random=random.Random(seed * 1_000_003 + k))
        except (NoSuchExample, Unsatisfiable):
            found = None
        trace = _cut(model, k, walker.play(found)) if found is not None else quick.traces[k]
        if prop.kind == "reachable":          # walks can miss a witness: undecided
            note = "" if trace else (f"no state of {examples + fast:,} walks satisfies it; "
                                     "--exhaustive decides")
            outcomes.append(Outcome(prop.name, prop.kind, True if trace else None, prop.span,
                                    trace, note))
        else:
            outcomes.append(Outcome(prop.name, prop.kind, trace is None, prop.span, trace))
    if progress is not None and total:
        progress(total, total)
    if not walker.transitions:                 # no property played a walk: a few anyway
        draw = random.Random(seed)
        for _ in range(50):
            walker.play(random_walk(draw, max_steps))
    report = Report(outcomes, walker.states + quick.states, walker.walks + quick.walks, False,
                    engine_mismatches=compare_engines(model, walker.transitions))
    report.compared = len(walker.transitions)
    return report


OUTCOME_KINDS = ("deterministic", "stochastic")
OUTCOME_TRIES = 8                      # random draws per step when looking for a second outcome


def two_outcomes(model, s, a: int, seed: int):
    """Two different (next state, observation) outcomes of action a in state s among
    OUTCOME_TRIES draws of its random numbers, or None."""
    if model.n_uniforms == 0:
        return None
    seen = None
    for i in range(OUTCOME_TRIES):
        u = model.uniforms(1, seed * OUTCOME_TRIES + i, model.n_uniforms)[0]
        out = np.empty_like(s)
        obs, _, status = model.kernels.step(s, a, out, u)
        if status < 0:
            raise model.fault_error(status)
        outcome = (out, int(obs))
        if seen is None:
            seen = outcome
        elif outcome[1] != seen[1] or not np.array_equal(outcome[0], seen[0]):
            return seen, outcome
    return None


def _outcome_note(model, a: int, pair) -> str:
    (s1, o1), (s2, o2) = pair
    return (f"{model.describe_action(a)} here can give {model.describe_obs(o1)} and "
            f"{model.describe_state(s1)}, or {model.describe_obs(o2)} and "
            f"{model.describe_state(s2)}")


def _outcomes_by_walks(model, walker, prop, walks: int, seed: int, max_steps: int):
    """A deterministic or stochastic property decided on the steps of random walks."""
    draw, steps = random.Random(seed), 0
    for _ in range(walks):
        trace = walker.play(random_walk(draw, max_steps))
        for i, (_, pre, a, _) in enumerate(visits(trace)):
            if a < 0 or model.task.ground_actions[a].schema != prop.action:
                continue
            steps += 1
            pair = two_outcomes(model, pre, a, draw.randrange(MAX_SEED))
            if pair is not None:
                prefix = Trace(trace.initial, trace.steps[:i - 1])
                note = _outcome_note(model, a, pair)
                if prop.kind == "stochastic":
                    return Outcome(prop.name, prop.kind, True, prop.span)
                return Outcome(prop.name, prop.kind, False, prop.span, prefix, note)
    if prop.kind == "deterministic":
        return Outcome(prop.name, prop.kind, True, prop.span)
    return Outcome(prop.name, prop.kind, None, prop.span, None,
                   f"no step of {prop.action} had two outcomes in {steps:,} steps tried; "
                   "--exhaustive decides")


def _cut(model, k: int, trace: Trace) -> Trace:
    """The trace up to the first state that decides property k."""
    for i, visit in enumerate(visits(trace)):
        if broken_at(model, k, *visit):
            return Trace(trace.initial, trace.steps[:i])
    return trace


# ---------------------------------------------------------------- both engines


def compare_engines(model, transitions, limit: int = 20) -> list[str]:
    """Steps the compiled kernels and the reference interpreter disagree on."""
    from ipu.compiler.interpret import Interpreter
    interp = Interpreter(model.task)
    out = []
    for s, a, u in transitions:
        mine = np.empty_like(s)
        obs, reward, status = model.kernels.step(s, a, mine, u)
        ref = interp.step([int(v) for v in s], a, list(u))
        same = (list(mine[:len(ref.state)]) == list(ref.state) and int(obs) == ref.obs
                and int(status) == ref.status and abs(float(reward) - ref.reward) <= 1e-9)
        if not same:
            out.append(f"{model.describe_action(a)} from {model.describe_state(s)}: kernels "
                       f"give obs {int(obs)}, reward {float(reward)}, the interpreter "
                       f"obs {ref.obs}, reward {ref.reward}")
            if len(out) >= limit:
                break
    return out
