"""A task file (and a preference file) to a compiled Model in one call: what a script,
a benchmark, an experiment job or a test needs when it has paths and parameter values
rather than a command line (`ipu plan` and the web app check their inputs themselves,
to report each mistake in its own words)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path


def compile_file(path, params: Mapping[str, object] | None = None, prefs_path=None,
                 cache_dir=None, overrides: Mapping | None = None, import_root=None):
    """The compiled Model of the task file at ``path`` with ``params`` set (values as
    `-p` would give them: ``{"boxes": 4}``, booleans as true/false), checked with the
    preference file at ``prefs_path`` if given; compiled once and cached like any task.
    ``overrides`` (name -> (text, span), as cli.commands.param_overrides makes them)
    instead of ``params`` lets a mistake in a value point at where it was written.
    ``import_root``: a folder the task's imports may also come from (see
    ``ipu.dsl.load_task_file``)."""
    from ipu.dsl import load_prefs_file, load_task_file

    from .check import CheckOptions, check_task
    from .model import compile_task
    if overrides is None:
        overrides = {name: (_text(value), None) for name, value in (params or {}).items()}
    prefs = load_prefs_file(prefs_path) if prefs_path else None
    task = check_task(load_task_file(path, import_root), CheckOptions(overrides=overrides, prefs=prefs))
    prefs_text = Path(prefs_path).read_text(encoding="utf-8") if prefs_path else None
    return compile_task(task, Path(path).read_text(encoding="utf-8"), prefs_text=prefs_text,
                        cache_dir=cache_dir)


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)
