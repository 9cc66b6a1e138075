"""Compiled box-stacking models shared by the planner tests (one cache per session)."""

import pytest

from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.dsl import load_prefs_file, load_task_file

TASK = "tasks/box_stacking.yaml"


@pytest.fixture(scope="session")
def cache_dir(shared_cache):
    return shared_cache


@pytest.fixture
def isolated_cache(monkeypatch, cache_dir):
    """Commands run in-process compile into the session's cache, not the user's."""
    monkeypatch.setenv("IPU_CACHE_DIR", str(cache_dir))


@pytest.fixture(scope="session")
def box_model(cache_dir):
    """box_model(boxes=3, prefs=None, **params) -> a compiled Model (memoised)."""
    made = {}

    def build(prefs=None, **params):
        key = (prefs, tuple(sorted(params.items())))
        if key not in made:
            overrides = {k: (str(v), None) for k, v in params.items()}
            prefs_spec = load_prefs_file(prefs) if prefs else None
            task = check_task(load_task_file(TASK), CheckOptions(overrides=overrides,
                                                                 prefs=prefs_spec))
            text = open(prefs).read() if prefs else None
            made[key] = compile_task(task, open(TASK).read(), prefs_text=text,
                                     cache_dir=cache_dir)
        return made[key]
    return build


@pytest.fixture
def assert_thread_count_free():
    """assert_thread_count_free(model, settings): plans on one thread and on all are equal."""
    import numba
    import numpy as np

    from ipu.runtime.pgi import plan_pgi

    def check(model, settings):
        threads = numba.get_num_threads()
        try:
            numba.set_num_threads(1)
            one = plan_pgi(model, settings)
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            many = plan_pgi(model, settings)
        finally:
            numba.set_num_threads(threads)
        assert one.value == many.value
        assert np.array_equal(one.graph.action, many.graph.action)
        assert np.array_equal(one.graph.next, many.graph.next)
    return check
