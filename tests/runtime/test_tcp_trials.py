"""Whole trials of `ipu run --world tcp://` against the fake bridge on 127.0.0.1, one
for each fault: each ends in a retry, a replan from the poses read back, or a safe stop,
and the log (one line per step taken) and the knowledge file are whole."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from ipu.cli.main import main

HIDDEN = "unknown_1.coin=1,unknown_2.coin=0"


@pytest.fixture(scope="module")
def policy(tmp_path_factory, shared_cache):
    folder = tmp_path_factory.mktemp("tcp")
    path = folder / "p.json"
    os.environ["IPU_CACHE_DIR"] = str(shared_cache)
    try:
        assert main(["plan", "tasks/box_stacking.yaml", "-p", "boxes=3", "--solver", "pgi",
                     "-o", str(path), "--json"]) == 0
    finally:
        del os.environ["IPU_CACHE_DIR"]
    return path


@pytest.fixture
def trial(policy, tmp_path, capsys, monkeypatch, shared_cache):
    """trial(world, *options) -> (exit status, summary, log records, knowledge); its
    standard error is then trial.err."""
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))

    def run(world, *options):
        log, knowledge = tmp_path / "run.jsonl", tmp_path / "k.json"
        for f in (log, knowledge):
            f.unlink(missing_ok=True)
        capsys.readouterr()
        status = main(["run", str(policy), "--world", world, "--hidden", HIDDEN, "--json",
                       "--log", str(log), "--knowledge", str(knowledge), *options])
        out, run.err = capsys.readouterr()
        summary = json.loads(out) if status == 0 else None
        records = [json.loads(line) for line in log.read_text().splitlines()] \
            if log.exists() else None
        kept = json.loads(knowledge.read_text()) if knowledge.exists() else None
        return status, summary, records, kept
    return run


def interruptible():
    """In the child, before exec: Ctrl-C back to its default. A test worker may run
    with SIGINT ignored, and a process started so would ignore Ctrl-C too."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def tcp(bridge):
    return f"tcp://127.0.0.1:{bridge.port}"


def steps(records):
    return [(r["action"], r["observation"]) for r in records]


def link_events(records):
    return [e["event"] for r in records for e in r["world"].get("link", [])]


def whole(summary, records, kept, outcome):
    """Nothing lost: one log line per step taken, a knowledge file that says how it went."""
    assert len(records) == summary["actions"]
    assert kept["last_trial"]["outcome"] == outcome
    assert kept["last_trial"]["actions"] == summary["actions"]


def test_over_the_link_the_trial_is_the_pymunk_trial(trial, bridge_with):
    status, here, local, _ = trial("pymunk")
    bridge = bridge_with()
    status_tcp, there, remote, kept = trial(tcp(bridge))
    assert status == status_tcp == 0 and here["success"] and there["success"]
    assert steps(remote) == steps(local)
    assert [r["world"]["poses"] for r in remote] == [r["world"]["poses"] for r in local]
    whole(there, remote, kept, "goal")
    assert link_events(remote) == []


@pytest.mark.parametrize("fault, event", [("drop:1", "resent"), ("delay:2:3", "resent"),
                                          ("malformed:2", "malformed"),
                                          ("refuse:2", "connect_failed")])
def test_a_lost_answer_is_retried_and_the_trial_goes_on(trial, bridge_with, fault, event):
    _, clean, clean_log, _ = trial(tcp(bridge_with()))
    bridge = bridge_with(fault)
    status, summary, records, kept = trial(tcp(bridge), "--command-timeout", "1")
    assert status == 0 and summary["success"] and summary["stopped"] is None
    assert steps(records) == steps(clean_log)
    motions = [e for e in bridge.executed if e[1] != "scene"]
    assert len(motions) == len({e[0] for e in motions}) == summary["actions"]
    if event != "connect_failed":                  # those happen before the first step
        assert event in link_events(records)
    whole(summary, records, kept, "goal")


def test_a_bridge_restart_mid_command_replans_from_the_poses_read_back(trial, bridge_with):
    bridge = bridge_with("die:1:0.3")
    status, summary, records, kept = trial(tcp(bridge))
    assert status == 0 and bridge.restarts == 1
    assert "restarted" in link_events(records)
    assert any("restarted" in n for n in records[0]["world"]["notes"])
    assert summary["surprises"] >= 1 and summary["replans"] >= 1
    assert summary["success"] or summary["stopped"]
    whole(summary, records, kept, "goal" if summary["success"] else "stopped")


