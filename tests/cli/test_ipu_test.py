"""`ipu test`: properties of a task hunted with random walks shrunk by hypothesis, or
decided over every reachable state; a wrong model fails with a short trace."""

import json
import re
from pathlib import Path

import pytest

from ipu.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted(p.name for p in (ROOT / "tasks").glob("*.yaml"))

COUNTER = """\
ipu: 1
task: counter
types:
  dial:
    dynamic:
      value: {type: int in 0..5, default: 0}
objects:
  d: {type: dial}
actions:
  up:
    when: d.value < 5
    do: [d.value = d.value + 1]
  reset:
    do: [d.value = 0]
goal: d.value == 5
reward: {goal: 1}
discount: 0.9
horizon: 8
properties:
  bounded: {invariant: d.value <= 5}
  small_steps: {invariant: d.value <= pre(d.value) + 1}
  never_four: {never: d.value == 4}
  three_is_reachable: {reachable: d.value == 3}
  seven_is_reachable: {reachable: d.value == 7}
  up_adds_one: {after: up, holds: d.value == pre(d.value) + 1}
  reset_changes_nothing: {after: reset, holds: d.value == pre(d.value)}
"""


@pytest.fixture(autouse=True)
def _here(monkeypatch, shared_cache):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))


def run_json(capsys, *args) -> tuple[int, dict]:
    capsys.readouterr()
    status = main(["test", *args, "--json"])
    return status, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("task", SHIPPED)
def test_every_shipped_task_has_properties_that_hold(task, capsys):
    status, report = run_json(capsys, f"tasks/{task}", "--examples", "60")
    assert status == 0, report
    assert report["properties"] and report["states"] > 0
    assert not report["model_problems"] and not report["engine_mismatches"]
    assert report["steps_compared"] > 0


def test_each_kind_of_property_is_decided_and_a_failure_is_shrunk(tmp_path, capsys):
    path = tmp_path / "counter.yaml"
    path.write_text(COUNTER)
    status, report = run_json(capsys, str(path), "--examples", "300")
    outcome = {p["name"]: p for p in report["properties"]}
    assert status == 1
    assert outcome["bounded"]["holds"] and outcome["small_steps"]["holds"]
    assert outcome["three_is_reachable"]["holds"] is True
    assert outcome["seven_is_reachable"]["holds"] is None            # walks cannot tell
    failed = outcome["never_four"]
    assert failed["holds"] is False and failed["where"] == f"{path}:22:23"
    steps = failed["trace"]["steps"]
    assert [s["action"] for s in steps] == ["up"] * 4                # the shortest way there
    assert steps[-1]["state"].startswith("d.value=4")
    assert outcome["up_adds_one"]["holds"] is True
    reset = outcome["reset_changes_nothing"]                         # false from 1 on
    assert [s["action"] for s in reset["trace"]["steps"]] == ["up", "reset"]


def test_exhaustive_mode_decides_reachability_and_counts_the_states(tmp_path, capsys):
    path = tmp_path / "counter.yaml"
    path.write_text(COUNTER)
    status, report = run_json(capsys, str(path), "--exhaustive")
    outcome = {p["name"]: p for p in report["properties"]}
    assert status == 1 and outcome["seven_is_reachable"]["holds"] is False
    assert outcome["three_is_reachable"]["holds"] is True
    assert report["exhaustive"] and report["states"] > 6
    shortest = outcome["never_four"]["trace"]["steps"]                 # breadth first
    assert [s["action"] for s in shortest] == ["up"] * 4


@pytest.mark.parametrize("task, params, states", [("tiger.yaml", [], 2),
                                                  ("box_stacking.yaml", ["-p", "boxes=3"], 296)])
def test_the_exhaustive_count_of_reachable_states(task, params, states, capsys):
    status, report = run_json(capsys, f"tasks/{task}", *params, "--exhaustive")
    assert status == 0 and report["states"] == states


