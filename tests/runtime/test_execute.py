"""The executor: following a graph with a tracked belief, replanning, kept knowledge."""

import numpy as np
import pytest

from ipu.runtime.execute import ModelWorld, NoisyUser, TruthfulUser, execute
from ipu.runtime.knowledge import (apply_knowledge, read_knowledge, static_hidden_slots,
                                   write_knowledge)
from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.tracking import ParticleBelief

SETTINGS = PGISettings(length=10, width=10, particles=300, iterations=15, seed=2)


def world_with(model, coins, seed=0):
    """The model's world with the movable boxes' coins set (foundation first)."""
    state = model.sample_initial(1, seed)[0].copy()
    names = model.layout.names
    for name, cell in coins.items():
        state[names.index(f"{name}.coin")] = cell
    return ModelWorld(model, state, seed)


def test_a_trial_ends_in_the_goal_and_its_belief_holds_the_truth(box_model):
    model = box_model(boxes=4)
    graph = plan_pgi(model, SETTINGS).graph
    coins = {"unknown_1": 1, "unknown_2": 0, "unknown_3": 1}
    trial = execute(model, graph, world_with(model, coins), TruthfulUser(), SETTINGS)
    assert trial.success and trial.actions >= 3
    marginals = trial.belief.marginals()
    for name, cell in coins.items():
        # whatever the belief still allows, the true cell has positive probability
        assert marginals[f"{name}.coin"].get(cell, 0.0) > 0.0


def test_the_same_seed_gives_the_same_trial(box_model):
    model = box_model(boxes=4)
    graph = plan_pgi(model, SETTINGS).graph
    runs = [execute(model, graph, world_with(model, {"unknown_1": 0}, seed=5),
                    TruthfulUser(), SETTINGS, seed=5) for _ in range(2)]
    assert runs[0].steps == runs[1].steps


def test_a_graph_that_runs_out_is_replanned_from_the_belief(box_model):
    model = box_model(boxes=4)
    short = PGISettings(length=2, width=4, particles=100, iterations=5, seed=1)
    graph = plan_pgi(model, short).graph
    trial = execute(model, graph, world_with(model, {"unknown_1": 1, "unknown_2": 1}),
                    TruthfulUser(), PGISettings(length=10, width=10, particles=300,
                                                iterations=10, seed=1))
    assert trial.replans >= 1
    assert any(step["replanned"] == "the graph ran out of layers" for step in trial.steps)
    assert trial.success


def test_a_lying_user_is_not_believed_when_nothing_explains_the_answers(box_model):
    # A truthful-user task: a second answer contradicting the first is explained by no
    # state; the person is less reliable than the task says, so both answers are set
    # aside (replayed as unanswered questions) instead of ending the trial.
    model = box_model(boxes=3, questions=2, height_limit=0)
    belief = ParticleBelief(model, 100, 0)
    ask = model.action_names.index("ask(unknown_1)")
    answer = model.obs_names.index("answer coin=0")
    belief.update(ask, answer)
    assert set(belief.marginals()["unknown_1.coin"]) == {0}
    assert belief.update(ask, model.obs_names.index("answer coin=1")) is False
    assert set(belief.marginals()["unknown_1.coin"]) == {0, 1}
    assert belief.set_aside == 2 and belief.answers == []


def test_a_noisy_user_never_gives_an_answer_outside_the_question(box_model):
    model = box_model(boxes=3, questions=2)
    ask = model.action_names.index("ask(unknown_2)")
    user = NoisyUser(0.0, seed=3)
    right = model.obs_names.index("answer coin=1")
    assert model.obs_names[user.answer(model, ask, right)] == "answer coin=0"


