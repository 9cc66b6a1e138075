"""The flat model is exactly the task: every step of every reachable state, enumerated
by the interpreter, is what T and O say; and the conventions of the header hold."""

import math
import os
import random

import numpy as np
import pytest

from ipu.compiler import export
from ipu.compiler.check import check_task
from ipu.compiler.errors import GroundingError
from ipu.app.exports import write_pomdp
from ipu.compiler.export import enumerate_model, outcomes, step_with
from ipu.compiler.interpret import Draws, Interpreter
from ipu.dsl import load_task_text

def _rows(flat):
    """(action, state) -> [(next state, probability)], without a dense T."""
    rows = {}
    for (a, i, j), p in zip(flat.T_index.tolist(), flat.T_prob.tolist()):
        rows.setdefault((a, i), []).append((j, p))
    return rows


SMALL = [("tiger.yaml", {}), ("rock_sample.yaml", {"n": 4, "k": 4}),
         ("box_stacking.yaml", {"boxes": 3}), ("bookshelf.yaml", {"max_actions": 3})]
IDS = [name.split(".")[0] for name, _ in SMALL]


@pytest.mark.parametrize("name, params", SMALL, ids=IDS)
def test_step_with_is_the_interpreters_step(load_task, flat_of, name, params):
    """export.step_with mirrors Interpreter.step; they must agree on the same numbers."""
    task = load_task(name, **params)
    interp = Interpreter(task)
    rng = random.Random(0)
    flat = flat_of(name, **params)
    running = [s for s in flat.sources if s[interp.layout.status] == 0]
    for _ in range(300):
        s = list(rng.choice(running))
        a = rng.randrange(len(task.ground_actions))
        if not interp.legal(s, a):
            continue
        u = [rng.random() for _ in range(32)]
        ours, theirs = step_with(interp, s, a, Draws(u)), interp.step(s, a, u)
        assert (ours.state, ours.obs, ours.reward, ours.status) == \
            (theirs.state, theirs.obs, theirs.reward, theirs.status)


@pytest.mark.parametrize("name, params", SMALL, ids=IDS)
def test_flat_model_is_every_step_of_the_interpreter(load_task, flat_of, name, params):
    """P(s', o | s, a) of the flat model, summed over the copies of s', is the
    interpreter's, for every reachable state and legal action."""
    task = load_task(name, **params)
    flat = flat_of(name, **params)
    interp = Interpreter(task)
    lay = interp.layout
    obs_index = {n: i for i, n in enumerate(flat.observations)}
    names = [export._identifier(n) for n in export.symbol_names(task, interp.alphabet)]
    rows = _rows(flat)
    keep_t = task.horizon is not None
    rng = random.Random(1)
    flat_states = list(range(len(flat.states)))
    if len(flat_states) > 400:
        flat_states = rng.sample(flat_states, 400)
    for i in flat_states:
        s = list(flat.sources[i])
        for a in range(len(task.ground_actions)):
            if s[lay.status] != 0 or not interp.legal(s, a):
                continue
            want, reward = {}, 0.0
            for res, p in outcomes(interp, s, a):
                nxt = list(res.state)
                if not keep_t:
                    nxt[lay.t] = 0
                key = (tuple(nxt), obs_index[names[res.obs]])
                want[key] = want.get(key, 0.0) + p
                reward += p * res.reward
            got = {}
            for j, p in rows[(a, i)]:
                for o in np.flatnonzero(flat.O[a, j]):
                    key = (flat.sources[j], o)
                    got[key] = got.get(key, 0.0) + p * flat.O[a, j, o]
            assert set(got) == set(want), (flat.states[i], flat.actions[a])
            for key in want:
                assert got[key] == pytest.approx(want[key], abs=1e-12)
            assert flat.R[a, i] == pytest.approx(reward, abs=1e-12)


def test_reachable_counts_of_the_benchmarks(flat_of):
    assert flat_of("tiger.yaml").shape == (2, 3, 2)
    # RockSample(4,4): 16 cells x 16 rock configurations, plus the 4 exit cells east of
    # the grid x 16 (terminal); t is not in the state since nothing reads it.
    flat = flat_of("rock_sample.yaml", n=4, k=4)
    assert flat.shape == (320, 9, 3)
    assert sum(1 for s in flat.sources if s[-1] != 0) == 64


def test_observations_that_read_pre_split_states(flat_of, load_task):
    """box_stacking's `fallen` counts boxes that were in the tower before the step, so
    one next state can be reached with different observations: it gets copies."""
    flat = flat_of("box_stacking.yaml", boxes=3)
    distinct = len(set(flat.sources))
    assert len(flat.states) > distinct
    assert any("split into copies" in n for n in flat.notes)
    assert any("(copy 2 of" in d for d in flat.descriptions)


