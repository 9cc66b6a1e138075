"""Wall time of whole trials in the pymunk world, planning excluded.

    .venv/bin/python bench/bench_physical_trial.py [--boxes 6] [--trials 30]

Plans the basic problem once (N = M = 15, B = 1000, seed 0), then runs trials with
coins drawn from the prior through the executor exactly as `ipu run --world pymunk`
does: the simulated arm, settling, read-back of the state from the poses, the task's
observation, belief tracking. Replanning during a trial (after a surprise of physics)
is planning too: its time is measured apart and subtracted. Prints a markdown table:
median and p90 per trial, actions per trial, and the share of trials that replanned.
The machine may be shared: quote medians.
"""

from __future__ import annotations

import argparse
import statistics
import time

import ipu.runtime.execute as execute_module
from ipu.app.pymunk_world import arm_factory
from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.dsl import load_task_file
from ipu.hardware import ArmError
from ipu.runtime.execute import TruthfulUser, execute
from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.physical import PhysicalWorld

TASK = "tasks/box_stacking.yaml"


class ReplanClock:
    """Wraps the executor's replanning to time it apart."""

    def __init__(self):
        self.inner, self.seconds = execute_module._replan, 0.0

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--boxes", type=int, default=6)
    parser.add_argument("--trials", type=int, default=30)
    args = parser.parse_args()
    task = check_task(load_task_file(TASK),
                      CheckOptions(overrides={"boxes": (str(args.boxes), None)}))
    model = compile_task(task)
    settings = PGISettings(length=15, width=15, particles=1000, iterations=30, seed=0)
    graph = plan_pgi(model, settings).graph
    clock = ReplanClock()
    execute_module._replan = clock
    make_arm = arm_factory(task.world)
    walls, actions, replanned = [], [], 0
    for seed in range(args.trials + 1):
        state = model.sample_initial(1, 50_000 + seed)[0]
        clock.seconds = 0.0
        start = time.perf_counter()
        world = PhysicalWorld(model, state, seed, make_arm, (ArmError,))
        trial = execute(model, graph, world, TruthfulUser(), settings, seed=seed)
        wall = time.perf_counter() - start - clock.seconds
        if seed == 0:
            continue                     # the first trial loads the interpreter's caches
        walls.append(wall)
        actions.append(trial.actions)
        replanned += trial.replans > 0
    walls.sort()
    p90 = walls[int(0.9 * (len(walls) - 1))]
    print(f"| boxes | trials | median s per trial | p90 s | mean actions | "
          f"replanned |\n| --- | --- | --- | --- | --- | --- |\n"
          f"| {args.boxes} | {len(walls)} | {statistics.median(walls):.3f} | {p90:.3f} | "
          f"{statistics.mean(actions):.2f} | {replanned}/{len(walls)} |")


if __name__ == "__main__":
    main()
