"""The exact solver on tasks whose steps draw random numbers (runtime/exact_stochastic.py).

Its values are checked against computations that share nothing with it: for Tiger a
hand-written model of the classic problem, solved by enumerating every policy tree
(H <= 3) or every action-observation history (H = 4, 5); for tests/runtime/tasks/melon.yaml
(noisy look, unreliable and unavailable answers, a carry that slips) a search over every
history of the task's flat model (`ipu export`'s arrays).
"""

import itertools
import json

import numpy as np
import pytest

from ipu.cli.main import main
from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.compiler.export import enumerate_model
from ipu.dsl import load_task_file
from ipu.runtime.exact import TooBig, exact_graph, policy_layers, shared_nodes, solve_exact
from ipu.runtime.exact_stochastic import StochasticExactSolver
from ipu.runtime.simulate import simulate_graph

TIGER, MELON = "tasks/tiger.yaml", "tests/runtime/tasks/melon.yaml"
GAMMA = 0.95                                  # tiger.yaml's default discount


@pytest.fixture(scope="module")
def compiled(cache_dir):
    """compiled(path, **params) -> Model (memoised)."""
    made = {}

    def build(path, **params):
        key = (path, tuple(sorted(params.items())))
        if key not in made:
            overrides = {k: (str(v), None) for k, v in params.items()}
            task = check_task(load_task_file(path), CheckOptions(overrides=overrides))
            made[key] = compile_task(task, open(path).read(), cache_dir=cache_dir)
        return made[key]
    return build


# ---------------------------------------------------------------- Tiger, by hand

# States: 0 = tiger left, 1 = tiger right. Actions: listen, open left, open right.
# Observations: 0 = heard left, 1 = heard right.

def tiger_step(s: int, a: int, accuracy: float):
    """(reward, [(next state, observation, probability)]) of the classic problem."""
    if a == 0:
        return -1.0, [(s, s, accuracy), (s, 1 - s, 1 - accuracy)]
    reward = -100.0 if s == a - 1 else 10.0
    return reward, [(n, o, 0.25) for n in (0, 1) for o in (0, 1)]


def tiger_trees_optimum(horizon: int, accuracy: float) -> float:
    """The best policy tree's value from the uniform belief, over every tree of depth H.

    A tree's alpha vector is alpha(s) = r(s, a) + gamma * sum p(n, o | s, a) alpha_o(n).
    """
    alphas = [np.zeros(2)]                    # depth 0: the empty tree
    for _ in range(horizon):
        deeper = []
        for a in range(3):
            for subtrees in itertools.product(alphas, repeat=2):
                alpha = np.zeros(2)
                for s in (0, 1):
                    reward, moves = tiger_step(s, a, accuracy)
                    alpha[s] = reward + GAMMA * sum(p * subtrees[o][n] for n, o, p in moves)
                deeper.append(alpha)
        alphas = deeper
    return max(0.5 * alpha.sum() for alpha in alphas)


def tiger_histories_optimum(horizon: int, accuracy: float) -> float:
    """Expectimax over every action-observation history, the belief updated by Bayes."""
    def value(b, h):
        if h == 0:
            return 0.0
        best = -np.inf
        for a in range(3):
            q, joint = 0.0, np.zeros((2, 2))          # joint[o, next state]
            for s in (0, 1):
                reward, moves = tiger_step(s, a, accuracy)
                q += b[s] * reward
                for n, o, p in moves:
                    joint[o, n] += b[s] * p
            for o in (0, 1):
                po = joint[o].sum()
                if po > 0:
                    q += GAMMA * po * value(joint[o] / po, h - 1)
            best = max(best, q)
        return best
    return value(np.array([0.5, 0.5]), horizon)


@pytest.mark.parametrize("horizon, accuracy", [(2, 0.85), (3, 0.85), (3, 1.0)])
def test_tiger_with_a_horizon_matches_every_policy_tree(compiled, horizon, accuracy):
    model = compiled(TIGER, horizon=horizon, listen_accuracy=accuracy)
    assert solve_exact(model).value == pytest.approx(tiger_trees_optimum(horizon, accuracy),
                                                     abs=1e-9)


@pytest.mark.parametrize("horizon", [4, 5])
def test_tiger_with_a_longer_horizon_matches_every_history(compiled, horizon):
    model = compiled(TIGER, horizon=horizon)
    assert solve_exact(model).value == pytest.approx(tiger_histories_optimum(horizon, 0.85),
                                                     abs=1e-9)


def test_the_two_tiger_references_agree():
    for horizon in (1, 2, 3):
        assert tiger_trees_optimum(horizon, 0.85) == pytest.approx(
            tiger_histories_optimum(horizon, 0.85), abs=1e-12)


# ---------------------------------------------------------------- melon, over its flat model

