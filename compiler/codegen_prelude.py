"""The fixed part of every kernel module, read from ``kernel_prelude.py`` as text.

``PRELUDE`` maps each helper's name to its source (the assembly copies those the task's
code calls, in file order); ``FIXED_KERNELS`` are the task-independent kernels, copied
into every module after the task's own.
"""

from __future__ import annotations

import ast
from importlib import resources

PRELUDE_FILE = "kernel_prelude.py"


def inline_faults(text: str) -> str:
    """`fault(f, fid)` spelled out: the first fault of a call wins."""
    out = []
    for line in text.split("\n"):
        if line.strip() == "fault(f, fid)":
            pad = line[:len(line) - len(line.lstrip())]
            out += [f"{pad}if f[FAULT] >= 0:", f"{pad}    f[FAULT] = -1 - fid"]
        else:
            out.append(line)
    return "\n".join(out)


def _decorator(node: ast.AST) -> str | None:
    """The name of a function's only decorator, if it is a plain name."""
    if not isinstance(node, ast.FunctionDef) or len(node.decorator_list) != 1:
        return None
    deco = node.decorator_list[0]
    return deco.id if isinstance(deco, ast.Name) else None


def _function_text(lines: list[str], node: ast.FunctionDef) -> str:
    """A function's source from its decorator to its last line, with the comment lines
    right above it (they document the kernel in the generated module too)."""
    first = node.decorator_list[0].lineno - 1
    while first > 0 and lines[first - 1].startswith("#"):
        first -= 1
    return "\n".join(lines[first:node.end_lineno])


def _read_prelude() -> tuple[dict[str, str], list[str]]:
    text = resources.files(__package__).joinpath(PRELUDE_FILE).read_text(encoding="utf-8")
    lines = text.split("\n")
    helpers, kernels = {}, []
    for node in ast.parse(text).body:
        kind = _decorator(node)
        if kind == "inner":
            helpers[node.name] = inline_faults(_function_text(lines, node))
        elif kind == "jit":
            kernels.append(inline_faults(_function_text(lines, node)))
    return helpers, kernels


PRELUDE, FIXED_KERNELS = _read_prelude()

__all__ = ["PRELUDE", "FIXED_KERNELS", "inline_faults"]
