"""States explored per second by `ipu test` on box stacking, every property of the
task checked at every state: the compiled random walks, and the walks hypothesis drives
(which shrink counterexamples).

    .venv/bin/python bench/bench_ipu_test.py [--boxes 6] [--walks 50000] [--examples 200]

Prints the median over runs of states visited per second of each (compile apart).
"""

from __future__ import annotations

import argparse
import statistics
import time

from bench_link import machine
from bench_planning import model_for

from ipu.runtime.property_search import explore, search


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, default=6)
    ap.add_argument("--walks", type=int, default=50_000)
    ap.add_argument("--examples", type=int, default=200)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    model = model_for(args.boxes)
    search(model, 5, 0, 15, fast=100)             # compiles property_value and the walker
    rows = []
    for label, run in (("compiled walks", lambda seed: explore(model, args.walks, seed, 15)),
                       ("hypothesis walks", lambda seed: search(model, args.examples, seed,
                                                                 15))):
        rates, states = [], 0
        for seed in range(args.runs):
            start = time.perf_counter()
            states = run(seed).states
            rates.append(states / (time.perf_counter() - start))
        rows.append((label, states, statistics.median(rates)))
    print(f"({machine()})\n")
    print(f"| search | boxes | properties | states per run | states/s (median of "
          f"{args.runs}) |")
    print("|---|---:|---:|---:|---:|")
    for label, states, rate in rows:
        print(f"| {label} | {args.boxes} | {len(model.task.properties)} | {states:,} | "
              f"{rate:,.0f} |")


if __name__ == "__main__":
    main()
