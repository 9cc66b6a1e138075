"""People as they are: a person who does not know, one who does not answer in time, and
plans that ask less of a person whose answers are unreliable."""

import json
import os
import subprocess
import sys

import pytest

from ipu.runtime.exact import exact_graph, solve_exact
from ipu.runtime.execute import ModelWorld, execute
from ipu.runtime.pgi import PGISettings
from ipu.runtime.simulate import simulate_graph
from ipu.runtime.users import AnswerTimeout, TerminalUser, answer_choices, picture

QUESTIONS = {"boxes": 3, "questions": 2, "height_limit": 0}
BUSY = {**QUESTIONS, "answer_availability": 0.5}
SETTINGS = PGISettings(length=6, width=4, particles=200, iterations=3, seed=1)


class Silent:
    """Nobody ever answers."""

    def answer(self, model, action, world_obs):
        return None


def ask_of(model, box="unknown_1"):
    return model.action_names.index(f"ask({box})")


def test_a_person_may_say_they_do_not_know(box_model):
    model = box_model(**QUESTIONS)
    said = []
    user = TerminalUser(ask=lambda prompt: "?", say=said.append)
    assert user.answer(model, ask_of(model), world_obs=0) is None
    assert "  ?. don't know" in said


def test_a_person_who_does_not_answer_in_time_gives_no_answer(box_model):
    model = box_model(**QUESTIONS)
    said = []

    def away(prompt):
        raise AnswerTimeout(1.0)
    assert TerminalUser(ask=away, say=said.append).answer(model, ask_of(model), 0) is None
    assert any("no answer in time" in line for line in said)


def test_the_box_asked_about_is_drawn_with_its_numbered_cells(box_model):
    model = box_model(**QUESTIONS)
    state = model.sample_initial(1, 0)[0]
    choices = answer_choices(model, ask_of(model))
    box = next(o for o in model.task.objects if o.name == "unknown_1")
    lo, hi = box.domains["coin"]
    cells = hi - lo + 1
    assert len(choices) == cells
    lines = picture(model, ask_of(model), state, choices)
    inside = lines[2].strip()[1:-1]
    assert lines[1] == lines[3] and lines[1].strip().startswith("+-")
    assert [int(c) for c in inside.split()] == list(range(1, cells + 1))
    positions = [inside.index(str(n)) for n in range(1, cells + 1)]
    assert positions == sorted(positions)                  # left cell first


def unanswered_trial(model, seed):
    graph = exact_graph(solve_exact(model), model)
    state = model.sample_initial(1, seed)[0]
    return execute(model, graph, ModelWorld(model, state, seed), Silent(), SETTINGS,
                   seed=seed)


def assert_counted_and_learnt_nothing(trial):
    asked = [i for i, s in enumerate(trial.steps) if s["question"]]
    assert asked and trial.questions == trial.unanswered == len(asked)
    for i in asked:
        step = trial.steps[i]
        assert "no answer" in step["observation"] and not step["answered"]
        if i:
            assert step["belief"] == trial.steps[i - 1]["belief"]     # nothing learnt


def test_a_plan_for_a_busy_person_follows_its_no_answer_branch(box_model):
    """With availability below 1 the plan has a branch for "no answer": a person who
    never answers is counted, teaches nothing, and the plan goes on without replanning."""
    trial = unanswered_trial(box_model(**BUSY), seed=3)
    assert_counted_and_learnt_nothing(trial)
    assert trial.replans == 0


def test_without_a_no_answer_branch_the_executor_replans(box_model):
    trial = unanswered_trial(box_model(**QUESTIONS), seed=3)
    assert_counted_and_learnt_nothing(trial)
    assert trial.replans >= 1
    assert all(s["replanned"] in (None, "nobody answered the question")
               for s in trial.steps)


def test_a_plan_asks_less_when_answers_are_unreliable(box_model):
    """The same task with a person right 60% of the time: its exact plan asks fewer
    questions (measured: 2.0 against 1.63 per trial over 2,000 episodes)."""
    asked = {}
    for reliability in (1.0, 0.6):
        model = box_model(**QUESTIONS, answer_reliability=reliability)
        graph = exact_graph(solve_exact(model), model)
        asked[reliability] = simulate_graph(model, graph, 2000, seed=5).mean_questions
    assert asked[1.0] == pytest.approx(2.0)
    assert asked[0.6] < asked[1.0] - 0.2


def test_the_terminal_user_times_out_and_the_trial_goes_on(tmp_path, shared_cache):
    """`ipu run --user terminal --answer-timeout`: standard input open but silent; the
    plan's "no answer" branch is followed."""
    env = {**os.environ, "IPU_CACHE_DIR": str(shared_cache)}
    policy = tmp_path / "e.json"
    params = [a for k, v in BUSY.items() for a in ("-p", f"{k}={v}")]
    subprocess.run([sys.executable, "-m", "ipu.cli.main", "plan", "tasks/box_stacking.yaml",
                    *params, "--solver", "exact", "-o", str(policy)], env=env, check=True,
                   capture_output=True)
    run = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "run", str(policy),
                            "--user", "terminal", "--answer-timeout", "0.3", "--json"],
                           env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        run.wait(timeout=120)              # standard input stays open: nobody types
        out, err = run.stdout.read(), run.stderr.read()
    finally:
        run.kill()
        run.stdin.close()
    assert run.returncode == 0, err
    summary = json.loads(out)
    assert summary["questions"] >= 1 and summary["unanswered"] == summary["questions"]
    assert "no answer in time" in err and "don't know" in err
    assert "+----" in err                               # the box was drawn
