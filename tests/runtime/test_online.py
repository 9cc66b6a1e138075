"""The online planner: a belief-tree search at every step from the tracked belief.
Near the exact optimum on small tasks, the same actions for the same simulation budget,
within its time budget, a fallback when nothing fits in it, and chosen by auto where
no offline solver takes the task."""

import json

import numpy as np
import pytest

from ipu.cli.main import main
from ipu.runtime import online_search
from ipu.runtime.exact import solve_exact
from ipu.runtime.online import (OnlineController, OnlinePlanner, OnlineSettings,
                                simulate_online)
from ipu.runtime.particles import initial_particles
from ipu.runtime.pgi import SettingsError
from ipu.testing import load

pytestmark = pytest.mark.usefixtures("isolated_cache")

PARCELS = "tasks/parcel_sorting.yaml"


def test_the_online_planner_earns_about_the_exact_optimum_of_a_small_task():
    """Parcel sorting (noisy scale, slips, horizon 6): the optimum is certified by the
    exact stochastic search; the online planner's mean over 200 episodes is within its
    95% interval and a 3% search gap of it."""
    model = load(PARCELS)
    optimum = solve_exact(model).value
    stats = simulate_online(model, OnlineSettings(trials_per_step=1500), 200, seed=1).stats
    assert stats.mean_discounted_reward >= optimum - stats.ci95_discounted_reward \
        - 0.03 * abs(optimum)
    assert stats.mean_discounted_reward <= optimum + stats.ci95_discounted_reward


def test_the_same_simulations_per_step_give_the_same_trial():
    model = load(PARCELS)
    runs = [simulate_online(model, OnlineSettings(trials_per_step=200, seed=3), 5, seed=2)
            for _ in range(2)]
    first, second = (r.as_dict() for r in runs)
    for timing in ("mean_step_s", "max_step_s"):
        first.pop(timing), second.pop(timing)
    assert first == second


class FakeClock:
    """A clock that simulations advance: each costs ``per_sim`` seconds."""

    def __init__(self, per_sim: float, reads: float = 0.0):
        self.now, self.per_sim, self.reads = 0.0, per_sim, reads

    def __call__(self) -> float:
        self.now += self.reads
        return self.now


def _clocked_batches(monkeypatch, clock):
    real = online_search.simulate_batch

    def batch(*args):
        ran = real(*args)
        clock.now += ran * clock.per_sim
        return ran
    monkeypatch.setattr(online_search, "simulate_batch", batch)


@pytest.mark.parametrize("per_sim", [1e-5, 1e-3, 0.02])
def test_a_step_keeps_to_its_time_budget(monkeypatch, per_sim):
    model = load(PARCELS)
    clock = FakeClock(per_sim)
    _clocked_batches(monkeypatch, clock)
    planner = OnlinePlanner(model, OnlineSettings(time_per_step=0.5), clock)
    S, W = initial_particles(model, 200, 0)
    result = planner.search(S, W, 0, seed=0)
    assert not result.fallback and result.trials >= 1
    assert result.seconds <= 0.5 * 1.1
    # and the budget is used: the search stops only when the next batch cannot fit
    assert result.seconds >= 0.5 - max(per_sim, 0.05 * 0.5) - 1e-9


def test_with_no_time_for_one_simulation_the_greedy_rule_chooses(monkeypatch):
    model = load(PARCELS)
    clock = FakeClock(0.0, reads=1.0)                 # every look at the clock: 1 s later
    planner = OnlinePlanner(model, OnlineSettings(time_per_step=0.5), clock)
    S, W = initial_particles(model, 200, 0)
    result = planner.search(S, W, 0, seed=0)
    assert result.fallback and result.trials == 0 and np.isnan(result.value)
    q = planner.passes.expected_rewards(S, W, model.n_actions, planner.is_oracle, 0, 0,
                                        model.n_uniforms)
    assert q[result.action] == q.max()


def test_the_controller_runs_a_trial_with_the_search_in_its_log():
    from ipu.runtime.execute import ModelWorld, TruthfulUser, execute
    from ipu.runtime.pgi import PGISettings
    model = load(PARCELS)
    controller = OnlineController(model, OnlineSettings(trials_per_step=100), seed=0)
    trial = execute(model, controller, ModelWorld(model, model.sample_initial(1, 0)[0], 0),
                    TruthfulUser(), PGISettings(), 0)
    assert trial.actions == len(controller.results) >= 1
    assert all(step["search"]["trials"] == 100 for step in trial.steps)


@pytest.mark.parametrize("field, value", [("time_per_step", 0.0), ("time_per_step", -1.0),
                                          ("time_per_step", float("nan")),
                                          ("trials_per_step", 0), ("rollout", "psychic")])
def test_settings_that_cannot_work_are_refused(field, value):
    with pytest.raises(SettingsError):
        OnlineSettings(**{field: value}).validate()


def test_plan_and_simulate_an_online_policy_from_the_command_line(tmp_path, capsys):
    policy = tmp_path / "p.json"
    assert main(["plan", PARCELS, "--solver", "online", "--trials-per-step", "150",
                 "--quiet", "--json", "-o", str(policy)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["solver"] == "online" and summary["iterations"] == 150
    runs = []
    for _ in range(2):
        assert main(["simulate", str(policy), "--episodes", "4", "--seed", "1",
                     "--json"]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0]["mean_trials_per_step"] == 150 and runs[0]["mean_step_s"] > 0
    assert runs[0]["mean_discounted_reward"] == runs[1]["mean_discounted_reward"]
    assert main(["run", str(policy), "--seed", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["actions"] >= 1
    assert main(["graph", str(policy), "-o", str(tmp_path / "p.dot")]) == 2
    assert "searches at every step" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--time-per-step=0", "--time-per-step=-2",
                                    "--time-per-step=nan", "--trials-per-step=0"])
def test_budgets_that_cannot_work_exit_2(tmp_path, capsys, option):
    assert main(["plan", PARCELS, "--solver", "online", option, "-o",
                 str(tmp_path / "p.json")]) == 2
    assert option.split("=")[0] in capsys.readouterr().err


def test_auto_takes_the_online_planner_beyond_the_flat_model(tmp_path, capsys):
    """RockSample(15,15): about 10^7.2 states, beyond HSVI's flat model."""
    assert main(["plan", "tasks/rock_sample.yaml", "-p", "n=15", "-p", "k=15",
                 "--trials-per-step", "20", "--quiet", "--json", "-o",
                 str(tmp_path / "p.json")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["solver"] == "online"
    assert "too many for the flat model" in summary["solver_reason"]
