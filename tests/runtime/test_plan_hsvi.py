"""`ipu plan --solver hsvi` (and auto's choice of it for small stochastic tasks): the
policy is the controller of the lower bound, its value the bound, the upper bound in
the note; it runs in the model like any policy; what it cannot plan is refused."""

import json

import pytest

from ipu.runtime.solvers import hsvi as solvers_hsvi, solver
from ipu.cli.main import main

pytestmark = pytest.mark.usefixtures("isolated_cache")


def planned(tmp_path, capsys, *args):
    out = tmp_path / "p.json"
    assert main(["plan", *args, "--quiet", "--json", "-o", str(out)]) == 0
    return json.loads(capsys.readouterr().out), json.loads(out.read_text()), out


def test_auto_plans_tiger_with_hsvi_and_the_policy_earns_its_value(tmp_path, capsys):
    summary, doc, out = planned(tmp_path, capsys, "tasks/tiger.yaml", "--solver", "auto")
    assert summary["solver"] == doc["solver"]["name"] == "hsvi"
    assert "point-based search" in summary["solver_reason"]
    assert summary["value"] == pytest.approx(19.371, abs=2e-3)     # the optimum
    bounds = next(n for n in summary["notes"] if n.startswith("HSVI bounds"))
    assert "≤ optimum ≤" in bounds and summary["converged"]
    assert main(["simulate", str(out), "--episodes", "20000", "--seed", "3", "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    half = stats["ci95_discounted_reward"]
    assert abs(stats["mean_discounted_reward"] - summary["value"]) < 1.5 * half


def test_a_time_limit_stops_the_trials(tmp_path, capsys):
    summary, _, _ = planned(tmp_path, capsys, "tasks/rock_sample.yaml", "-p", "n=7", "-p",
                            "k=8", "--solver", "hsvi", "--time-limit", "0.5")
    assert not summary["converged"]
    assert any(n.startswith("stopped at the time limit (0.5 s)") for n in summary["notes"])


def test_auto_leaves_big_stochastic_tasks_to_the_online_planner(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(solvers_hsvi, "AUTO_LOG10_STATES", 0.1)
    monkeypatch.setattr(solvers_hsvi, "AUTO_COMPILED_LOG10_STATES", 0.1)
    summary, _, _ = planned(tmp_path, capsys, "tasks/tiger.yaml", "--solver", "auto",
                            "--iterations", "2")
    assert summary["solver"] == "online"
    assert "too many for the flat model" in summary["solver_reason"]


def test_hsvi_refuses_an_undiscounted_task(tmp_path, capsys):
    code = main(["plan", "tasks/rock_sample.yaml", "-p", "discount=1", "--solver", "hsvi",
                 "--quiet", "-o", str(tmp_path / "p.json")])
    assert code == 2
    err = capsys.readouterr().err
    assert "hsvi needs a discount below 1" in err and err.count("error:") == 1
    assert not (tmp_path / "p.json").exists()


def test_ipu_run_follows_the_controller_to_the_end(tmp_path, capsys):
    """A one-layer periodic controller on a task without a horizon runs until the task
    ends (RockSample(4,4): the exit), not ten steps as a finite graph would."""
    summary, _, out = planned(tmp_path, capsys, "tasks/rock_sample.yaml", "--solver", "hsvi")
    assert summary["value"] == pytest.approx(17.92, abs=0.01)
    assert main(["run", str(out), "--seed", "3", "--json"]) == 0
    trial = json.loads(capsys.readouterr().out)
    assert trial["success"] and trial["actions"] > 10 and trial["replans"] == 0


def test_a_trial_budget_gives_the_same_policy_every_time(tmp_path, capsys):
    """--trials instead of a time limit: the plan no longer depends on the machine."""
    texts = []
    for run in range(2):
        out = tmp_path / f"p{run}.json"
        assert main(["plan", "tasks/rock_sample.yaml", "--solver", "hsvi", "--trials", "40",
                     "--quiet", "--json", "-o", str(out)]) == 0
        summary = json.loads(capsys.readouterr().out)
        texts.append(out.read_text())
    assert summary["iterations"] == 40 and not summary["converged"]
    assert any("the 40 trials --trials allows" in n for n in summary["notes"])
    assert texts[0] == texts[1]


def test_the_4x3_maze_to_within_its_bounds(tmp_path, capsys):
    """The classic 4x3.95 maze (tasks/maze_4x3.yaml): auto plans it with HSVI, the gap
    closes below 0.001 (0.05% of the value), and the policy earns its value."""
    summary, doc, out = planned(tmp_path, capsys, "tasks/maze_4x3.yaml", "--solver", "auto")
    assert summary["solver"] == "hsvi" and summary["converged"]
    assert summary["value"] == pytest.approx(1.906, abs=2e-3)
    assert main(["simulate", str(out), "--episodes", "20000", "--seed", "1", "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert abs(stats["mean_discounted_reward"] - summary["value"]) < \
        1.5 * stats["ci95_discounted_reward"]


def test_auto_takes_hsvi_for_rock_sample_11_11():
    """270,336 flat states: beyond the interpreter's enumeration, but the effects draw
    no random numbers, so the compiled kernels build the flat model."""
    from ipu.testing import load
    offer = solver("hsvi").offer(load("tasks/rock_sample.yaml", n=11, k=11))
    assert offer.takes and "10^5.7" in offer.reason


@pytest.mark.slow
def test_rock_sample_11_11_passes_20_5(tmp_path, capsys):
    """The standard benchmark's target, with a trial budget instead of a time limit (the
    same on any machine; 150 trials take about 40 s here): the controller earns its
    lower bound in the task's own model."""
    summary, _, out = planned(tmp_path, capsys, "tasks/rock_sample.yaml", "-p", "n=11", "-p",
                              "k=11", "--solver", "hsvi", "--trials", "150")
    assert summary["value"] >= 20.5
    assert main(["simulate", str(out), "--episodes", "2000", "--seed", "1", "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert abs(stats["mean_discounted_reward"] - summary["value"]) < \
        1.5 * stats["ci95_discounted_reward"]
