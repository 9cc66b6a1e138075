"""`ipu test`: hunt for counterexamples to a task's properties, and check the model."""

from __future__ import annotations

import sys
import time

from ipu.app.properties import where

from .commands import add_task_options, compile_checked, count, load_checked, seed
from .messages import EXIT_OK, bad_input, print_json

EXIT_PROPERTY_FAILS = 1
PROGRESS_EVERY = 5.0            # seconds between progress lines on stderr


def add_test(sub) -> None:
    p = sub.add_parser("test", help="check a task's properties by exploring its model",
                       description="Explore the model of a task — random initial states "
                       "from the prior, random legal actions, random outcomes — looking "
                       "for a state that breaks one of the task's properties; a "
                       "counterexample is shrunk to a short trace and printed in the task's "
                       "names. Also runs the model's consistency checks and compares the "
                       "compiled kernels with the reference interpreter on the explored "
                       "steps. Exit 1 when a property fails.",
                       epilog="example: ipu test tasks/box_stacking.yaml -p boxes=4 "
                       "--examples 500")
    add_task_options(p)
    p.add_argument("--walks", type=count(0, 100_000_000), default=20_000, metavar="N",
                   help="compiled random walks first, to explore many states fast "
                   "(default 20000)")
    p.add_argument("--examples", type=count(1, 1_000_000), default=200, metavar="N",
                   help="then walks per property driven by hypothesis, which shrinks a "
                   "counterexample (default 200)")
    p.add_argument("--max-steps", type=count(1, 10_000), default=None, metavar="N",
                   help="actions per walk (default: the task's horizon, at most 30)")
    p.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    p.add_argument("--exhaustive", action="store_true",
                   help="visit every reachable state instead (small tasks)")
    p.add_argument("--max-states", type=count(1, 10_000_000), default=100_000, metavar="N",
                   help="--exhaustive: refuse more reachable states than this (default "
                   "100000)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(run=run_test)


def run_test(args) -> int:
    from ipu.app.properties import test_properties
    from ipu.compiler.errors import CheckError
    _, task = load_checked(args)
    say = _silent if args.json else _to_stderr
    if not _cached(args, task):
        say(f"testing: compiling the model of {len(task.properties):,} properties")
    model = compile_checked(args, task)
    progress = None if args.json or args.exhaustive else \
        property_progress(time.perf_counter())
    try:
        report = test_properties(model, args.task, args.walks, args.examples, args.max_steps,
                                 args.seed, args.exhaustive, args.max_states, say, progress)
    except CheckError as exc:
        if not args.exhaustive:             # only the exhaustive walk refuses a size
            raise
        return bad_input(f"{args.task}: {exc.message}", "test without --exhaustive, or "
                         "make the task smaller")
    if args.json:
        print_json(report.as_dict())
    else:
        print("\n".join(report_lines(model, report.search, args.task, report.seconds)))
    return EXIT_OK if report.ok else EXIT_PROPERTY_FAILS


# ---------------------------------------------------------------- for people


def _to_stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _silent(text: str) -> None:
    pass


def _cached(args, task) -> bool:
    """Whether the model is in the cache already (compiling a task of thousands of
    properties takes minutes, which deserve a line)."""
    from pathlib import Path

    from ipu.compiler.model import is_compiled
    prefs = Path(args.prefs).read_text(encoding="utf-8") if args.prefs else None
    return is_compiled(task, Path(args.task).read_text(encoding="utf-8"), prefs_text=prefs)


def property_progress(started: float):
    """``show(done, total)``: a line on stderr every PROGRESS_EVERY seconds, so that a
    task of thousands of properties is never silent for minutes."""
    shown = [started]

    def show(done: int, total: int) -> None:
        now = time.perf_counter()
        if now - shown[0] >= PROGRESS_EVERY:
            shown[0] = now
            print(f"testing: {done:,} of {total:,} properties ({now - started:.0f} s)",
                  file=sys.stderr, flush=True)
    return show


def report_lines(model, report, path: str, elapsed: float) -> list[str]:
    how = (f"{report.states:,} reachable states, every one visited" if report.exhaustive
           else f"{report.states:,} states visited in {report.examples:,} walks")
    n = len(report.outcomes)
    lines = [f"{path}: {n} propert{'y' if n == 1 else 'ies'}; {how} ({elapsed:.1f} s)"]
    if not n:
        lines.append("  (the task declares no properties: add a properties: section)")
    about = {p.name: p.action for p in model.task.properties if p.action is not None}
    for o in report.outcomes:
        mark = {True: "ok  ", False: "FAIL", None: "?   "}[o.holds]
        kind = f"{o.kind} {about[o.name]}" if o.name in about else o.kind
        lines.append(f"  {mark} {o.name} ({kind}) {where(o.span)}")
        if o.holds is not True:
            if o.note:
                lines.append(f"       {o.note}")
            if o.trace is not None:
                lines += ["       " + line for line in trace_lines(model, o.trace)]
    lines.append("  model checks: " + ("ok" if not report.model_problems else
                                        f"{len(report.model_problems)} problems"))
    lines += [f"    {p}" for p in report.model_problems]
    if not report.exhaustive:
        lines.append("  kernels and interpreter: " + (
            f"agree on all {report.compared:,} steps compared" if not report.engine_mismatches
            else f"{len(report.engine_mismatches)} of {report.compared:,} steps differ"))
        lines += [f"    {m}" for m in report.engine_mismatches]
    return lines


def trace_lines(model, trace) -> list[str]:
    """The counterexample as a person reads it: the first state in full, then each
    action, what was observed and what changed."""
    lines = [f"counterexample, {len(trace.steps)} step{'s' * (len(trace.steps) != 1)}:",
             f"  start: {model.describe_state(trace.initial)}"]
    before = trace.initial
    for i, step in enumerate(trace.steps, 1):
        if step.action < 0:                       # exhaustive: a state, not a walk
            lines.append(f"  then:  {model.describe_state(step.state)}")
            continue
        changed = _changes(model, before, step.state)
        lines.append(f"  {i}. {model.describe_action(step.action)} -> "
                     f"{model.describe_obs(step.obs)}; {changed or 'nothing changed'}")
        before = step.state
    return lines


def _changes(model, before, after) -> str:
    old = model.describe_state(before).split()
    new = model.describe_state(after).split()
    return " ".join(b for a, b in zip(old, new) if a != b and not b.startswith("t="))

