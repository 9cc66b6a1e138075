"""`ipu experiments`: the thesis' chapter 5 rerun from the experiment files, shown as
tables (the thesis' claim beside what was measured) and plots, with every raw number
in a JSON file; settings and policies in parallel, results cached per job."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from .commands import count, made_folder, seed
from .messages import EXIT_OK, bad_input

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def add_experiments(sub) -> None:
    p = sub.add_parser("experiments", help="rerun the thesis' experiments: tables and plots",
                       description="Run the experiments of thesis chapter 5 (each a file in "
                       "experiments/: a task, a parameter grid, solvers, the protocol, the "
                       "claim to check and the plots) and write DIR/README.md (a table per "
                       "experiment, the thesis' claim beside the measured numbers and a "
                       "verdict), one PNG per figure, and results.json with every raw "
                       "number. Results are cached per job under DIR/cache, so a rerun "
                       "is instant and an interrupted run resumes.",
                       epilog="example: ipu experiments E1 E2 --quick --out /tmp/results")
    p.add_argument("ids", nargs="*", metavar="ID", help="experiments to run (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="the reduced protocol of each file (fewer policies, episodes and "
                   "grid points): minutes, not hours")
    p.add_argument("--out", default="docs/results", metavar="DIR",
                   help="where README.md, the plots, results.json and the cache go "
                   "(default docs/results)")
    p.add_argument("--from", dest="folder", default=str(EXPERIMENTS), metavar="DIR",
                   help="the folder of experiment files (default: the project's)")
    p.add_argument("--workers", type=count(1, 256), default=os.cpu_count() or 1,
                   metavar="N", help="processes on this machine (default: every core)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run the jobs on a Dask cluster (tcp://HOST:PORT of its "
                   "scheduler; needs ipu[cluster])")
    p.add_argument("--seed", type=seed, default=0, metavar="S",
                   help="the first policy seed: policy k of a setting plans and simulates "
                   "with seed S + k (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run_experiments)


def run_experiments(args) -> int:
    from ipu.lab.spec import find_experiments
    from ipu.lab.sweep import Cache, SweepError
    folder = Path(args.folder)
    if not folder.is_dir():
        return bad_input(f"--from {args.folder}: no such folder", "give the folder of the "
                         "experiment files")
    experiments = find_experiments(folder, args.ids)
    out = Path(args.out)
    if problem := made_folder("--out", out):
        return bad_input(*problem)
    plan = [(e, _jobs(e, args)) for e in experiments]
    started = time.perf_counter()
    cache = Cache(out / "cache")
    try:
        progress = _progress(args, plan)
        with progress as done:
            results = _run(plan, cache, args, done)
    except SweepError as exc:
        return bad_input(*exc.args)
    wall = time.perf_counter() - started
    _write(plan, results, args, out, wall, cache, progress.cached)
    print(f"ipu experiments: {len(experiments)} experiment(s), "
          f"{sum(len(j) for _, j in plan)} jobs, {wall:.1f} s; wrote {out / 'README.md'}")
    return EXIT_OK


def _jobs(experiment, args):
    """The experiment's jobs, its grid checked against the task's parameters first."""
    from ipu.lab.sweep import jobs_of, texts_digest
    _check_params(experiment)
    if experiment.spec.needs:
        return []
    jobs = jobs_of(experiment, args.quick, texts_digest(experiment))
    if args.seed:
        from dataclasses import replace
        jobs = [replace(j, seed=j.seed + args.seed, key=f"{j.key}-s{args.seed}") for j in jobs]
    return jobs


def _check_params(experiment) -> None:
    """A grid or a parameter the task does not declare: a SchemaError at its key."""
    from ipu.dsl import SchemaError, load_task_file
    from ipu.lab.spec import PREFS_KEY
    task = load_task_file(experiment.task_path)
    declared = set(task.params)
    spec = experiment.spec
    cased = {name for case in spec.cases for name in case if name != PREFS_KEY}
    for where, names in (("params", spec.params), ("grid", spec.grid), ("cases", cased)):
        for name in names:
            if name not in declared:
                span = experiment.spans.get(f"grid.{name}") if where == "grid" else None
                raise SchemaError(f"{where} names '{name}', which task {experiment.task_path.name}"
                                  " does not declare", span or experiment.spans.get(where),
                                  "its parameters are " + ", ".join(sorted(declared)))
    schemas = [signature.split("(")[0].strip() for signature in task.actions]
    unknown = sorted(set(spec.actions) - set(schemas))
    if unknown:
        raise SchemaError(f"actions names '{unknown[0]}', which task "
                          f"{experiment.task_path.name} does not declare",
                          experiment.spans.get("actions"),
                          "its action schemas are " + ", ".join(schemas))
    _check_case_prefs(experiment)
    _check_references(experiment)


def _check_case_prefs(experiment) -> None:
    """A case's own preference file must be one (its mistakes at their place in it)."""
    from ipu.dsl import SchemaError, load_prefs_file
    from ipu.lab.spec import PREFS_KEY
    for case in experiment.spec.cases:
        if PREFS_KEY not in case:
            continue
        path = experiment.path.parent / str(case[PREFS_KEY])
        if not path.is_file():
            raise SchemaError(f"cases: preference file {case[PREFS_KEY]} not found",
                              experiment.spans.get("cases"),
                              "a case's prefs is a path relative to the experiment file")
        load_prefs_file(str(path))


