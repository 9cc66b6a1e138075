"""imports: enums, types and derived values taken from library and task files; cycles,
missing names and clashes are errors naming both places; the task hash covers what was
imported."""

from pathlib import Path

import pytest

from ipu.compiler import check_task
from ipu.compiler.model import hash_of
from ipu.dsl import DslError, load_task_file

ROOT = Path(__file__).resolve().parents[2]

TASK = """\
ipu: 1
task: lamp
imports:
  - from: {lib}
types:
  lamp:
    dynamic:
      shade: {{type: color, default: blue}}
objects:
  l: {{type: lamp}}
actions:
  "paint(c: color)":
    when: not same(l.shade, c)
    do: [l.shade = c]
goal: l.shade == yellow
reward: {{goal: 1}}
discount: 0.9
horizon: 3
"""

LIB = """\
ipu-lib: 1
enums:
  color: [yellow, blue]
derived:
  "same(a: color, b: color)": a == b
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_two_shipped_tasks_share_the_colour_library():
    for task in ("box_stacking", "bookshelf"):
        spec = load_task_file(ROOT / "tasks" / f"{task}.yaml")
        assert list(spec.enums["color"]) == ["yellow", "blue", "red", "green"]
        assert [Path(p).name for p, _ in spec._imported] == ["colors.yaml"]


def test_everything_is_taken_when_take_is_absent(tmp_path):
    write(tmp_path, "lib/colors.yaml", LIB)
    task = check_task(load_task_file(write(tmp_path, "lamp.yaml",
                                           TASK.format(lib="lib/colors.yaml"))))
    assert task.enums["color"] == ("yellow", "blue") and "same" in task.derived


def test_an_error_inside_an_imported_definition_points_into_the_library(tmp_path):
    write(tmp_path, "lib/colors.yaml", LIB.replace("a == b", "a == 1 +"))
    path = write(tmp_path, "lamp.yaml", TASK.format(lib="lib/colors.yaml"))
    with pytest.raises(Exception) as caught:
        check_task(load_task_file(path))
    assert "colors.yaml:5:" in str(getattr(caught.value, "errors", [caught.value])[0])


def test_a_cycle_is_refused_with_the_files_it_goes_through(tmp_path):
    write(tmp_path, "a.yaml", "ipu-lib: 1\nimports:\n  - {from: b.yaml}\n")
    write(tmp_path, "b.yaml", "ipu-lib: 1\nimports:\n  - {from: a.yaml}\n")
    path = write(tmp_path, "lamp.yaml", TASK.format(lib="a.yaml"))
    with pytest.raises(DslError, match=r"round in a circle: lamp.yaml -> a.yaml -> b.yaml "
                                       r"-> a.yaml") as caught:
        load_task_file(path)
    assert caught.value.span.file.endswith("b.yaml")       # where the circle closes


def test_the_same_name_from_two_files_names_both(tmp_path):
    write(tmp_path, "one.yaml", LIB)
    write(tmp_path, "two.yaml", LIB)
    text = TASK.format(lib="one.yaml").replace("  - from: one.yaml\n",
                                               "  - from: one.yaml\n  - from: two.yaml\n")
    with pytest.raises(DslError, match=r"defined twice: here and at .*one.yaml:3:3"):
        load_task_file(write(tmp_path, "lamp.yaml", text))


def test_a_library_holds_only_shareable_sections(tmp_path):
    write(tmp_path, "lib.yaml", LIB + "objects:\n  x: {type: lamp}\n")
    with pytest.raises(DslError, match="a library file holds"):
        load_task_file(write(tmp_path, "lamp.yaml", TASK.format(lib="lib.yaml")))


def test_the_task_hash_covers_the_imported_text(tmp_path):
    lib = write(tmp_path, "lib/colors.yaml", LIB)
    path = write(tmp_path, "lamp.yaml", TASK.format(lib="lib/colors.yaml"))
    text = path.read_text()
    before = hash_of(check_task(load_task_file(path)), text)
    lib.write_text(LIB.replace("[yellow, blue]", "[yellow, blue, red]"))
    assert hash_of(check_task(load_task_file(path)), text) != before
