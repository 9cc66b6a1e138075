"""PGI against the exact solver on small box-stacking tasks, and planner behaviour."""

import math

import pytest

from ipu.runtime.exact import ExactSolver, exact_graph
from ipu.runtime.pgi import PGISettings, SettingsError, plan_pgi
from ipu.runtime.simulate import simulate_graph

SMALL = PGISettings(length=10, width=10, particles=300, iterations=20, seed=3)


def test_exact_solver_gives_the_thesis_figure_for_two_boxes(box_model):
    # One box on the foundation: the first try succeeds with probability 1/2, the
    # second surely (the robot learnt the coin): 1.5 actions, 0.5*100 + 0.5*90.
    result = ExactSolver(box_model(boxes=2)).solve()
    assert result.value == pytest.approx(95.0)


@pytest.mark.parametrize("boxes, optimum", [(2, 95.0), (3, 79.2)])
def test_pgi_is_within_one_percent_of_the_exact_optimum(box_model, boxes, optimum):
    model = box_model(boxes=boxes)
    assert ExactSolver(model).solve().value == pytest.approx(optimum, abs=1e-9)
    plan = plan_pgi(model, SMALL)
    stats = simulate_graph(model, plan.graph, episodes=2000, seed=11)
    assert stats.success_rate == 1.0
    assert stats.mean_discounted_reward >= 0.99 * optimum - stats.ci95_discounted_reward


def test_the_exact_policy_as_a_graph_earns_its_value(box_model):
    model = box_model(boxes=3)
    result = ExactSolver(model).solve()
    stats = simulate_graph(model, exact_graph(result, model), episodes=4000, seed=5)
    assert stats.mean_discounted_reward == pytest.approx(result.value,
                                                         abs=stats.ci95_discounted_reward + 0.3)


def test_foundation_setting_needs_exactly_n_minus_1_actions(box_model):
    # Boxes of sizes 1..n with the largest as foundation: no exploration is needed.
    model = box_model(boxes=4, setting="foundation")
    plan = plan_pgi(model, SMALL)
    stats = simulate_graph(model, plan.graph, episodes=500, seed=2)
    assert stats.success_rate == 1.0 and stats.mean_actions == 3.0


def test_the_same_seed_gives_the_same_graph(box_model):
    model = box_model(boxes=3)
    a, b = plan_pgi(model, SMALL), plan_pgi(model, SMALL)
    assert (a.graph.action == b.graph.action).all() and (a.graph.next == b.graph.next).all()
    assert a.value == b.value


@pytest.mark.parametrize("field, value", [("width", 0), ("particles", 0), ("length", 0)])
def test_impossible_settings_are_refused(box_model, field, value):
    settings = PGISettings(**{field: value})
    with pytest.raises(SettingsError, match=field):
        plan_pgi(box_model(boxes=2), settings)


@pytest.mark.slow                      # two exact solves and a plan, ~35 s
def test_questions_pay_at_height_limit_one(box_model):
    # With a fall above level 1 fatal, asking beats trying (thesis §5.3, E7).
    quiet = box_model(boxes=4, height_limit=1, questions=0)
    asking = box_model(boxes=4, height_limit=1, questions=3)
    v_quiet = ExactSolver(quiet).solve().value
    v_ask = ExactSolver(asking).solve().value
    assert v_ask > v_quiet + 1.0
    plan = plan_pgi(asking, SMALL)
    stats = simulate_graph(asking, plan.graph, episodes=1000, seed=4)
    assert stats.mean_questions > 0
    assert stats.mean_discounted_reward >= 0.97 * v_ask - stats.ci95_discounted_reward


@pytest.mark.parametrize("yellow", [pytest.param(y, marks=pytest.mark.slow) if y != 2 else y
                                    for y in range(5)])
def test_colour_constraint_is_met_when_it_can_be(box_model, yellow):
    # Thesis E9: six boxes, 0..4 of the five movable ones yellow (each count is a task
    # compiled of its own, ~17 s; the default suite keeps one).
    model = box_model(boxes=6, prefs="tasks/prefs/no_yellow_on_level_1.yaml",
                      yellow_boxes=yellow)
    plan = plan_pgi(model, PGISettings(length=15, width=10, particles=300, iterations=20,
                                       seed=1, objective="constraint"))
    stats = simulate_graph(model, plan.graph, episodes=500, seed=9)
    assert not plan.fell_back
    assert stats.constraint_rate == 1.0 and stats.success_rate == 1.0


@pytest.mark.parametrize("fixed", [4, pytest.param(5, marks=pytest.mark.slow)])
def test_a_feasible_constraint_is_never_given_up_for_reward(box_model, fixed):
    # Thesis E10: six boxes, box j on level j for j = 1..fixed. The constraint can
    # always be kept, yet one seed's first graphs keep it for no particle: the thesis'
    # rule would turn to reward after three such iterations and keep it in 0% of
    # trials. Every seed must end with a graph that keeps it.
    model = box_model(boxes=6, prefs="tasks/prefs/fixed_first_boxes.yaml",
                      fixed_boxes=fixed)
    for seed in range(10):
        plan = plan_pgi(model, PGISettings(seed=seed, iterations=5, objective="constraint"))
        assert not plan.fell_back and plan.constraint_value > 0, seed


def test_impossible_colour_constraint_falls_back_to_reward(box_model):
    model = box_model(boxes=6, prefs="tasks/prefs/no_yellow_on_level_1.yaml", yellow_boxes=5)
    assert model  # five movable boxes, all yellow: level 1 must hold a yellow box
    plan = plan_pgi(model, PGISettings(length=15, width=10, particles=300, iterations=20,
                                       seed=1, objective="constraint"))
    stats = simulate_graph(model, plan.graph, episodes=500, seed=9)
    assert plan.fell_back
    assert stats.success_rate > 0.9 and not math.isnan(plan.value)


def test_greedy_one_step_sits_between_random_and_planning(box_model):
    from ipu.runtime.baselines import simulate_greedy, simulate_random
    model = box_model(boxes=3)
    greedy = simulate_greedy(model, 300, seed=2)
    random = simulate_random(model, 300, seed=2, max_steps=model.horizon)
    optimum = ExactSolver(model).solve().value
    assert greedy.success_rate == 1.0
    assert random.mean_discounted_reward + random.ci95_discounted_reward \
        < greedy.mean_discounted_reward - greedy.ci95_discounted_reward
    assert greedy.mean_discounted_reward < optimum


def test_deterministic_planning_does_not_depend_on_the_thread_count(
        box_model, assert_thread_count_free):
    assert_thread_count_free(box_model(boxes=3), SMALL)
