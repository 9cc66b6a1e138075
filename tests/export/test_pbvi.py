"""Perseus on flat models: Tiger against exact value iteration on a fine belief grid,
a fully observable model against value iteration on states, RockSample(4,4) (slow)."""

import time

import numpy as np
import pytest

from ipu.compiler.export import FlatModel, parse_pomdp
from ipu.runtime.pbvi import evaluate_alpha_policy, solve_perseus



def grid_value_iteration(flat, points: int = 20001, tol: float = 1e-10) -> float:
    """Exact value iteration for a 2-state POMDP on a grid of P(state 0), with linear
    interpolation between grid points; the value at the start belief."""
    T, O, R, g = flat.transitions(), flat.O, flat.R, flat.discount
    p = np.linspace(0.0, 1.0, points)
    B = np.stack([p, 1 - p], axis=1)
    V = np.zeros(points)
    while True:
        q = []
        for a in range(len(flat.actions)):
            total = B @ R[a]
            for o in range(len(flat.observations)):
                nxt = (B @ T[a]) * O[a][:, o]
                po = nxt.sum(axis=1)
                p_next = np.divide(nxt[:, 0], po, out=np.zeros_like(po), where=po > 0)
                total += g * po * np.interp(p_next, p, V)
            q.append(total)
        new = np.max(q, axis=0)
        if np.max(np.abs(new - V)) < tol:
            return float(np.interp(flat.start[0], p, new))
        V = new


@pytest.fixture(scope="module")
def tiger(classic_tiger_text):
    """The classic model from its published text (conftest.py), not from our task file."""
    return parse_pomdp(classic_tiger_text)


def test_tiger_value_matches_exact_value_iteration(tiger):
    exact = grid_value_iteration(tiger)
    assert exact == pytest.approx(19.37, abs=0.05)            # published: about 19.4
    result = solve_perseus(tiger, rng=np.random.default_rng(0))
    assert result.converged
    assert result.value == pytest.approx(exact, rel=0.02)
    assert result.value <= exact + 1e-6                       # Perseus is a lower bound
    mean, half = evaluate_alpha_policy(tiger, result.policy, episodes=4000,
                                       rng=np.random.default_rng(1))
    assert abs(mean - result.value) < 3 * half


def test_tiger_greedy_execution_earns_the_value_too(tiger):
    result = solve_perseus(tiger, rng=np.random.default_rng(0))
    mean, half = evaluate_alpha_policy(tiger, result.policy, episodes=4000,
                                       rng=np.random.default_rng(2), mode="greedy")
    assert abs(mean - result.value) < 3 * half


def _chain() -> FlatModel:
    """Three states in a row, observed exactly; 'right' moves right (the last state pays
    1 per step), 'stay' stays. An MDP, so the optimal value is value iteration's."""
    S, A = 3, 2
    T = np.zeros((A, S, S))
    T[0] = np.eye(S)
    T[1] = [[0, 1, 0], [0, 0, 1], [0, 0, 1]]
    idx = np.argwhere(T > 0)
    R = np.array([[0, 0, 1.0], [0, 0, 1.0]])
    O = np.tile(np.eye(S), (A, 1, 1))
    return FlatModel(("a", "b", "c"), ("stay", "right"), ("sa", "sb", "sc"), 0.9,
                     np.array([1.0, 0, 0]), idx, T[tuple(idx.T)], O, R)


def chain_start_value(flat) -> float:
    """Value iteration on the states of a fully observable model: its start's value."""
    V = np.zeros(flat.shape[0])
    T = flat.transitions()
    for _ in range(2000):
        V = np.max(flat.R + flat.discount * T @ V, axis=0)
    return float(flat.start @ V)


def test_fully_observable_model_gets_the_mdp_value():
    flat = _chain()
    result = solve_perseus(flat, epsilon=1e-8)
    assert result.value == pytest.approx(chain_start_value(flat), abs=1e-6)   # 8.1
    assert result.policy.action(flat.start) == 1


def test_refuses_undiscounted_models(tiger):
    from dataclasses import replace
    with pytest.raises(ValueError, match="discount below 1"):
        solve_perseus(replace(tiger, discount=1.0))


@pytest.mark.slow
def test_rock_sample_4_4_value(flat_of):
    """The standard instance (illegal moves -100; published SARSOP/HSVI: about 18.0;
    HSVI here brackets the optimum in 17.9245 ± 1e-3): Perseus on 1,000 sampled beliefs
    stays below the optimum and within 5% of it."""
    flat = flat_of("rock_sample.yaml", n=4, k=4)
    t0 = time.perf_counter()
    result = solve_perseus(flat, n_beliefs=1000, rng=np.random.default_rng(0))
    seconds = time.perf_counter() - t0
    print(f"RS(4,4): Perseus value {result.value:.3f} after {result.stages} stages, "
          f"{result.backups} backups, {len(result.policy.alphas)} vectors, {seconds:.1f} s")
    assert result.converged
    assert 0.95 * 17.9245 <= result.value <= 17.9245 + 1e-3
    mean, half = evaluate_alpha_policy(flat, result.policy, episodes=2000,
                                       rng=np.random.default_rng(1))
    assert abs(mean - result.value) < 3 * half
