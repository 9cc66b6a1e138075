"""Wall time of the simulated arm on the thesis' 0.05 m boxes.

    .venv/bin/python bench/bench_physics.py [--repeat N]

1. One `SimArm.put` with settling onto a stable 3-box tower (foundation + 3 boxes, built
   by placement and settled first; a fresh world per repeat, only the put is timed).
2. A whole 6-body build: the foundation plus 5 boxes put one after another, coins and x
   alternating so every partial tower stands (timed from the first put to the last).

Prints a markdown table: median and p90 wall milliseconds, and simulated seconds per put.
The machine may be shared: medians, and say so when quoting. Target: one put with
settling at most 20 ms median.
"""

from __future__ import annotations

import argparse
import statistics
import time

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm

FOUNDATION = BodySpec("F", 0.05, 0.05, 1.0, 0.0, 0.0, 0.0, fixed=True)


def box(i: int) -> BodySpec:
    """Box i: coin in cell 1 for even i, cell 0 for odd i, so alternating x stacks."""
    return BodySpec(f"b{i}", 0.10, 0.05, 0.0, 0.01, 0.075 if i % 2 == 0 else 0.025, 0.025)


def x_of(i: int) -> float:
    return -0.05 if i % 2 == 0 else 0.0


def one_put() -> tuple[float, float]:
    """(wall s, simulated s) of putting box 3 onto a settled tower of boxes 0-2."""
    world = BoxWorld([FOUNDATION, *(box(i) for i in range(4))],
                     [Placement("F", 0, 0.0), *(Placement(f"b{i}", i + 1, x_of(i))
                                                 for i in range(3))])
    world.settle()
    arm = SimArm(world)
    start = time.perf_counter()
    result = arm.put("b3", x_of(3))
    wall = time.perf_counter() - start
    assert result.fell == {} and result.at_rest, result
    return wall, result.sim_time


def build(boxes: int = 5) -> tuple[float, float]:
    """(wall s, simulated s per put) of putting `boxes` boxes one after another."""
    arm = SimArm(BoxWorld([FOUNDATION, *(box(i) for i in range(boxes))],
                          [Placement("F", 0, 0.0)]))
    sim = 0.0
    start = time.perf_counter()
    for i in range(boxes):
        result = arm.put(f"b{i}", x_of(i))
        assert result.fell == {} and result.at_rest, result
        sim += result.sim_time
    return time.perf_counter() - start, sim / boxes


def p90(values: list[float]) -> float:
    return statistics.quantiles(values, n=10)[8] if len(values) > 1 else values[0]


def row(label: str, runs: list[tuple[float, float]]) -> str:
    walls = [w * 1000 for w, _ in runs]
    sims = [s for _, s in runs]
    return (f"| {label} | {statistics.median(walls):.2f} | {p90(walls):.2f} | "
            f"{statistics.median(sims):.3f} | {len(runs)} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=50, help="runs per case (default 50)")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    one_put(), build()                                  # warm up imports and caches
    puts = [one_put() for _ in range(args.repeat)]
    builds = [build() for _ in range(args.repeat)]
    print("| case | median wall ms | p90 wall ms | simulated s per put | runs |")
    print("| --- | ---: | ---: | ---: | ---: |")
    print(row("one put onto a 3-box tower, with settling", puts))
    print(row("6-body build (5 puts)", builds))


if __name__ == "__main__":
    main()
