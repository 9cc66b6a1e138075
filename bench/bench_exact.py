"""The exact solver on box stacking: time, beliefs and the optimal policy's width.

    .venv/bin/python bench/bench_exact.py [--boxes 2 .. 10] [--runs 3] [--settings]

For each n of the basic problem: the compiled search modulo swaps of the identical
boxes with branch and bound (the default), the same without pruning (up to
--unpruned-up-to boxes), without symmetry (up to --plain-up-to) and the readable
reference ExactSolver (up to --reference-up-to), each timed warm as the median of
--runs runs (one run past 8 boxes for the unpruned search); the beliefs each valued,
the states whose full-information value bounds them, and the most nodes one time step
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


def pruned(model, **options):
    """(result, states bounding it) of the branch-and-bound search."""
    solver = CompiledExactSolver(model, **options)
    return solver.solve(), len(solver.known)


def basic(args) -> None:
    print("| n | optimum | beliefs | states bounding them | s | beliefs (unpruned) | s | "
          "beliefs (no symmetry) | s | reference s | graph width |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in args.boxes:
        model = load(TASK, boxes=n)
        (result, states), seconds = timed(lambda: pruned(model), args.runs)
        unpruned = plain = reference = "—"
        unpruned_s = plain_s = "—"
        if n <= args.unpruned_up_to:
            runs = args.runs if n <= 8 else 1
            r, s = timed(lambda: CompiledExactSolver(model, prune=False).solve(), runs)
            assert abs(r.value - result.value) < 1e-9
            unpruned, unpruned_s = f"{r.beliefs:,}", f"{s:.2f}"
        if n <= args.plain_up_to:
            (r, _), s = timed(lambda: pruned(model, symmetry=False), args.runs)
            assert abs(r.value - result.value) < 1e-9
            plain, plain_s = f"{r.beliefs:,}", f"{s:.2f}"
        if n <= args.reference_up_to:
            start = time.perf_counter()
            r = ExactSolver(model).solve()
            reference = f"{time.perf_counter() - start:.2f}"
            assert abs(r.value - result.value) < 1e-9
        print(f"| {n} | {result.value:.4f} | {result.beliefs:,} | {states:,} | {seconds:.2f} | "
              f"{unpruned} | {unpruned_s} | {plain} | {plain_s} | {reference} | "
              f"{width(result, model)} |", flush=True)


def settings(args) -> None:
    print("\n| setting | optimum | beliefs | s | beliefs (unpruned) | s | graph width |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    cases = [(f"5 boxes, height limit {h}, {q} questions", dict(boxes=5, height_limit=h,
                                                                 questions=q))
             for h in range(5) for q in (0, 5)]
    cases += [(f"weights, k = {k}", dict(boxes=4, setting="weights", cells=k))
              for k in range(2, 6)]
    for label, params in cases:
        model = load(TASK, **params)
        result, seconds = timed(lambda: CompiledExactSolver(model).solve(), args.runs)
        r, s = timed(lambda: CompiledExactSolver(model, prune=False).solve(), args.runs)
        assert abs(r.value - result.value) < 1e-9
        print(f"| {label} | {result.value:.4f} | {result.beliefs:,} | {seconds:.2f} | "
              f"{r.beliefs:,} | {s:.2f} | {width(result, model)} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, nargs="*", default=list(range(2, 11)))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--unpruned-up-to", type=int, default=8)
    ap.add_argument("--plain-up-to", type=int, default=6)
    ap.add_argument("--reference-up-to", type=int, default=5)
    ap.add_argument("--settings", action="store_true")
    args = ap.parse_args()
    basic(args)
    if args.settings:
        settings(args)


if __name__ == "__main__":
    main()
