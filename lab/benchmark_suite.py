"""The benchmarks of docs/benchmarks.md as functions `ipu bench` runs in one go: compile
time cold and warm, compiled `step` against the reference interpreter, planning time and
value against the exact optimum on the basic box-stacking problem, and Tiger and
RockSample. Every timing is the median of several runs; the report names the machine.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BOXES = ROOT / "tasks" / "box_stacking.yaml"


def machine() -> str:
    """The CPU model, cores and Python, as a line for people."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def load(path: Path, params: dict, cache_dir=None):
    from ipu.compiler import compile_file
    return compile_file(path, params, cache_dir=cache_dir)


def timed(fn, runs: int) -> tuple[float, object]:
    """(median seconds of ``runs`` calls, the last result)."""
    times, out = [], None
    for _ in range(runs):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def bench_compile(boxes: int, runs: int) -> dict:
    """`ipu compile` of box stacking as a whole process (a process keeps what it
    compiled, so each run is a new one): into an empty cache (code generation and
    numba) and from a full one (the generated module and numba's cache loaded)."""
    colds, warms = [], []
    command = [sys.executable, "-m", "ipu.cli.main", "compile", str(BOXES), "-p",
               f"boxes={boxes}"]
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as folder:
            env = {**os.environ, "IPU_CACHE_DIR": folder}
            colds.append(_seconds(command, env))
            warms.append(_seconds(command, env))
    return {"task": f"box stacking, {boxes} boxes", "cold_s": statistics.median(colds),
            "warm_s": statistics.median(warms), "what": "ipu compile, whole process"}


def _seconds(command, env) -> float:
    start = time.perf_counter()
    done = subprocess.run(command, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command[2:])} failed: {done.stderr.strip()[-500:]}")
    return time.perf_counter() - start


def bench_step(boxes: int, n: int, runs: int) -> dict:
    """Transitions per second: the kernels in one compiled loop, and the reference
    interpreter, on the same random legal transitions."""
    from ipu.compiler.interpret import Interpreter
    model = load(BOXES, {"boxes": boxes})
    states, actions, us = transitions(model, n)
    out = np.zeros_like(states)
    obs, rew, status = (np.zeros(n, np.int64), np.zeros(n), np.zeros(n, np.int64))
    model.kernels.step_each(states, actions, out, us, obs, rew, status)     # compiles
    kernel, _ = timed(lambda: model.kernels.step_each(states, actions, out, us, obs, rew,
                                                      status), runs)
    interp = Interpreter(model.task)
    few = min(n, 2000)
    python, _ = timed(lambda: [interp.step(list(map(int, states[i])), int(actions[i]),
                                           list(us[i])) for i in range(few)], runs)
    return {"task": f"box stacking, {boxes} boxes", "kernel_per_s": n / kernel,
            "interpreter_per_s": few / python, "ratio": (n / kernel) / (few / python)}


def transitions(model, n: int, seed: int = 0):
    """n (state, action, uniforms) triples along random legal walks."""
    rng = np.random.Generator(np.random.PCG64(seed))
    states = np.zeros((n, model.state_size), np.int32)
    actions = np.zeros(n, np.int64)
    us = rng.random((n, max(model.n_uniforms, 1)))
    s = model.sample_initial(1, seed)[0]
    for i in range(n):
        legal = np.flatnonzero(model.legal_mask(s))
        while len(legal) == 0:
            s = model.sample_initial(1, int(rng.integers(1 << 30)))[0]
            legal = np.flatnonzero(model.legal_mask(s))
        states[i], actions[i] = s, rng.choice(legal)
        nxt = np.zeros_like(s)
        _, _, st = model.kernels.step(s, actions[i], nxt, us[i])
        s = nxt if st == 0 else model.sample_initial(1, int(rng.integers(1 << 30)))[0]
    return states, actions, us


def bench_planning(boxes: int, runs: int, exact: bool) -> dict:
    """PGI at the thesis' settings, warm (the median of ``runs`` plans), its value, and
    the exact optimum of the same model where asked."""
    from ipu.runtime.evaluation import plan_value
    from ipu.runtime.pgi import PGISettings, plan_pgi
    model = load(BOXES, {"boxes": boxes})
    settings = PGISettings()
    plan_pgi(model, PGISettings(length=1, width=1, particles=1, iterations=1))   # warm
    seconds, result = timed(lambda: plan_pgi(model, settings), runs)
    value = plan_value(model, result, settings).value
    row = {"boxes": boxes, "plan_s": seconds, "iterations": result.iterations,
           "value": value, "exact": None, "gap_pct": None}
    if exact:
        from ipu.runtime.exact import solve_exact
        optimum = solve_exact(model).value
        gap = 100 * (optimum - value) / abs(optimum) if optimum else None
        row |= {"exact": optimum, "gap_pct": gap}
    return row


