"""The exact solver's compiled search (runtime/exact_search.py) against the readable
reference (ExactSolver): the same optimum on box stacking with and without height
limits and questions and on a task with a start condition, a policy graph that earns
that value, and the size limit."""

import pytest

from ipu.compiler import check_task, compile_task
from ipu.dsl import load_task_file
from ipu.runtime.exact import CompiledExactSolver, ExactSolver, TooBig, exact_graph, \
    solve_exact
from ipu.runtime.simulate import simulate_graph


@pytest.mark.parametrize("params", [dict(boxes=2), dict(boxes=3), dict(boxes=4),
                                    dict(boxes=4, height_limit=0, questions=5),
                                    dict(boxes=4, height_limit=1, questions=0),
                                    dict(boxes=4, height_limit=2, questions=5)])
def test_the_compiled_search_finds_the_reference_optimum(box_model, params):
    model = box_model(**params)
    reference = ExactSolver(model).solve()
    compiled = CompiledExactSolver(model).solve()
    assert compiled.value == pytest.approx(reference.value, abs=1e-9)
    assert 0 < compiled.beliefs <= reference.beliefs
    graph = exact_graph(compiled, model)
    assert graph.value[0, 0] == pytest.approx(reference.value, abs=1e-9)


def test_solve_exact_uses_the_compiled_search_for_a_compiled_model(box_model):
    result = solve_exact(box_model(boxes=4))
    assert result.value == pytest.approx(69.63975, abs=1e-9)
    # the compiled search keeps the policy's beliefs only: 14 for four boxes
    assert len(result.policy) < result.beliefs


def test_the_compiled_policy_earns_its_value(box_model):
    model = box_model(boxes=4, height_limit=1, questions=5)
    result = CompiledExactSolver(model).solve()
    stats = simulate_graph(model, exact_graph(result, model), episodes=4000, seed=5)
    assert stats.mean_discounted_reward == pytest.approx(
        result.value, abs=stats.ci95_discounted_reward + 0.3)


def test_a_start_condition_conditions_the_compiled_search(shared_cache):
    # exactly one of three cups hides the ball: 1/3 * 9 + 2/3 * 8.1
    path = "tests/compiler/tasks/cups_one_ball.yaml"
    model = compile_task(check_task(load_task_file(path)), open(path).read(),
                         cache_dir=shared_cache)
    assert CompiledExactSolver(model).solve().value == pytest.approx(8.4)
    assert ExactSolver(model).solve().value == pytest.approx(8.4)


def test_the_compiled_search_stops_at_its_size_limit(box_model):
    with pytest.raises(TooBig, match="more than 100 beliefs"):
        CompiledExactSolver(box_model(boxes=4), max_beliefs=100).solve()


def test_a_trial_of_an_exact_policy_replans_exactly_from_its_belief(box_model, monkeypatch):
    import numpy as np

    from ipu.runtime import execute as executor
    from ipu.runtime.graph import PolicyGraph
    from ipu.runtime.pgi import PGISettings
    from ipu.runtime.users import TruthfulUser

    model = box_model(boxes=4)
    full = exact_graph(CompiledExactSolver(model).solve(), model)
    # only the first layer: the trial must replan after one action
    first = PolicyGraph(full.action[:1].copy(), full.next[:1].copy(), full.value[:1].copy(),
                        full.reach[:1].copy(), False)
    monkeypatch.setattr(executor, "plan_pgi", lambda *a, **k: pytest.fail("PGI replanned"))
    for seed in range(4):
        state = model.sample_initial(1, seed)[0]
        whole = executor.execute(model, full, executor.ModelWorld(model, state, seed),
                                 TruthfulUser(), PGISettings(), seed)
        cut = executor.execute(model, first, executor.ModelWorld(model, state, seed),
                               TruthfulUser(), PGISettings(), seed, replan_exact=True)
        assert cut.replans == 1 and whole.replans == 0 and cut.success
        assert cut.discounted_reward == pytest.approx(whole.discounted_reward)
        assert [s["action"] for s in cut.steps] == [s["action"] for s in whole.steps]
        assert np.isfinite(cut.discounted_reward)
