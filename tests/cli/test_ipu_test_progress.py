"""`ipu test` on a task of many properties says how far it is on stderr (a line every
few seconds), so that thousands of properties never leave the terminal silent for
minutes; --json prints nothing there."""

import re
from pathlib import Path

import pytest

from ipu.cli import test_cmd
from ipu.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
PROPERTIES = 40

MANY = """\
ipu: 1
task: many
types:
  dial:
    dynamic:
      value: {type: int in 0..3, default: 0}
objects:
  d: {type: dial}
actions:
  up:
    when: d.value < 3
    do: [d.value = d.value + 1]
goal: d.value == 3
reward: {goal: 1}
discount: 0.9
horizon: 4
properties:
""" + "".join(f"  bounded_{i}: {{invariant: d.value <= 3}}\n" for i in range(PROPERTIES))


@pytest.fixture
def many(tmp_path, monkeypatch, shared_cache):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    monkeypatch.setattr(test_cmd, "PROGRESS_EVERY", 0.0)      # every property, for the test
    path = tmp_path / "many.yaml"
    path.write_text(MANY)
    return path


def test_progress_lines_count_the_properties(many, capsys):
    assert main(["test", str(many), "--examples", "2", "--walks", "10"]) == 0
    err = capsys.readouterr().err
    assert "testing: 10 compiled random walks first\n" in err
    lines = [line for line in err.splitlines() if re.match(r"testing: \d+ of ", line)]
    assert len(lines) == PROPERTIES
    assert lines[0].startswith(f"testing: 1 of {PROPERTIES} properties (")
    assert lines[-1].startswith(f"testing: {PROPERTIES} of {PROPERTIES} properties (")


def test_a_model_not_yet_compiled_is_announced(many, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("IPU_CACHE_DIR", str(tmp_path / "empty-cache"))
    assert main(["test", str(many), "--examples", "1", "--walks", "0"]) == 0
    err = capsys.readouterr().err
    assert f"testing: compiling the model of {PROPERTIES} properties\n" in err


def test_json_keeps_stderr_quiet(many, capsys):
    assert main(["test", str(many), "--examples", "2", "--walks", "10", "--json"]) == 0
    assert "testing: " not in capsys.readouterr().err
