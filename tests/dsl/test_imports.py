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


# ---------------------------------------------------------------- where imports may come from


def refused_at_from(path: Path, *words, **load) -> DslError:
    """The import of the task at ``path`` is refused at its ``from:`` (line 4)."""
    with pytest.raises(DslError) as caught:
        load_task_file(path, **load)
    err = caught.value
    for word in words:
        assert word in err.message, err.message
    assert err.span.file == str(path) and err.span.line == 4, err.span
    assert err.hint
    return err


@pytest.mark.parametrize("source", ["/etc/passwd", "/proc/self/environ", "../colors.yaml",
                                    "lib/../../colors.yaml"])
def test_an_import_that_leaves_the_folder_of_the_task_is_refused(tmp_path, source):
    write(tmp_path, "colors.yaml", LIB)
    path = write(tmp_path, "task/lamp.yaml", TASK.format(lib=source))
    err = refused_at_from(path, f"cannot import {source}: it is outside")
    assert "--allow-import-outside" in err.hint


def test_a_symbolic_link_that_leads_out_of_the_folder_is_refused(tmp_path):
    write(tmp_path, "outside/colors.yaml", LIB)
    (tmp_path / "task" / "lib").mkdir(parents=True)
    (tmp_path / "task" / "lib" / "colors.yaml").symlink_to(tmp_path / "outside" / "colors.yaml")
    path = write(tmp_path, "task/lamp.yaml", TASK.format(lib="lib/colors.yaml"))
    refused_at_from(path, "it is outside")


def test_a_library_may_not_leave_its_own_folder_either(tmp_path):
    write(tmp_path, "task/colors.yaml", LIB)
    write(tmp_path, "task/lib/inner.yaml", "ipu-lib: 1\nimports:\n  - {from: ../colors.yaml}\n")
    path = write(tmp_path, "task/lamp.yaml", TASK.format(lib="lib/inner.yaml"))
    with pytest.raises(DslError, match="cannot import ../colors.yaml: it is outside") as caught:
        load_task_file(path)
    assert caught.value.span.file.endswith("inner.yaml")


def test_a_root_named_by_allow_import_outside_lets_imports_reach_it(tmp_path):
    write(tmp_path, "library/colors.yaml", LIB)
    path = write(tmp_path, "task/lamp.yaml", TASK.format(lib="../library/colors.yaml"))
    refused_at_from(path, "it is outside")
    spec = load_task_file(path, import_root=tmp_path / "library")
    assert list(spec.enums["color"]) == ["yellow", "blue"]
    # the root lets in what is under it, nothing beside it
    write(tmp_path, "other/colors.yaml", LIB)
    other = write(tmp_path, "task/other.yaml", TASK.format(lib="../other/colors.yaml"))
    refused_at_from(other, "it is outside", import_root=tmp_path / "library")


def test_a_file_that_is_not_an_ipu_file_is_refused_at_the_import_unread(tmp_path):
    # inside the folder, or under an allowed root: still not parsed, so no error points
    # into it (and so no message quotes a line of it)
    write(tmp_path, "notes.txt", "root:x:0:0:root:/root:/bin/bash\n")
    path = write(tmp_path, "lamp.yaml", TASK.format(lib="notes.txt"))
    err = refused_at_from(path, "notes.txt is neither a library")
    assert "root:x" not in err.message
    env = write(tmp_path, "env.yaml", TASK.format(lib="/proc/self/environ"))
    refused_at_from(env, "is neither a library", import_root="/proc/self")


def test_a_nul_byte_in_an_import_path_is_an_error_at_the_path(tmp_path):
    path = write(tmp_path, "lamp.yaml", TASK.format(lib='"lib/a\\0b.yaml"'))
    refused_at_from(path, "control character", "\\x00")


@pytest.mark.parametrize("text, ipu", [
    ("ipu: 1\ntask: x\n", True), ("\ufeffipu-lib: 1\n", True), ("{ipu: 1, task: x}\n", True),
    ("# a comment\n'ipu-prefs': 1\n", True), ("root:x:0:0:root:/root:/bin/bash\n", False),
    ("HOME=/root\x00SHELL=/bin/sh\x00", False), ("xipu: 1\n", False),
])
def test_what_counts_as_an_ipu_file(text, ipu):
    from ipu.dsl.yamlpos import looks_like_ipu_file
    assert looks_like_ipu_file(text) is ipu
