"""The flat int32 state layout: one slot per in-state property of each object, then
the counters. Code generation, the interpreter and people all read states through it.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import ir

RUNNING, GOAL, RISK, HORIZON = 0, 1, 2, 3
STATUS_NAMES = ("running", "goal", "risk", "horizon")


@dataclass(frozen=True)
class Layout:
    slots: tuple[tuple[int, str], ...]          # (object index, property) per slot
    names: tuple[str, ...]                      # "blue_1.level" per slot, then counters

    @property
    def t(self) -> int:
        return len(self.slots)

    @property
    def questions(self) -> int:
        return len(self.slots) + 1

    @property
    def status(self) -> int:
        return len(self.slots) + 2

    @property
    def size(self) -> int:
        return len(self.slots) + 3

    def slot(self, obj: int, prop: str) -> int:
        return self._index[(obj, prop)]

    def __post_init__(self):
        object.__setattr__(self, "_index", {key: i for i, key in enumerate(self.slots)})


def build_layout(task: ir.TaskIR) -> Layout:
    slots, names = [], []
    for o in task.objects:
        for p in task.types[o.type_name].props:
            if p.in_state:
                slots.append((o.index, p.name))
                names.append(f"{o.name}.{p.name}")
    return Layout(tuple(slots), tuple(names) + ("t", "questions_left", "status"))
