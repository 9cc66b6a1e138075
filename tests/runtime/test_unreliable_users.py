"""A person who answers worse than the task says: the trial's outcome is never lost,
and an answer no state explains is set aside (replayed as a question nobody answered)
instead of ending the trial as an impossible history.

The task: cups_ask with a person the task believes (reliability 1, always available);
the policy asks where the ball is and points at the cup the answer names. A user who
is always wrong (NoisyUser(0)) makes the robot point at an empty cup: the world ends
the trial at once (risk), which the belief, sure of the answer, did not predict."""

from pathlib import Path

import numpy as np
import pytest

from ipu.compiler.files import compile_file
from ipu.runtime.execute import ModelWorld, NoisyUser, TruthfulUser, execute
from ipu.runtime.graph import PolicyGraph
from ipu.runtime.pgi import PGISettings
from ipu.runtime.tracking import NO_ANSWER, ImpossibleHistory, ParticleBelief

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tests" / "runtime" / "tasks" / "cups_ask.yaml"
RISK = 2
SETTINGS = PGISettings(length=3, width=3, particles=300, iterations=2, seed=0)


@pytest.fixture(scope="module")
def model(cache_dir):
    return compile_file(TASK, {"reliability": 1, "availability": 1}, cache_dir=cache_dir)


def ask_then_point(model) -> PolicyGraph:
    """Layer 0: ask; layer 1: point at the cup the answer names."""
    ask = model.action_names.index("ask")
    answer = {model.obs_names.index(f"answer under={k}"): k for k in range(3)}
    action = np.zeros((2, 3), np.int32)
    nxt = np.zeros((2, 3, model.n_obs), np.int32)
    action[0, :] = ask
    for o, k in answer.items():
        nxt[0, 0, o] = k
    for k in range(3):
        action[1, k] = model.action_names.index(f"point(cup_{k + 1})")
    return PolicyGraph(action, nxt, np.zeros((2, 3)), np.ones((2, 3)))


def world(model, under: int, seed: int = 0) -> ModelWorld:
    S = model.sample_initial(1, seed)[0]
    ball = [o.name for o in model.task.objects].index("ball")
    S[model.layout.slot(ball, "under")] = under
    return ModelWorld(model, S, seed)


def test_a_wrong_answer_before_the_end_is_logged_and_the_outcome_reported(model):
    logged = []
    trial = execute(model, ask_then_point(model), world(model, under=1), NoisyUser(0.0, 3),
                    SETTINGS, on_step=logged.append)
    assert trial.status == RISK and trial.actions == 2
    assert [r["status"] for r in logged] == [0, RISK]       # the last step is in the log
    assert trial.surprises >= 1


def test_the_answer_no_state_explains_is_set_aside(model):
    belief = ParticleBelief(model, 300, 0)
    ask = model.action_names.index("ask")
    belief.update(ask, model.obs_names.index("answer under=0"))
    assert belief.marginals()["ball.under"] == {0: 1.0}
    # pointing at cup 1 ends in risk although the answer said the ball is there
    point = model.action_names.index("point(cup_1)")
    after = world(model, under=2)
    after.step(ask)
    obs, _, status = after.step(point)
    assert status == RISK
    assert belief.update(point, obs, after.observed()) is False      # a surprise
    assert belief.set_aside == 1
    assert set(belief.marginals()["ball.under"]) == {1, 2}
    assert belief.history[0][1] == NO_ANSWER


def test_a_truthful_user_changes_nothing(model):
    trial = execute(model, ask_then_point(model), world(model, under=1), TruthfulUser(),
                    SETTINGS)
    assert trial.success and trial.answers_set_aside == 0


def test_a_history_nothing_explains_without_answers_is_still_impossible(model):
    belief = ParticleBelief(model, 300, 0)
    lift = model.action_names.index("lift(cup_1)")
    shown = model.sample_initial(1, 0)[0]                   # cup 1 still down: impossible
    with pytest.raises(ImpossibleHistory):
        belief.update(lift, model.obs_names.index("seen=true"), shown)


class ContradictingWorld(ModelWorld):
    """The model's world, but its first step shows what no state of the model can be:
    ``status`` set by force, and every cup left down."""

    def __init__(self, model, state, status: int):
        super().__init__(model, state, 0)
        self.forced = status

    def step(self, action: int):
        obs, reward, _ = super().step(action)
        self.state[self.model.layout.status] = self.forced
        for cup in range(3):
            self.state[self.model.layout.slot(cup, "lifted")] = 0
        return obs, reward, self.forced


def lift_first(model) -> PolicyGraph:
    action = np.full((1, 1), model.action_names.index("lift(cup_2)"), np.int32)
    return PolicyGraph(action, np.zeros((1, 1, model.n_obs), np.int32), np.zeros((1, 1)),
                       np.ones((1, 1)))


def test_a_terminal_outcome_nothing_explains_is_still_reported_and_logged(model):
    logged = []
    start = model.sample_initial(1, 0)[0]
    trial = execute(model, lift_first(model), ContradictingWorld(model, start, RISK),
                    TruthfulUser(), SETTINGS, on_step=logged.append)
    assert trial.status == RISK and len(logged) == 1 and logged[0]["status"] == RISK
    assert "no state of the model explains" in trial.unexplained


def test_a_step_nothing_explains_mid_trial_is_logged_before_it_stops_the_trial(model):
    logged = []
    start = model.sample_initial(1, 0)[0]
    with pytest.raises(ImpossibleHistory):
        execute(model, lift_first(model), ContradictingWorld(model, start, 0),
                TruthfulUser(), SETTINGS, on_step=logged.append)
    assert len(logged) == 1
