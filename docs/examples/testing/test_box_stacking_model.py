"""An example test file for a task model, to copy into your own project and adapt:
run it with `pytest test_box_stacking_model.py` from the repository root (where
tasks/ is), or point TASK at your own file."""

from hypothesis import given, settings

import ipu.testing as it

TASK = "tasks/box_stacking.yaml"
MODEL = it.load(TASK, boxes=4)
BOXES = [name.split(".")[0] for name in MODEL.layout.names if name.endswith(".level")]


@settings(max_examples=200)
@given(it.histories(MODEL, max_len=8))
def test_the_foundation_never_leaves_level_0(history):
    for state in history.states:
        assert it.value(MODEL, state, "base.level") == 0, it.describe(MODEL, state)


@settings(max_examples=200)
@given(it.histories(MODEL, max_len=8))
def test_each_step_moves_at_most_one_box_up(history):
    for before, after in zip(history.states, history.states[1:]):
        raised = [b for b in BOXES
                  if it.value(MODEL, after, f"{b}.level") > it.value(MODEL, before, f"{b}.level")]
        assert len(raised) <= 1


@given(it.states(MODEL, max_len=6).flatmap(
    lambda s: it.actions(MODEL, s).map(lambda a: (s, a))))
def test_a_legal_action_never_faults_and_keeps_the_time(pair):
    state, action = pair
    after, _, _, _ = it.step(MODEL, state, action)
    assert it.value(MODEL, after, "t") == it.value(MODEL, state, "t") + 1
