"""The exact solver on box stacking: time, beliefs and the optimal policy's width.

    .venv/bin/python bench/bench_exact.py [--boxes 2 .. 9] [--runs 3] [--settings]

For each n of the basic problem: the compiled search modulo swaps of the identical
boxes (the default), the compiled search without symmetry (up to --plain-up-to boxes)
and the readable reference ExactSolver (up to --reference-up-to), each timed warm as
the median of --runs runs; the beliefs each memoised, and the most nodes one time step
of the optimal policy's graph needs (beliefs that go on alike share a node). With
--settings also the thesis' other box-stacking settings at 5 boxes: every height
limit 0..4 with and without 5 questions, and the weights setting with k = 2..5 cells.
Prints markdown tables.
"""

from __future__ import annotations

import argparse
import statistics
import time

from ipu.runtime.exact import CompiledExactSolver, ExactSolver, exact_graph
from ipu.testing import load

TASK = "tasks/box_stacking.yaml"


def timed(solve, runs: int):
    """(result, median seconds) of ``solve()`` over ``runs`` runs after a warm-up."""
    result = solve()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        result = solve()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def width(result, model) -> int:
    graph = exact_graph(result, model)
    return int(max((graph.reach[t] > 0).sum() for t in range(graph.length)))


def basic(args) -> None:
    print("| n | optimum | beliefs (modulo swaps) | s | beliefs (plain) | s | reference s "
          "| graph width |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for n in args.boxes:
        model = load(TASK, boxes=n)
        runs = args.runs if n <= 8 else 1
        result, seconds = timed(lambda: CompiledExactSolver(model).solve(), runs)
        plain = reference = "—"
        plain_s = "—"
        if n <= args.plain_up_to:
            r, s = timed(lambda: CompiledExactSolver(model, symmetry=False).solve(), runs)
            assert abs(r.value - result.value) < 1e-9
            plain, plain_s = f"{r.beliefs:,}", f"{s:.2f}"
        if n <= args.reference_up_to:
            start = time.perf_counter()
            r = ExactSolver(model).solve()
            reference = f"{time.perf_counter() - start:.2f}"
            assert abs(r.value - result.value) < 1e-9
        print(f"| {n} | {result.value:.4f} | {result.beliefs:,} | {seconds:.2f} | {plain} | "
              f"{plain_s} | {reference} | {width(result, model)} |", flush=True)


def settings(args) -> None:
    print("\n| setting | optimum | beliefs | s | graph width |")
    print("|---|---:|---:|---:|---:|")
    cases = [(f"5 boxes, height limit {h}, {q} questions", dict(boxes=5, height_limit=h,
                                                                 questions=q))
             for h in range(5) for q in (0, 5)]
    cases += [(f"weights, k = {k}", dict(boxes=4, setting="weights", cells=k))
              for k in range(2, 6)]
    for label, params in cases:
        model = load(TASK, **params)
        result, seconds = timed(lambda: CompiledExactSolver(model).solve(), args.runs)
        print(f"| {label} | {result.value:.4f} | {result.beliefs:,} | {seconds:.2f} | "
              f"{width(result, model)} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, nargs="*", default=list(range(2, 10)))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--plain-up-to", type=int, default=6)
    ap.add_argument("--reference-up-to", type=int, default=5)
    ap.add_argument("--settings", action="store_true")
    args = ap.parse_args()
    basic(args)
    if args.settings:
        settings(args)


if __name__ == "__main__":
    main()