def _check_references(experiment) -> None:
    """Names the checks, plots, exact rule and planner settings use must be the grid's
    (or the cases'), values the grid's: else a check would silently compare nothing."""
    from dataclasses import fields

    from ipu.dsl import SchemaError
    from ipu.lab.spec import param_text
    from ipu.runtime.pgi import PGISettings
    spec = experiment.spec
    values = {k: set(v) for k, v in experiment.grid(False).items()}
    for case in spec.cases:
        for k, v in case.items():
            values.setdefault(k, set()).add(param_text(v))

    def refuse(where, message):
        raise SchemaError(f"{where}: {message}", experiment.spans.get(where),
                          "the grid's and cases' parameters are " + (", ".join(values) or
                                                                     "none"))

    def names(where, mapping):
        for k, listed in mapping.items():
            if k not in values:
                refuse(where, f"'{k}' is not a parameter of the grid or the cases")
            missing = [v for v in listed if param_text(v) not in values[k]]
            if missing:
                refuse(where, f"{k} = {missing[0]} is not one of its values "
                       f"({', '.join(sorted(values[k]))})")
    for check in spec.checks:
        names("checks", check.where)
        for rule in (check.linear, check.grows):
            if rule is not None and rule.param not in values:
                refuse("checks", f"'{rule.param}' is not a parameter of the grid or the cases")
    for plot in spec.plots:
        names("plots", plot.where)
        for axis in ([plot.x] if plot.kind == "metric" else []) + \
                ([plot.series] if plot.series != "solver" else []):
            if axis not in values:
                refuse("plots", f"'{axis}' is not a parameter of the grid or the cases")
    if isinstance(spec.exact, dict):
        names("exact", spec.exact)
    known = {f.name for f in fields(PGISettings)} - {"seed", "objective"}
    for key in spec.settings:
        if key not in known:
            refuse("settings", f"'{key}' is not a planner setting ({', '.join(sorted(known))})")


def _run(plan, cache, args, done) -> dict:
    from ipu.lab.sweep import run_jobs
    jobs = [j for _, js in plan for j in js]
    workers = 1 if args.dask else args.workers
    return run_jobs(jobs, cache, workers, args.dask, done)


