"""The jobs of experiments, run on this machine's cores or a Dask cluster, each result
cached in a file of its own: an interrupted run resumes where it stopped, and a rerun
of an unchanged experiment reads every number back.

A job's cache key covers everything its numbers depend on: the experiment, setting and
seed, the protocol, the planner settings, the texts of the task, its imports and the
preference file, and the versions of ipu, its code generator, numba and numpy. Seeds
are the policy's index, so the same experiment gives the same numbers on one core, on many, or
on a cluster.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from ipu import __version__
from ipu.runtime.documents import atomic_write_bytes

from .spec import Experiment, Setting
from .units import Job, run_job


class SweepError(Exception):
    """(message, hint): the sweep cannot run (a cluster that does not answer)."""


def jobs_of(experiment: Experiment, quick: bool, texts: str) -> list[Job]:
    """Every job of an experiment: its units, and an exact job per setting that wants
    one. ``texts``: the digest of the task's, imports' and preferences' texts."""
    spec, out = experiment.spec, []
    base = experiment.base_params
    settings = tuple(sorted(spec.settings.items()))
    for unit in experiment.units(quick):
        params = base + unit.setting.params
        out.append(_job(experiment, unit.setting, params, unit.setting.solver, unit.seed,
                        unit.episodes, settings, texts, unit.trials, unit.walk))
    seen = set()
    for setting in experiment.settings(quick):
        if setting.params in seen or not experiment.wants_exact(setting):
            continue
        seen.add(setting.params)
        out.append(_job(experiment, setting, base + setting.params, "exact", 0, 0, (), texts))
    return out


def _job(experiment, setting: Setting, params, solver, seed, episodes, settings, texts,
         trials=0, walk=0):
    described = {"experiment": experiment.id, "params": params, "solver": solver,
                 "objective": setting.objective, "seed": seed, "episodes": episodes,
                 "settings": settings, "history": experiment.spec.history, "texts": texts,
                 "ipu": __version__, "codegen": _codegen(), "libraries": _libraries()}
    prefs = experiment.prefs_of(setting)
    if setting.prefs:                   # a case's own preference file
        described["prefs_text"] = _digest([prefs.read_text(encoding="utf-8")])
    if trials:
        described["trials"] = trials
    actions = tuple(experiment.spec.actions) if solver == "agreement" else ()
    if solver == "agreement":
        described |= {"walk": walk, "actions": actions}
    key = hashlib.sha256(json.dumps(described, sort_keys=True, default=str).encode())
    return Job(key.hexdigest()[:24], str(experiment.task_path), str(prefs) if prefs else None,
               params, solver, setting.objective, seed, episodes, settings,
               experiment.spec.history, setting.label, trials, walk, actions)


def _libraries() -> dict:
    """The versions of the libraries a job's numbers can depend on (numba's code and
    numpy's random streams and sums)."""
    import numba
    import numpy
    return {"numba": numba.__version__, "numpy": numpy.__version__}


def _codegen() -> str:
    from ipu.compiler.codegen import CODEGEN_VERSION
    return CODEGEN_VERSION


def texts_digest(experiment: Experiment) -> str:
    """The digest of the texts an experiment's numbers depend on."""
    from ipu.dsl import load_task_file
    spec = load_task_file(experiment.task_path)
    parts = [experiment.task_path.read_text(encoding="utf-8")]
    parts += [text for _, text in getattr(spec, "_imported", ())]
    if experiment.prefs_path:
        parts.append(experiment.prefs_path.read_text(encoding="utf-8"))
    return _digest(parts)


def _digest(texts: list[str]) -> str:
    return hashlib.sha256("\0".join(texts).encode()).hexdigest()[:24]


class Cache:
    """One JSON file per job under ``folder``, written atomically."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def path(self, job: Job) -> Path:
        return self.folder / f"{job.key}.json"

    def get(self, job: Job) -> dict | None:
        try:
            result = json.loads(self.path(job).read_text(encoding="utf-8"))["result"]
        except (OSError, ValueError, KeyError, TypeError):
            return None
        wanted = {"exact": ("value", "refused"), "agreement": ("agreement",)}.get(
            job.solver, ("reward", "success"))
        if not isinstance(result, dict) or not any(k in result for k in wanted):
            return None                        # damaged: run the job again
        return result

    def seconds(self, job: Job) -> float:
        """How long the job took when it ran (0 when the file does not say)."""
        try:
            return float(json.loads(self.path(job).read_text(encoding="utf-8"))["job_s"])
        except (OSError, ValueError, KeyError, TypeError):
            return 0.0

    def put(self, job: Job, result: dict, seconds: float = 0.0) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        doc = {"job": {"label": job.label, "params": job.params, "solver": job.solver,
                       "objective": job.objective, "seed": job.seed,
                       "episodes": job.episodes}, "result": result,
               "job_s": round(seconds, 2)}
        atomic_write_bytes(self.path(job), (json.dumps(doc, indent=1) + "\n").encode())


def run_jobs(jobs: list[Job], cache: Cache, workers: int = 1, dask: str | None = None,
             done=None) -> dict[str, dict]:
    """Every job's result by key: from the cache, else run (in ``workers`` processes, or
    on the Dask scheduler at ``dask``) and cached as it arrives. ``done(job, cached)`` is
    called once per job."""
    results, pending = {}, []
    for job in jobs:
        found = cache.get(job)
        if found is not None:
            results[job.key] = found
            if done:
                done(job, True)
        else:
            pending.append(job)
    for job, (result, seconds) in _run(pending, workers, dask):
        cache.put(job, result, seconds)
        results[job.key] = result
        if done:
            done(job, False)
    return results


def _run(jobs: list[Job], workers: int, dask: str | None):
    if not jobs:
        return
    if dask:
        yield from _on_dask(jobs, dask)
    elif workers <= 1:
        for job in jobs:
            yield job, timed_job(job)
    else:
        # spawn, not fork: a forked child would inherit numba's running thread pool
        context = multiprocessing.get_context("spawn")
        failed = None
        with ProcessPoolExecutor(workers, mp_context=context, initializer=_one_thread) as pool:
            futures = {pool.submit(timed_job, job): job for job in jobs}
            for future in as_completed(futures):
                if future.exception() is not None:
                    failed = failed or future.exception()    # the others still finish
                    continue
                yield futures[future], future.result()
        if failed is not None:
            raise failed


def timed_job(job: Job) -> tuple[dict, float]:
    """A job's result and the seconds it took where it ran."""
    started = time.perf_counter()
    result = run_job(job)
    return result, time.perf_counter() - started


def _one_thread() -> None:
    """A worker process plans on one core: the others are the other workers'."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    if "numba" in sys.modules:
        sys.modules["numba"].set_num_threads(1)


def _on_dask(jobs: list[Job], address: str):
    try:
        from distributed import Client, as_completed as arrived
    except ImportError:
        raise SweepError("--dask needs Dask's distributed package",
                         "pip install 'ipu[cluster]'") from None
    try:
        client = Client(address, timeout=5)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"--dask {address}: no scheduler answers there ({exc})",
                         "start one (dask scheduler) or give its tcp://HOST:PORT") from None
    try:
        futures = {client.submit(timed_job, job, key=f"ipu-{job.key}", pure=False): job
                   for job in jobs}
        for future in arrived(list(futures)):
            yield futures[future], future.result()
    finally:
        client.close()
