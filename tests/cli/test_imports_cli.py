"""`ipu check` on imports that try to leave the task's folder, and error excerpts that
would quote a file that is not an ipu file: one positioned error and a hint, exit 2,
and not a line of the other file."""

from __future__ import annotations

from pathlib import Path


from ipu.cli.main import main
from ipu.cli.messages import render_error
from ipu.dsl import SchemaError, Span

TASK = """\
ipu: 1
task: lamp
imports:
  - {{from: {lib}}}
types:
  lamp:
    dynamic:
      shade: {{type: color, default: blue}}
objects:
  l: {{type: lamp}}
actions:
  "paint(c: color)":
    do: [l.shade = c]
goal: l.shade == yellow
reward: {{goal: 1}}
discount: 0.9
horizon: 3
"""
LIB = "ipu-lib: 1\nenums:\n  color: [yellow, blue]\n"


def check(capsys, *args) -> tuple[int, str]:
    capsys.readouterr()
    status = main(["check", *map(str, args)])
    return status, capsys.readouterr().err


def task_importing(folder: Path, lib: str) -> Path:
    path = folder / "task" / "lamp.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(TASK.format(lib=lib))
    return path


def test_the_process_environment_is_never_printed(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("IPU_TEST_SECRET", "do-not-show-this")
    status, err = check(capsys, task_importing(tmp_path, "/proc/self/environ"))
    assert status == 2
    assert "do-not-show-this" not in err and "internal error" not in err
    assert err.startswith(f"{tmp_path}/task/lamp.yaml:4:12: error: cannot import "
                          "/proc/self/environ: it is outside")
    assert "hint:" in err


def test_no_line_of_the_password_file_is_printed(tmp_path, capsys):
    status, err = check(capsys, task_importing(tmp_path, "/etc/passwd"))
    assert status == 2 and "/bin/bash" not in err and "root:x" not in err
    assert ":4:12: error: cannot import /etc/passwd" in err


def test_a_nul_byte_in_an_import_path_is_a_positioned_error(tmp_path, capsys):
    status, err = check(capsys, task_importing(tmp_path, '"lib/a\\0b.yaml"'))
    assert status == 2, err
    assert "internal error" not in err and "embedded null byte" not in err
    assert ":4:12: error: an import path cannot hold a control character" in err


def test_an_error_in_a_file_that_is_not_an_ipu_file_shows_no_line_of_it(tmp_path):
    other = tmp_path / "passwd"
    other.write_text("root:x:0:0:root:/root:/bin/bash\n")
    shown = render_error(SchemaError("not a mapping", Span(str(other), 1, 1, 1, 5), "hint"))
    assert "/bin/bash" not in shown and shown.startswith(f"{other}:1:1: error: not a mapping")
    task = tmp_path / "t.yaml"
    task.write_text("ipu: 1\ntask: x\n")
    shown = render_error(SchemaError("here", Span(str(task), 2, 1, 2, 5)))
    assert "    task: x" in shown                          # an ipu file is quoted


def test_an_error_pointing_into_a_pipe_does_not_open_it(tmp_path):
    import os
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)                            # opening it would wait for a writer
    shown = render_error(SchemaError("odd", Span(str(pipe), 1, 1, 1, 2)))
    assert shown.startswith(f"{pipe}:1:1: error: odd")


def test_allow_import_outside_must_name_a_folder(tmp_path, capsys):
    status, err = check(capsys, task_importing(tmp_path, "lib.yaml"),
                        "--allow-import-outside", tmp_path / "missing")
    assert status == 2 and "is not a folder" in err


def test_allow_import_outside_lets_the_task_import_from_that_root(tmp_path, capsys):
    library = tmp_path / "library"
    library.mkdir()
    (library / "colors.yaml").write_text(LIB)
    task = task_importing(tmp_path, "../library/colors.yaml")
    status, err = check(capsys, task)
    assert status == 2 and "it is outside" in err
    status, err = check(capsys, task, "--allow-import-outside", library)
    assert status == 0, err
