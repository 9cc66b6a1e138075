"""Plain data and pure geometry: validation, mass properties, levels, landing spots."""

import ast
import math
import sys
from pathlib import Path

import pytest

from ipu.hardware import BodySpec, Placement, Pose, WorldSettings
from ipu.hardware.bodies import MOMENT_FLOOR
from ipu.hardware.geometry import Outline, landing_spot, normalise_angle, tower_levels
from ipu.hardware.arrangement import storage_slots

GOOD = dict(name="b", width=0.1, height=0.05, shell_mass=0.01, point_mass=0.01,
            point_x=0.025, point_y=0.025)


@pytest.mark.parametrize("field, value", [
    ("width", 0.0), ("height", -1.0), ("shell_mass", -0.1), ("point_mass", -0.1),
    ("point_x", 0.2), ("point_x", -0.01), ("point_y", 0.06), ("width", math.nan),
    ("point_mass", math.inf), ("height", "tall"), ("name", ""),
])
def test_bad_body_fields_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        BodySpec(**{**GOOD, field: value})


def test_a_body_needs_some_mass():
    with pytest.raises(ValueError, match="mass"):
        BodySpec(**{**GOOD, "shell_mass": 0.0, "point_mass": 0.0})


def test_point_on_the_edge_is_allowed():
    BodySpec(**{**GOOD, "point_x": 0.1, "point_y": 0.0})


def test_uniform_body_has_the_rectangle_moment():
    b = BodySpec(**{**GOOD, "point_mass": 0.0})
    assert b.center_of_gravity == pytest.approx((0.05, 0.025))
    assert b.moment == pytest.approx(0.01 * (0.1 ** 2 + 0.05 ** 2) / 12)


def test_composite_centre_and_parallel_axis_moment():
    b = BodySpec(**GOOD)                      # coin at (0.025, 0.025), shell centre (0.05, 0.025)
    cx, cy = b.center_of_gravity
    assert (cx, cy) == pytest.approx((0.0375, 0.025))
    shell = 0.01 * ((0.1 ** 2 + 0.05 ** 2) / 12 + 0.0125 ** 2)
    coin = 0.01 * 0.0125 ** 2
    assert b.moment == pytest.approx(shell + coin)


def test_point_mass_only_body_gets_the_floored_moment():
    b = BodySpec(**{**GOOD, "shell_mass": 0.0})
    assert b.center_of_gravity == pytest.approx((0.025, 0.025))
    assert b.moment == pytest.approx(MOMENT_FLOOR * 0.01 * (0.1 ** 2 + 0.05 ** 2) / 12)


@pytest.mark.parametrize("change", [dict(dt=0.0), dict(reach=(1.0, -1.0)),
                                    dict(rest_speed=-1.0), dict(iterations=0),
                                    dict(reach=(-2.0, 1.0)), dict(gravity=math.nan)])
def test_bad_settings_are_refused(change):
    with pytest.raises(ValueError):
        WorldSettings(**change)


def test_placement_levels():
    with pytest.raises(ValueError, match="level"):
        Placement("a", -2, 0.0)
    assert Placement("a", -1).x == 0.0


def test_pose_corners_of_a_tilted_body():
    pose = Pose("b", 1.0, 2.0, math.pi / 2, -1, False, 0.1, 0.05)
    assert pose.left == pytest.approx(0.95)
    assert pose.bottom == pytest.approx(2.0)
    assert pose.top == pytest.approx(2.1)
    assert pose.right == pytest.approx(1.0)


def test_normalise_angle_range():
    assert normalise_angle(-math.pi) == math.pi
    assert normalise_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert normalise_angle(0.25) == 0.25


def _outline(name, left, bottom, width=0.1, height=0.05, angle=0.0, fixed=False, held=False):
    corners = ((left, bottom), (left + width, bottom), (left + width, bottom + height),
               (left, bottom + height))
    return Outline(name, corners, angle, fixed, held)


def test_levels_follow_the_support_chain():
    outlines = [_outline("F", 0.0, 0.0, 0.05, 0.05, fixed=True),
                _outline("a", -0.05, 0.0502),          # within tolerance of F's top
                _outline("b", 0.0, 0.1),
                _outline("beside", 0.06, 0.0),          # on the floor, not fixed
                _outline("floating", 0.0, 0.3),
                _outline("tilted", -0.05, 0.15, angle=0.2),
                _outline("held", 0.0, 0.15, held=True)]
    assert tower_levels(outlines, 0.005, 0.06) == {
        "F": 0, "a": 1, "b": 2, "beside": -1, "floating": -1, "tilted": -1, "held": -1}


def test_touching_side_by_side_is_not_resting():
    outlines = [_outline("F", 0.0, 0.0, 0.05, 0.05, fixed=True), _outline("a", 0.05, 0.05)]
    assert tower_levels(outlines, 0.005, 0.06)["a"] == -1


def test_landing_spot_takes_the_highest_overlapping_top():
    outlines = [_outline("F", 0.0, 0.0, 0.05, 0.05, fixed=True), _outline("a", -0.05, 0.05),
                _outline("far", 0.5, 0.0, height=0.3)]
    assert landing_spot(outlines, 0.02, 0.1) == (pytest.approx(0.1), "a")
    assert landing_spot(outlines, 0.2, 0.1) == (0.0, None)
    assert landing_spot(outlines, 0.05, 0.1)[1] is None   # only touches a's right edge


def test_storage_slots_are_stable_and_leftwards():
    bodies = [BodySpec(**{**GOOD, "name": n}) for n in "abc"]
    slots = storage_slots(bodies, -1.5, 0.02)
    assert list(slots) == ["a", "b", "c"]
    assert slots["a"] == pytest.approx(-1.6)
    assert slots["b"] == pytest.approx(-1.72)
    assert slots["c"] == pytest.approx(-1.84)


ALLOWED = {"numpy", "pymunk", "PIL"}


def test_hardware_imports_nothing_of_ipu():
    folder = Path(__file__).resolve().parents[2] / "hardware"
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level > 0:
                    continue
                roots = [node.module.split(".")[0]]
            else:
                continue
            for root in roots:
                assert root in ALLOWED or root in sys.stdlib_module_names, (path.name, root)