def test_box_stacking_without_its_guard_fails_on_the_foundation(task_copy, capsys):
    # the comment in the task warns that without `b.level >= 1` placing a stored box
    # sweeps the whole tower into storage, the foundation included
    text = (ROOT / "tasks/box_stacking.yaml").read_text()
    guarded = "      - every: u in box if b.level >= 1 and u.level > b.level\n"
    assert guarded in text
    wrong = task_copy(text.replace(guarded, "      - every: u in box if u.level > b.level\n"),
                      "box_stacking.yaml")
    capsys.readouterr()
    assert main(["test", str(wrong), "-p", "boxes=4", "--examples", "60"]) == 1
    out = capsys.readouterr().out
    line = next(i for i, row in enumerate(text.splitlines(), 1)
                if row.strip().startswith("invariant: all(b.level == 0 and b.x == pre(b.x)"))
    assert re.search(rf"FAIL foundation_stays \(invariant\) {re.escape(str(wrong))}:{line}:",
                     out)
    steps = int(re.search(r"counterexample, (\d+) step", out).group(1))
    assert 1 <= steps <= 4 and "place(" in out


def test_a_task_too_big_to_exhaust_is_refused(capsys):
    capsys.readouterr()
    assert main(["test", "tasks/box_stacking.yaml", "-p", "boxes=4", "--exhaustive",
                 "--max-states", "10"]) == 2
    assert "error:" in capsys.readouterr().err


def test_a_counterexample_only_the_compiled_walks_met_is_a_real_walk(tmp_path, capsys):
    import ipu.testing as it
    path = tmp_path / "counter.yaml"
    path.write_text(COUNTER)
    status, report = run_json(capsys, str(path), "--examples", "1", "--walks", "5000")
    failed = {p["name"]: p for p in report["properties"]}["never_four"]
    assert status == 1 and failed["holds"] is False
    steps = failed["trace"]["steps"]
    assert steps[-1]["state"].startswith("d.value=4")
    model = it.load(str(path))
    state = model.sample_initial(1, 0)[0]
    for s in steps:                                   # the walk replays in the model
        action = model.action_names.index(s["action"])
        assert model.legal_mask(state)[action]
        state, _, _, _ = it.step(model, state, action)
        assert it.describe(model, state) == s["state"]
    assert report["states"] > 5000


@pytest.mark.parametrize("mode", [[], ["--exhaustive"]])
def test_deterministic_and_stochastic_claims_about_an_action(task_copy, mode, capsys):
    text = (ROOT / "tasks/parcel_sorting.yaml").read_text()
    claim = "    stochastic: weigh\n"
    assert claim in text
    wrong = task_copy(text.replace(claim, claim + "  carrying_is_sure:\n"
                                   "    doc: Wrong, carrying may slip.\n"
                                   "    deterministic: carry\n"), "parcels.yaml")
    status, report = run_json(capsys, str(wrong), *mode)
    outcome = {p["name"]: p for p in report["properties"]}
    assert status == 1
    assert outcome["weighing_is_noisy"]["holds"] is True
    assert outcome["carrying_is_sure"]["holds"] is False
    assert "carry(" in outcome["carrying_is_sure"]["note"]


