"""The planning passes are compiled once for every task: what the install step compiles
covers what planning, simulation, belief tracking and the exact solver call, and a task's kernel table
is refused when a kernel compiled to another signature."""

import os
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit

from ipu.runtime.kernel_table import KernelSignatureError, kernel_table

EXERCISE = textwrap.dedent("""
    from ipu.compiler import check_task, compile_task
    from ipu.compiler.check import CheckOptions
    from ipu.dsl import load_task_file
    from ipu.runtime import exact_search, passes
    from ipu.runtime.baselines import simulate_greedy, simulate_random
    from ipu.runtime.execute import ModelWorld
    from ipu.runtime.pgi import PGISettings, plan_pgi
    from ipu.runtime.exact import solve_exact
    from ipu.runtime.bound_passes import ENTRY_POINTS
    from ipu.runtime.precompile import compile_passes, exact_signatures
    from ipu.runtime.simulate import simulate_graph
    from ipu.runtime.tracking import ParticleBelief

    compile_passes()
    def counts():
        return ({name: len(getattr(passes, name).signatures) for name in ENTRY_POINTS}
                | {name: len(getattr(exact_search, name).signatures)
                   for name in exact_signatures()})

    before = counts()

    def model(path, **params):
        overrides = {k: (str(v), None) for k, v in params.items()}
        task = check_task(load_task_file(path), CheckOptions(overrides=overrides))
        return compile_task(task, open(path).read())

    for path, params, objective in (("tasks/box_stacking.yaml", {"boxes": 3}, "reward"),
                                    ("tasks/box_stacking.yaml", {"boxes": 3}, "constraint"),
                                    ("tasks/rock_sample.yaml", {}, "reward")):
        m = model(path, **params)
        plan = plan_pgi(m, PGISettings(length=4, width=4, particles=50, iterations=2,
                                       objective=objective, evaluation="rollout"))
        simulate_graph(m, plan.graph, 10, 0)
        simulate_random(m, 5, 0)
        simulate_greedy(m, 2, 0, particles=20, max_steps=3)
        first = int(plan.graph.action[0, 0])
        obs, _, _ = ModelWorld(m, m.sample_initial(1, 0)[0], 0).step(first)
        ParticleBelief(m, 20, 0).update(first, obs)
        if not m.n_uniforms:
            solve_exact(m)
    after = counts()
    print(before == after, before, after)
""")


def test_the_precompiled_signatures_are_the_ones_the_runtime_calls(shared_cache):
    env = dict(os.environ, IPU_CACHE_DIR=str(shared_cache))
    done = subprocess.run([sys.executable, "-c", EXERCISE], capture_output=True, text=True,
                          env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.startswith("True"), done.stdout


def _kernels(legal):
    @njit
    def step(s, a, out, u):
        out[:] = s
        return 0, 0.0, np.int64(1)

    @njit
    def constraint(s, t):
        return True

    @njit
    def obs_likelihood(s, a, s_next, o):
        return 1.0

    return SimpleNamespace(step=step, legal=legal, constraint=constraint,
                           obs_likelihood=obs_likelihood)


def test_a_kernel_of_another_signature_is_refused():
    @njit
    def legal_as_int(s, a):
        return a + 1

    legal_as_int(np.zeros(4, np.int32), 0)          # compiled to return an int64
    with pytest.raises(KernelSignatureError, match="kernel legal cannot be called"):
        kernel_table(_kernels(legal_as_int))


def test_the_table_calls_the_kernels_it_was_built_from():
    from ipu.runtime import passes

    @njit
    def legal_below_two(s, a):
        return a < 2

    table = kernel_table(_kernels(legal_below_two))
    states = np.zeros((3, 4), np.int32)
    assert [passes._legal_all(table, states, a) for a in range(4)] == [True, True, False,
                                                                      False]