# name: (label, task, parameters, planner settings, published value and whose)
POMDPS = {
    "tiger": ("Tiger", ROOT / "tasks" / "tiger.yaml", {},
              dict(length=10, width=10, iterations=40), "19.4 (SARSOP/HSVI)"),
    "rs44": ("RockSample(4,4)", ROOT / "tasks" / "rock_sample.yaml", {},
             dict(length=20, width=15, iterations=50),
             "18.0 (SARSOP/HSVI)"),
}
QUICK_POMDP = dict(length=4, width=4, iterations=5)


def bench_pomdp(name: str, runs: int, quick: bool = False) -> dict:
    """PGI and HSVI on a standard benchmark: warm planning time and the value of the
    plan; HSVI's time includes building the flat model, and its bounds bracket the
    optimum."""
    from ipu.runtime.evaluation import plan_value
    from ipu.runtime.hsvi import plan_hsvi
    from ipu.runtime.pgi import PGISettings, plan_pgi
    label, path, params, settings, published = POMDPS[name]
    model = load(path, params)
    chosen = PGISettings(**(QUICK_POMDP if quick else settings))
    seconds, result = timed(lambda: plan_pgi(model, chosen), runs)
    hsvi_s, (_, bounds) = timed(lambda: plan_hsvi(model, HSVI_SECONDS), runs)
    return {"task": label, "plan_s": seconds, "value": plan_value(model, result, chosen).value,
            "hsvi_s": hsvi_s, "hsvi_lower": bounds.lower, "hsvi_upper": bounds.upper,
            "published": published}


HSVI_SECONDS = 60.0                   # the most an HSVI plan of the benchmarks may take


PARTS = ("compile", "step", "planning", "pomdp")


def run_all(quick: bool, runs: int, progress=print, parts=PARTS) -> dict:
    """The benchmarks named in ``parts``; ``quick`` a small version of each (tests)."""
    boxes = [2, 3] if quick else list(range(2, 11))
    exact_up_to = 3 if quick else 9
    report = {"machine": machine(), "runs": runs, "quick": quick}
    if "compile" in parts:
        progress("compile")
        report["compile"] = bench_compile(3 if quick else 6, runs)
    if "step" in parts:
        progress("step")
        report["step"] = bench_step(3 if quick else 6, 2_000 if quick else 200_000, runs)
    if "planning" in parts:
        report["planning"] = []
        for n in boxes:
            progress(f"planning {n} boxes")
            report["planning"].append(bench_planning(n, runs, n <= exact_up_to))
    if "pomdp" in parts:
        report["pomdp"] = []
        for name in (["tiger"] if quick else list(POMDPS)):
            progress(name)
            report["pomdp"].append(bench_pomdp(name, runs, quick))
    return report


def markdown(report: dict) -> str:
    """The report as the tables of docs/benchmarks.md."""
    lines = [f"Machine: {report['machine']}; every time the median of {report['runs']} "
             "run(s)."]
    if "compile" in report:
        c = report["compile"]
        lines += ["", "| `ipu compile`, whole process | cold s | warm s |", "|---|---:|---:|",
                  f"| {c['task']} | {c['cold_s']:.2f} | {c['warm_s']:.2f} |"]
    if "step" in report:
        s = report["step"]
        lines += ["", "| step | kernels per s | interpreter per s | ratio |",
                  "|---|---:|---:|---:|",
                  f"| {s['task']} | {s['kernel_per_s']:,.0f} | {s['interpreter_per_s']:,.0f} "
                  f"| {s['ratio']:,.0f} |"]
    if "planning" in report:
        lines += ["", "| boxes | plan s (warm) | iterations | PGI value | exact optimum | gap |",
                  "|---:|---:|---:|---:|---:|---:|"]
        for row in report["planning"]:
            exact = f"{row['exact']:.2f}" if row["exact"] is not None else "—"
            gap = "—" if row["gap_pct"] is None else \
                f"{0.0 if abs(row['gap_pct']) < 1e-9 else row['gap_pct']:.2f}%"
            lines.append(f"| {row['boxes']} | {row['plan_s']:.2f} | {row['iterations']} | "
                         f"{row['value']:.2f} | {exact} | {gap} |")
    if "pomdp" in report:
        lines += ["", "| benchmark | PGI plan s (warm) | PGI value | HSVI plan s | "
                  "HSVI bounds (policy – optimum's upper bound) | published |",
                  "|---|---:|---:|---:|---:|---:|"]
        for row in report["pomdp"]:
            lines.append(f"| {row['task']} | {row['plan_s']:.2f} | {row['value']:.2f} | "
                         f"{row['hsvi_s']:.2f} | {row['hsvi_lower']:.3f} – "
                         f"{row['hsvi_upper']:.3f} | {row['published']} |")
    return "\n".join(lines) + "\n"