def test_knowledge_kept_across_trials_makes_the_next_trial_cheaper(box_model, tmp_path):
    model = box_model(boxes=4)
    coins = {"unknown_1": 1, "unknown_2": 0, "unknown_3": 1}
    first = plan_pgi(model, SETTINGS)
    trial = execute(model, first.graph, world_with(model, coins), TruthfulUser(), SETTINGS)
    assert trial.success
    path = tmp_path / "knowledge.json"
    write_knowledge(path, model, trial.belief.marginals(static_hidden_slots(model)), 1)
    marginals, trials = read_knowledge(path, model)
    assert trials == 1 and ("unknown_1", "coin") in marginals
    assert all(0.0 <= p <= 1.0 for d in marginals.values() for p in d.values())
    learnt = apply_knowledge(model, marginals)
    # the next plan starts from the kept marginals ...
    start = ParticleBelief(learnt, 300, 0).marginals(static_hidden_slots(model))
    for (name, prop), dist in marginals.items():
        assert start[f"{name}.{prop}"] == pytest.approx(dist)
    # ... and, knowing more, expects more and needs no more actions in the same world
    second = plan_pgi(learnt, SETTINGS)
    assert second.value >= first.value
    again = execute(learnt, second.graph, world_with(learnt, coins), TruthfulUser(), SETTINGS)
    assert again.success and again.actions <= trial.actions


def test_knowledge_of_another_task_is_refused(box_model, tmp_path):
    from ipu.runtime.knowledge import KnowledgeError
    model = box_model(boxes=3)
    path = tmp_path / "k.json"
    path.write_text('{"format": "ipu-knowledge", "version": 1, "task": "tiger", '
                    '"marginals": {}}')
    with pytest.raises(KnowledgeError, match="task 'tiger'"):
        read_knowledge(path, model)
    path.write_text('{"format": "ipu-knowledge", "version": 1, "task": "box_stacking", '
                    '"marginals": {"unknown_9.coin": {"0": 1.0}}}')
    with pytest.raises(KnowledgeError, match="not a hidden static property"):
        read_knowledge(path, model)


def test_a_missing_knowledge_file_is_no_knowledge(box_model, tmp_path):
    model = box_model(boxes=3)
    assert read_knowledge(tmp_path / "none.json", model) == ({}, 0)
    assert apply_knowledge(model, {}) is model


def test_listening_moves_the_tiger_belief_by_bayes_rule(cache_dir):
    # A stochastic task: a particle filter over the noisy listen (accuracy 0.85).
    from ipu.compiler import check_task, compile_task
    from ipu.dsl import load_task_file
    task = check_task(load_task_file("tasks/tiger.yaml"))
    model = compile_task(task, open("tasks/tiger.yaml").read(), cache_dir=cache_dir)
    belief = ParticleBelief(model, 4000, 0)
    listen = model.action_names.index("listen")
    left = model.obs_names.index("heard=left")
    belief.update(listen, left)
    p_left = belief.marginals()["tiger.door"].get(0, 0.0)
    assert p_left == pytest.approx(0.85, abs=0.03)
    belief.update(listen, left)                       # 0.85^2 / (0.85^2 + 0.15^2)
    assert belief.marginals()["tiger.door"].get(0, 0.0) == pytest.approx(0.9698, abs=0.02)
    assert belief.states.shape[0] == 4000 and np.isclose(belief.weights.sum(), 1.0)


def test_a_person_at_the_terminal_picks_an_answer_by_number(box_model):
    from ipu.runtime.execute import TerminalUser, answers_of
    model = box_model(boxes=3, questions=2)
    ask = model.action_names.index("ask(unknown_1)")
    replies, said = iter(["x", "9", "2"]), []
    user = TerminalUser(ask=lambda prompt: next(replies), say=said.append)
    answer = user.answer(model, ask, world_obs=answers_of(model, ask)[0])
    assert model.obs_names[answer] == "answer coin=1"
    assert said[0] == "The robot asks: what is the coin of unknown_1?"
    assert sum("please type a number" in line for line in said) == 2


def test_a_noisy_user_never_answers_with_silence(box_model):
    # with an availability below 1 the question's answers include "no answer": a wrong
    # answer is still an answer
    model = box_model(boxes=3, questions=2, answer_availability=0.9)
    ask = model.action_names.index("ask(unknown_2)")
    user = NoisyUser(0.0, seed=3)
    right = model.obs_names.index("answer coin=1")
    given = {model.obs_names[user.answer(model, ask, right)] for _ in range(50)}
    assert given == {"answer coin=0"}