def test_a_bridge_that_stays_down_stops_the_trial_safely(trial, bridge_with):
    bridge = bridge_with("die:2:600")
    status, summary, records, kept = trial(tcp(bridge))
    assert status == 0 and not summary["success"] and summary["status"] == "stopped"
    assert "cannot reach the robot bridge" in summary["stopped"]
    assert summary["actions"] == 1                       # the step before it died
    whole(summary, records, kept, "stopped")
    assert kept["last_trial"]["stopped"] == summary["stopped"]


def test_a_box_not_where_it_was_put_is_a_surprise_that_replans(trial, bridge_with):
    bridge = bridge_with("contradict:2:0.05")             # one task unit to the right
    status, summary, records, kept = trial(tcp(bridge))
    assert status == 0 and summary["surprises"] >= 1
    assert summary["replans"] >= 1 or summary["stopped"]
    seen = records[1]["world"]["poses"]
    put = records[1]["world"]
    assert seen[put["body"]]["x"] != pytest.approx(put["x"] * 0.05, abs=0.01)
    whole(summary, records, kept, "goal" if summary["success"] else "stopped")


def test_an_unreachable_bridge_is_refused_before_anything_is_written(trial, bridge_with):
    bridge = bridge_with("refuse:all")
    status, summary, records, kept = trial(tcp(bridge))
    assert status == 2 and records is None and kept is None
    assert "cannot reach the robot bridge" in trial.err and "hint:" in trial.err


@pytest.mark.parametrize("address", ["tcp://", "tcp://host", "tcp://h:0", "tcp://h:99999",
                                     "udp://h:1", "pymunks"])
def test_a_world_that_is_not_an_address_is_bad_input(trial, address):
    status, _, records, _ = trial(address)
    assert status == 2 and records is None
    assert "expected model, pymunk or tcp://HOST:PORT" in trial.err


def test_ctrl_c_during_a_trial_sends_the_arm_home_and_keeps_the_log(policy, tmp_path,
                                                                    shared_cache,
                                                                    bridge_with):
    bridge = bridge_with("delay:2:60")
    log = tmp_path / "run.jsonl"
    env = {**os.environ, "IPU_CACHE_DIR": str(shared_cache)}
    proc = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "run", str(policy),
                             "--world", tcp(bridge), "--hidden", HIDDEN, "--log", str(log),
                             "--command-timeout", "120"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    try:
        deadline = time.monotonic() + 120
        while bridge.received < 3 and time.monotonic() < deadline:   # scene, put, put
            time.sleep(0.05)
        assert bridge.received >= 3, "the trial never reached its second motion"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err and "sent home" in err
    assert bridge.executed[-1][1] == "home"
    taken = int(re.search(r"holds the (\d+) steps taken", err).group(1))
    assert taken == 1                       # the second motion's answer never came
    assert [json.loads(line)["t"] for line in log.read_text().splitlines()] == [0]



def lay_out_as_a_robot(bridge, policy, tamper=None):
    """Set up a bridge that does not offer "scene" (as a real robot's) with the world
    the trial expects, the way its owner would; ``tamper(specs, places)`` changes it."""
    from ipu.app.policies import load_policy_model
    from ipu.app.pymunk_world import scene_of
    from ipu.app.worlds import true_state
    from ipu.compiler.world_state import WorldMap
    from ipu.hardware.tcp_arm import TcpArm
    _, _, model = load_policy_model(str(policy), None, None)
    state = true_state(model, HIDDEN, 0)
    bodies = WorldMap(model.task).bodies(state)
    specs, places, settings = scene_of(model.task.world, bodies, model.task.world.unit)
    if tamper:
        tamper(specs, places)
    arm = TcpArm("127.0.0.1", bridge.port)
    arm.scene(specs, places, settings)
    arm.close()


def test_a_robot_without_scene_runs_the_trial_on_its_own_world(trial, bridge_with, policy):
    bridge = bridge_with(capabilities=())
    lay_out_as_a_robot(bridge, policy)
    status, summary, records, kept = trial(tcp(bridge))
    assert status == 0 and summary["success"], (summary, trial.err)
    assert [e[1] for e in bridge.executed].count("scene") == 1      # only its owner's
    whole(summary, records, kept, "goal")


def test_a_robot_whose_world_is_not_the_initial_state_is_refused(trial, bridge_with,
                                                                 policy):
    from ipu.hardware import Placement
    bridge = bridge_with(capabilities=())
    lay_out_as_a_robot(bridge, policy, lambda specs, places: places.append(
        Placement("unknown_1", 1, 0.0)))
    status, _, records, _ = trial(tcp(bridge))
    assert status == 2 and records is None
    assert "not the task's initial state: unknown_1 is at level 1" in trial.err
