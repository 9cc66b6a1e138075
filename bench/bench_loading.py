"""Load time of task files: the shipped tasks and a synthetic 200 KB file.

    .venv/bin/python bench/bench_loading.py

Prints the median of several runs per file (this machine is shared and noisy).
"""

import statistics
import time
from pathlib import Path

from ipu.dsl import load_task_file, load_task_text

BLOCK = (
    '  "move_{0}(b: box, x: int in -r..r)":\n'
    "    doc: >\n      Move a box somewhere else,\n      if nothing sits on it.\n"
    "    when: not b.fixed and b.level in (-1, top)\n"
    "    do:\n      - b.level = top + 1\n      - 'b.x = x'\n"
    "    cost: 1\n"
)


def median_s(fn, runs=7) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    print("| file | median load s |\n| --- | --- |")
    for path in sorted(Path("tasks").glob("*.yaml")):
        print(f"| {path} | {median_s(lambda: load_task_file(path)):.4f} |")
    big = "ipu: 1\ntask: big\nactions:\n" + "".join(BLOCK.format(i) for i in range(900))
    print(f"| synthetic {len(big) // 1000} KB | {median_s(lambda: load_task_text(big, 'big.yaml')):.4f} |")


if __name__ == "__main__":
    main()
