"""PGI on stochastic tasks: exact evaluation over the flat model, and rollouts that
give the same result on any number of threads."""

import numpy as np
import pytest

from ipu.compiler import check_task, compile_task
from ipu.dsl import load_task_file
from ipu.runtime.pgi import PGISettings, SettingsError, plan_pgi
from ipu.runtime.simulate import simulate_graph

TIGER_OPTIMUM = 19.371      # value iteration on a 20,001-point belief grid (tests/export)


@pytest.fixture(scope="module")
def tiger(cache_dir):
    task = check_task(load_task_file("tasks/tiger.yaml"))
    return compile_task(task, open("tasks/tiger.yaml").read(), cache_dir=cache_dir)


def test_exact_evaluation_finds_the_tiger_optimum(tiger):
    plan = plan_pgi(tiger, PGISettings(length=10, width=10, iterations=40, seed=0))
    assert plan.graph.periodic
    assert plan.value >= 0.98 * TIGER_OPTIMUM
    stats = simulate_graph(tiger, plan.graph, episodes=3000, seed=2, max_steps=200)
    assert abs(stats.mean_discounted_reward - plan.value) < stats.ci95_discounted_reward + 0.5


def test_exact_evaluation_is_reproducible(tiger):
    settings = PGISettings(length=5, width=5, iterations=10, seed=4)
    a, b = plan_pgi(tiger, settings), plan_pgi(tiger, settings)
    assert a.value == b.value
    assert np.array_equal(a.graph.action, b.graph.action)
    assert np.array_equal(a.graph.next, b.graph.next)


def test_exact_evaluation_refuses_constraints(tiger):
    with pytest.raises(SettingsError, match="reward only"):
        plan_pgi(tiger, PGISettings(evaluation="exact", objective="constraint"))


def test_rollouts_do_not_depend_on_the_thread_count(tiger, assert_thread_count_free):
    assert_thread_count_free(tiger, PGISettings(length=3, width=3, particles=200,
                                                iterations=4, seed=1, evaluation="rollout"))


def test_a_small_periodic_graph_is_solved_exactly_as_sweeping_would_converge(tiger):
    from ipu.compiler.export import enumerate_model
    from ipu.runtime import flat_pgi
    from ipu.runtime.pbvi import _Model

    d = _Model.of(enumerate_model(tiger.task))
    rng = np.random.default_rng(3)
    A, O = d.R.shape[0], d.O.shape[2]
    action = rng.integers(0, A, size=(4, 3)).astype(np.int32)
    nxt = rng.integers(0, 3, size=(4, 3, O)).astype(np.int32)
    start = np.zeros((4, 3, d.R.shape[1]))
    solved = flat_pgi.evaluate(d, action, nxt, True, start)
    # sweep by hand: the fixed point of the layer backups
    alpha = start.copy()
    for _ in range(5_000):
        for layer in range(3, -1, -1):
            alpha[layer] = flat_pgi._backup_layer(d, action[layer], nxt[layer],
                                                  alpha[(layer + 1) % 4])
    assert np.allclose(solved, alpha, atol=1e-8)
