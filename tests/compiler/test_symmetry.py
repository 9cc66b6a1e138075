"""Interchangeable objects (compiler/symmetry.py): which objects the exact solver may
swap. Box stacking's unknown boxes are one class; anything that tells objects apart
(a name in the dynamics, argmin's first-in-order ties, an `every` loop whose
iterations see each other's writes, a static value the dynamics read) keeps them
apart; and on the real task a swap commutes with every step the search can take."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.compiler.symmetry import interchangeable_objects, swapped_arguments
from ipu.dsl import load_task_file, load_task_text
from ipu.runtime.exact import CompiledExactSolver, ExactSolver

CUPS = Path(__file__).resolve().parent / "tasks" / "cups_one_ball.yaml"
BOXES = "tasks/box_stacking.yaml"


def names(task):
    return [[task.objects[i].name for i in c] for c in interchangeable_objects(task)]


def boxes(**params):
    overrides = {k: (str(v), None) for k, v in params.items()}
    return check_task(load_task_file(BOXES), CheckOptions(overrides=overrides))


def cups(change=None):
    text = CUPS.read_text()
    if change:
        old, new = change
        assert old in text
        text = text.replace(old, new)
    return check_task(load_task_text(text, str(CUPS)))


def test_box_stackings_unknown_boxes_are_one_class():
    assert names(boxes(boxes=5)) == [[f"unknown_{i}" for i in range(1, 5)]]
    # known coins are another prior: a class of their own
    assert names(boxes(boxes=6, known_coins=3)) == [["known_1", "known_2"],
                                                     ["unknown_1", "unknown_2", "unknown_3"]]
    # the foundation setting's boxes differ in length, which the dynamics read
    assert names(boxes(boxes=5, setting="foundation")) == []


def test_an_id_the_dynamics_never_read_does_not_tell_cups_apart():
    assert names(cups()) == [["cup_1", "cup_2", "cup_3"]]


@pytest.mark.parametrize("change, expected", [
    # a cup named in an action: the other two stay interchangeable
    (('when: not c.lifted', 'when: not c.lifted and not cup_1.pointed'), [["cup_2", "cup_3"]]),
    # argmin's ties go to the first cup in order
    (('do: [c.pointed = true]',
      'do: [c.pointed = true, "argmin(1 if d.lifted else 0 for d in cup).lifted = true"]'),
     []),
    # an every loop whose condition reads what other iterations write
    (('do: [c.lifted = true]',
      'do: [c.lifted = true, "every d in cup if count(e for e in cup if e.lifted) < 2: '
      'd.lifted = true"]'), []),
    # a static value the dynamics read, different per cup
    (('when: not c.lifted', 'when: not c.lifted and c.id < 5'), []),
])
def test_what_tells_objects_apart(change, expected):
    assert names(cups(change)) == expected


def test_an_every_loop_over_other_objects_is_order_free_when_its_condition_says_so():
    # box stacking's brush: "every u in box if b.level >= 1 and u.level > b.level" writes
    # u's level and reads b's, and the strict comparison rules out u == b
    assert interchangeable_objects(boxes(boxes=4))


@pytest.fixture(scope="module")
def five_boxes(shared_cache):
    task = boxes(boxes=5)
    return compile_task(task, open(BOXES).read(), cache_dir=shared_cache)


def _swap_tables(model, a, b):
    """The state slots and ground actions of swapping objects a and b."""
    slot = list(range(model.state_size))
    for i, (obj, prop) in enumerate(model.layout.slots):
        if obj in (a, b):
            slot[i] = model.layout.slot(b if obj == a else a, prop)
    index = {(g.schema, g.args): i for i, g in enumerate(model.task.ground_actions)}
    action = [index[(g.schema, swapped_arguments(model.task, g, {a: b, b: a}))]
              for g in model.task.ground_actions]
    return np.array(slot), action


@settings(max_examples=40, deadline=None)
@given(walk=st.lists(st.integers(0, 10_000), min_size=1, max_size=8),
       seed=st.integers(0, 2**31), pair=st.sampled_from([(0, 1), (0, 3), (1, 2), (2, 3)]))
def test_a_swap_of_interchangeable_boxes_commutes_with_every_step(five_boxes, walk, seed,
                                                                  pair):
    m = five_boxes
    members = interchangeable_objects(m.task)[0]
    slot, action = _swap_tables(m, members[pair[0]], members[pair[1]])
    s = m.sample_initial(1, seed)[0]
    u = np.zeros((1, 1))
    for choice in walk:
        legal = m.legal_mask(s)
        assert np.array_equal(m.legal_mask(s[slot])[action], legal)
        a = int(np.flatnonzero(legal)[choice % legal.sum()])
        nxt, obs, rew, status = m.step_batch(s[None], a, u)
        nxt2, obs2, rew2, status2 = m.step_batch(s[slot][None], action[a], u)
        assert (obs[0], rew[0], status[0]) == (obs2[0], rew2[0], status2[0])
        assert np.array_equal(nxt[0][slot], nxt2[0])
        if status[0] != 0:
            break
        s = nxt[0]


def test_the_search_modulo_swaps_finds_the_same_optimum(five_boxes, shared_cache):
    cups4 = compile_task(cups(("default: 3", "default: 4")), CUPS.read_text(),
                         cache_dir=shared_cache)
    for model in (five_boxes, cups4):
        swapped = CompiledExactSolver(model).solve()
        plain = CompiledExactSolver(model, symmetry=False).solve()
        assert swapped.value == pytest.approx(plain.value, abs=1e-9)
        assert swapped.beliefs < plain.beliefs
    assert ExactSolver(cups4).solve().value == pytest.approx(swapped.value, abs=1e-9)
