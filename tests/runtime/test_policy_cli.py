"""`ipu plan`, `simulate` and `graph` end to end, and what they refuse."""

import json

import pytest

from ipu.cli.main import main

TASK = "tasks/box_stacking.yaml"
QUICK = ["--length", "6", "--width", "6", "--particles", "200", "--iterations", "5",
         "--quiet"]


@pytest.fixture(autouse=True)
def _cache(monkeypatch, cache_dir):
    monkeypatch.setenv("IPU_CACHE_DIR", str(cache_dir))


def plan(tmp_path, name="p.json", *extra):
    out = tmp_path / name
    assert main(["plan", TASK, "-p", "boxes=3", *QUICK, "-o", str(out), *extra]) == 0
    return out


def test_the_same_seed_gives_a_byte_identical_policy_file(tmp_path):
    a, b = plan(tmp_path, "a.json"), plan(tmp_path, "b.json")
    assert a.read_bytes() == b.read_bytes()


def test_simulate_reports_the_contract_fields(tmp_path, capsys):
    policy = plan(tmp_path)
    capsys.readouterr()
    assert main(["simulate", str(policy), "--episodes", "300", "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    for field in ("episodes", "success_rate", "mean_actions", "mean_discounted_reward",
                  "ci95_discounted_reward", "constraint_rate", "mean_questions"):
        assert field in stats
    assert stats["episodes"] == 300 and stats["success_rate"] == 1.0


def test_graph_writes_dot_with_actions_and_observations(tmp_path):
    policy = plan(tmp_path)
    dot = tmp_path / "p.dot"
    assert main(["graph", str(policy), "-o", str(dot)]) == 0
    text = dot.read_text()
    assert text.startswith("digraph policy {") and "place(" in text and "fallen=" in text


def test_a_policy_for_other_parameters_is_refused(tmp_path, capsys):
    policy = plan(tmp_path)
    doc = json.loads(policy.read_text())
    doc["task"]["params"]["boxes"] = "4"
    policy.write_text(json.dumps(doc))
    assert main(["simulate", str(policy), "--episodes", "10"]) == 2
    assert "another version of the task" in capsys.readouterr().err


def test_a_corrupt_policy_file_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "ipu-policy", "version": 1, "graph": ')
    assert main(["simulate", str(bad)]) == 2
    assert "not a readable policy file" in capsys.readouterr().err


@pytest.mark.parametrize("option", [["--width", "0"], ["--particles", "0"]])
def test_impossible_settings_exit_2(tmp_path, option, capsys):
    out = tmp_path / "never.json"
    code = main(["plan", TASK, "-p", "boxes=2", "--quiet", "-o", str(out), *option])
    assert code == 2 and not out.exists()
    assert "must be at least 1" in capsys.readouterr().err
