"""Planning time and quality on the basic box-stacking problem (thesis §5.1).

    .venv/bin/python bench/bench_planning.py [--boxes 2 3 4 5 6] [--exact 2 3 4 5]

For each n: compile (reported apart), PGI with N = M = 15, B = 1000, up to 30
iterations, seed 0, timed warm (a first plan compiles the planner passes; the figure
is the median of the following runs), then 1000 simulated episodes; where asked, the
exact optimum for comparison. Up to 10 boxes the prior has at most 1000 states, so
PGI plans on all of them and its value is the graph's exact expected reward; the gap
compares that value with the optimum. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import time

from ipu.compiler import check_task, compile_task
from ipu.compiler.check import CheckOptions
from ipu.dsl import load_task_file
from ipu.runtime.exact import solve_exact
from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.simulate import simulate_graph

TASK = "tasks/box_stacking.yaml"


def model_for(n: int):
    task = check_task(load_task_file(TASK), CheckOptions(overrides={"boxes": (str(n), None)}))
    return compile_task(task, open(TASK).read())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, nargs="*", default=[2, 3, 4, 5, 6])
    ap.add_argument("--exact", type=int, nargs="*", default=[2, 3, 4, 5])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    print("| n | compile s | plan s (median) | iterations | PGI value | simulated (95% CI) "
          "| mean actions | exact optimum | gap of the value |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in args.boxes:
        model = model_for(n)
        settings = PGISettings(length=15, width=15, particles=1000, iterations=30, seed=0)
        plan_pgi(model, settings)                       # compiles the passes once
        times, result = [], None
        for _ in range(args.runs):
            start = time.perf_counter()
            result = plan_pgi(model, settings)
            times.append(time.perf_counter() - start)
        stats = simulate_graph(model, result.graph, 1000, 1)
        exact = solve_exact(model).value if n in args.exact else None
        gap = f"{100 * (exact - result.value) / exact:.2f}%" if exact else "—"
        print(f"| {n} | {model.compile_s:.2f} | {statistics.median(times):.2f} | "
              f"{result.iterations} | {result.value:.3f} | {stats.mean_discounted_reward:.3f} "
              f"± {stats.ci95_discounted_reward:.3f} | {stats.mean_actions:.3f} | "
              f"{f'{exact:.4f}' if exact else '—'} | {gap} |", flush=True)


if __name__ == "__main__":
    main()
