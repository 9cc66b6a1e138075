"""runtime/readings.py on hand-made reports: what no world can show is found (and said
in words), what physics may do is a surprise, and an honest report passes."""

from dataclasses import dataclass, field

import pytest

from ipu.compiler.world_state import Body, Motion
from ipu.hardware import Pose
from ipu.runtime.readings import Before, surprises, unbelievable

UNIT = 0.05
BODIES = [Body("base", 0, 1, 1, 1.0, 0.0, 0.5, 0.5, True, 0, 0.0),
          Body("a", 1, 2, 1, 0.0, 0.01, 0.5, 0.5, False, -1, 0.0),
          Body("b", 2, 2, 1, 0.0, 0.01, 1.5, 0.5, False, -1, 0.0)]
PUT_A = Motion("put", "a", 0.0)


@dataclass
class Result:
    poses: dict
    fell: dict = field(default_factory=dict)


def pose(name, x, y, level, width=0.1, height=0.05, angle=0.0):
    return Pose(name, x, y, angle, level, level < 0 and x < -1, width, height)


def honest():
    """a put on the foundation; b in storage."""
    return {"base": pose("base", 0.0, 0.0, 0, width=0.05),
            "a": pose("a", 0.0, 0.05, 1), "b": pose("b", -1.6, 0.0, -1)}


def test_an_honest_report_passes():
    assert unbelievable(Result(honest()), BODIES, UNIT, Before(BODIES), PUT_A) is None
    assert surprises(Result(honest()), Before(BODIES), PUT_A, UNIT) == []


@pytest.mark.parametrize("change, says", [
    (lambda p: p.update(a=pose("a", 0.0, 0.05, -1), b=pose("b", -1.6, 0.0, 1)),
     "b is said to be at level 1 but rests on no body of level 0"),
    (lambda p: p.update(b=pose("b", 0.0, 0.10, 2)), "b came into the tower"),
    (lambda p: p.update(a=pose("a", 0.0, 0.05, 1, width=0.2)), "a is reported 4 units wide"),
    (lambda p: p.update(base=pose("base", 0.0, 0.3, 0, width=0.05)), "said to stand at level 0"),
    (lambda p: p.update(a=pose("a", 1e308, 0.05, 1)), "x = 1e+308 is no position"),
    (lambda p: p.update(a=pose("a", 0.0, 0.05, 7)), "level 7 is no level"),
    (lambda p: p.pop("b"), "did not report body b"),
])
def test_what_no_world_shows_is_found(change, says):
    poses = honest()
    change(poses)
    assert says in unbelievable(Result(poses), BODIES, UNIT, Before(BODIES), PUT_A)


def test_a_stored_body_still_in_the_tower_is_found():
    before = Before(BODIES)
    before.update(honest(), UNIT)
    problem = unbelievable(Result(honest()), BODIES, UNIT, before, Motion("store", "a", None))
    assert "a is still in the tower" in problem


def test_a_put_body_away_from_where_it_was_put_is_a_surprise():
    poses = honest()
    poses["a"] = pose("a", -0.025, 0.05, 1)             # half a unit to the left
    assert unbelievable(Result(poses), BODIES, UNIT, Before(BODIES), PUT_A) is None
    assert surprises(Result(poses), Before(BODIES), PUT_A, UNIT) == \
        ["a rests at -0.50 units, not at 0 where it was put"]


def test_fell_levels_of_the_tasks_bodies_are_bounded():
    fell = {"a": 99, "\x1bzz": "x"}
    problem = unbelievable(Result(honest(), fell), BODIES, UNIT, Before(BODIES), PUT_A)
    assert problem == "a fell from level 99, no level of the tower"
