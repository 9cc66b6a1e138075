"""HSVI (`ipu plan --solver hsvi`) on Tiger and RockSample: both bounds over time.

    .venv/bin/python bench/bench_hsvi.py [--tasks tiger rs44 rs78 rs1111] [--time-limit 120]

Each task runs in a process of its own (so that its peak memory is its own): the flat
model is enumerated (timed; by the compiled kernels when the task's effects draw no
random numbers, as `ipu plan --solver hsvi` does), then HSVI runs, its vectors kept per
observable class, until the gap closes to 1e-3 or the time
limit passes; the lower and upper bounds at the start belief are read after 10, 30, 60
and 120 s of search, and the final controller is simulated in the task's own model
(4,000 episodes) to check that it earns its lower bound. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import platform
import resource
import time

TASKS = {"tiger": ("tasks/tiger.yaml", {}), "rs44": ("tasks/rock_sample.yaml", {"n": 4, "k": 4}),
         "rs78": ("tasks/rock_sample.yaml", {"n": 7, "k": 8}),
         "rs1111": ("tasks/rock_sample.yaml", {"n": 11, "k": 11})}
MARKS = (10, 30, 60, 120)


def one(name: str, time_limit: float, queue) -> None:
    from ipu.runtime.flat_pgi import FlatPlan, to_model_graph
    from ipu.runtime.hsvi import flat_model_of, solve_hsvi
    from ipu.runtime.simulate import simulate_graph
    from ipu.testing import load
    path, params = TASKS[name]
    model = load(path, **params)
    started = time.perf_counter()
    flat = flat_model_of(model)
    flat_s = time.perf_counter() - started
    seen = {}

    def progress(trial, low, up, elapsed):
        for mark in MARKS:
            if elapsed >= mark and mark not in seen:
                seen[mark] = (low, up)
    result = solve_hsvi(flat, time_limit, progress=progress, hidden_slots=model.hidden_slots)
    plan = FlatPlan(result.graph, result.lower, result.trials, result.converged,
                    result.seconds, result.history)
    stats = simulate_graph(model, to_model_graph(plan, None, model), 4000, 0)
    queue.put({"task": name, "states": flat.S, "flat_s": flat_s,
               "marks": {m: seen.get(m) for m in MARKS}, "lower": result.lower,
               "upper": result.upper, "seconds": result.seconds, "trials": result.trials,
               "vectors": result.vectors, "points": result.points,
               "nodes": result.graph.width, "converged": result.converged,
               "simulated": stats.mean_discounted_reward,
               "ci95": stats.ci95_discounted_reward,
               "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", nargs="+", choices=list(TASKS), default=list(TASKS))
    parser.add_argument("--time-limit", type=float, default=120.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    context = multiprocessing.get_context("spawn")
    rows = []
    for name in args.tasks:
        queue = context.Queue()
        worker = context.Process(target=one, args=(name, args.time_limit, queue))
        worker.start()
        rows.append(queue.get())
        worker.join()
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"machine: {platform.machine()}, {multiprocessing.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    head = ["task", "flat states", "flat model s"] + [f"bounds at {m} s" for m in MARKS] + \
        ["final bounds", "search s", "trials", "vectors", "controller nodes",
         "simulated (4,000 ep.)", "peak MiB"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        marks = [f"{m[0]:.3f} – {m[1]:.3f}" if m else "" for m in r["marks"].values()]
        print(f"| {r['task']} | {r['states']:,} | {r['flat_s']:.1f} | " + " | ".join(marks) +
              f" | {r['lower']:.4f} – {r['upper']:.4f} | {r['seconds']:.1f} | "
              f"{r['trials']:,} | {r['vectors']:,} | {r['nodes']:,} | "
              f"{r['simulated']:.3f} ± {r['ci95']:.3f} | {r['peak_mib']:,.0f} |")


if __name__ == "__main__":
    main()
