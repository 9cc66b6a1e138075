"""The solver interface: every solver is one registered object with its settings type,
an offer to auto, and ``solve``; adding one is one class and a registry line, and the
command line, policy files and simulation take it like the others."""

import dataclasses
import json

import numpy as np
import pytest

from ipu.cli.main import main
from ipu.runtime.graph import PolicyGraph
from ipu.runtime.solvers import REGISTRY, Budget, Solution, Solver

pytestmark = pytest.mark.usefixtures("isolated_cache")

CLI_OPTIONS = {"length": 3, "width": 2, "particles": 50, "iterations": 2, "seed": 4,
               "periodic": None, "objective": "constraint", "evaluation": "auto",
               "time_limit": None}


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_solver_builds_its_settings_from_the_options_it_knows(name):
    solver = REGISTRY[name]
    assert solver.name == name and solver.summary
    settings = solver.settings(CLI_OPTIONS)
    assert dataclasses.is_dataclass(settings)
    given = {f.name for f in dataclasses.fields(settings)} & CLI_OPTIONS.keys()
    for field in given - {"objective"}:
        assert getattr(settings, field) == CLI_OPTIONS[field]
    assert dataclasses.asdict(solver.settings({})) == dataclasses.asdict(
        solver.settings_type()) | ({"objective": "constraint"} if name == "cpgi" else {})


def test_pgi_plans_for_reward_and_cpgi_for_its_constraints():
    assert REGISTRY["pgi"].settings(CLI_OPTIONS).objective == "reward"
    assert REGISTRY["cpgi"].settings(CLI_OPTIONS).objective == "constraint"
    assert REGISTRY["cpgi"].settings({"objective": "thesis"}).objective == "thesis"


class FirstActionSolver(Solver):
    """A solver as a user would add one: a periodic one-node graph that always takes
    the task's first action."""

    name = "first-action"
    summary = "the first grounded action at every step"

    @dataclasses.dataclass
    class Settings:
        seed: int = 0

    settings_type = Settings

    def solve(self, model, settings, budget: Budget, progress=None) -> Solution:
        graph = PolicyGraph(np.zeros((1, 1), np.int32), np.zeros((1, 1, model.n_obs), np.int32),
                            np.zeros((1, 1)), np.ones((1, 1)), periodic=True)
        return Solution(graph, 0.0, 1, True, ["always the first action"])


def test_a_solver_added_by_one_class_plans_simulates_and_is_read_back(tmp_path, capsys,
                                                                      monkeypatch):
    monkeypatch.setitem(REGISTRY, FirstActionSolver.name, FirstActionSolver())
    policy = tmp_path / "p.json"
    assert main(["plan", "tasks/tiger.yaml", "--solver", "first-action", "--quiet",
                 "--json", "-o", str(policy)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["solver"] == "first-action" and summary["notes"] == [
        "always the first action"]
    assert main(["simulate", str(policy), "--episodes", "20", "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["episodes"] == 20


def test_a_policy_file_of_an_unknown_solver_is_refused(tmp_path, capsys):
    policy = tmp_path / "p.json"
    assert main(["plan", "tasks/tiger.yaml", "--solver", "random", "--quiet", "-o",
                 str(policy)]) == 0
    doc = json.loads(policy.read_text())
    doc["solver"]["name"] = "telepathy"
    policy.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["simulate", str(policy)]) == 2
    assert "'telepathy' is not a solver ipu knows" in capsys.readouterr().err


def _strict(text: str):
    def refuse(constant):
        raise AssertionError(f"{constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_json_outputs_are_strict_where_a_number_is_undefined(tmp_path, capsys):
    """A baseline has no planned value; Tiger has no goal, so no success rate."""
    policy = tmp_path / "p.json"
    assert main(["plan", "tasks/tiger.yaml", "--solver", "random", "--quiet", "--json",
                 "-o", str(policy)]) == 0
    assert _strict(capsys.readouterr().out)["value"] is None
    assert main(["simulate", str(policy), "--episodes", "10", "--json"]) == 0
    assert _strict(capsys.readouterr().out)["success_rate"] is None
    assert main(["plan", "tasks/tiger.yaml", "--solver", "pgi", "--iterations", "1",
                 "--width", "3", "--length", "3", "--quiet", "--json", "-o",
                 str(policy)]) == 0
    assert _strict(capsys.readouterr().out)["constraint_rate"] is None
