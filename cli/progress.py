"""The planning progress bar on stderr (rich): iteration, value, constraint value, elapsed.

Shown only when stderr is a terminal and neither --quiet nor --json is given, so logs
and pipes get no control characters.
"""

from __future__ import annotations

import contextlib
import sys


@contextlib.contextmanager
def planning_progress(args, iterations: int):
    """Yields ``show(it, value, cvalue, elapsed)`` for plan_pgi, or None."""
    if args.quiet or args.json or not sys.stderr.isatty():
        yield None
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
