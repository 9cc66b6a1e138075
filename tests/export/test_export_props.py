"""Property: for any parameters of the small shipped tasks, the exported model is a
POMDP: every row of T and of O is a distribution, and so is the start."""

from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ipu.compiler.check import CheckOptions, check_task
from ipu.compiler.export import enumerate_model
from ipu.dsl import load_task_file

TASKS = Path(__file__).resolve().parents[2] / "tasks"
PROB = st.floats(0.0, 1.0).map(lambda p: round(p, 3))
SETTINGS = settings(max_examples=10, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def _flat(name, **params):
    overrides = {k: (repr(v) if isinstance(v, float) else str(v), None)
                 for k, v in params.items()}
    return enumerate_model(check_task(load_task_file(str(TASKS / name)),
                                      CheckOptions(overrides=overrides)))


def _assert_distributions(flat):
    S, A, _ = flat.shape
    a, s, _ = flat.T_index.T
    row_sums = np.bincount(a * S + s, weights=flat.T_prob, minlength=A * S)
    assert np.all(flat.T_prob > 0) and np.all(flat.O >= 0)
    assert np.allclose(row_sums, 1.0, atol=1e-12), "a row of T does not sum to 1"
    assert np.allclose(flat.O.sum(axis=2), 1.0, atol=1e-12), "a row of O does not sum to 1"
    assert abs(flat.start.sum() - 1.0) < 1e-12 and np.all(flat.start >= 0)
    assert np.all(np.isfinite(flat.R))


@SETTINGS
@given(accuracy=PROB)
def test_tiger(accuracy):
    _assert_distributions(_flat("tiger.yaml", listen_accuracy=accuracy))


@SETTINGS
@given(half=st.floats(1.0, 60.0).map(lambda x: round(x, 2)), penalty=st.sampled_from([0.0, -100.0]))
def test_rock_sample_4_4(half, penalty):
    _assert_distributions(_flat("rock_sample.yaml", n=4, k=4, half_efficiency=half,
                                illegal_penalty=penalty))


@SETTINGS
@given(tall=PROB, damage=PROB, reliability=PROB, availability=PROB,
       actions=st.integers(1, 2), questions=st.integers(0, 1))
def test_bookshelf(tall, damage, reliability, availability, actions, questions):
    _assert_distributions(_flat("bookshelf.yaml", tall_prior=tall, damage_probability=damage,
                                answer_reliability=reliability,
                                answer_availability=availability, max_actions=actions,
                                questions=questions))


@SETTINGS
@given(reliability=PROB, questions=st.integers(0, 2), actions=st.integers(1, 6))
def test_box_stacking_3(reliability, questions, actions):
    _assert_distributions(_flat("box_stacking.yaml", boxes=3, answer_reliability=reliability,
                                questions=questions, max_actions=actions))
