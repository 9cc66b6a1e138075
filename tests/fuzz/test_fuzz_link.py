"""Fuzzing the robot link: a proxy between `ipu run --world tcp://` and the fake bridge
(both on 127.0.0.1) rewrites one of the bridge's answers at random: numbers at and past
the protocol's bounds, values of the wrong type, deep nesting, two bodies' poses or
levels swapped, an old result replayed, the answer to another body, control characters.
Every trial ends in exit 0 or 2 with a log of whole lines, one per step taken, and a
knowledge file that says how it ended; never an internal error. Seeded: a failure
names its seed, and the same seed replays it."""

from __future__ import annotations

import json
import os
import random

import pytest

from ipu.cli.main import main

HIDDEN = "unknown_1.coin=1,unknown_2.coin=0"
SEEDS = range(40)                    # about 1 s a trial
POSE_FIELDS = ("x", "y", "angle", "level", "width", "height", "stored")
ODD_NUMBERS = [1e308, -1e308, 1000.0, 1000.0001, -1000.0001, 9999.0, 5e-324, 0, -1, -2,
               10**18, 2**63, 7.0, 3.5, True, None, "0.1", [], {}]


def set_number(rng, message, history):
    poses = message["poses"]
    name = rng.choice(sorted(poses))
    poses[name][rng.choice(POSE_FIELDS)] = rng.choice(ODD_NUMBERS)
    return message


def set_fell(rng, message, history):
    message["fell"] = {rng.choice(sorted(message["poses"])): rng.choice(ODD_NUMBERS)}
    return message


def deep(rng, message, history):
    depth = rng.choice([33, 1000, 30_000])
    return (json.dumps(message)[:-1] + ',"x_deep":' + "[" * depth + "]" * depth
            + "}").encode()


def swap_poses(rng, message, history):
    poses = message["poses"]
    a, b = rng.sample(sorted(poses), 2)
    if rng.random() < 0.5:
        poses[a], poses[b] = poses[b], poses[a]
    else:
        poses[a]["level"], poses[b]["level"] = poses[b]["level"], poses[a]["level"]
    return message


def replay(rng, message, history):
    if not history:
        return None
    return {**rng.choice(history), "id": message["id"]}


def other_body(rng, message, history):
    message["body"] = rng.choice(sorted(message["poses"]))
    message["command"] = rng.choice(["put", "store", "home", "poses"])
    return message


def control_characters(rng, message, history):
    return {"type": "error", "id": message["id"], "code": "jam\x1b[2J\x07",
            "message": "\x1b]0;title\x07\x1b[31m" + "\u202e" * 3}


def garble(rng, message, history):
    line = json.dumps(message).encode()
    cut = rng.randrange(1, len(line))
    return rng.choice([line[:cut], line[:cut] + b"\xff" + line[cut:],
                       line.replace(b"0.", b"NaN", 1), b"[]", b'"result"'])


MUTATIONS = [set_number, set_fell, deep, swap_poses, replay, other_body,
             control_characters, garble]


class Hostile:
    """Rewrites the k-th motion's result (and every answer to that id, resends too)."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)
        self.mutation = self.rng.choice(MUTATIONS)
        self.target = self.rng.randint(1, 4)
        self.motions, self.history, self.ids = 0, [], set()

    def __call__(self, message):
        if message.get("type") != "result" or message["command"] not in ("put", "store"):
            return None
        if message["id"] not in self.ids:
            self.ids.add(message["id"])
            self.motions += 1
            if self.motions == self.target:
                self.hit = message["id"]
        if getattr(self, "hit", None) == message["id"]:
            return self.mutation(self.rng, json.loads(json.dumps(message)), self.history)
        self.history.append(json.loads(json.dumps(message)))
        return None


def run(policy, port, folder, capsys):
    """(exit status, standard output, standard error) of one trial over the link."""
    capsys.readouterr()
    status = main(["run", str(policy), "--world", f"tcp://127.0.0.1:{port}",
                   "--hidden", HIDDEN, "--json", "--log", str(folder / "run.jsonl"),
                   "--knowledge", str(folder / "k.json"), "--command-timeout", "2"])
    return (status, *capsys.readouterr())


@pytest.fixture(scope="module")
def clean_actions(box_stacking_policy, tmp_path_factory, shared_cache):
    """The actions of the trial when nobody lies."""
    from ipu.hardware.bridge import FakeBridge
    bridge = FakeBridge("127.0.0.1", 0, heartbeat=0.1)
    bridge.start()
    out = tmp_path_factory.mktemp("clean") / "out.json"
    os.environ["IPU_CACHE_DIR"] = str(shared_cache)
    try:
        assert main(["run", str(box_stacking_policy), "--world", f"tcp://127.0.0.1:{bridge.port}",
                     "--hidden", HIDDEN, "--json", "--log", str(out.with_suffix(".jsonl"))
                     ]) == 0
    finally:
        del os.environ["IPU_CACHE_DIR"]
        bridge.stop()
    return len(out.with_suffix(".jsonl").read_text().splitlines())


@pytest.mark.parametrize("seed", SEEDS)
def test_a_hostile_link_ends_every_trial_cleanly(seed, box_stacking_policy, clean_actions, tmp_path,
                                                 capsys, monkeypatch, shared_cache,
                                                 bridge_with, link_proxy):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    hostile = Hostile(seed)
    bridge = bridge_with()
    proxy = link_proxy(bridge, hostile)
    log, knowledge = tmp_path / "run.jsonl", tmp_path / "k.json"
    status, out, err = run(box_stacking_policy, proxy.port, tmp_path, capsys)
    where = f"seed {seed}: {hostile.mutation.__name__} at motion {hostile.target}"
    assert status in (0, 2), f"{where}: exit {status}: {err}"
    assert "Traceback" not in err and "internal error" not in err, where
    assert "\x1b" not in err and "\x1b" not in out, where
    if status == 2:
        return
    summary = json.loads(out)
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert [r["t"] for r in records] == list(range(summary["actions"])), where
    kept = json.loads(knowledge.read_text())
    outcome = kept["last_trial"]["outcome"]
    assert outcome == ("stopped" if summary["stopped"] else
                       "goal" if summary["success"] else "failed"), where
    if summary["stopped"]:
        assert bridge.executed[-1][1] == "home" or "the arm cannot" in summary["stopped"], \
            where
    elif summary["success"]:            # a lie believed would reach the goal sooner
        assert summary["actions"] >= clean_actions, where
