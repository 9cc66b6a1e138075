"""The `ipu` command line. See docs/cli.md for the contract."""

from __future__ import annotations

import argparse
import sys

from ipu import __version__
from ipu.dsl.errors import TaskError, TaskErrors

from ipu.runtime.policy_file import InputFileError

from . import agreement_cmd, commands, compile_cmd, export_cmd, plan_cmd, run_cmd
from .report import EXIT_BAD_INPUT, EXIT_OK, bad_input, print_errors, report_bug


class UsageError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line with exit status 2 and one message."""

    def error(self, message):
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="ipu", description="Interactive planning under uncertainty: check, "
               "compile and plan robot manipulation tasks written in YAML.",
               epilog="example: ipu check tasks/box_stacking.yaml -p boxes=5")
    p.add_argument("--version", action="version", version=f"ipu {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    commands.add_check(sub)
    compile_cmd.add_compile(sub)
    plan_cmd.add_plan(sub)
    plan_cmd.add_simulate(sub)
    plan_cmd.add_graph(sub)
    run_cmd.add_run(sub)
    agreement_cmd.add_agreement(sub)
    export_cmd.add_export(sub)
    commands.add_schema(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:            # --help and --version: their status, returned
            return exc.code if isinstance(exc.code, int) else EXIT_OK
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        return args.run(args)
    except UsageError as exc:
        print(f"ipu: error: {exc}", file=sys.stderr)
        print("  hint: see `ipu --help` or `ipu COMMAND --help`", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (TaskError, TaskErrors) as exc:
        print_errors(exc)
        return EXIT_BAD_INPUT
    except InputFileError as exc:
        return bad_input(exc.message, exc.hint)
    except KeyboardInterrupt:
        print("ipu: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:                      # a bug: say where the traceback is
        return report_bug(exc)


if __name__ == "__main__":
    sys.exit(main())
