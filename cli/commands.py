"""The sub-commands: each adds its parser and a `run(args) -> exit status`."""

from __future__ import annotations

import argparse
import json
import sys

from ipu.app import tasks
from ipu.app.tasks import COMMAND_LINE

from .messages import EXIT_OK, print_json, print_warnings
from .summary import check_json, check_text


def unwritable(option: str, path) -> tuple[str, str] | None:
    """(message, hint) when ``path`` cannot be written, checked before any work so that
    minutes of planning are not lost to a missing folder at the end."""
    import tempfile
    from pathlib import Path

    from ipu.runtime.documents import not_a_regular_file, output_refusal
    if not path:
        return None
    target = Path(path)
    folder = target.resolve().parent
    if target.is_dir():
        return f"{option} {path}: that is a folder, not a file", "name a file"
    # `rm *` in that folder would read such a name as an option (-rf.yaml: -r -f ...)
    if target.name.startswith("-"):
        return (f"{option} {path}: a file name that starts with '-' is read as an option "
                "by other commands", f"name it without the '-', e.g. "
                f"{target.name.lstrip('-') or 'output'}")
    # a device or a pipe can be written to, but the atomic rename would replace the node
    if (what := not_a_regular_file(target)) is not None:
        message, hint = output_refusal(path, what)
        return f"{option} {message}", hint
    if not folder.is_dir():
        return (f"{option} {path}: the folder {target.parent} does not exist",
                "create it first, or write the file elsewhere")
    try:                        # a real probe: permissions alone say nothing to root
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        return (f"{option} {path}: cannot write in {target.parent} ({exc.strerror})",
                "write the file elsewhere")
    return None


def count(lo: int, hi: int):
    """An argparse type: a whole number in lo..hi. The upper bounds keep what an option
    can make ipu allocate within a few gigabytes (docs/cli.md, "Limits")."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not '{text}'") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be in {lo:,}..{hi:,}, not {value:,}")
        return value
    parse.__name__ = "count"                 # argparse names the type in its messages
    return parse


MAX_SEED = 2**63 - 1            # seeds become uint64 in the kernels; sums of them int64


def seconds(lo: float, hi: float):
    """An argparse type: a duration in seconds, lo < value <= hi."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not lo < value <= hi:
            raise argparse.ArgumentTypeError(f"expected seconds in ({lo:g}, {hi:g}], "
                                             f"not '{text}'")
        return value
    parse.__name__ = "seconds"
    return parse


def seed(text: str) -> int:
    """An argparse type: an integer seed in 0..2^63-1."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is an integer in 0..{MAX_SEED}, not {text}")
    return value


def made_folder(option: str, path) -> tuple[str, str] | None:
    """Create an output folder (and its parents); (message, hint) when it cannot be."""
    from pathlib import Path
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return (f"{option} {path}: cannot create the folder: {exc.strerror or exc}",
                "choose a folder you may write to")
    return None


def add_listen_options(p: argparse.ArgumentParser, port: int) -> None:
    """--host and --port of a command that serves on this machine."""
    p.add_argument("--host", default="127.0.0.1", metavar="H",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=count(0, 65535), default=port, metavar="P",
                   help=f"TCP port (default {port}; 0: any free port, printed)")


def add_task_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("task", metavar="TASK", help="task file (YAML)")
    p.add_argument("-p", dest="params", action="append", metavar="K=V", default=[],
                   help="set a task parameter (repeatable)")
    p.add_argument("--prefs", metavar="FILE", help="a preference file (constraints, params)")
    p.add_argument("--max-actions", type=count(1, 10_000_000), default=100_000, metavar="N",
                   help="refuse to ground more actions than this (default 100000)")
    p.add_argument("--allow-import-outside", type=_existing_folder, metavar="ROOT",
                   help="let the task's imports take files under the folder ROOT too "
                   "(default: only the importing file's folder and the folders below it)")


def _existing_folder(text: str) -> str:
    """An argparse type: the path of a folder that exists."""
    import os
    if not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"'{text}' is not a folder")
    return text


def load_checked(args):
    """Load and check the task named on the command line; returns (spec, task IR)."""
    origin = getattr(args, "params_origin", None) or COMMAND_LINE
    return tasks.load_checked(args.task, args.params, args.prefs, args.max_actions, origin,
                              getattr(args, "allow_import_outside", None))


def compile_checked(args, task):
    """The Model of a task checked from ``args`` (task and prefs paths)."""
    model = tasks.compile_checked(task, args.task, args.prefs)
    if model.cache_note:
        print(f"ipu: note: {model.cache_note}", file=sys.stderr)
    return model


# ---------------------------------------------------------------- check


def add_check(sub) -> None:
    p = sub.add_parser("check", help="parse and check a task; print a summary",
                       description="Parse and check a task file; print a summary of its "
                       "types, objects, grounded actions, observations and state space.",
                       epilog="example: ipu check tasks/box_stacking.yaml -p boxes=6 "
                       "--prefs tasks/prefs/no_yellow_on_level_1.yaml")
    add_task_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(run=run_check)


def run_check(args) -> int:
    _, task = load_checked(args)
    if args.json:
        print_json(check_json(task))
    else:
        print_warnings(task.warnings)
        print(check_text(task, args.task))
    return EXIT_OK


# ---------------------------------------------------------------- schema


def add_schema(sub) -> None:
    p = sub.add_parser("schema", help="print the JSON Schema of task files",
                       description="Print the JSON Schema of task files, for editors.",
                       epilog="example: ipu schema > ipu-task.schema.json")
    p.add_argument("--prefs", action="store_true", help="the schema of preference files")
    p.set_defaults(run=run_schema)


def run_schema(args) -> int:
    from ipu.dsl import schema
    doc = _prefs_json_schema() if args.prefs else schema.task_json_schema()
    json.dump(doc, sys.stdout, indent=2)
    print()
    return EXIT_OK


def _prefs_json_schema() -> dict:
    """The JSON Schema of preference files, built like the task file's."""
    from ipu.dsl import schema
    if hasattr(schema, "prefs_json_schema"):
        return schema.prefs_json_schema()
    doc = schema._any_of(schema.PrefsSpec.model_json_schema(by_alias=True))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "ipu preference file",
            "description": "Parameter values and constraints for one ipu task.",
            **{k: v for k, v in doc.items() if k not in ("title", "description")}}
