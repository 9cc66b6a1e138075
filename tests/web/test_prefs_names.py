"""Two preference rows with the same name are refused beside the second row's name,
as `ipu check --prefs` refuses two constraints of one name (the web page and the
command line share the checker)."""

from pathlib import Path

import pytest

from ipu.app.tasks import param_overrides
from ipu.dsl import load_task_file
from ipu.web.prefs_form import Row, check_rows

ROOT = Path(__file__).resolve().parents[2]
SCENE = [("boxes", "4"), ("yellow_boxes", "2")]
NO_YELLOW_ON_1 = dict(type="box", select_prop="color", select_value="yellow", prop="level",
                      relation="!=", value="1")


@pytest.fixture(scope="module")
def spec():
    return load_task_file(ROOT / "tasks" / "box_stacking.yaml")


def verdict(spec, *rows):
    overrides = param_overrides([f"{k}={v}" for k, v in SCENE])
    return check_rows(spec, overrides, SCENE, [Row(**r) for r in rows], "mine.yaml")


def test_two_rows_of_one_name_are_refused_at_the_second_name(spec):
    result = verdict(spec, NO_YELLOW_ON_1 | {"name": "low"},
                     NO_YELLOW_ON_1 | {"name": "low", "value": "2"})
    assert [(e.row, e.field) for e in result.errors] == [(1, "name")]
    assert "two constraints are named 'low'" in result.errors[0].message


def test_the_same_row_twice_is_refused(spec):
    result = verdict(spec, NO_YELLOW_ON_1, NO_YELLOW_ON_1)
    assert [(e.row, e.field) for e in result.errors] == [(1, "name")]


def test_rows_of_different_names_check(spec):
    assert verdict(spec, NO_YELLOW_ON_1, NO_YELLOW_ON_1 | {"value": "2"}).errors == []
