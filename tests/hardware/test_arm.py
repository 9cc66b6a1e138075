"""SimArm: puts that stand and fall, brushing, storing, errors, determinism."""

import math

import pytest

from ipu.hardware import (Arm, ArmError, Collision, NotFound, NotMovable, Placement, SimArm,
                          Unreachable, WorldSettings)


def levels(result):
    return {n: p.level for n, p in result.poses.items()}


def test_sim_arm_is_an_arm(kit):
    assert isinstance(kit.arm(kit.box("A", 1)), Arm)


@pytest.mark.parametrize("shell", [0.0, 0.01])
def test_box_over_the_edge_stands_with_its_coin_on_the_foundation(kit, shell):
    # Covering [-0.05, 0.05] over F = [0, 0.05]; coin at world x = 0.025.
    arm = kit.arm(kit.box("A", 1, shell))
    result = arm.put("A", -0.05)
    assert result.command == "put" and result.body == "A"
    assert result.at_rest and result.fell == {} and result.brushed == ()
    pose = result.poses["A"]
    assert pose.level == 1 and not pose.stored
    assert pose.left == pytest.approx(-0.05, abs=1e-3)
    assert pose.bottom == pytest.approx(0.05, abs=1e-3)
    assert abs(pose.angle) < 0.01
    # The last approach (3 mm at 2 cm/s) and the hold time are simulated.
    assert result.sim_time >= 0.15 + 0.15 - 1e-9


@pytest.mark.parametrize("shell", [0.0, 0.01])
def test_box_over_the_edge_falls_with_its_coin_beside_the_foundation(kit, shell):
    arm = kit.arm(kit.box("A", 0, shell))          # coin at world x = -0.025
    result = arm.put("A", -0.05)
    assert result.at_rest
    assert result.fell == {"A": 1}
    assert result.poses["A"].stored and result.poses["A"].level == -1


def test_pair_falls_when_their_joint_centre_misses_the_foundation(kit):
    # A alone: centre of gravity at x = 0.045, inside F = [0, 0.05]. B (shell + coin) has
    # its centre at 0.061, inside A = [-0.03, 0.07], but A and B together are at 0.0557.
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0, shell=0.01))
    first = arm.put("A", -0.03)
    assert first.fell == {} and levels(first)["A"] == 1
    second = arm.put("B", 0.0235)
    assert second.fell == {"A": 1, "B": 2}
    assert second.poses["A"].stored and second.poses["B"].stored
    assert {levels(second)[n] for n in "AB"} == {-1}


def test_picking_a_lower_box_brushes_the_ones_above(kit):
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0))
    arm.put("A", -0.05)
    assert levels(arm.put("B", 0.0)) == {"F": 0, "A": 1, "B": 2}
    result = arm.pick("A")
    assert result.command == "pick" and result.brushed == ("B",)
    assert result.fell == {"B": 2}
    assert result.poses["B"].stored and result.poses["A"].held
    assert result.poses["A"].bottom >= 0.1           # lifted 5 cm clear of F, all that is left
    again = arm.put("A", -0.05)                      # held: no second pick, nothing brushed
    assert again.fell == {} and again.brushed == () and levels(again)["A"] == 1


def test_store_on_purpose_is_not_a_fall(kit):
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0))
    arm.put("A", -0.05)
    arm.put("B", 0.0)
    top = arm.store("B")
    assert top.fell == {} and top.brushed == () and top.poses["B"].stored
    arm.put("B", 0.0)
    lower = arm.store("A")
    assert lower.fell == {"B": 2} and lower.brushed == ("B",)
    assert lower.poses["A"].stored and lower.poses["B"].stored


def test_put_on_the_floor_does_not_stay_in_the_tower(kit):
    arm = kit.arm(kit.box("A", 1))
    result = arm.put("A", 0.5)
    assert result.fell == {"A": 0} and result.poses["A"].stored


def test_picking_another_body_sets_the_held_one_down(kit):
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0))
    arm.pick("A")
    result = arm.pick("B")
    assert result.fell == {} and result.poses["A"].stored and result.poses["B"].held


def test_home_does_not_move(kit):
    arm = kit.arm(kit.box("A", 1))
    arm.put("A", -0.05)
    before = arm.poses()
    result = arm.home()
    assert result.command == "home" and result.body is None and result.sim_time == 0.0
    assert result.poses == before == arm.poses()


@pytest.mark.parametrize("call, error, code", [
    (lambda arm: arm.pick("nope"), NotFound, "not_found"),
    (lambda arm: arm.put("nope", 0.0), NotFound, "not_found"),
    (lambda arm: arm.store("F"), NotMovable, "not_movable"),
    (lambda arm: arm.pick("F"), NotMovable, "not_movable"),
    (lambda arm: arm.put("A", -1.01), Unreachable, "unreachable"),
    (lambda arm: arm.put("A", 0.95), Unreachable, "unreachable"),      # x + width > 1.0
    (lambda arm: arm.put("A", math.nan), Unreachable, "unreachable"),
])
def test_errors_are_typed_and_move_nothing(kit, call, error, code):
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0))
    arm.put("B", -0.05)                              # falls: coin beside F; stored again
    arm.put("A", -0.05)
    before = arm.poses()
    with pytest.raises(error) as err:
        call(arm)
    assert isinstance(err.value, ArmError) and err.value.code == code
    assert str(err.value)
    assert arm.poses() == before


def test_landing_above_the_carry_height_is_a_collision(kit):
    arm = kit.arm(kit.box("A", 1), kit.box("B", 0), settings=WorldSettings(carry_height=0.08))
    arm.put("A", -0.05)
    before = arm.poses()
    with pytest.raises(Collision) as err:
        arm.put("B", 0.0)                            # would land at 0.10 m
    assert err.value.code == "collision" and err.value.body == "B"
    assert arm.poses() == before


def test_six_box_tower_stands(kit):
    boxes = [kit.box(f"b{i}", 1 - i % 2) for i in range(5)]
    arm = kit.arm(*boxes)
    for i, b in enumerate(boxes):
        result = arm.put(b.name, -0.05 if i % 2 == 0 else 0.0)
        assert result.fell == {} and result.at_rest
    assert levels(result) == {"F": 0, **{f"b{i}": i + 1 for i in range(5)}}


COMMANDS = [("put", "A", -0.05), ("put", "B", 0.0), ("put", "C", -0.06), ("pick", "A"),
            ("put", "A", -0.04)]


def _run(kit):
    arm = SimArm(kit.world(kit.box("A", 1), kit.box("B", 0, 0.01), kit.box("C", 1),
                           placements=[Placement("C", -1)]))
    return [getattr(arm, c)(*args) for c, *args in COMMANDS], arm.poses()


def test_same_commands_give_bit_identical_poses(kit):
    results_1, poses_1 = _run(kit)
    results_2, poses_2 = _run(kit)
    assert any(r.fell for r in results_1)            # the run includes a brush
    for a, b in zip(results_1, results_2):
        assert a == b                                # floats compared with ==, not approx
    assert poses_1 == poses_2
    assert [p.x for p in poses_1.values()] == [p.x for p in poses_2.values()]
