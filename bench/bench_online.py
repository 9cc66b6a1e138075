"""The online planner at a fixed time per step: Tiger and the RockSample layouts, each
episode a fresh initial state, the search's time per step measured.

    .venv/bin/python bench/bench_online.py [--only tiger rs78 rs1111 rs1515]
        [--episodes 200] [--time-per-step 1.0] [--trials-per-step N] [--seed 0]

Each row: mean discounted return ± the 95% interval (1.96 standard errors), success
(RockSample: the rover left the grid), actions, the median and the largest time a
step's search took, and the simulations a step ran. Tiger has no end: an episode
stops where the discount weighs less than 0.1% (135 steps at 0.95). Prints a
markdown table.
"""

from __future__ import annotations

import argparse
import time

from ipu.runtime.online import OnlineSettings, simulate_online
from ipu.testing import load

PROBLEMS = {
    "tiger": ("Tiger", "tasks/tiger.yaml", {}),
    "rs78": ("RockSample(7,8)", "tasks/rock_sample.yaml", {"n": 7, "k": 8}),
    "rs1111": ("RockSample(11,11)", "tasks/rock_sample.yaml", {"n": 11, "k": 11}),
    "rs1515": ("RockSample(15,15)", "tasks/rock_sample.yaml", {"n": 15, "k": 15}),
}


def row(key: str, args) -> dict:
    name, path, params = PROBLEMS[key]
    model = load(path, **params)
    settings = OnlineSettings(time_per_step=args.time_per_step,
                              trials_per_step=args.trials_per_step, seed=args.seed)
    simulate_online(model, OnlineSettings(trials_per_step=10), 1, args.seed)   # compile
    start = time.perf_counter()
    out = simulate_online(model, settings, args.episodes, args.seed)
    wall = time.perf_counter() - start
    s = out.stats
    return {"problem": name, "value": s.mean_discounted_reward,
            "ci95": s.ci95_discounted_reward, "success": s.success_rate,
            "actions": s.mean_actions, "mean_step_s": out.mean_step_s,
            "max_step_s": out.max_step_s, "trials": out.mean_trials_per_step,
            "fallbacks": out.fallbacks, "wall_s": wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", choices=tuple(PROBLEMS), default=list(PROBLEMS))
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--time-per-step", type=float, default=1.0)
    ap.add_argument("--trials-per-step", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print("| problem | value ± 95% | success | actions | step s (mean / max) | "
          "simulations a step | fallbacks | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for key in args.only:
        r = row(key, args)
        success = "—" if r["success"] != r["success"] else f"{r['success']:.3f}"
        print(f"| {r['problem']} | {r['value']:.2f} ± {r['ci95']:.2f} | {success} | "
              f"{r['actions']:.1f} | {r['mean_step_s']:.3f} / {r['max_step_s']:.3f} | "
              f"{r['trials']:,.0f} | {r['fallbacks']} | {r['wall_s']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
