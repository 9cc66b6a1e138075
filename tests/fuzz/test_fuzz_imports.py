"""Fuzzing import paths: whatever a task writes as `from:` (absolute paths, `..`, links,
control characters, a device, the process's own files), loading either succeeds with
files from the task's folder tree only, or fails with one positioned error at the
import; nothing outside the folder is ever read, and no error points into it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ipu.dsl import DslError, load_task_file

LIB = "ipu-lib: 1\nenums:\n  color: [yellow, blue]\n"
TASK = "ipu: 1\ntask: lamp\nimports:\n  - {{from: {path}}}\ngoal: true\n"
PIECES = ["lib", "colors.yaml", "..", ".", "", "/", "//", "~", "outside", "link",
          "proc", "self", "environ", "etc", "passwd", "dev", "zero", "\x00", "\n", "\t",
          "\x1b[2J", "é", " ", "*", "?", "-rf", "a" * 300]


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    """task/ with lib/colors.yaml and a link out; outside/ beside it, which no import of
    a task in task/ may read."""
    root = tmp_path_factory.mktemp("imports")
    (root / "task" / "lib").mkdir(parents=True)
    (root / "task" / "lib" / "colors.yaml").write_text(LIB)
    (root / "outside").mkdir()
    (root / "outside" / "colors.yaml").write_text(LIB)
    (root / "task" / "link").symlink_to(root / "outside")
    return root


paths = st.lists(st.sampled_from(PIECES), min_size=1, max_size=6).map("/".join) | \
    st.text(max_size=40)


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(source=paths)
def test_an_import_path_loads_inside_the_folder_or_is_an_error_at_it(tree, source):
    task = tree / "task" / "lamp.yaml"
    task.write_text(TASK.format(path=json.dumps(source)))
    try:
        spec = load_task_file(task)
    except DslError as err:
        assert err.span is not None and err.span.file == str(task), (source, err)
        return
    inside = (tree / "task").resolve()
    for path, _ in spec._imported:
        assert Path(path).resolve().is_relative_to(inside), (source, path)
    assert os.path.isdir(tree / "outside")
