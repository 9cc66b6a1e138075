"""`world:` values the physics cannot hold are refused by the checker at their line
(exit 2, one message and a hint), so `ipu run --world pymunk` never meets them."""

from pathlib import Path

import pytest

from ipu.cli.main import main

TASK = Path("tasks/box_stacking.yaml").read_text()


@pytest.mark.parametrize("old, new, says", [
    ("width: b.length", "width: 1e308", "its width is 1e+308 units"),
    ("height: 1\n", "height: 1e308\n", "its height is 1e+308 units"),
    ("width: b.length", "width: 1e-9", "outside 0.0001..100 m"),
    ("unit: 0.05", "unit: 1e308", "the world's unit must be a number in 0.0001..10"),
    ("unit: 0.05", "unit: 1e-300", "the world's unit must be a number in 0.0001..10"),
    ("unit: 0.05", "unit: 0.05\n  friction: 1e308",
     "the world's friction must be a number in 0..100"),
    ("point_mass: coin_mass", "point_mass: 1e300", "over 10000 kg"),
])
def test_a_world_no_physics_can_hold_is_refused_at_its_line(task_copy, capsys, old, new,
                                                            says):
    assert old in TASK
    text = TASK.replace(old, new, 1)
    path = task_copy(text, "big.yaml")
    changed = new.strip().splitlines()[-1]
    line = next(i for i, x in enumerate(text.splitlines(), 1) if changed in x)
    assert main(["check", str(path), "-p", "boxes=3"]) == 2
    err = capsys.readouterr().err
    assert says in err and "hint:" in err and "Traceback" not in err
    assert f"big.yaml:{line}:" in err


def test_the_shipped_worlds_are_within_the_bounds(capsys):
    for task in ("tasks/box_stacking.yaml",):
        assert main(["check", task]) == 0
