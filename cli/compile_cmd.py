"""`ipu compile`: check a task and compile it to cached numba kernels."""

from __future__ import annotations

from pathlib import Path

from .commands import add_task_options, compile_checked, load_checked
from .messages import EXIT_OK, print_json, print_warnings


def add_compile(sub) -> None:
    p = sub.add_parser("compile", help="compile a task to cached numba kernels",
                       description="Check a task, generate its numba kernels and compile them "
                       "into the cache ($IPU_CACHE_DIR, else $XDG_CACHE_HOME/ipu, else "
                       "~/.cache/ipu). A second compile of the same task is a cache hit.",
                       epilog="example: ipu compile tasks/box_stacking.yaml -p boxes=6 --show")
    add_task_options(p)
    p.add_argument("--show", action="store_true",
                   help="print the path and the text of the generated source")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(run=run_compile)


def run_compile(args) -> int:
    _, task = load_checked(args)
    model = compile_checked(args, task)
    if args.json:
        doc = {"task_hash": model.task_hash, "state_size": model.state_size,
               "n_actions": model.n_actions, "n_obs": model.n_obs,
               "compile_s": round(model.compile_s, 3), "cache_hit": model.cache_hit}
        if args.show:
            doc |= {"source_path": model.source_path, "source": _source(model)}
        print_json(doc)
        return EXIT_OK
    print_warnings(task.warnings)
    if args.show:
        print(f"# {model.source_path}")
        print(_source(model), end="")
        return EXIT_OK
    how = "cache hit" if model.cache_hit else "compiled"
    print(f"{args.task}: {how} in {model.compile_s:.2f} s — task {task.name}, "
          f"{model.state_size} slots, {model.n_actions} actions, {model.n_obs} observations, "
          f"{model.n_uniforms} uniforms per step")
    print(f"  kernels  {model.source_path}")
    print(f"  hash     {model.task_hash}")
    return EXIT_OK


def _source(model) -> str:
    return Path(model.source_path).read_text(encoding="utf-8")
