"""Trials of a planned policy in the pymunk world against the model's own prediction.

    .venv/bin/python experiments/pymunk_trials.py [--boxes 4] [--trials 100] [-p K=V ...]

Plans the basic box-stacking problem as `ipu plan` does by default (PGI, N = M = 15,
B = 1000, seed 0), simulates the policy in the model (1000 episodes: the share of towers
the model predicts it completes), then runs trials in the pymunk world, each with coins
drawn from the prior and a truthful user, exactly as `ipu run --world pymunk --seed S`.
Prints both shares (with 95% Wilson intervals), surprises and replans.
"""

from __future__ import annotations

import argparse
import json
import math

from ipu.app.pymunk_world import arm_factory
from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.dsl import load_task_file
from ipu.hardware import ArmError
from ipu.runtime.execute import TruthfulUser, execute
from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.physical import PhysicalWorld
from ipu.runtime.simulate import simulate_graph


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--boxes", type=int, default=4)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("-p", dest="params", action="append", default=[], metavar="K=V")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    overrides = {"boxes": (str(args.boxes), None)}
    overrides.update({k: (v, None) for k, v in (p.split("=", 1) for p in args.params)})
    task = check_task(load_task_file("tasks/box_stacking.yaml"), CheckOptions(overrides))
    model = compile_task(task)
    settings = PGISettings(length=15, width=15, particles=1000, iterations=30, seed=0)
    graph = plan_pgi(model, settings).graph
    predicted = simulate_graph(model, graph, 1000, 0).success_rate
    make_arm = arm_factory(task.world)
    done = surprises = replans = stopped = 0
    for seed in range(args.trials):
        state = model.sample_initial(1, seed + 104_729)[0]      # as ipu run --seed does
        world = PhysicalWorld(model, state, seed, make_arm, (ArmError,))
        trial = execute(model, graph, world, TruthfulUser(), settings, seed)
        done += trial.success
        surprises += trial.surprises
        replans += trial.replans
        stopped += trial.stopped is not None
    low, high = wilson(done, args.trials)
    result = {"boxes": args.boxes, "params": args.params, "trials": args.trials,
              "model_success": predicted, "physics_success": done / args.trials,
              "physics_ci95": [round(low, 4), round(high, 4)], "surprises": surprises,
              "replans": replans, "stopped": stopped}
    print(json.dumps(result, indent=2) if args.json else
          f"boxes={args.boxes} {' '.join(args.params)}: the model predicts {predicted:.3f}; "
          f"pymunk completed {done}/{args.trials} ({low:.3f}..{high:.3f}); "
          f"{surprises} surprises, {replans} replans, {stopped} stopped")


if __name__ == "__main__":
    main()
