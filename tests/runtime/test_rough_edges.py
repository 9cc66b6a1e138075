"""What a new user meets: exact priors, notes, refusals, file modes, progress in logs."""

import json
import os

import numpy as np
import pytest

from ipu.cli.main import main
from ipu.compiler import check_task, compile_task
from ipu.dsl import load_task_file
from ipu.runtime.particles import initial_particles

QUICK = ["--solver", "pgi", "--length", "4", "--width", "4", "--particles", "100", "--iterations", "3"]


pytestmark = pytest.mark.usefixtures("isolated_cache")


def test_a_stochastic_task_starts_from_its_exact_prior():
    model = compile_task(check_task(load_task_file("tests/runtime/tasks/cups.yaml")))
    assert model.n_uniforms > 0
    S, W = initial_particles(model, 1000, 0)
    under = S[:, model.layout.names.index("ball.under")]
    shares = [W[under == v].sum() for v in range(3)]
    assert np.allclose(shares, 1 / 3, atol=1e-12)
    assert len(W) >= 990                       # copies, each with its own random stream


@pytest.mark.slow
def test_pgi_says_it_ignored_the_constraints(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["plan", "tasks/box_stacking.yaml", "-p", "boxes=3", "--prefs",
                 "tasks/prefs/no_yellow_on_level_1.yaml", "-p", "yellow_boxes=1", *QUICK,
                 "--quiet", "-o", str(out)]) == 0
    assert "so they were ignored" in capsys.readouterr().out
    assert any("ignored" in note for note in json.loads(out.read_text())["solver"]["notes"])


def plan(tmp_path, *extra):
    out = tmp_path / "p.json"
    assert main(["plan", "tasks/box_stacking.yaml", "-p", "boxes=3", *QUICK, "--quiet",
                 "-o", str(out), *extra]) == 0
    return out


def test_a_baseline_has_no_graph_to_draw(tmp_path, capsys):
    policy = plan(tmp_path, "--solver", "random")
    assert "no graph and no planned value" in capsys.readouterr().out
    assert main(["graph", str(policy), "-o", str(tmp_path / "g.dot")]) == 2
    assert "has no graph to draw" in capsys.readouterr().err


def test_a_picture_without_graphviz_still_writes_the_dot(tmp_path, capsys, monkeypatch):
    policy = plan(tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path))              # no `dot` here
    assert main(["graph", str(policy), "-o", str(tmp_path / "g.svg")]) == 2
    err = capsys.readouterr().err
    assert "Graphviz" in err and "internal error" not in err
    assert (tmp_path / "g.dot").read_text().startswith("digraph policy {")


def test_written_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        policy = plan(tmp_path)
    finally:
        os.umask(old)
    assert policy.stat().st_mode & 0o777 == 0o644


def test_planning_without_a_terminal_prints_a_line_per_iteration(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["plan", "tasks/box_stacking.yaml", "-p", "boxes=3", *QUICK,
                 "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "planning: iteration 1/3" in err


def test_hidden_values_take_enum_names(tmp_path, capsys):
    out = tmp_path / "tiger.json"
    assert main(["plan", "tasks/tiger.yaml", *QUICK, "--quiet", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["run", str(out), "--hidden", "tiger.door=right", "--json"]) == 0
    assert main(["run", str(out), "--hidden", "tiger.door=middle"]) == 2
    assert "takes left, right" in capsys.readouterr().err


@pytest.mark.parametrize("seed", ["-1", "99999999999999999999999", "x"])
def test_seeds_outside_the_kernels_range_are_refused(tmp_path, capsys, seed):
    assert main(["plan", "tasks/box_stacking.yaml", "--seed", seed, "-o",
                 str(tmp_path / "p.json")]) == 2
    assert "a seed is an integer in 0.." in capsys.readouterr().err


@pytest.mark.parametrize("task, param", [
    ("tasks/tiger.yaml", "tiger_penalty=inf"),
    ("tasks/tiger.yaml", "tiger_penalty=nan"),
    ("tasks/rock_sample.yaml", "rock_reward=1e308"),
    ("tasks/box_stacking.yaml", "discount=1e-300"),
])
def test_unworkable_numbers_are_refused_naming_the_parameter(tmp_path, capsys, task, param):
    assert main(["plan", task, "-p", param, "--quiet", "-o", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert param.split("=")[0] in err and "internal error" not in err
    assert not (tmp_path / "p.json").exists()


def test_a_stochastic_plan_reports_a_value_its_policy_earns(tmp_path, capsys):
    # cups: whatever the noisy looks say, a policy can do no better than lifting the
    # cups in turn: 10·(1 + 0.9 + 0.81)/3. The search's own figure is measured on the
    # noise it fitted; the reported one on fresh episodes, with its standard error.
    out = tmp_path / "cups.json"
    assert main(["plan", "tests/runtime/tasks/cups.yaml", "--solver", "pgi",
                 "--evaluation", "rollout",
                 "--length", "6", "--width", "4", "--particles", "300", "--iterations", "6",
                 "--json", "-o", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    optimum = 10 * (1 + 0.9 + 0.81) / 3
    assert summary["value_method"] == "fresh episodes" and summary["value_stderr"] > 0
    assert summary["value"] <= optimum + 3 * summary["value_stderr"]
    assert "fitted_value" in summary
    assert main(["simulate", str(out), "--episodes", "2000", "--json"]) == 0
    simulated = json.loads(capsys.readouterr().out)
    spread = 3 * (summary["value_stderr"] ** 2 + (simulated["ci95_discounted_reward"] / 1.96)
                  ** 2) ** 0.5
    assert abs(summary["value"] - simulated["mean_discounted_reward"]) <= spread
