"""A plan's printed value is one its policy earns.

On the shipped tasks and on two tasks written from the language reference alone
(parcels with hidden weights, weight-dependent slips and a noisy scale; cups with a
noisy look, a person to ask and a constraint), the value `ipu plan` prints agrees with
what `ipu simulate` measures on other random numbers, within three combined standard
errors, and never exceeds the exact optimum where the exact solver reaches one.
"""

import json

import pytest

from ipu.cli.main import main

pytestmark = pytest.mark.usefixtures("isolated_cache")

SMALL = ["--length", "6", "--width", "6", "--particles", "500", "--iterations", "8"]
EPISODES = 4000


def case(task, params, solver, exact, slow=False):
    """(task, parameters, solver, whether the exact solver reaches the optimum)."""
    name = f"{task.split('/')[-1].removesuffix('.yaml')}-{solver}"
    return pytest.param(task, params, solver, exact, id=name,
                        marks=[pytest.mark.slow] if slow else [])


CASES = [
    case("tasks/parcel_sorting.yaml", [], "pgi", True),
    case("tests/runtime/tasks/cups_ask.yaml", [], "pgi", True),
    case("tests/runtime/tasks/cups_ask.yaml", [], "cpgi", True),
    case("tasks/tiger.yaml", ["-p", "horizon=4"], "pgi", True),
    case("tasks/rock_sample.yaml", ["-p", "n=4", "-p", "k=4"], "pgi", False),
    # each compiles for about half a minute: with the slow checks
    case("tasks/box_stacking.yaml", ["-p", "boxes=3"], "pgi", True, slow=True),
    case("tasks/tutorial_fruit.yaml", [], "pgi", False, slow=True),
    case("tasks/bookshelf.yaml", [], "pgi", False, slow=True),
]


def _json_of(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("task, params, solver, exact", CASES)
def test_the_printed_value_is_what_the_policy_earns(tmp_path, capsys, task, params, solver,
                                                    exact):
    policy = tmp_path / "p.json"
    plan = _json_of(capsys, ["plan", task, *params, "--solver", solver, *SMALL, "--quiet",
                             "--json", "-o", str(policy)])
    sim = _json_of(capsys, ["simulate", str(policy), "--episodes", str(EPISODES),
                            "--seed", "7", "--json"])
    plan_se = plan["value_stderr"]
    sim_se = sim["ci95_discounted_reward"] / 1.96
    spread = 3 * (plan_se ** 2 + sim_se ** 2) ** 0.5
    assert abs(plan["value"] - sim["mean_discounted_reward"]) <= spread
    if solver == "cpgi":
        assert plan["constraint_rate"] == pytest.approx(sim["constraint_rate"], abs=0.05)
    if exact:
        optimum = _json_of(capsys, ["plan", task, *params, "--solver", "exact", "--quiet",
                                    "--json", "-o", str(tmp_path / "x.json")])["value"]
        assert plan["value"] <= optimum + 3 * plan_se + 1e-9
