"""Text of generated code: safe names, comments and literals, numpy tables, and the
shapes of code several constructs share (a random pick, a kernel definition).

User text reaches the source only through ``safe`` (names) and ``comment``; every
number through ``literal``.
"""

from __future__ import annotations

import math
import re

from . import ir
from .errors import DomainError

INT64 = (-(2 ** 63), 2 ** 63 - 1)


def safe(name: str, limit: int = 24) -> str:
    """A user name reduced to ASCII identifier characters (it follows a generated prefix)."""
    return re.sub(r"[^A-Za-z0-9_]", "_", str(name))[:limit]


def comment(text: str, limit: int = 110) -> str:
    """User text made safe for one `#` comment line: printable ASCII, no line breaks."""
    flat = " ".join(str(text).split())
    flat = flat.encode("ascii", "backslashreplace").decode("ascii")
    flat = "".join(ch if 32 <= ord(ch) < 127 else f"\\x{ord(ch):02x}" for ch in flat)
    return flat if len(flat) <= limit else flat[:limit - 3] + "..."


def literal(value, span=None) -> str:
    """A Python literal with the value the interpreter would compute with."""
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, int):
        if not INT64[0] <= value <= INT64[1]:
            raise DomainError(f"the constant {value} does not fit a 64-bit integer", span)
        return f"({value})" if value < 0 else str(value)
    value = float(value)
    if math.isnan(value):
        return "math.nan"
    if math.isinf(value):
        return "math.inf" if value > 0 else "(-math.inf)"
    text = repr(value)
    return f"({text})" if text.startswith("-") else text


def indent(lines: list[str], depth: int = 1) -> list[str]:
    return [("    " * depth + line) if line else line for line in lines]


def var_name(v: ir.Var) -> str:
    return f"v{v.vid}_{safe(v.name)}"


class Tables:
    """Module-level numpy constants (numba freezes them into the compiled code)."""

    def __init__(self):
        self.blocks: list[str] = []
        self._names: dict[tuple, str] = {}

    def add(self, name: str, values, dtype: str, note: str = "", key=None) -> str:
        key = key if key is not None else (name,)
        if key in self._names:
            return self._names[key]
        self._names[key] = name
        head = f"# {note}\n" if note else ""
        self.blocks.append(f"{head}{name} = np.array({_array_text(values)}, dtype=np.{dtype})")
        return name


def _array_text(values) -> str:
    if values and isinstance(values[0], (list, tuple)):
        rows = [_array_text(list(r)) for r in values]
        return "[\n    " + ",\n    ".join(rows) + ",\n]" if len(rows) > 1 else f"[{rows[0]}]"
    items = [literal(v) for v in values]
    text = "[" + ", ".join(items) + "]"
    if len(text) <= 88:
        return text
    lines, cur = [], ""
    for item in items:
        if len(cur) + len(item) > 84:
            lines.append(cur.rstrip())
            cur = ""
        cur += item + ", "
    lines.append(cur.rstrip())
    return "[\n    " + "\n    ".join(lines) + "\n]"


def dtype_of(values) -> str:
    if all(isinstance(v, bool) for v in values):
        return "bool_"
    if all(isinstance(v, int) for v in values):
        return "int64"
    return "float64"


def pick_chain(probs: list[str], cum: str, bodies: list[list[str]]) -> list[str]:
    """interpret.pick as code: the first index whose running sum exceeds x; the last
    takes the rounding slack. Running sums are added in the same order as in Python."""
    if len(bodies) == 1:
        return bodies[0]
    lines = [f"{cum}_0 = 0.0 + {probs[0]}"]
    for j in range(1, len(probs) - 1):
        lines.append(f"{cum}_{j} = {cum}_{j - 1} + {probs[j]}")
    for j, body in enumerate(bodies):
        if j == len(bodies) - 1:
            lines += ["else:"] + indent(body)
        else:
            lines += [f"{'if' if j == 0 else 'elif'} x < {cum}_{j}:"] + indent(body)
    return lines


def kernel_source(name, params, body, doc) -> str:
    lines = [f"# {line}" for line in doc.splitlines()] if doc else []
    return "\n".join(lines + ["@jit", f"def {name}({', '.join(params)}):"] + indent(body))


__all__ = ["INT64", "safe", "comment", "literal", "indent", "var_name", "Tables", "dtype_of",
           "pick_chain", "kernel_source"]
