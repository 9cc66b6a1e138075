"""ipu.testing, the strategies users write their own model tests with: the worked
example in docs/examples/testing passes, and the strategies draw what they promise."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import ipu.testing as it

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def model(cache_dir):
    previous = os.environ.get("IPU_CACHE_DIR")
    os.environ["IPU_CACHE_DIR"] = str(cache_dir)
    try:
        return it.load("tasks/box_stacking.yaml", boxes=3)
    finally:
        if previous is None:
            del os.environ["IPU_CACHE_DIR"]
        else:
            os.environ["IPU_CACHE_DIR"] = previous


def test_the_worked_example_passes(cache_dir):
    example = ROOT / "docs/examples/testing/test_box_stacking_model.py"
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-o", "addopts=",
                           "-p", "no:cacheprovider", str(example)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "IPU_CACHE_DIR": str(cache_dir)})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "3 passed" in done.stdout


def test_histories_are_walks_of_legal_actions(model):
    @settings(max_examples=50)
    @given(it.histories(model, max_len=5))
    def check(history):
        assert len(history) <= 5
        for state, action, after in zip(history.states, history.actions, history.after):
            assert model.legal_mask(state)[action]
            again, _, _, _ = it.step(model, state, action)
            assert np.array_equal(again, after)          # deterministic task
    check()


def test_actions_are_the_legal_ones(model):
    start = model.sample_initial(1, 0)[0]
    legal = set(np.flatnonzero(model.legal_mask(start)).tolist())

    @settings(max_examples=50)
    @given(it.actions(model, start))
    def check(action):
        assert action in legal
    check()


def test_value_names_a_slot_or_says_which_exist(model):
    start = model.sample_initial(1, 0)[0]
    assert it.value(model, start, "base.level") == 0
    with pytest.raises(KeyError, match="slots: base.coin"):
        it.value(model, start, "base.height")
    assert it.describe(model, start).startswith("base.coin=0")