class _progress:
    """Progress on stderr: a rich bar on a terminal, a line per 10% elsewhere."""

    def __init__(self, args, plan):
        self.quiet = args.quiet
        self.total = sum(len(j) for _, j in plan)
        self.count = self.cached = 0
        self.bar = None

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty() and self.total:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)
            self.bar = Progress(TextColumn("{task.fields[what]:<28}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn(),
                                TimeRemainingColumn(), console=Console(stderr=True),
                                transient=True)
            self.bar.__enter__()
            self.task = self.bar.add_task("jobs", total=self.total, what="")
        return self.done

    def done(self, job, cached: bool) -> None:
        self.count += 1
        self.cached += cached
        if self.bar is not None:
            self.bar.update(self.task, completed=self.count, what=job.label[:28])
        elif not self.quiet and (self.count == self.total or
                                 self.count % max(1, self.total // 10) == 0):
            print(f"experiments: {self.count}/{self.total} jobs ({self.cached} cached)",
                  file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False


def _overview_row(experiment, verdicts) -> str:
    count = {h: sum(v.holds is h for v in verdicts) for h in (True, False, None)}
    anchor = f"{experiment.id}: {experiment.spec.title}".lower()
    anchor = "".join(c for c in anchor.replace(" ", "-") if c.isalnum() or c in "-_")
    return (f"| [{experiment.id}](#{anchor}) | {experiment.spec.title} | {count[True]} | "
            f"{count[False]} | {count[None]} |")


def _write(plan, results, args, out: Path, wall: float, cache, cached: int) -> None:
    import platform

    from ipu.lab.report import draw, experiment_markdown, judge, summarize, write_json
    sections, raw, overview = [], {}, []
    for experiment, jobs in plan:
        if experiment.spec.needs:
            needs = " ".join(experiment.spec.needs.split())
            sections.append(f"## {experiment.id}: {experiment.spec.title}\n\nSkipped: needs "
                            f"{needs}.\n")
            overview.append(f"| {experiment.id} | {experiment.spec.title} | skipped | | |")
            continue
        summaries = summarize(experiment, args.quick, results, jobs)
        verdicts = [judge(c, summaries) for c in experiment.spec.checks]
        plots = [draw(p, experiment, summaries, out) for p in experiment.spec.plots]
        sections.append(experiment_markdown(experiment, summaries, verdicts, plots))
        overview.append(_overview_row(experiment, verdicts))
        raw[experiment.id] = {"title": experiment.spec.title, "claim": experiment.spec.claim,
                              "jobs": [{"label": j.label, "params": j.params,
                                        "solver": j.solver, "objective": j.objective,
                                        "seed": j.seed, "episodes": j.episodes,
                                        "job_s": cache.seconds(j),
                                        "result": results[j.key]} for j in jobs],
                              "verdicts": [{"says": v.check.says, "holds": v.holds,
                                            "why": v.why} for v in verdicts]}
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    where = f"on a Dask cluster ({args.dask})" if args.dask else f"{args.workers} worker(s)"
    command = "ipu experiments" + (" " + " ".join(args.ids) if args.ids else "") + \
        (" --quick" if args.quick else "")
    jobs = [j for _, js in plan for j in js]
    job_s = sum(cache.seconds(j) for j in jobs)
    head = ["# Results of the thesis' experiments", "",
            f"Produced by `{command}` ({'reduced' if args.quick else 'full'} protocol) "
            f"in {wall:.0f} s of wall time with {where} on {machine}: {len(jobs) - cached} "
            f"of its {len(jobs)} jobs ran, {cached} were read back from the cache of an "
            f"earlier run; all {len(jobs)} took {job_s:,.0f} s together where and when "
            "they ran. Every number is in `results.json`; the experiment files are in "
            "`experiments/`.", "",
            "Claims per experiment, as the tables below judge them (each experiment's "
            "notes say why a claim differs):", "",
            "| experiment | title | reproduced | differs | undecided |", "|---|---|---:|---:|---:|",
            *overview, ""]
    from ipu.runtime.documents import atomic_write_bytes
    atomic_write_bytes(out / "README.md", ("\n".join(head) + "\n" + "\n".join(sections))
                       .encode("utf-8"))
    write_json(out / "results.json", {"command": command, "wall_s": round(wall, 1),
                                      "job_s": round(job_s, 1),
                                      "machine": machine, "experiments": raw})
