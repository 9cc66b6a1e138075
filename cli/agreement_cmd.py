"""`ipu agreement`: how often the task's model predicts what its pymunk world does."""

from __future__ import annotations

import sys

from .commands import add_task_options, compile_checked, count, load_checked, seed
from .messages import EXIT_OK, bad_input, print_json


def add_agreement(sub) -> None:
    p = sub.add_parser(
        "agreement", help="compare the task's model with its pymunk world",
        description="Draw random reachable states (random legal walks in the model from "
        "true initial states), take every legal action of the chosen schemas once in the "
        "model and once in a pymunk world built from the same state, and report how often "
        "the observation and the observable next state agree.",
        epilog="example: ipu agreement tasks/box_stacking.yaml -p boxes=5 --states 400 "
        "--actions place --pictures out/")
    add_task_options(p)
    p.add_argument("--states", type=count(1, 1_000_000), default=200, metavar="N",
                   help="random states to draw (default 200)")
    p.add_argument("--walk", type=count(0, 10_000), default=8, metavar="K",
                   help="longest random walk that reaches a state (default 8)")
    p.add_argument("--actions", default="", metavar="SCHEMA,...",
                   help="only these action schemas (default: every one but questions)")
    p.add_argument("--seed", type=seed, default=0, metavar="S")
    p.add_argument("--pictures", metavar="DIR",
                   help="draw the worst disagreements (before and after) as PNG files here")
    p.add_argument("--worst", type=count(0, 1_000), default=6, metavar="K",
                   help="how many disagreements to draw (default 6)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_agreement)


def run_agreement(args) -> int:
    from ipu.app.agreement import checked_schemas, measure_agreement
    _, task = load_checked(args)
    try:
        checked_schemas(task, args.task, args.actions, args.states, args.walk, args.pictures)
    except ValueError as exc:
        return bad_input(*exc.args)
    model = compile_checked(args, task)
    report = measure_agreement(model, args.task, args.states, args.walk, args.actions,
                               args.seed, args.pictures, args.worst)
    if report.pictures is not None:
        print(f"drew {len(report.pictures)} disagreements in {args.pictures}",
              file=sys.stderr)
    summary = report.as_dict()
    if args.json:
        print_json(summary)
    else:
        _print(summary)
    return EXIT_OK


def _print(summary) -> None:
    print(f"{summary['task']}: {summary['cases']} actions in {summary['states']} distinct states "
          f"({summary['draws']} drawn); "
          f"model and world agree in {summary['agree']} ({100 * summary['share']:.1f}%), "
          f"same observation in {summary['same_observation']}, world stopped in "
          f"{summary['stopped']}")
    print(f"  {'model says':<24} {'world does':<24} count")
    for row in summary["confusion"]:
        print(f"  {row['model']:<24} {row['world']:<24} {row['count']}")
    for path in summary.get("pictures", []):
        print(f"  drawn: {path}")
