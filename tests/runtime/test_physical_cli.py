"""`ipu run --world pymunk` and `ipu agreement` from the command line."""

import json
from pathlib import Path

import pytest
from PIL import Image

from ipu.cli.main import main

TASK = "tasks/box_stacking.yaml"
QUICK = ["--length", "6", "--width", "6", "--particles", "200", "--iterations", "5",
         "--quiet"]


pytestmark = pytest.mark.usefixtures("isolated_cache")


def plan(tmp_path, task=TASK, name="p.json"):
    out = tmp_path / name
    assert main(["plan", str(task), "-p", "boxes=3", *QUICK, "-o", str(out)]) == 0
    return out


def test_a_pymunk_trial_completes_and_draws_every_step(tmp_path, capsys):
    policy = plan(tmp_path)
    gif, log, kept = tmp_path / "run.gif", tmp_path / "run.jsonl", tmp_path / "k.json"
    capsys.readouterr()
    assert main(["run", str(policy), "--world", "pymunk", "--render", str(gif),
                 "--log", str(log), "--json", "--seed", "2", "--knowledge", str(kept)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["world"] == "pymunk" and out["status"] == "goal"
    steps = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(steps) == out["actions"]
    assert all(set(s["world"]["poses"]) == {"base", "unknown_1", "unknown_2"} for s in steps)
    with Image.open(gif) as im:
        assert im.n_frames == out["actions"] + 1          # the start, then every step
    # what physics taught is kept with doubt: no value becomes impossible
    marginals = json.loads(kept.read_text())["marginals"]
    assert all(p >= 0.02 for dist in marginals.values() for p in dist.values())


def test_a_png_render_is_one_sheet(tmp_path):
    policy = plan(tmp_path)
    png = tmp_path / "run.png"
    assert main(["run", str(policy), "--world", "pymunk", "--render", str(png)]) == 0
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 0


def without_world(task_copy) -> Path:
    text = Path(TASK).read_text()
    return task_copy(text[:text.index("\nworld:")] + "\n", "no_world.yaml")


@pytest.mark.slow
def test_a_task_without_a_world_section_is_refused_for_pymunk(tmp_path, task_copy, capsys):
    policy = plan(tmp_path, without_world(task_copy))
    capsys.readouterr()
    assert main(["run", str(policy), "--world", "pymunk"]) == 2
    err = capsys.readouterr().err
    assert "has no world: section" in err and "hint:" in err


@pytest.mark.parametrize("extra, message", [
    (["--render", "x.gif"], "--render draws the pymunk world"),
    (["--world", "pymunk", "--render", "x.bmp"], "give a .gif or .png"),
    (["--world", "pymunk", "--log", "no/such/dir/run.jsonl"], "does not exist"),
])
def test_unusable_run_options_are_refused_before_the_trial(tmp_path, capsys, extra, message):
    policy = plan(tmp_path)
    capsys.readouterr()
    assert main(["run", str(policy), *extra]) == 2
    assert message in capsys.readouterr().err


def out_of_reach(task_copy) -> Path:
    return task_copy(Path(TASK).read_text().replace("place: {put: b, x: x}",
                                                    "place: {put: b, x: x + 100}"), "far.yaml")


def test_a_motion_out_of_reach_stops_safely_and_keeps_log_and_knowledge(tmp_path, task_copy,
                                                                      capsys):
    policy = plan(tmp_path, out_of_reach(task_copy))
    log, knowledge = tmp_path / "run.jsonl", tmp_path / "k.json"
    capsys.readouterr()
    assert main(["run", str(policy), "--world", "pymunk", "--log", str(log),
                 "--knowledge", str(knowledge), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["status"] == "stopped" and not out["success"]
    assert "the arm cannot" in out["stopped"] and "reach" in out["stopped"]
    assert "stopped safely" in captured.err
    assert log.exists() and json.loads(knowledge.read_text())["trials"] == 1


def test_agreement_reports_a_share_and_a_confusion_table(tmp_path, capsys):
    assert main(["agreement", TASK, "-p", "boxes=3", "--states", "20", "--actions", "place",
                 "--pictures", str(tmp_path), "--worst", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cases"] == sum(row["count"] for row in out["confusion"]) > 0
    assert 0.0 <= out["share"] <= 1.0 and out["agree"] <= out["cases"]
    assert all(Path(p).exists() for p in out.get("pictures", []))


def test_agreement_refuses_an_unknown_schema(capsys):
    assert main(["agreement", TASK, "-p", "boxes=3", "--actions", "plase"]) == 2
    assert "no action schema named plase" in capsys.readouterr().err
