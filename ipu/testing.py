"""Hypothesis strategies and helpers for testing a task model in your own test suite.

    from hypothesis import given
    import ipu.testing as it

    MODEL = it.load("tasks/box_stacking.yaml", boxes=4)

    @given(it.histories(MODEL, max_len=8))
    def test_the_foundation_never_moves(history):
        for state in history.states:
            assert it.value(MODEL, state, "base.level") == 0

A history is an initial state drawn from the task's prior and a walk of legal actions
with their outcomes, drawn the way `ipu test` draws them, so hypothesis shrinks a
failing one to a short walk. States are the compiled model's int32 arrays; ``value``
and ``describe`` read them in the task's own names. See docs/testing.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["History", "actions", "describe", "histories", "initial_states", "load",
           "states", "step", "value"]


def load(path: str, **params):
    """The compiled Model of a task file with parameters set (``boxes=4``), as
    `ipu check -p boxes=4` would check it; compiled once and cached like any task."""
    from ipu.compiler import compile_file
    return compile_file(path, params)


@dataclass
class History:
    """A walk: ``initial`` then, per step, the action, its observation and the state
    after it."""

    initial: np.ndarray
    actions: list[int]
    observations: list[int]
    after: list[np.ndarray]

    @property
    def states(self) -> list[np.ndarray]:
        return [self.initial, *self.after]

    def __len__(self) -> int:
        return len(self.actions)


def histories(model, max_len: int = 10):
    """Strategy: histories of at most ``max_len`` actions (a walk stops early where no
    action is legal or the task ends)."""
    from ipu.runtime.property_search import Walker, walks
    walker = Walker(model, max_len, keep=0)

    def play(walk) -> History:
        trace = walker.play(walk)
        return History(trace.initial, [s.action for s in trace.steps],
                       [s.obs for s in trace.steps], [s.state for s in trace.steps])
    return walks(max_len).map(play)


def initial_states(model):
    """Strategy: initial states drawn from the task's prior."""
    from hypothesis import strategies as st
    return st.integers(0, 2**32 - 1).map(lambda seed: model.sample_initial(1, seed)[0])


def states(model, max_len: int = 10):
    """Strategy: states reachable within ``max_len`` actions (the last of a history)."""
    return histories(model, max_len).map(lambda h: h.states[-1])


def actions(model, state):
    """Strategy: the legal actions in ``state`` (an int each; nothing when none is)."""
    from hypothesis import strategies as st
    legal = [int(a) for a in np.flatnonzero(model.legal_mask(state))]
    return st.sampled_from(legal) if legal else st.nothing()


def step(model, state, action: int, seed: int = 0):
    """One step of the compiled model: (next state, observation, reward, status), the
    random numbers of its outcome drawn from ``seed``. Status 0 running, 1 goal, 2 risk,
    3 horizon; a model fault raises ModelFault with the task's position."""
    u = model.uniforms(1, seed, max(model.n_uniforms, 1))[0]
    out = np.empty_like(state)
    obs, reward, status = model.kernels.step(np.ascontiguousarray(state, np.int32),
                                             int(action), out, u)
    if status < 0:
        raise model.fault_error(status)
    return out, int(obs), float(reward), int(status)


def value(model, state, name: str):
    """The value of ``object.property`` (or ``t``, ``questions_left``, ``status``) in
    ``state``, as an int (enum values by their index, bools as 0/1)."""
    names = list(model.layout.names)
    if name not in names:
        raise KeyError(f"no slot '{name}' in the state of task {model.task.name}; "
                       f"slots: {', '.join(names)}")
    return int(state[names.index(name)])


def describe(model, state) -> str:
    """The state in the task's own names, as `ipu test` prints it."""
    return model.describe_state(state)
