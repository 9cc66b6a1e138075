"""The generated module as it is being written: the state every construct's code
generator shares (tables, functions, the fault table, the prelude helpers used) and the
bookkeeping around it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ipu.dsl.source import Span

from . import ir
from .codegen_text import Tables, comment, indent
from .layout import Layout
from .observations import Alphabet

CODEGEN_VERSION = "4"          # bump whenever the generated code changes (cache key)
NO_FAULT_SPAN = None


@dataclass(frozen=True)
class Fault:
    message: str
    span: Span | None


@dataclass
class Generated:
    """The generated module and what the host needs to use it."""

    source: str
    faults: list[Fault]
    n_uniforms: int


class Emitter:
    """What the code of one task is written into; the construct mixins of Codegen read
    the task through it and add tables, functions and faults to it."""

    def __init__(self, task: ir.TaskIR, layout: Layout, alphabet: Alphabet, sources):
        self.task, self.layout, self.alphabet = task, layout, alphabet
        self.lines_of = {f: text.splitlines() for f, text in sources.items()}
        self.tables = Tables()
        self.functions: list[str] = []
        self.faults: list[Fault] = [Fault("the step was given fewer random numbers than "
                                          "the model's n_uniforms", NO_FAULT_SPAN)]
        self.used: set[str] = set()              # prelude helpers the code calls
        self.helpers: dict = {}                  # memo: node -> helper function name
        self.derived_names: dict[str, str] = {}
        self.schema_ids = {name: i for i, name in enumerate(task.actions)}
        self._fault_memo: dict = {}
        self._can_fault_derived: dict[str, bool] = {}
        self._n = 0

    def fresh(self) -> int:
        self._n += 1
        return self._n

    def fault(self, message: str, span) -> int:
        key = (message, span)
        if key not in self._fault_memo:
            self._fault_memo[key] = len(self.faults)
            self.faults.append(Fault(message, span))
        return self._fault_memo[key]

    def use(self, helper: str) -> str:
        self.used.add(helper)
        return helper

    def where(self, span, what: str = "") -> str:
        """`file:line text` for a comment: the location and the task text there."""
        if span is None:
            return comment(what)
        text = what
        lines = self.lines_of.get(span.file)
        if not text and lines and 0 < span.line <= len(lines):
            row = lines[span.line - 1]
            end = span.end_col - 1 if span.end_line == span.line else len(row)
            text = row[span.col - 1:end]
        return comment(f"{span.file}:{span.line} {text}")

    def function(self, name: str, params: list[str], body: list[str], note: str = ""):
        head = [f"# {note}"] if note else []
        text = head + ["@inner", f"def {name}({', '.join(params)}):"] + indent(body)
        self.functions.append("\n".join(text))


__all__ = ["CODEGEN_VERSION", "Fault", "Generated", "Emitter"]
