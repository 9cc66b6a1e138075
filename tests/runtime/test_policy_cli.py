"""`ipu plan`, `simulate` and `graph` end to end, and what they refuse."""

import json

import pytest

from ipu.cli.main import main

TASK = "tasks/box_stacking.yaml"
QUICK = ["--length", "6", "--width", "6", "--particles", "200", "--iterations", "5",
         "--quiet"]


pytestmark = pytest.mark.usefixtures("isolated_cache")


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
    assert "must be in 1.." in capsys.readouterr().err


def test_run_reports_the_contract_fields_and_writes_log_and_knowledge(tmp_path, capsys):
    policy = plan(tmp_path)
    log, knowledge = tmp_path / "run.jsonl", tmp_path / "k.json"
    capsys.readouterr()
    assert main(["run", str(policy), "--hidden", "unknown_1.coin=1,unknown_2.coin=0",
                 "--log", str(log), "--knowledge", str(knowledge), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for field in ("success", "actions", "questions", "fallen", "log"):
        assert field in out
    assert out["success"] and out["actions"] == len(log.read_text().splitlines())
    kept = json.loads(knowledge.read_text())
    assert kept["trials"] == 1 and "unknown_1.coin" in kept["marginals"]
    # the next plan starts from it, and says so in the policy file
    again = plan(tmp_path, "again.json", "--knowledge", str(knowledge))
    assert json.loads(again.read_text())["knowledge"]["marginals"] == kept["marginals"]
    assert main(["run", str(again), "--knowledge", str(knowledge), "--json"]) == 0
    assert json.loads(knowledge.read_text())["trials"] == 2


@pytest.mark.parametrize("hidden, message", [
    ("unknown_1.coin", "not NAME=VALUE"),
    ("unknown_7.coin=1", "not NAME=VALUE"),
    ("unknown_1.coin=5", "takes 0..1"),
])
def test_run_refuses_bad_hidden_values(tmp_path, capsys, hidden, message):
    policy = plan(tmp_path)
    capsys.readouterr()
    assert main(["run", str(policy), "--hidden", hidden]) == 2
    assert message in capsys.readouterr().err


def test_plan_refuses_a_damaged_knowledge_file(tmp_path, capsys):
    bad = tmp_path / "k.json"
    bad.write_text("{not json")
    out = tmp_path / "p.json"
    assert main(["plan", TASK, "-p", "boxes=3", *QUICK, "--knowledge", str(bad),
                 "-o", str(out)]) == 2
    assert "not a readable knowledge file" in capsys.readouterr().err
    assert not out.exists()


def test_plan_refuses_a_task_with_no_legal_first_action(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["plan", "tests/runtime/tasks/stuck.yaml", "--quiet", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no action is legal in the initial state" in err and "hint:" in err
    assert not out.exists()
