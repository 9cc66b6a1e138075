"""Where PGI's value falls short of the optimum on basic box stacking (docs/planning.md).

    .venv/bin/python bench/bench_pgi_gap.py [--boxes 4 5 6] [--seeds 4]

For each n: the exact optimum (runtime/exact.py) and the nodes per time step of the
optimal policy's graph (beliefs that go on alike share a node: does the optimal policy
fit a graph of width 15?), then PGI
with the thesis' settings (N = M = 15, B = 1000, 30 iterations) and with one setting
changed at a time: 100 iterations (is the search still moving?), width 30 and 60
(room for alternatives), length 20, for seeds 0..SEEDS-1. Up to 10 boxes PGI plans on
the whole prior (it has at most 1000 states), so its values are exact and the gaps are
the search's, not sampling error. Prints markdown tables; times are medians per plan.
"""

from __future__ import annotations

import argparse
import statistics
import time

from bench_planning import model_for

from ipu.runtime.exact import exact_graph, solve_exact
from ipu.runtime.pgi import PGISettings, plan_pgi

VARIANTS = [("thesis settings", {}), ("100 iterations", {"iterations": 100, "patience": 20}),
            ("width 30", {"width": 30}), ("width 60", {"width": 60}),
            ("length 20", {"length": 20})]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, nargs="*", default=[4, 5, 6])
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args()
    rows = []
    print("| n | exact optimum | beliefs searched | solve s | nodes per time step "
          "of the optimal policy |")
    print("|---|---:|---:|---:|---|")
    for n in args.boxes:
        model = model_for(n)
        began = time.perf_counter()
        result = solve_exact(model)
        solve_s = time.perf_counter() - began
        graph = exact_graph(result, model)
        widths = [int((graph.reach[t] > 0).sum()) for t in range(graph.length)]
        print(f"| {n} | {result.value:.4f} | {result.beliefs:,} | {solve_s:.1f} | "
              f"{' '.join(map(str, widths))} (max {max(widths)}) |", flush=True)
        rows.append((n, model, result.value))
    print("\n| n | settings | value per seed | best gap | worst gap | reachable nodes per "
          "layer (max) | plan s |")
    print("|---|---|---|---:|---:|---|---:|")
    for n, model, optimum in rows:
        plan_pgi(model, PGISettings(iterations=1))          # compiles the passes
        for label, changes in VARIANTS:
            values, reach, times = [], [], []
            for seed in range(args.seeds):
                began = time.perf_counter()
                plan = plan_pgi(model, PGISettings(**{"seed": seed, **changes}))
                times.append(time.perf_counter() - began)
                values.append(plan.value)
                reach.append(int((plan.graph.reach > 0).sum(axis=1).max()))
            # rounding can put a plan a hair above the optimum: that is a gap of 0
            gaps = [max(100 * (optimum - v) / optimum, 0.0) for v in values]
            print(f"| {n} | {label} | {' '.join(f'{v:.3f}' for v in values)} | "
                  f"{min(gaps):.2f}% | {max(gaps):.2f}% | {' '.join(map(str, reach))} | "
                  f"{statistics.median(times):.1f} |", flush=True)


if __name__ == "__main__":
    main()
