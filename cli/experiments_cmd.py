"""`ipu experiments`: the thesis' chapter 5 rerun from the experiment files, shown as
tables (the thesis' claim beside what was measured) and plots, with every raw number
in a JSON file; settings and policies in parallel, results cached per job."""

from __future__ import annotations

import os
import sys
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
    from ipu.lab.experiments import plan_of, run_experiments as run
    from ipu.lab.spec import find_experiments
    from ipu.lab.sweep import SweepError
    folder = Path(args.folder)
    if not folder.is_dir():
        return bad_input(f"--from {args.folder}: no such folder", "give the folder of the "
                         "experiment files")
    experiments = find_experiments(folder, args.ids)
    out = Path(args.out)
    if problem := made_folder("--out", out):
        return bad_input(*problem)
    plan = plan_of(experiments, args.quick, args.seed)
    try:
        with _progress(args, plan) as done:
            result = run(plan, out, args.quick, args.workers, args.dask, done, args.ids)
    except SweepError as exc:
        return bad_input(*exc.args)
    print(f"ipu experiments: {len(experiments)} experiment(s), "
          f"{sum(len(j) for _, j in plan)} jobs, {result.wall_s:.1f} s; "
          f"wrote {out / 'README.md'}")
    return EXIT_OK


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
