"""`ipu plan --solver auto` (the exact optimum when the task allows it, else PGI, the
reason said) and `--time-limit` (the best graph when time runs out)."""

import json

import pytest

from ipu.runtime.solvers import exact as solvers_exact
from ipu.cli.main import main
from ipu.runtime.pgi import PGISettings, SettingsError, plan_pgi

TASK = "tasks/box_stacking.yaml"

pytestmark = pytest.mark.usefixtures("isolated_cache")


def planned(tmp_path, capsys, *args):
    out = tmp_path / "p.json"
    assert main(["plan", *args, "--quiet", "--json", "-o", str(out)]) == 0
    return json.loads(capsys.readouterr().out), json.loads(out.read_text())


def test_auto_plans_a_small_deterministic_task_exactly(tmp_path, capsys):
    summary, doc = planned(tmp_path, capsys, TASK, "-p", "boxes=4", "--solver", "auto")
    assert summary["solver"] == doc["solver"]["name"] == "exact"
    assert summary["value"] == pytest.approx(69.63975, abs=1e-9)
    assert "deterministic" in summary["solver_reason"]
    assert summary["notes"][0].startswith("solver auto chose exact: ")


def test_auto_falls_back_to_pgi_past_its_belief_budget(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(solvers_exact, "AUTO_EXACT_BELIEFS", 50)
    summary, doc = planned(tmp_path, capsys, TASK, "-p", "boxes=4", "--solver", "auto",
                           "--iterations", "3")
    assert summary["solver"] == doc["solver"]["name"] == "pgi"
    assert summary["solver_reason"].startswith("the exact search stopped: more than 50 beliefs")


def test_auto_keeps_constraints_exactly_when_the_search_fits(tmp_path, capsys):
    summary, doc = planned(tmp_path, capsys, TASK, "-p", "boxes=3", "--prefs",
                           "tasks/prefs/no_yellow_on_level_1.yaml", "-p", "yellow_boxes=1")
    assert summary["solver"] == doc["solver"]["name"] == "cexact"
    assert "constraints" in summary["solver_reason"]
    assert doc["solver"]["settings"]["objective"] == "constraint"   # replans with cPGI


def test_auto_keeps_constraints_with_cpgi_past_the_exact_search(tmp_path, capsys,
                                                                monkeypatch):
    from ipu.runtime.solvers import constrained_exact
    monkeypatch.setattr(constrained_exact, "AUTO_BELIEFS", 5)
    summary, _ = planned(tmp_path, capsys, TASK, "-p", "boxes=3", "--prefs",
                         "tasks/prefs/no_yellow_on_level_1.yaml", "-p", "yellow_boxes=1",
                         "--solver", "auto", "--iterations", "3", "--width", "5")
    assert summary["solver"] == "cpgi"
    assert summary["solver_reason"].startswith("the exact constrained search stopped: "
                                               "more than 5 beliefs")


# a stochastic task: hsvi when small, pgi when big (tests/runtime/test_plan_hsvi.py)


def test_a_time_limit_stops_planning_with_the_best_graph_so_far(box_model):
    model = box_model(boxes=5)
    full = plan_pgi(model, PGISettings())
    cut = plan_pgi(model, PGISettings(time_limit=1e-9))
    # the first iteration always runs; none starts after the limit
    assert cut.timed_out and cut.iterations == 1 and not cut.converged
    assert cut.value == pytest.approx(full.history[0][1])
    assert not full.timed_out


def test_the_time_limit_is_said_in_the_notes(tmp_path, capsys):
    summary, doc = planned(tmp_path, capsys, TASK, "-p", "boxes=4", "--solver", "pgi",
                           "--time-limit", "1e-9")
    assert summary["iterations"] == 1
    assert any("stopped at the time limit" in n for n in summary["notes"])
    assert doc["solver"]["settings"]["time_limit"] == 1e-9


@pytest.mark.parametrize("limit", ["0", "-3", "nan", "soon"])
def test_a_time_limit_that_cannot_work_exits_2(tmp_path, capsys, limit):
    out = tmp_path / "never.json"
    assert main(["plan", TASK, "-p", "boxes=2", "--time-limit", limit, "-o", str(out)]) == 2
    assert "--time-limit" in capsys.readouterr().err and not out.exists()


def test_settings_refuse_a_time_limit_of_zero():
    with pytest.raises(SettingsError, match="more than 0 seconds"):
        PGISettings(time_limit=0).validate()
