"""`ipu bench`: the benchmarks of docs/benchmarks.md in one command, as a JSON report
and the markdown tables."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .commands import count, unwritable
from .messages import EXIT_OK, bad_input


def add_bench(sub) -> None:
    p = sub.add_parser("bench", help="run the benchmarks: compile, step, planning, POMDPs",
                       description="Measure compile time (cold and warm), compiled steps "
                       "against the reference interpreter, planning time and value "
                       "against the exact optimum for the basic box-stacking problem with "
                       "2..10 boxes, and PGI on Tiger and RockSample(4,4); every time "
                       "the median of --runs runs, the machine named. Prints the markdown "
                       "tables; --json writes every number.",
                       epilog="example: ipu bench --runs 3 --json bench.json -o bench.md")
    p.add_argument("--quick", action="store_true", help="a small version of each benchmark")
    p.add_argument("--runs", type=count(1, 100), default=3, metavar="N",
                   help="runs per timing; the median is reported (default 3)")
    p.add_argument("--only", metavar="PART,...", default="all",
                   help="some of compile, step, planning, pomdp (default: all)")
    p.add_argument("--json", dest="json_out", metavar="FILE", help="write the report here")
    p.add_argument("-o", "--output", metavar="FILE.md", help="write the tables here too")
    p.set_defaults(run=run_bench)


def run_bench(args) -> int:
    for option, path in (("--json", args.json_out), ("-o", args.output)):
        if problem := unwritable(option, path):
            return bad_input(*problem)
    from ipu.lab.benchmark_suite import PARTS, markdown, run_all
    parts = list(PARTS) if args.only == "all" else \
        [p.strip() for p in args.only.split(",") if p.strip()]
    if not parts or any(p not in PARTS for p in parts):
        return bad_input(f"--only {args.only}: name some of {', '.join(PARTS)}",
                         "e.g. --only planning,pomdp")
    from ipu.runtime.documents import atomic_write_bytes

    def say(what):
        print(f"bench: {what}", file=sys.stderr, flush=True)
    report = run_all(args.quick, args.runs, say, parts)
    text = markdown(report)
    if args.json_out:
        atomic_write_bytes(Path(args.json_out), (json.dumps(report, indent=1) + "\n").encode())
    if args.output:
        atomic_write_bytes(Path(args.output), text.encode("utf-8"))
    print(text, end="")
    return EXIT_OK
