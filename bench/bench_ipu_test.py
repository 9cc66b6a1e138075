"""States explored per second by `ipu test` on box stacking (random walks shrunk by
hypothesis, every property of the task checked at every state).

    .venv/bin/python bench/bench_ipu_test.py [--boxes 6] [--examples 200] [--runs 3]

Prints the median over runs of states visited per second of search (compile apart).
"""

from __future__ import annotations

import argparse
import statistics
import time

from bench_link import machine
from bench_planning import model_for

from ipu.runtime.property_search import search


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, default=6)
    ap.add_argument("--examples", type=int, default=200)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    model = model_for(args.boxes)
    search(model, 5, 0, 15)                       # compiles property_value
    rates, states = [], 0
    for run in range(args.runs):
        start = time.perf_counter()
        report = search(model, args.examples, run, 15)
        rates.append(report.states / (time.perf_counter() - start))
        states = report.states
    print(f"({machine()})\n")
    print("| boxes | properties | walks per property | states per run | states/s (median) |")
    print("|---:|---:|---:|---:|---:|")
    print(f"| {args.boxes} | {len(model.task.properties)} | {args.examples} | {states:,} | "
          f"{statistics.median(rates):,.0f} |")


if __name__ == "__main__":
    main()
