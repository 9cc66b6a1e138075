"""PGI at its default settings against the exact optimum of the same model (the
project's exact solver), on the basic problem and on height limits with and without
questions; and the value of a plan never falls from one iteration to the next when
its beliefs are fixed (a deterministic task planned on its whole prior)."""

import pytest

from ipu.runtime.exact import solve_exact
from ipu.runtime.pgi import PGISettings, plan_pgi

DEFAULTS = PGISettings()                 # N = M = 15, B = 1000, 30 iterations, seed 0


# Each setting compiles a task of its own: one of each family runs by default, the others
# with the slow checks.
SLOW = pytest.mark.slow


@pytest.mark.parametrize("boxes", [2, 3, pytest.param(4, marks=SLOW)])
def test_pgi_finds_the_optimum_of_the_basic_problem(box_model, boxes):
    model = box_model(boxes=boxes)
    optimum = solve_exact(model).value
    assert plan_pgi(model, DEFAULTS).value == pytest.approx(optimum, abs=1e-9)


def test_pgi_is_within_half_a_percent_of_the_optimum_at_five_boxes(box_model):
    model = box_model(boxes=5)
    optimum = solve_exact(model).value            # 60.1653
    value = plan_pgi(model, DEFAULTS).value
    assert optimum * (1 - 0.005) <= value <= optimum + 1e-9


@pytest.mark.parametrize("height_limit, questions", [
    pytest.param(0, 0, marks=SLOW), pytest.param(0, 5, marks=SLOW),
    pytest.param(1, 0, marks=SLOW), (1, 5), pytest.param(2, 5, marks=SLOW)])
def test_pgi_finds_the_optimum_under_a_height_limit(box_model, height_limit, questions):
    model = box_model(boxes=4, height_limit=height_limit, questions=questions)
    optimum = solve_exact(model).value
    assert plan_pgi(model, DEFAULTS).value == pytest.approx(optimum, abs=1e-9)


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=SLOW), pytest.param(2, marks=SLOW)])
def test_the_value_never_falls_over_iterations_on_fixed_beliefs(box_model, seed):
    # Up to 10 boxes PGI plans on every coin configuration with its exact weight: the
    # beliefs do not change between iterations, and node values are exact.
    plan = plan_pgi(box_model(boxes=5), PGISettings(seed=seed))
    values = [value for _, value, _, _ in plan.history]
    assert len(values) >= 2
    assert all(later >= earlier - 1e-9 for earlier, later in zip(values, values[1:]))
    assert plan.value == pytest.approx(max(values))
