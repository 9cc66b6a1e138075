"""The preferences page's rows as a preference file: the text, the plain words, the
checker's errors placed at the row and field they came from, and the file accepted by
`ipu check --prefs` exactly as the command line reads it."""

from pathlib import Path

import pytest
from pydantic import ValidationError

from ipu.app.tasks import param_overrides
from ipu.cli.main import main
from ipu.compiler.check import CheckOptions, check_task
from ipu.dsl import load_task_file
from ipu.web.prefs_form import Row, check_rows, choices, plain_words, prefs_text

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tasks" / "box_stacking.yaml"
SCENE = [("boxes", "4"), ("yellow_boxes", "2"), ("questions", "5")]
NO_YELLOW_ON_1 = dict(type="box", select_prop="color", select_value="yellow", prop="level",
                      relation="!=", value="1")


@pytest.fixture(scope="module")
def spec():
    return load_task_file(TASK)


def verdict(spec, *rows, scene=SCENE):
    overrides = param_overrides([f"{k}={v}" for k, v in scene])
    return check_rows(spec, overrides, scene, [Row(**r) for r in rows], "mine.yaml")


def test_the_choices_are_the_tasks_own(spec):
    task = check_task(spec, CheckOptions(overrides=param_overrides(["boxes=4",
                                                                    "yellow_boxes=2"])))
    box = choices(task)["types"][0]
    select = {s["prop"]: s["values"] for s in box["select"]}
    relate = {r["prop"]: r["values"] for r in box["relate"]}
    assert select["color"] == ["yellow", "blue", "green"]       # the colours present
    assert select["id"] == ["1", "2", "3", "4"]
    assert "coin" not in select and "coin" not in relate        # hidden: nobody sees it
    assert relate["level"] == ["-1", "0", "1", "2", "3"]


def test_a_row_is_the_thesis_form_in_words_and_as_a_file(spec):
    result = verdict(spec, NO_YELLOW_ON_1)
    assert result.ok, result.errors
    assert result.words == ["Every box with color yellow: its level is not 1, at every step."]
    assert "    where: {color: yellow}\n    require: level != 1\n    scope: always\n" \
        in result.text
    assert "params:\n  boxes: 4\n  yellow_boxes: 2\n  questions: 5\n" in result.text


def test_scopes_in_words_and_text():
    end = Row(**NO_YELLOW_ON_1, scope="end", quantifier="exists")
    step = Row(**NO_YELLOW_ON_1 | {"relation": "<", "value": "2"}, scope="step", step=3)
    assert plain_words(end) == "Some box with color yellow: its level is not 1, when the task ends."
    assert plain_words(step).endswith("its level is below 2, at step 3.")
    text = prefs_text("box_stacking", [], [end, step]).text
    assert "scope: end" in text and "scope: t in 3..3" in text and "for: exists" in text


def test_an_error_is_placed_beside_its_field(spec):
    result = verdict(spec, NO_YELLOW_ON_1, NO_YELLOW_ON_1 | {"select_value": "purple"},
                     NO_YELLOW_ON_1 | {"prop": "colour"})
    placed = {(e.row, e.field) for e in result.errors}
    assert (1, "select_value") in placed and (2, "value") in placed
    purple = next(e for e in result.errors if e.row == 1)
    assert "purple" in purple.message and purple.where.startswith("mine.yaml:")
    assert purple.hint


def test_a_missing_step_is_asked_for_before_any_check(spec):
    result = verdict(spec, NO_YELLOW_ON_1 | {"scope": "step"})
    assert [(e.row, e.field) for e in result.errors] == [(0, "step")]


def test_a_parameter_error_belongs_to_no_row(spec):
    result = verdict(spec, NO_YELLOW_ON_1, scene=[("boxes", "40")])
    assert result.errors and result.errors[0].row is None


@pytest.mark.parametrize("field, value", [
    ("value", "1\nconstraints: []"), ("select_value", "yellow}"), ("type", "box: x"),
    ("prop", "level #"), ("name", "1st"), ("relation", "in"), ("step", -1)])
def test_a_row_cannot_change_the_files_shape(field, value):
    with pytest.raises(ValidationError):
        Row(**NO_YELLOW_ON_1 | {field: value})


def test_the_saved_text_is_a_file_ipu_plan_accepts(spec, tmp_path, capsys):
    import json

    from ipu.dsl import load_prefs_file
    prefs = tmp_path / "mine.yaml"
    prefs.write_text(verdict(spec, NO_YELLOW_ON_1).text)
    assert main(["check", str(TASK), "--prefs", str(prefs), "--json"]) == 0
    params = json.loads(capsys.readouterr().out)["params"]
    assert (params["boxes"], params["yellow_boxes"], params["questions"]) == (4, 2, 5)
    task = check_task(spec, CheckOptions(prefs=load_prefs_file(prefs)))
    assert [c.name for c in task.constraints] == ["all_box_yellow_level_ne_1_always"]
