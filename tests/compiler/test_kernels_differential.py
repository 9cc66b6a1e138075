"""Every compiled kernel against the reference interpreter, on every shipped task.

CI: hypothesis draws the walks (action choices and uniform numbers, with the edges of
the tasks' cumulative probabilities among them), up to 2,000 transitions per task.
Slow (`make test-slow`, or `.venv/bin/python -m pytest -m slow tests/compiler`): numpy
walks of 100,000 transitions per task.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from kernel_diff import DIFFERENTIAL_IDS, EDGES, Walk, numpy_walk

UNIFORM = st.one_of(st.floats(0.0, 1.0, exclude_max=True), st.sampled_from(EDGES))
# (examples, steps per walk, full legal mask and likelihoods every n-th state): the
# interpreter's legal mask of box stacking (65+ actions) dominates the test's time.
BUDGET = {"box3": (40, 40, 3), "box6": (40, 40, 8), "box_foundation": (40, 40, 8),
          "box_weights": (40, 40, 6), "box_asking": (40, 40, 6)}
DEFAULT_BUDGET = (50, 40, 2)
SLOW_TRANSITIONS = 100_000


@pytest.mark.parametrize("cid", DIFFERENTIAL_IDS)
def test_kernels_agree_with_the_interpreter(pairs, cid):
    pair = pairs(cid)
    examples, steps, mask_every = BUDGET.get(cid, DEFAULT_BUDGET)
    count = []

    # Shrinking a failing box stacking walk takes many minutes; the failure message
    # names the state, action and uniforms anyway, so those walks are not shrunk.
    phases = [p for p in Phase if p != Phase.shrink or cid not in BUDGET]

    @settings(max_examples=examples, deadline=None, database=None, phases=phases,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(st.data())
    def walk(data):
        choose = lambda n: data.draw(st.integers(0, n - 1), label="action")      # noqa: E731
        uniforms = lambda k: data.draw(st.lists(UNIFORM, min_size=k, max_size=k),  # noqa: E731
                                       label="u")
        count.append(Walk(pair, choose, uniforms, mask_every).run(steps))

    walk()
    assert sum(count) >= examples * steps // 2, "the walks made too few transitions"


@pytest.mark.slow
@pytest.mark.parametrize("cid", DIFFERENTIAL_IDS)
def test_kernels_agree_on_long_walks(pairs, cid):
    pair = pairs(cid)
    mask_every = 20 if cid.startswith("box") else 2
    assert numpy_walk(pair, seed=7, transitions=SLOW_TRANSITIONS,
                      mask_every=mask_every) >= SLOW_TRANSITIONS


@pytest.mark.parametrize("cid", ["box6", "rock78", "bookshelf"])
def test_batch_kernels_agree_with_step(pairs, cid):
    """step_many, step_each and sample_many are loops over the single kernels."""
    model = pairs(cid).model
    states = model.sample_initial(64, seed=3)
    u = model.uniforms(64, seed=4)
    legal = [np.flatnonzero(model.legal_mask(s)) for s in states]
    acts = np.array([row[i % len(row)] for i, row in enumerate(legal)])
    nxt, obs, rew, status = model.step_batch(states, acts, u)
    for i in range(len(states)):
        out = np.zeros_like(states[i])
        want = model.kernels.step(states[i], acts[i], out, u[i])
        assert (nxt[i] == out).all() and (obs[i], rew[i], status[i]) == want
    same = model.step_batch(states, int(acts[0]), u)
    for i in range(len(states)):
        out = np.zeros_like(states[i])
        assert model.kernels.step(states[i], int(acts[0]), out, u[i])[0] == same[1][i]
        assert (same[0][i] == out).all()


def test_sample_initial_is_reproducible(pairs):
    model = pairs("box6").model
    a, b = model.sample_initial(100, seed=11), model.sample_initial(100, seed=11)
    assert (a == b).all() and a.dtype == np.int32 and a.shape == (100, model.state_size)
    assert not (a == model.sample_initial(100, seed=12)).all()
