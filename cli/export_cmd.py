"""`ipu export`: the flat model of a small task, for other POMDP solvers."""

from __future__ import annotations

import sys

from .commands import add_task_options, count, load_checked, unwritable
from .messages import EXIT_OK, bad_input, print_warnings


def add_export(sub) -> None:
    from ipu.compiler.export import DEFAULT_MAX_STATES
    p = sub.add_parser(
        "export", help="write the flat model of a small task (.pomdp)",
        description="Enumerate the states a task can reach from its initial belief and "
        "write them as a flat POMDP in Cassandra's .pomdp format, for other solvers. "
        "Terminal states become absorbing with reward 0; an illegal action loops with a "
        "penalty (see the file's header). Refuses tasks with more reachable states than "
        "--max-states.",
        epilog="example: ipu export tasks/tiger.yaml --format pomdp -o tiger.pomdp")
    add_task_options(p)
    p.add_argument("--format", choices=["pomdp"], default="pomdp",
                   help="output format (only pomdp: Cassandra's .pomdp)")
    p.add_argument("-o", dest="output", metavar="FILE",
                   help="write here (atomically) instead of standard output")
    p.add_argument("--max-states", type=count(1, 10_000_000), default=DEFAULT_MAX_STATES, metavar="N",
                   help=f"refuse more reachable states than this (default {DEFAULT_MAX_STATES})")
    p.add_argument("--illegal-reward", type=float, default=None, metavar="R",
                   help="reward of an illegal action (default: low enough that it is "
                   "never better than a legal one)")
    p.set_defaults(run=run_export)


def run_export(args) -> int:
    from ipu.app.exports import write_pomdp
    from ipu.compiler.export import enumerate_model, pomdp_text
    if problem := unwritable("-o", args.output):
        return bad_input(*problem)
    _, task = load_checked(args)
    print_warnings(task.warnings)
    flat = enumerate_model(task, args.max_states, illegal_penalty=args.illegal_reward)
    if args.output is None:
        sys.stdout.write(pomdp_text(flat))
        return EXIT_OK
    write_pomdp(flat, args.output)
    S, A, n_obs = flat.shape
    print(f"{args.output}: {S:,} states, {A} actions, {n_obs} observations "
          f"(task {task.name}, discount {flat.discount:g})")
    return EXIT_OK
