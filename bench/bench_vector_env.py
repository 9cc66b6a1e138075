"""Steps per second of ipu.gym's compiled vector environment against Gymnasium's
SyncVectorEnv of the same TaskEnv, both in next-step autoreset.

    .venv/bin/python bench/bench_vector_env.py [--envs 1024] [--runs 5] [--task tiger]

Both are driven alike. With legal masks (the environments' default), each step picks a
random legal action per environment from the masks the previous step returned; without
(``action_masks=False``), a uniformly random action, an illegal one ending its episode
with the penalty. Only the environments' own ``step`` calls are timed (the action
picking is not); each run steps a fresh reset for a fixed number of steps, and the
figure is the median over ``--runs`` runs after one warm-up. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from gymnasium.vector import SyncVectorEnv

import ipu
from ipu.gym import TaskEnv, TaskVectorEnv

TASKS = {"box_stacking": ("tasks/box_stacking.yaml", {}),
         "tiger": ("tasks/tiger.yaml", {}),
         "rock_sample": ("tasks/rock_sample.yaml", {}),
         "maze_4x3": ("tasks/maze_4x3.yaml", {})}


def random_actions(envs, info: dict, rng: np.random.Generator) -> np.ndarray:
    """One random legal action per environment when the info has masks (0 where none
    is legal: an episode that restarts on this step ignores its action), else any."""
    mask = info.get("action_mask")
    if mask is None:
        return rng.integers(envs.single_action_space.n, size=envs.num_envs)
    keys = rng.random(mask.shape)
    keys[~mask] = -1.0
    return keys.argmax(axis=1)


def steps_per_second(envs, steps: int, seed: int) -> float:
    """Environment steps per second over ``steps`` vector steps from a fresh reset."""
    rng = np.random.default_rng(seed)
    _, info = envs.reset(seed=seed)
    spent = 0.0
    for _ in range(steps):
        actions = random_actions(envs, info, rng)
        start = time.perf_counter()
        _, _, _, _, info = envs.step(actions)
        spent += time.perf_counter() - start
    return steps * envs.num_envs / spent


def median_rate(envs, steps: int, runs: int) -> tuple[float, list[float]]:
    steps_per_second(envs, max(steps // 10, 2), seed=99)          # warm-up: compiles
    rates = [steps_per_second(envs, steps, seed) for seed in range(runs)]
    return statistics.median(rates), rates


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=1024)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--task", choices=sorted(TASKS), action="append",
                   help="repeatable; default: box_stacking and tiger")
    p.add_argument("--sync-steps", type=int, default=100, help="vector steps per run")
    p.add_argument("--vector-steps", type=int, default=2000, help="vector steps per run")
    args = p.parse_args()
    print("| task | masks | environments | SyncVectorEnv steps/s | TaskVectorEnv steps/s "
          "| ratio |")
    print("|---|---|---:|---:|---:|---:|")
    runs = []
    for name in args.task or ["box_stacking", "tiger"]:
        path, params = TASKS[name]
        task = ipu.load(path, **params)
        for masks in (True, False):
            sync = SyncVectorEnv([lambda: TaskEnv(task, action_masks=masks)] * args.envs)
            vector = TaskVectorEnv(task, num_envs=args.envs, action_masks=masks)
            slow, slow_runs = median_rate(sync, args.sync_steps, args.runs)
            fast, fast_runs = median_rate(vector, args.vector_steps, args.runs)
            print(f"| {name} | {'yes' if masks else 'no'} | {args.envs:,} | {slow:,.0f} | "
                  f"{fast:,.0f} | {fast / slow:,.0f} |", flush=True)
            runs.append(f"{name}, masks {masks}: SyncVectorEnv {_rounded(slow_runs)}, "
                        f"TaskVectorEnv {_rounded(fast_runs)}")
    print("\nEvery run's steps/s:\n" + "\n".join(runs))


def _rounded(rates: list[float]) -> str:
    return ", ".join(f"{r:,.0f}" for r in rates)


if __name__ == "__main__":
    main()
