"""Compiled `step` against the reference interpreter, and `ipu compile` wall time.

    .venv/bin/python bench/bench_kernels.py [--quick]

1. Throughput of `step` on the same transitions for both back ends: box stacking with
   6 boxes and RockSample(7, 8). The transitions come from random legal walks; the
   kernel runs them in one njit loop (step_each, as a planner would) and also one Python
   call per transition; the interpreter one Python call each. Median of several runs.
2. `ipu compile tasks/box_stacking.yaml` as a whole process, cold (empty cache) and warm.

Prints markdown tables. The machine may be shared: medians, and say so when quoting.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ipu.compiler import CheckOptions, check_task, compile_task
from ipu.compiler.interpret import Interpreter
from ipu.dsl import load_task_file
from ipu.dsl.source import Span
from ipu.lab.benchmark_suite import transitions

ROOT = Path(__file__).resolve().parents[1]
CASES = [("box stacking, 6 boxes", "tasks/box_stacking.yaml", {"boxes": "6"}),
         ("RockSample(7, 8)", "tasks/rock_sample.yaml", {"n": "7", "k": "8"})]


def load(path, params, cache_dir):
    span = Span("<bench>", 1, 1, 1, 2)
    task = check_task(load_task_file(ROOT / path),
                      CheckOptions(overrides={k: (v, span) for k, v in params.items()}))
    return task, compile_task(task, (ROOT / path).read_text(), cache_dir=cache_dir)


def median_rate(fn, n: int, runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return n / statistics.median(times)


def bench_step(cache_dir, quick: bool):
    rows = []
    for label, path, params in CASES:
        task, model = load(path, params, cache_dir)
        n_interp = 300 if quick else 2000
        states, actions, us = transitions(model, n_interp)
        k, interp = model.kernels, Interpreter(task)
        n = len(states)
        out, obs, rew, st = (np.zeros_like(states), np.zeros(n, np.int64), np.zeros(n),
                             np.zeros(n, np.int64))
        k.step_each(states, actions, out, us, obs, rew, st)          # compile step_each once
        # The kernel is fast: repeat the same transitions so one run lasts long enough.
        reps = 20 if quick else 200
        big = (np.tile(states, (reps, 1)), np.tile(actions, reps), np.tile(us, (reps, 1)))
        big_out = np.zeros_like(big[0])
        bo, br, bs = (np.zeros(len(big[1]), np.int64), np.zeros(len(big[1])),
                      np.zeros(len(big[1]), np.int64))
        loop = median_rate(lambda: k.step_each(big[0], big[1], big_out, big[2], bo, br, bs),
                           len(big[1]), 5)

        def one_by_one():
            o = np.zeros(model.state_size, np.int32)
            for s, a, u in zip(states, actions, us):
                k.step(s, a, o, u)
        calls = median_rate(one_by_one, len(states), 5)
        py = [(s.tolist(), int(a), u.tolist()) for s, a, u in zip(states, actions, us)]

        def interpret():
            for s, a, u in py:
                interp.step(s, a, u)
        ref = median_rate(interpret, len(py), 3 if quick else 5)
        rows.append((label, loop, calls, ref))
    print("| task | kernel, njit loop (steps/s) | kernel, Python call each (steps/s) | "
          "interpreter (steps/s) | ratio loop / interpreter |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for label, loop, calls, ref in rows:
        print(f"| {label} | {loop:,.0f} | {calls:,.0f} | {ref:,.0f} | {loop / ref:,.0f}× |")


def bench_compile(quick: bool):
    cmd = [sys.executable, "-m", "ipu.cli.main", "compile", "tasks/box_stacking.yaml"]
    cold, warm = [], []
    for _ in range(1 if quick else 3):
        with tempfile.TemporaryDirectory() as d:
            env = {**os.environ, "IPU_CACHE_DIR": d}
            for times in (cold, warm, warm):
                start = time.perf_counter()
                subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=ROOT)
                times.append(time.perf_counter() - start)
    print("\n`ipu compile tasks/box_stacking.yaml`, whole process:\n")
    print("| cache | median wall s | runs |\n| --- | ---: | ---: |")
    print(f"| cold (empty IPU_CACHE_DIR) | {statistics.median(cold):.2f} | {len(cold)} |")
    print(f"| warm | {statistics.median(warm):.2f} | {len(warm)} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer transitions and runs")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache_dir:
        bench_step(cache_dir, args.quick)
    bench_compile(args.quick)


if __name__ == "__main__":
    main()
