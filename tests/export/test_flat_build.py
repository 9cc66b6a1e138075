"""The flat model enumerated by the compiled kernels (runtime/flat_build.py) against
`ipu export`'s enumeration by the reference interpreter: the same states, and from
each the same next state and reward per action, and the same observation distribution
per legal step; its
observable classes; HSVI on both gives the same bounds."""

import numpy as np
import pytest

from ipu.compiler.export import enumerate_model
from ipu.compiler.reference import effects_draw
from ipu.runtime import flat_build
from ipu.runtime.hsvi import solve_hsvi
from ipu.testing import load

CASES = [
    ("tasks/rock_sample.yaml", {"n": 4, "k": 4}),
    ("tasks/rock_sample.yaml", {"n": 5, "k": 5, "illegal_penalty": 0}),
    # a box-stacking task whose only randomness is the user's answers
    ("tasks/box_stacking.yaml", {"boxes": 3, "questions": 2, "answer_reliability": 0.8,
                                 "answer_availability": 0.7, "max_actions": 4}),
]


def _export_rows(flat):
    """Per (action, export state): {next source: (probability, obs distribution)}."""
    S = flat.shape[0]
    rows = {}
    for (a, s, t), p in zip(flat.T_index.tolist(), flat.T_prob.tolist()):
        key = flat.sources[t]
        mass, obs = rows.setdefault((a, s), {}).get(key, (0.0, np.zeros(flat.O.shape[2])))
        rows[(a, s)][key] = (mass + p, obs + p * flat.O[a, t])
    assert len({k[1] for k in rows}) == S
    return rows


@pytest.mark.parametrize("path,params", CASES, ids=["rs44", "rs55", "boxes3-noisy-user"])
def test_the_compiled_enumeration_is_the_exports(path, params):
    model = load(path, **params)
    assert not effects_draw(model.task)
    built = flat_build.build(model, 100_000)
    flat = enumerate_model(model.task, 100_000)
    first_copy = {}
    for i, src in enumerate(flat.sources):
        first_copy.setdefault(tuple(src), i)
    assert {tuple(s) for s in built.states.tolist()} == set(first_copy)
    rows = _export_rows(flat)
    status = model.layout.status
    for s, src in enumerate(built.states.tolist()):
        e = first_copy[tuple(src)]
        legal = model.legal_mask(built.states[s]) & (src[status] == 0)
        for a in range(built.A):
            j = built.ptr[a * built.S + s]
            assert built.ptr[a * built.S + s + 1] == j + 1           # one next state
            nxt = tuple(built.states[built.col[j]].tolist())
            assert list(rows[(a, e)]) == [nxt]
            mass, obs = rows[(a, e)][nxt]
            assert mass == pytest.approx(1.0)
            assert built.R[a, s] == pytest.approx(flat.R[a, e])
            if legal[a]:      # a self-loop's symbol means nothing (both say something)
                np.testing.assert_allclose(built.obs[j], obs, atol=1e-12)
    start = {tuple(built.states[i].tolist()): p for i, p in zip(built.start_idx, built.start_p)}
    for i in np.flatnonzero(flat.start):
        assert start[tuple(flat.sources[i])] == pytest.approx(flat.start[i])


def test_rock_sample_has_a_class_per_cell():
    """The rover's cell is known at every step: one class per cell (and the exit's)."""
    model = load("tasks/rock_sample.yaml", n=4, k=4)
    built = flat_build.build(model, 100_000)
    classes = flat_build.observable_classes(built, model.hidden_slots)
    cells = {tuple(s[:2]) for s in built.states.tolist()}
    assert classes.count == len(cells)
    for c in range(classes.count):
        members = classes.members[classes.ptr[c]:classes.ptr[c + 1]]
        assert len({tuple(built.states[s, :2]) for s in members}) == 1
        assert (classes.local[members] == np.arange(len(members))).all()


def test_classes_fall_back_to_one_when_a_step_hides_where_it_went():
    """A step that may end in either of two visible states under the same symbol hides
    which: then there are no classes to keep, and one class is the plain POMDP."""
    built = flat_build.SparseModel(
        ptr=np.arange(5, dtype=np.int64), col=np.array([0, 1, 1, 0], np.int64),
        val=np.ones(4), obs=np.ones((4, 1)), R=np.zeros((2, 2)), gamma=0.9,
        start_idx=np.array([0], np.int64), start_p=np.ones(1),
        states=np.array([[0, 0], [1, 0]], np.int32))
    # state 0 -> 0 or (action 1) -> 1 and back: the class after (class, action, symbol)
    # is one, so this one keeps its classes ...
    assert flat_build.observable_classes(built, [1]).count == 2
    # ... while a step that may land in either class under one symbol does not
    built.ptr = np.array([0, 2, 3, 4, 5], np.int64)
    built.col = np.array([0, 1, 1, 0, 1], np.int64)
    built.val = np.array([0.5, 0.5, 1, 1, 1])
    built.obs = np.ones((5, 1))
    assert flat_build.observable_classes(built, [1]).count == 1


def test_hsvi_with_classes_finds_the_same_optimum():
    model = load("tasks/rock_sample.yaml", n=4, k=4)
    built = flat_build.build(model, 100_000)
    plain = solve_hsvi(built, time_limit=120, target_gap=1e-2)
    split = solve_hsvi(built, time_limit=120, target_gap=1e-2,
                       hidden_slots=model.hidden_slots)
    assert plain.converged and split.converged
    assert split.lower == pytest.approx(17.92, abs=0.01)
    assert abs(split.lower - plain.lower) <= 1e-2
    # a symbol a belief does not see continues with a blind plan, so the controller
    # holds little more than the plans it follows (17 nodes reachable)
    assert plain.graph.width <= 30 and split.graph.width <= 30
    # the controller of the per-class vectors earns their bound: a linear solve of its
    # values over the export's flat model (same actions and symbols, other states)
    from .test_hsvi import controller_value
    flat = enumerate_model(model.task, 100_000)
    assert controller_value(flat, split.graph) == pytest.approx(split.lower, abs=1e-6)


@pytest.mark.parametrize("limit", [100, 16, 10])
def test_too_many_states_is_a_grounding_error(limit):
    """Also when the start belief alone (16 states) passes the limit."""
    from ipu.compiler.errors import GroundingError
    model = load("tasks/rock_sample.yaml", n=4, k=4)
    with pytest.raises(GroundingError, match=f"more than {limit} states"):
        flat_build.build(model, limit)
    assert flat_build.build(model, 320).S == 320


def test_hsvi_refuses_rewards_that_are_not_finite():
    model = load("tasks/rock_sample.yaml", n=4, k=4)
    built = flat_build.build(model, 1000)
    built.R[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite rewards"):
        solve_hsvi(built, time_limit=1)


def test_effects_that_draw_are_left_to_the_export():
    model = load("tasks/tiger.yaml")
    assert effects_draw(model.task)
    with pytest.raises(flat_build.CannotBuild):
        flat_build.build(model, 1000)
