"""BoxWorld: layout, physics sanity, settling, tidying, and the motions the arm uses."""

import pytest

from ipu.hardware import (BodySpec, BoxWorld, NotFound, NotHeld, NotMovable, Placement,
                          WorldSettings)


def test_start_layout_stacks_and_stores(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), kit.box("C", 1),
                  placements=[Placement("A", 1, -0.05), Placement("B", 2, 0.0)])
    poses = w.poses()
    assert list(poses) == ["F", "A", "B", "C"]
    assert {n: p.level for n, p in poses.items()} == {"F": 0, "A": 1, "B": 2, "C": -1}
    assert (poses["A"].x, poses["A"].y) == pytest.approx((-0.05, 0.05), abs=1e-15)
    assert (poses["B"].x, poses["B"].y) == pytest.approx((0.0, 0.1), abs=1e-15)
    assert poses["C"].stored and not poses["A"].stored and not poses["F"].stored
    assert poses["C"].left == pytest.approx(-1.5 - 2 * 0.12 - 0.10)
    assert poses["C"].bottom == 0.0 and poses["C"].angle == 0.0


def test_every_movable_body_has_its_own_slot(kit):
    w = kit.world(*(kit.box(n, 0) for n in "abcd"))
    lefts = [w.poses()[n].left for n in "abcd"]
    assert lefts == sorted(lefts, reverse=True)
    assert all(b - a >= 0.12 - 1e-12 for a, b in zip(lefts[1:], lefts))
    assert all(p.stored for n, p in w.poses().items() if n != "F")


@pytest.mark.parametrize("bodies, placements, match", [
    ([BodySpec("F", 0.05, 0.05, 1, 0, 0, 0, fixed=True)], [], "fixed"),
    ([BodySpec("a", 0.1, 0.05, 1, 0, 0, 0)] * 2, [], "duplicate"),
    ([BodySpec("a", 0.1, 0.05, 1, 0, 0, 0)], [Placement("zz", 0, 0.0)], "unknown"),
    ([BodySpec("a", 0.1, 0.05, 1, 0, 0, 0)], [Placement("a", 2, 0.0)], "level 1"),
    ([], [], "at least one"),
])
def test_bad_worlds_are_refused(bodies, placements, match):
    with pytest.raises(ValueError, match=match):
        BoxWorld(bodies, placements)


def test_pymunk_body_carries_the_composite_mass(kit):
    spec = kit.box("A", 1, shell=0.01)
    w = kit.world(spec)
    body = w._entries["A"].body
    assert body.mass == spec.mass
    assert body.moment == pytest.approx(spec.moment)
    assert tuple(body.center_of_gravity) == pytest.approx(spec.center_of_gravity)


@pytest.mark.parametrize("cell, shell, stands", [
    (1, 0.0, True), (1, 0.01, True),      # centre of gravity at x = 0.025 / 0.0125: on F
    (0, 0.0, False), (0, 0.01, False),    # at x = -0.025 / -0.0125: beside F
])
def test_one_box_over_the_foundation_edge(kit, cell, shell, stands):
    w = kit.world(kit.box("A", cell, shell), placements=[Placement("A", 1, -0.05)])
    settled = w.settle()
    assert settled.at_rest
    assert (w.level_of("A") == 1) is stands


def test_settle_on_a_stable_stack_is_short(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0),
                  placements=[Placement("A", 1, -0.05), Placement("B", 2, 0.0)])
    settled = w.settle()
    assert settled.at_rest and settled.time < 1.0
    assert settled.steps == w.steps and w.time == settled.steps * w.settings.dt


def test_tiny_budget_gives_up_while_moving(kit):
    settings = WorldSettings(settle_budget=0.01)
    w = kit.world(kit.box("A", 0), placements=[Placement("A", 1, -0.05)], settings=settings)
    w.step(24)                                     # the fall has started
    settled = w.settle()
    assert not settled.at_rest
    assert settled.steps == 2 and settled.time == pytest.approx(0.01, abs=w.settings.dt)