def test_terminal_states_absorb_with_reward_zero(flat_of):
    flat = flat_of("rock_sample.yaml", n=4, k=4)
    T = flat.transitions()
    for i, s in enumerate(flat.sources):
        if s[-1] != 0:
            assert np.all(T[:, i, i] == 1.0) and np.all(flat.R[:, i] == 0.0)


def test_illegal_actions_loop_with_a_dominated_penalty(flat_of, load_task):
    flat = flat_of("bookshelf.yaml", max_actions=3)
    task = load_task("bookshelf.yaml", max_actions=3)
    interp = Interpreter(task)
    rows = _rows(flat)
    legal, illegal = [], []
    for i, s in enumerate(flat.sources):
        if s[-1] != 0:
            continue
        for a in range(len(task.ground_actions)):
            (legal if interp.legal(list(s), a) else illegal).append((a, i))
    assert illegal
    for a, i in illegal:
        assert rows[(a, i)] == [(i, 1.0)]
    penalty = {flat.R[a, i] for a, i in illegal}
    assert len(penalty) == 1
    # below (lo - γ·hi) / (1 - γ), [lo, hi] spanning the legal rewards and 0: taking an
    # illegal action, whatever follows, is worse than the worst legal policy
    rewards = [flat.R[a, i] for a, i in legal] + [0.0]
    gamma = task.discount
    bound = (min(rewards) - gamma * max(rewards)) / (1 - gamma)
    assert penalty.pop() == math.floor(round(bound, 6)) - 1
    assert any("Illegal actions" in n for n in flat.notes)


def test_illegal_penalty_can_be_chosen(load_task):
    flat = enumerate_model(load_task("bookshelf.yaml", max_actions=1), illegal_penalty=-5.5)
    assert -5.5 in flat.R and any("reward -5.5" in n for n in flat.notes)


def test_refuses_beyond_the_limit_with_the_count(load_task):
    with pytest.raises(GroundingError) as info:
        enumerate_model(load_task("rock_sample.yaml", n=4, k=4), limit=50)
    err = info.value
    assert "more than 50 states" in err.message and "rock_sample" in err.message
    assert "--max-states" in err.hint


CLOCK = """\
ipu: 1
task: clock
types:
  lamp:
    dynamic: {on: {type: bool, default: false}}
objects:
  lamp: {type: lamp}
actions:
  toggle:
    do: ["lamp.on = not lamp.on"]
    reward: "1 if t < 3 else 0"
discount: 0.9
"""


def test_refuses_a_task_that_reads_the_time_without_horizon():
    task = check_task(load_task_text(CLOCK, "clock.yaml"))
    with pytest.raises(GroundingError, match="reads the time t but has no horizon"):
        enumerate_model(task)
    bounded = check_task(load_task_text(CLOCK + "horizon: 5\n", "clock.yaml"))
    flat = enumerate_model(bounded)
    assert len(flat.states) == 6                  # t = 0..5, the lamp follows t


def test_write_is_atomic(tmp_path, flat_of, monkeypatch):
    out = tmp_path / "tiger.pomdp"
    out.write_text("old\n")

    def broken(flat):
        raise RuntimeError("disk full")

    from ipu.app import exports
    monkeypatch.setattr(exports, "pomdp_text", broken)
    with pytest.raises(RuntimeError):
        write_pomdp(flat_of("tiger.yaml"), out)
    assert out.read_text() == "old\n" and os.listdir(tmp_path) == ["tiger.pomdp"]


def test_reader_handles_the_other_forms_of_the_format():
    text = """\
    # a comment
    discount: 0.5
    values: cost
    states: 3
    actions: go stay
    observations: beep quiet
    start include: 0 2
    T: go : 0
    0.0 1.0 0.0
    T: go : 1 : 2 1.0
    T: go : 2 : 2 1.0
    T: stay identity
    O: * : * : beep 0.25
    O: * : * : quiet 0.75
    R: go : 0 : 1 : beep 8
    R: stay : * : * : * 2
    """
    m = export.parse_pomdp(text)
    assert m.states == ("0", "1", "2") and m.discount == 0.5
    assert np.allclose(m.start, [0.5, 0, 0.5])
    T = m.transitions()
    assert np.allclose(T[0], [[0, 1, 0], [0, 0, 1], [0, 0, 1]]) and np.allclose(T[1], np.eye(3))
    # costs are negated; R(go, 0) is the expectation over (s', o): 8 · P(1, beep) = 2
    assert np.allclose(m.R, [[-2, 0, 0], [-2, -2, -2]])