def test_a_model_fault_met_by_the_compiled_walks_is_bad_input_with_its_place(tmp_path, capsys):
    path = tmp_path / "counter.yaml"
    path.write_text(COUNTER.replace("    when: d.value < 5\n    do: [d.value = d.value + 1]",
                                    "    do: [d.value = d.value + 2]"))
    capsys.readouterr()
    assert main(["test", str(path), "--examples", "5"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:" in err and "Traceback" not in err


GAUGE = """\
ipu: 1
task: gauge
types:
  dial:
    dynamic:
      value: {type: int in 0..5, default: 0}
objects:
  d: {type: dial}
actions:
  up:
    when: d.value < 5
    do: [d.value = d.value + 1]
    observe:
      shown: d.value
      odd: d.value % 2 == 1
  reset:
    do: [d.value = 0]
goal: d.value == 5
horizon: 8
properties:
  shows_the_value: {after: up, holds: shown == d.value and odd == (d.value % 2 == 1)}
  never_shows_three: {after: up, holds: shown != 3}
"""


@pytest.mark.parametrize("mode", [[], ["--exhaustive"]])
def test_an_after_property_reads_what_the_action_observed(tmp_path, mode, capsys):
    task = tmp_path / "gauge.yaml"
    task.write_text(GAUGE)
    status, report = run_json(capsys, str(task), "--examples", "80", *mode)
    outcomes = {o["name"]: o for o in report["properties"]}
    assert status == 1 and outcomes["shows_the_value"]["holds"] is True
    broken = outcomes["never_shows_three"]
    assert broken["holds"] is False
    steps = broken["trace"]["steps"]
    assert [s["action"] for s in steps] == ["up"] * 3            # shrunk: the shortest way
    assert steps[-1]["observation"] == "shown=3, odd=true"


def test_kernels_and_interpreter_judge_an_observed_step_alike(tmp_path, shared_cache):
    import numpy as np

    from ipu.compiler import check_task, compile_task
    from ipu.compiler.export import enumerate_model
    from ipu.compiler.interpret import Interpreter
    from ipu.dsl import load_task_text
    task = check_task(load_task_text(GAUGE, str(tmp_path / "gauge.yaml")))
    model = compile_task(task, GAUGE, cache_dir=shared_cache)
    interp, flat = Interpreter(task), enumerate_model(task, 1000)
    checked = 0
    for (a, i, j), p in zip(flat.T_index, flat.T_prob):
        pre, s = (np.asarray(flat.sources[x], np.int32) for x in (i, j))
        for o in range(model.n_obs):
            for k in range(2):
                assert bool(model.kernels.after_value(pre, int(a), s, o, k)) == \
                    interp.after_value(list(pre), int(a), list(s), o, k)
                checked += 1
    assert checked > 100


def test_a_channel_of_another_action_is_not_in_scope(tmp_path, capsys):
    task = tmp_path / "gauge.yaml"
    task.write_text(GAUGE.replace("never_shows_three: {after: up,",
                                  "never_shows_three: {after: reset,"))
    assert main(["check", str(task)]) == 2
    assert "shown" in capsys.readouterr().err


COLLIDE = """\
ipu: 1
task: collide
types:
  thing:
    hidden:
      n: {type: int in 0..3}
objects:
  th: {type: thing}
actions:
  small:
    observe:
      v: min(th.n, 1)
  big:
    observe:
      v: th.n
horizon: 2
properties:
  big_shows_n: {after: big, holds: v == th.n}
"""


def test_exhaustive_mode_decodes_each_actions_own_observations(tmp_path, capsys):
    # `v=1` is a symbol of both actions; the flat model keeps one observation per name,
    # and the property must see big's own symbol for it.
    task = tmp_path / "collide.yaml"
    task.write_text(COLLIDE)
    for mode in ([], ["--exhaustive"]):
        status, report = run_json(capsys, str(task), "--examples", "40", *mode)
        assert status == 0 and report["properties"][0]["holds"] is True, (mode, report)


def test_a_channel_never_shadows_a_name_of_the_file(tmp_path, capsys):
    shadow = COLLIDE.replace("horizon: 2", "horizon: 2\nparams:\n  limit: {type: int, default: 3}") \
        .replace("      v: th.n", "      v: th.n\n      limit: min(th.n, 1)") \
        .replace("big_shows_n: {after: big, holds: v == th.n}",
                 "big_shows_n: {after: big, holds: v == th.n and th.n <= limit}")
    task = tmp_path / "shadow.yaml"
    task.write_text(shadow)
    status, report = run_json(capsys, str(task), "--exhaustive")
    assert status == 0 and report["properties"][0]["holds"] is True   # limit is the parameter
