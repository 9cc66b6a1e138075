"""An oracle whose target is a condition is a yes/no question ("is the ball under cup
c?"): its answer is the condition's truth, noisy with the person's reliability and
silent with their availability, the same in the kernels and the reference interpreter,
and a person reads it as a question."""

from pathlib import Path

import numpy as np
import pytest

from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.compiler.export import initial_states
from ipu.compiler.interpret import Interpreter
from ipu.dsl import load_task_file, load_task_text
from ipu.runtime.users import TerminalUser, answer_choices, question_text

TASK = Path(__file__).resolve().parent / "tasks" / "cups_question.yaml"


def compiled(cache, **params):
    from ipu.app.tasks import param_overrides
    overrides = param_overrides([f"{k}={v}" for k, v in params.items()])
    task = check_task(load_task_file(TASK), CheckOptions(overrides=overrides))
    return compile_task(task, TASK.read_text(), cache_dir=cache)


@pytest.fixture(scope="module")
def noisy(shared_cache):
    return compiled(shared_cache, reliability=0.8, availability=0.9)


def asks(model):
    return [a for a, name in enumerate(model.action_names) if name.startswith("ask_under")]


def test_kernels_and_interpreter_answer_alike(noisy):
    interp = Interpreter(noisy.task)
    for state in initial_states(interp):
        s = np.array(state, np.int32)
        for a in asks(noisy):
            for u in ([0.05, 0.05], [0.5, 0.85], [0.95, 0.3], [0.3, 0.99]):
                out = np.empty_like(s)
                obs, reward, status = noisy.kernels.step(s, a, out, np.array(u))
                ref = interp.step(list(state), a, u)
                assert (obs, list(out)) == (ref.obs, list(ref.state))
            for o in range(noisy.n_obs):
                assert noisy.kernels.obs_likelihood(s, a, out, o) == pytest.approx(
                    interp.obs_likelihood(list(state), a, list(out), o))


def test_the_answer_is_the_conditions_truth_with_the_persons_noise(noisy):
    interp = Interpreter(noisy.task)
    under = noisy.layout.names.index("ball.under")
    state = next(s for s in initial_states(interp) if s[under] == 1)
    s = np.array(state, np.int32)
    a = asks(noisy)[1]                           # ask_under(cup_2): cup id 1, where it is
    out = noisy.step_batch(np.repeat(s[None], 4000, 0), a, noisy.uniforms(4000, 3))[0]
    names = [noisy.obs_names[o] for o in range(noisy.n_obs)]
    p = {n: noisy.kernels.obs_likelihood(s, a, out[0], i) for i, n in enumerate(names)
         if n.startswith("answer")}
    assert p == pytest.approx({"answer=false": 0.9 * 0.2, "answer=true": 0.9 * 0.8,
                               "answer=no answer": 0.1})


def test_a_person_reads_a_question(noisy):
    a = asks(noisy)[2]
    assert question_text(noisy, a) == "Is the ball under this cup? (ask_under(cup_3); yes or no)"
    labels = [noisy.describe_obs(s) for s, _ in answer_choices(noisy, a)]
    assert labels == ["answer=false", "answer=true"]
    said = []
    user = TerminalUser(ask=lambda prompt: "2", say=said.append)
    assert noisy.describe_obs(user.answer(noisy, a, 0)) == "answer=true"
    assert said[0] == "The robot asks: Is the ball under this cup? (ask_under(cup_3); yes or no)"


def test_the_exact_optimum_asks(shared_cache):
    from ipu.runtime.exact import solve_exact
    # Ask about cup 1; if not, ask about cup 2; point after 2 or 3 actions:
    # 1/3 * 0.9 * 10 + 2/3 * 0.81 * 10 = 8.4.
    assert solve_exact(compiled(shared_cache)).value == pytest.approx(8.4)


@pytest.mark.parametrize("question, words", [
    ("c.pointed", "'pointed', which the robot can already see"),
    ("c.id == 1", "reads nothing hidden"),
    ("ball.under + c.id", "must be true or false"),
])
def test_a_question_must_be_about_something_hidden(question, words):
    text = TASK.read_text().replace("oracle: ball.under == c.id", f"oracle: {question}")
    with pytest.raises(Exception, match=words):
        check_task(load_task_text(text, str(TASK)))


def test_a_question_about_a_type_without_objects_is_checked_not_crashed():
    """Found by the load fuzzer: `oracle: f.ripe` on a type with no objects took the
    answer's domain from no objects at all (min of nothing)."""
    text = """\
ipu: 1
task: no_fruit
types:
  fruit:
    hidden:
      ripe: {type: bool}
    dynamic:
      done: {type: bool, default: false}
objects:
actions:
  "ask(f: fruit)":
    oracle: f.ripe
    reliability: 0.9
goal: all(f.done for f in fruit)
"""
    task = check_task(load_task_text(text, "no_fruit.yaml"))
    assert len(task.ground_actions) == 0