def flat_optimum(flat, horizon: int) -> float:
    """Expectimax over every history of a flat POMDP (illegal actions carry the export's
    penalty, terminal states are absorbing with reward 0)."""
    T, O, R = flat.transitions(), flat.O, flat.R

    def value(b, h):
        if h == 0:
            return 0.0
        best = -np.inf
        for a in range(len(flat.actions)):
            q = float(b @ R[a])
            predicted = b @ T[a]
            for o in range(len(flat.observations)):
                joint = predicted * O[a, :, o]
                po = joint.sum()
                if po > 1e-15:
                    q += flat.discount * po * value(joint / po, h - 1)
            best = max(best, q)
        return best
    return value(flat.start, horizon)


def test_melon_matches_a_search_over_its_flat_model(compiled):
    model = compiled(MELON, max_actions=4)
    assert model.n_uniforms > 0
    flat = enumerate_model(model.task)
    assert solve_exact(model).value == pytest.approx(flat_optimum(flat, 4), abs=1e-9)


# ---------------------------------------------------------------- the policy it makes

@pytest.mark.parametrize("path, params", [(TIGER, {"horizon": 5}), (MELON, {"max_actions": 4})])
def test_the_exact_policy_earns_its_value_in_simulation(compiled, path, params):
    model = compiled(path, **params)
    result = solve_exact(model)
    graph = exact_graph(result, model)
    stats = simulate_graph(model, graph, episodes=20_000, seed=3)
    assert abs(stats.mean_discounted_reward - result.value) <= stats.ci95_discounted_reward


def visited(result) -> int:
    """How many beliefs the optimal policy visits with positive probability."""
    seen, todo = {result.root}, [result.root]
    while todo:
        key = todo.pop()
        _, kids = result.policy[key]
        for obs, child in kids.items():
            if (result.chances[key][obs] > 0 and result.policy[child][0] >= 0
                    and child not in seen):
                seen.add(child)
                todo.append(child)
    return len(seen)


@pytest.mark.parametrize("path, params", [(TIGER, {"horizon": 5}), (MELON, {"max_actions": 4})])
def test_every_node_the_policy_visits_has_a_reach(compiled, path, params):
    # The executor replans where an observation leads to a node of reach 0, so an exact
    # graph without reach (as it was) made `ipu run` replan at every step.
    model = compiled(path, **params)
    result = solve_exact(model)
    graph = exact_graph(result, model)
    assert graph.reach[0, 0] == 1.0
    # every belief the policy visits sits at a node with reach; beliefs that go on
    # alike share a node, so there may be fewer nodes than beliefs
    layers = policy_layers(result)
    node_of = shared_nodes(result, layers)
    for t, layer in enumerate(layers):
        for key in layer:
            assert graph.reach[t, node_of[t][key]] > 0
    assert 1 < (graph.reach > 0).sum() <= visited(result)


def test_plan_simulate_and_run_tiger_with_a_horizon(tmp_path, capsys, monkeypatch, cache_dir):
    monkeypatch.setenv("IPU_CACHE_DIR", str(cache_dir))
    out = str(tmp_path / "t.json")
    assert main(["plan", TIGER, "-p", "horizon=5", "--solver", "exact", "-o", out]) == 0
    assert "exact policy, value 2.7631" in capsys.readouterr().out
    assert main(["simulate", out, "--episodes", "200", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mean_actions"] == 5.0
    # the graph's reach lets a trial follow it to the end without replanning
    assert main(["run", out, "--seed", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["replans"] == 0


# ---------------------------------------------------------------- refusals

def test_a_stochastic_task_without_a_horizon_is_refused(capsys, monkeypatch, cache_dir,
                                                        tmp_path):
    monkeypatch.setenv("IPU_CACHE_DIR", str(cache_dir))
    assert main(["plan", TIGER, "--solver", "exact", "-o", str(tmp_path / "t.json")]) == 2
    err = capsys.readouterr().err
    assert "needs a horizon for a stochastic task" in err and "-p horizon=" in err


def test_size_limits_are_refused_with_the_limit(compiled):
    model = compiled(TIGER, horizon=5)
    with pytest.raises(TooBig, match=r"stops at 10 beliefs; this task has more \(found at "
                                     r"time step \d of 5\)"):
        StochasticExactSolver(model, max_beliefs=10).solve()
    with pytest.raises(TooBig, match="stops at 3 distinct states"):
        StochasticExactSolver(model, max_states=3).solve()
    assert StochasticExactSolver(model, max_beliefs=25, max_states=10).solve().beliefs == 25


def test_tiger_keeps_its_infinite_default():
    def horizon(**params):
        overrides = {k: (str(v), None) for k, v in params.items()}
        return check_task(load_task_file(TIGER), CheckOptions(overrides=overrides)).horizon
    assert horizon() is None and horizon(horizon=0) is None and horizon(horizon=7) == 7
