"""Wall time of `ipu plan` as a whole process: on an empty task cache (the task's
kernels compile; the planning passes are compiled once at install) and warm.

    .venv/bin/python bench/bench_first_plan.py [--boxes 6] [--runs 3] [--passes]

``--passes`` also times compiling the planning passes themselves (what `make` does once
after installing), by dropping numba's cache of runtime/passes.py first.
Prints a markdown table of medians.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_link import machine

BIN = Path(sys.executable).parent
PASSES_CACHE = Path(__file__).resolve().parents[1] / "runtime" / "__pycache__"


def wall(command: list[str], env: dict) -> float:
    start = time.perf_counter()
    subprocess.run(command, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--boxes", type=int, default=6)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--passes", action="store_true")
    args = ap.parse_args()
    rows = []
    if args.passes:
        for stale in PASSES_CACHE.glob("passes.*.nb*"):
            stale.unlink()
        rows.append(("compile the planning passes (once per install)", 1,
                     wall([str(BIN / "python"), "-m", "ipu.runtime.precompile"], dict(os.environ))))
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as out:
        plan = [str(BIN / "ipu"), "plan", "tasks/box_stacking.yaml", "-p",
                f"boxes={args.boxes}", "-o", f"{out}/p.json"]
        for _ in range(args.runs):
            with tempfile.TemporaryDirectory() as cache:
                env = dict(os.environ, IPU_CACHE_DIR=cache)
                cold.append(wall(plan, env))
                warm.append(wall(plan, env))
    rows.append((f"`ipu plan` {args.boxes} boxes, empty task cache", args.runs,
                 statistics.median(cold)))
    rows.append((f"`ipu plan` {args.boxes} boxes, warm", args.runs, statistics.median(warm)))
    print(f"({machine()})\n")
    print("| what | runs | median wall s |\n| --- | ---: | ---: |")
    for what, runs, seconds in rows:
        print(f"| {what} | {runs} | {seconds:.1f} |")


if __name__ == "__main__":
    main()
