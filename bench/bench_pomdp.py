"""PGI on the standard stochastic benchmarks, next to the published values (pgi.md).

    .venv/bin/python bench/bench_pomdp.py [--only tiger rs44 rs78]

Tiger and RockSample(4,4) plan with exact evaluation over their flat models (the
default for small stochastic tasks); RockSample(7,8) (12,545 states) with particle
rollouts on both cores. Every plan is then simulated (RockSample: until the rover
leaves; Tiger: 200 steps, where the discount weighs 3.5e-5). The illegal-move
convention is APPL's (-100). Prints a markdown table.
"""

from __future__ import annotations

import argparse
import time

from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.dsl import load_task_file
from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.simulate import simulate_graph

CASES = {
    "tiger": ("Tiger", "tasks/tiger.yaml", {}, 19.4,
              PGISettings(length=10, width=10, iterations=40), 200),
    "rs44": ("RockSample(4,4)", "tasks/rock_sample.yaml", {}, 18.0,
             PGISettings(length=20, width=15, iterations=50), None),
    "rs78": ("RockSample(7,8)", "tasks/rock_sample.yaml", {"n": "7", "k": "8"}, 21.3,
             PGISettings(length=30, width=15, particles=500, iterations=30), None),
}


def model_of(path, params):
    task = check_task(load_task_file(path),
                      CheckOptions(overrides={k: (v, None) for k, v in params.items()}))
    return compile_task(task, open(path).read())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=list(CASES))
    ap.add_argument("--episodes", type=int, default=4000)
    args = ap.parse_args()
    print("| task | evaluation | N × M, B | plan s | iterations | PGI value | simulated (95% CI) "
          "| published |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for key in args.only:
        name, path, params, published, settings, steps = CASES[key]
        model = model_of(path, params)
        start = time.perf_counter()
        result = plan_pgi(model, settings)
        plan_s = time.perf_counter() - start
        stats = simulate_graph(model, result.graph, args.episodes, 1, max_steps=steps)
        how = {"exact": "exact (flat model)", "rollout": "rollout"}[result.evaluation]
        print(f"| {name} | {how} | {settings.length} × {settings.width}, {settings.particles} "
              f"| {plan_s:.1f} | {result.iterations} | {result.value:.3f} | "
              f"{stats.mean_discounted_reward:.3f} ± {stats.ci95_discounted_reward:.3f} "
              f"| ≈ {published} |", flush=True)


if __name__ == "__main__":
    main()
