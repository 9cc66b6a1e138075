"""`ipu run --world tcp://` against a bridge that lies or breaks: a proxy in front of the
fake bridge rewrites its answers. Every trial ends in a clean safe stop (the arm sent
home, the log kept with the steps taken, exit 0) or a surprise that replans, never an
internal error."""

import json

import pytest

from ipu.cli.main import main

HIDDEN = "unknown_1.coin=1,unknown_2.coin=0"


@pytest.fixture
def trial(box_stacking_policy, tmp_path, capsys, monkeypatch, shared_cache):
    """trial(port, *options) -> (exit status, summary, log records, knowledge)."""
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))

    def run(port, *options):
        log, knowledge = tmp_path / "run.jsonl", tmp_path / "k.json"
        for f in (log, knowledge):
            f.unlink(missing_ok=True)
        capsys.readouterr()
        status = main(["run", str(box_stacking_policy), "--world", f"tcp://127.0.0.1:{port}",
                       "--hidden", HIDDEN, "--json", "--log", str(log),
                       "--knowledge", str(knowledge), "--command-timeout", "2", *options])
        out, run.err = capsys.readouterr()
        summary = json.loads(out) if status == 0 else None
        records = [json.loads(line) for line in log.read_text().splitlines()] \
            if log.exists() else None
        kept = json.loads(knowledge.read_text()) if knowledge.exists() else None
        return status, summary, records, kept
    return run


def motion_results(rewrite, start=1):
    """A rewrite applied to the results of motions from the start-th on (1-based)."""
    count = [0]

    def change(message):
        if message.get("type") == "result" and message["command"] in ("put", "store"):
            if not message.get("replayed"):
                count[0] += 1
            if count[0] >= start:
                return rewrite(message)
        return None
    return change


def stopped_safely(status, summary, records, kept, bridge):
    assert status == 0, "the trial must end with exit 0"
    assert summary["status"] == "stopped" and summary["stopped"]
    assert len(records) == summary["actions"]
    assert kept["last_trial"]["outcome"] == "stopped"
    assert bridge.executed[-1][1] == "home", "the arm is sent home"


def with_pose(field, value, body=None):
    def rewrite(message):
        name = body or next(iter(message["poses"]))
        message["poses"][name][field] = value
        return message
    return rewrite


@pytest.mark.parametrize("field, value", [("x", 1e308), ("x", -1e308), ("y", 1e308),
                                          ("width", 1e308), ("angle", 1e308),
                                          ("level", 10**18)])
def test_a_pose_beyond_the_bounds_stops_the_trial_safely(trial, bridge_with, link_proxy,
                                                         field, value):
    bridge = bridge_with()
    proxy = link_proxy(bridge, motion_results(with_pose(field, value), start=2))
    status, summary, records, kept = trial(proxy.port)
    assert "Traceback" not in trial.err and "internal error" not in trial.err
    stopped_safely(status, summary, records, kept, bridge)
    assert summary["actions"] == 1


def test_a_result_nested_deeper_than_the_limit_stops_the_trial_safely(trial, bridge_with,
                                                                      link_proxy):
    deep = b'{"type":"result","id":"x","x_deep":' + b"[" * 30000 + b"]" * 30000 + b"}"

    def rewrite(message):
        return deep.replace(b'"x"', json.dumps(message["id"]).encode(), 1)
    bridge = bridge_with()
    proxy = link_proxy(bridge, motion_results(rewrite, start=2))
    status, summary, records, kept = trial(proxy.port)
    assert "Traceback" not in trial.err and "internal error" not in trial.err
    stopped_safely(status, summary, records, kept, bridge)
    assert summary["actions"] == 1


def swap_levels(message):
    """The put body's level swapped with another body's (the poses left as they are)."""
    poses, body = message["poses"], message["body"]
    other = next(n for n in poses if n != body and poses[n]["level"] != poses[body]["level"])
    poses[body]["level"], poses[other]["level"] = poses[other]["level"], poses[body]["level"]
    return message


def replaying():
    """Every motion's result replaced by the first one's (under the new id)."""
    first = {}

    def rewrite(message):
        if not first:
            first.update(message)
            return None
        return {**first, "id": message["id"]}
    return rewrite


def test_a_clean_trial_reaches_the_goal(trial, bridge_with, link_proxy):
    bridge = bridge_with()
    proxy = link_proxy(bridge, lambda message: None)
    status, summary, records, kept = trial(proxy.port)
    assert status == 0 and summary["success"] and summary["actions"] >= 3


@pytest.mark.parametrize("lie", [swap_levels, replaying()], ids=["swap", "replay"])
def test_a_bridge_that_lies_about_the_tower_is_not_believed(trial, bridge_with, link_proxy,
                                                           lie):
    bridge = bridge_with()
    proxy = link_proxy(bridge, motion_results(lie))
    status, summary, records, kept = trial(proxy.port)
    assert "Traceback" not in trial.err
    stopped_safely(status, summary, records, kept, bridge)
    assert not summary["success"]


def test_a_result_for_another_body_is_not_taken_for_the_answer(trial, bridge_with,
                                                               link_proxy):
    def other_body(message):
        message["body"] = next(n for n in message["poses"] if n != message["body"])
        return message
    bridge = bridge_with()
    proxy = link_proxy(bridge, motion_results(other_body))
    status, summary, records, kept = trial(proxy.port)
    stopped_safely(status, summary, records, kept, bridge)
    assert "is a result of" in summary["stopped"]
    assert summary["actions"] == 0


def test_escape_sequences_in_a_bridge_error_reach_the_terminal_escaped(trial, bridge_with,
                                                                      link_proxy):
    def gripper_fault(message):
        return {"type": "error", "id": message["id"], "code": "gripper\x1b[2J",
                "message": "jammed \x1b]0;owned\x07 \x1b[31mred"}
    bridge = bridge_with()
    proxy = link_proxy(bridge, motion_results(gripper_fault))
    status, summary, records, kept = trial(proxy.port)
    assert status == 0 and summary["status"] == "stopped"
    assert "\x1b" not in trial.err and "\x1b" not in json.dumps(summary, ensure_ascii=False)
    assert "\\x1b[31mred" in summary["stopped"]