def test_tidy_puts_fallen_bodies_back_with_their_marked_levels(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 1),
                  placements=[Placement("A", 1, -0.05), Placement("B", 2, 0.0)])
    assert w.mark() == {"F": 0, "A": 1, "B": 2}
    assert w.settle().at_rest                  # B's coin at x = 0.075: beyond A and F
    assert w.level_of("B") == -1 and not w.poses()["B"].stored
    assert w.tidy() == {"B": 2}
    pose = w.poses()["B"]
    assert pose.stored and pose.level == -1 and pose.angle == 0.0
    assert w.tidy() == {}


def test_bodies_above_are_bottom_up(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), kit.box("C", 1), kit.box("D", 0),
                  placements=[Placement("A", 1, -0.05), Placement("C", 3, -0.05),
                              Placement("B", 2, 0.0)])
    assert w.bodies_above("A") == ["B", "C"]
    assert w.bodies_above("F") == ["A", "B", "C"]
    assert w.bodies_above("C") == [] and w.bodies_above("D") == []
    with pytest.raises(NotFound):
        w.bodies_above("nope")


def test_landing_height(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), placements=[Placement("A", 1, -0.05)])
    assert w.landing_height("B", 0.3) == (0.0, None)
    assert w.landing_height("B", 0.0) == (pytest.approx(0.1), "A")
    assert w.landing_height("B", 0.0, ignore=["A"]) == (pytest.approx(0.05), "F")
    assert w.landing_height("A", 0.0) == (pytest.approx(0.05), "F")   # never itself


def test_motions_refuse_wrong_bodies(kit):
    w = kit.world(kit.box("A", 1))
    with pytest.raises(NotMovable) as err:
        w.hold("F")
    assert err.value.code == "not_movable" and err.value.body == "F"
    with pytest.raises(NotHeld) as err:
        w.carry_to("A", 0.0, 0.5)
    assert err.value.code == "not_held"
    with pytest.raises(NotFound):
        w.move_to_storage("nope")


def test_a_held_body_touches_nothing(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), placements=[Placement("A", 1, -0.05)])
    w.settle()
    before = w.poses()["A"]
    w.hold("B")
    w.carry_to("B", -0.05, 0.06)                 # right through A
    w.step(60)
    after = w.poses()
    assert after["A"].level == 1 and after["A"].x == pytest.approx(before.x, abs=1e-4)
    assert after["B"].held and after["B"].level == -1
    assert (after["B"].x, after["B"].y, after["B"].angle) == pytest.approx((-0.05, 0.06, 0.0),
                                                                          abs=1e-15)


def test_lowering_stops_at_first_contact(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), placements=[Placement("A", 1, -0.05)])
    w.settle()
    top, support = w.landing_height("B", 0.0)
    w.hold("B")
    w.carry_to("B", 0.0, top + 0.003)
    steps = w.lower("B", top)
    assert support == "A"
    assert w.poses()["B"].bottom == pytest.approx(top, abs=2e-4)
    assert 30 <= steps <= 40                       # 3 mm at 2 cm/s, 240 steps per second
    w.release("B")
    assert w._entries["B"].body.mass == pytest.approx(0.01)
    assert w.settle().at_rest and w.level_of("B") == 2


def test_snapshot(kit):
    w = kit.world(kit.box("A", 1), kit.box("B", 0), placements=[Placement("A", 1, -0.05)])
    shots = {s.name: s for s in w.snapshot()}
    assert list(shots) == ["F", "A", "B"]
    assert shots["F"].fixed and shots["F"].point is None
    assert shots["A"].point == pytest.approx((0.025, 0.075))
    assert shots["B"].stored and not shots["A"].stored
    assert shots["A"].corners[0] == pytest.approx((-0.05, 0.05), abs=1e-15)
    assert len(shots["A"].corners) == 4
