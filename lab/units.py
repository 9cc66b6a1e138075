"""One unit of an experiment, run where a worker runs it: compile the setting's task
(once per process), plan a policy with the unit's seed, simulate it with the same seed,
and return plain numbers. Also the exact optimum of a setting. A job is a plain
dataclass so that it travels to another process or a Dask worker as it is.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

# The thesis' protocol (§5): N = M = 15, B = 1000, at most 30 iterations.
PLANNER_DEFAULTS = {"length": 15, "width": 15, "particles": 1000, "iterations": 30}


@dataclass(frozen=True)
class Job:
    """What a worker needs: files, parameters, solver, seed, protocol."""

    key: str                                   # the cache key (experiment, setting, seed, texts)
    task_path: str
    prefs_path: str | None
    params: tuple[tuple[str, str], ...]        # base and grid parameters, -p style
    solver: str                                # pgi | cpgi | random | exact
    objective: str = "constraint"
    seed: int = 0
    episodes: int = 1000
    settings: tuple[tuple[str, object], ...] = ()
    history: bool = False
    label: str = field(default="", compare=False)


def run_job(job: Job) -> dict:
    """The numbers of one job (a dict of JSON values); raises what the task raises."""
    model = _model(job.task_path, job.prefs_path, job.params)
    started = time.perf_counter()
    if job.solver == "exact":
        return _exact(model, started)
    if job.solver == "random":
        from ipu.runtime.baselines import simulate_random
        stats = simulate_random(model, job.episodes, job.seed)
        return _stats(stats) | {"plan_s": 0.0, "iterations": 0}
    from ipu.runtime.pgi import PGISettings, plan_pgi
    from ipu.runtime.simulate import simulate_graph
    objective = "reward" if job.solver == "pgi" else job.objective
    settings = PGISettings(**{**PLANNER_DEFAULTS, **dict(job.settings), "seed": job.seed,
                              "objective": objective})
    result = plan_pgi(model, settings)
    plan_s = time.perf_counter() - started
    stats = simulate_graph(model, result.graph, job.episodes, job.seed)
    out = _stats(stats) | {"plan_s": round(plan_s, 4), "iterations": result.iterations,
                           "converged": result.converged, "fitted_value": result.value,
                           "fell_back": result.fell_back}
    if job.history:
        out["history"] = [[int(it), float(v), float(c)] for it, v, c, *_ in result.history]
    return out


def _stats(stats) -> dict:
    return {"reward": stats.mean_discounted_reward, "success": stats.success_rate,
            "actions": stats.mean_actions, "questions": stats.mean_questions,
            "constraint_rate": stats.constraint_rate, "episodes": stats.episodes}


def _exact(model, started) -> dict:
    from ipu.runtime.exact import ExactRefused, solve_exact
    try:
        result = solve_exact(model)
    except ExactRefused as exc:
        return {"refused": str(exc)}
    return {"value": result.value, "beliefs": result.beliefs,
            "plan_s": round(time.perf_counter() - started, 4)}


@functools.lru_cache(maxsize=8)
def _model(task_path: str, prefs_path: str | None, params: tuple):
    """The compiled task of a setting, kept for the process's next jobs."""
    from pathlib import Path

    from ipu.cli.commands import param_overrides
    from ipu.compiler import check_task, compile_task
    from ipu.compiler.check import CheckOptions
    from ipu.dsl import load_prefs_file, load_task_file
    prefs = load_prefs_file(prefs_path) if prefs_path else None
    overrides = param_overrides([f"{k}={v}" for k, v in params], "<experiment>")
    task = check_task(load_task_file(task_path), CheckOptions(overrides=overrides, prefs=prefs))
    prefs_text = Path(prefs_path).read_text(encoding="utf-8") if prefs_path else None
    model = compile_task(task, Path(task_path).read_text(encoding="utf-8"),
                         prefs_text=prefs_text)
    _warm_up(model)
    return model


def _warm_up(model) -> None:
    """One tiny plan, so that the planning passes are loaded before a job's clock runs
    (a process's first plan would otherwise count their loading)."""
    from ipu.runtime.pgi import PGISettings, plan_pgi
    plan_pgi(model, PGISettings(length=1, width=1, particles=1, iterations=1))
