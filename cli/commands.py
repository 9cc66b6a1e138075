"""The sub-commands: each adds its parser and a `run(args) -> exit status`."""

from __future__ import annotations

import argparse
import json
import sys

from ipu.compiler.check import CheckOptions, check_task
from ipu.dsl.source import Span

from .report import EXIT_OK, print_warnings, remember_source
from .summary import check_json, check_text


COMMAND_LINE = "<command line>"


def param_overrides(pairs: list[str], origin: str = COMMAND_LINE) -> dict:
    """name -> (text, span); the spans point into the -p options, shown as one line,
    of the command line or of wherever else they came from (a policy file's record)."""
    options = [f"-p {pair}".replace("\n", " ") for pair in pairs or []]
    remember_source(origin, " ".join(options))
    out, col = {}, 1
    for pair, option in zip(pairs or [], options):
        span = Span(origin, 1, col, 1, col + len(option))
        col += len(option) + 1
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            from ipu.compiler.errors import ParameterError
            hint = f"write -p {name.strip()}=VALUE" if name.strip() else "for example -p boxes=5"
            raise ParameterError(f"-p {pair}: expected name=value", span, hint)
        out[name.strip()] = (value.strip(), span)
    return out


def unwritable(option: str, path) -> tuple[str, str] | None:
    """(message, hint) when ``path`` cannot be written, checked before any work so that
    minutes of planning are not lost to a missing folder at the end."""
    import tempfile
    from pathlib import Path
    if not path:
        return None
    target = Path(path)
    folder = target.resolve().parent
    if target.is_dir():
        return f"{option} {path}: that is a folder, not a file", "name a file"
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


def load_checked(args):
    """Load and check the task named on the command line; returns (spec, task IR)."""
    from ipu.dsl import load_prefs_file, load_task_file
    spec = _load(load_task_file, args.task, "ipu-prefs", "a preference file, not a task file",
                 "give the task as TASK and this file with --prefs FILE")
    prefs = _load(load_prefs_file, args.prefs, "ipu", "a task file, not a preference file",
                  "give it as TASK; --prefs takes a file that starts with 'ipu-prefs: 1'") \
        if args.prefs else None
    if prefs is not None:
        _prefs_match(prefs, spec)
    origin = getattr(args, "params_origin", None) or COMMAND_LINE
    options = CheckOptions(overrides=param_overrides(args.params, origin), prefs=prefs,
                           max_actions=args.max_actions)
    return spec, check_task(spec, options)


def _load(loader, path, other_key, what, hint):
    """Load with ``loader``; a file of the other kind gets one message, not a dozen."""
    from ipu.dsl import SchemaError, TaskError, TaskErrors, load_yaml
    from ipu.dsl.yamlpos import MAX_TEXT_CHARS
    try:
        return loader(path)
    except (TaskError, TaskErrors):
        try:
            with open(path, encoding="utf-8") as f:
                data = load_yaml(f.read(MAX_TEXT_CHARS + 1), path)
        except (OSError, UnicodeDecodeError, TaskError):
            data = None
        if isinstance(data, dict) and other_key in data:
            raise SchemaError(f"this is {what}", data.key_spans.get(other_key), hint) from None
        raise


def compile_checked(args, task):
    """The Model of a task checked from ``args`` (task and prefs paths); the texts
    enter the task hash, so both are read here, once."""
    from pathlib import Path

    from ipu.compiler import compile_task
    prefs_text = Path(args.prefs).read_text(encoding="utf-8") if args.prefs else None
    model = compile_task(task, Path(args.task).read_text(encoding="utf-8"),
                         prefs_text=prefs_text)
    if model.cache_note:
        print(f"ipu: note: {model.cache_note}", file=sys.stderr)
    return model


def _prefs_match(prefs, spec):
    if str(prefs.task) != str(spec.task):
        from ipu.dsl.errors import SchemaError
        raise SchemaError(f"this preference file is for task '{prefs.task}', not "
                          f"'{spec.task}'", getattr(prefs.task, "span", None),
                          "use the preference file written for this task")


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
        print(json.dumps(check_json(task), indent=2))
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
