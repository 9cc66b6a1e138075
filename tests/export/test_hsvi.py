"""HSVI on flat models: its two bounds bracket the optimum (Tiger against exact value
iteration on a fine belief grid, a fully observable chain against value iteration on
states), the bounds only tighten, and the controller it returns is worth its lower
bound exactly (solved as a linear system) and in simulation."""

import numpy as np
import pytest

from ipu.runtime.flat_pgi import evaluate
from ipu.runtime.hsvi import solve_hsvi
from ipu.runtime.pbvi import _Model

from .test_pbvi import _chain, chain_start_value, grid_value_iteration


@pytest.fixture(scope="module")
def tiger(classic_tiger_text):
    from ipu.compiler.export import parse_pomdp
    return parse_pomdp(classic_tiger_text)


def controller_value(flat, graph) -> float:
    """The value of the returned controller at the start belief, by a linear solve."""
    d = _Model.of(flat, max_states=flat.shape[0])
    alpha = evaluate(d, graph.action, graph.next, True,
                     np.zeros((1, graph.width, flat.shape[0])), tol=1e-12, max_sweeps=20000)
    return float(d.start @ alpha[0, 0])


def test_tiger_bounds_bracket_the_optimum(tiger):
    exact = grid_value_iteration(tiger)
    result = solve_hsvi(tiger, time_limit=60, target_gap=1e-3)
    assert result.converged and result.gap <= 1e-3
    # the grid's interpolation is within about 1e-4 of the optimum
    assert result.lower - 1e-3 <= exact <= result.upper + 1e-3
    assert controller_value(tiger, result.graph) == pytest.approx(result.lower, abs=1e-6)


def test_the_bounds_only_tighten(tiger):
    result = solve_hsvi(tiger, time_limit=60, target_gap=1e-2)
    lows = [low for _, low, _, _ in result.history]
    ups = [up for _, _, up, _ in result.history]
    assert all(b >= a - 1e-9 for a, b in zip(lows, lows[1:]))
    assert all(b <= a + 1e-9 for a, b in zip(ups, ups[1:]))
    assert lows[-1] <= ups[-1]


def test_a_fully_observable_model_gets_the_mdp_value():
    flat = _chain()
    optimum = chain_start_value(flat)                         # 0.81 / 0.1 = 8.1
    result = solve_hsvi(flat, time_limit=30, target_gap=1e-6)
    assert result.lower == pytest.approx(optimum, abs=1e-5)
    assert result.upper == pytest.approx(optimum, abs=1e-5)
    assert result.graph.action[0, 0] == 1                     # right


def test_refuses_undiscounted_models(tiger):
    from dataclasses import replace
    with pytest.raises(ValueError, match="discount below 1"):
        solve_hsvi(replace(tiger, discount=1.0))


def test_rock_sample_4_4_to_its_optimum(flat_of):
    """The standard RockSample(4,4) (the sensor's efficiency e^(-d)): the optimum 17.92
    (published: about 18.0), certified by the upper bound; the controller earns it (a
    linear solve of its values)."""
    flat = flat_of("rock_sample.yaml", n=4, k=4)
    result = solve_hsvi(flat, time_limit=120, target_gap=1e-2)
    assert result.converged, (result.lower, result.upper)
    assert result.lower == pytest.approx(17.92, abs=0.01)
    assert controller_value(flat, result.graph) == pytest.approx(result.lower, abs=1e-6)


def test_a_memory_budget_stops_the_trials_with_valid_bounds(flat_of):
    """Bounds that would outgrow the budget stop the search; what was found holds."""
    flat = flat_of("rock_sample.yaml", n=4, k=4)
    roomy = solve_hsvi(flat, time_limit=120, target_gap=1e-2)
    tight = solve_hsvi(flat, time_limit=120, target_gap=1e-2, memory_budget=1 << 20)
    assert tight.out_of_memory and not tight.converged and not roomy.out_of_memory
    assert tight.lower <= roomy.upper + 1e-9 and roomy.lower <= tight.upper + 1e-9
    assert controller_value(flat, tight.graph) == pytest.approx(tight.lower, abs=1e-6)
