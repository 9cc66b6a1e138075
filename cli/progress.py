"""Planning progress on stderr: iteration, value, constraint value, elapsed.

On a terminal a progress bar (rich); otherwise one plain line per iteration, as tools
that run for minutes in logs and CI do, so a log never falls silent. --quiet (and
--json, whose stdout is for machines) shows nothing.
"""

from __future__ import annotations

import contextlib
import sys


@contextlib.contextmanager
def planning_progress(args, iterations: int, solver: str = ""):
    """Yields ``show(it, value, cvalue, elapsed)`` for plan_pgi, or None."""
    if args.quiet or args.json:
        yield None
        return
    if not sys.stderr.isatty():
        def line(it, value, cvalue, elapsed):
            extra = f" constraint {cvalue:.3f}" if solver == "cpgi" else ""
            print(f"planning: iteration {it}/{iterations} value {value:.4f}{extra} "
                  f"({elapsed:.1f} s)", file=sys.stderr, flush=True)
        yield line
        return
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn)

    columns = (TextColumn("planning"), BarColumn(), MofNCompleteColumn(),
               TextColumn("value {task.fields[value]:>10.4f}"),
               TextColumn("constraint {task.fields[cvalue]:>6.3f}"),
               TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("plan", total=iterations, value=0.0, cvalue=0.0)

        def show(it, value, cvalue, elapsed):
            bar.update(task, completed=it, value=value, cvalue=cvalue)
        yield show


@contextlib.contextmanager
def hsvi_progress(args, every: float = 5.0):
    """Yields ``show(trial, lower, upper, elapsed)`` for runtime.hsvi, or None: a line
    every ``every`` seconds (trials are many and short, and their number is not known
    in advance, so there is no bar to fill)."""
    if args.quiet or args.json:
        yield None
        return
    shown = [0.0]

    def show(trial, lower, upper, elapsed):
        if elapsed >= shown[0] + every:
            shown[0] = elapsed
            print(f"planning: hsvi trial {trial:,}: {lower:.4f} ≤ optimum ≤ {upper:.4f} "
                  f"({elapsed:.0f} s)", file=sys.stderr, flush=True)
    yield show
