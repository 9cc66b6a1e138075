"""The planning passes bound to one task's kernels.

The passes (runtime/passes.py) are compiled once for all tasks and take the task's
kernel table as their first argument; ``passes_for(model)`` returns them with the
model's table filled in, so callers write ``p.forward(S0, W0, ...)``.
"""

from __future__ import annotations

import sys
from functools import partial

from . import passes
from .kernel_table import kernel_table

# The passes called from Python (the rest are called by these).
ENTRY_POINTS = ("forward", "improve_node", "step_all", "_legal_all", "filter_step",
                "expected_rewards", "episodes", "random_episodes")


class BoundPasses:
    """The entry points of runtime/passes.py with one task's kernel table bound."""

    def __init__(self, table):
        self.kernel_table = table
        for name in ENTRY_POINTS:
            setattr(self, name, partial(getattr(passes, name), table))


_bound: dict[str, BoundPasses] = {}


def is_compiled(model) -> bool:
    """Whether ``model``'s kernels are a generated module (not the interpreter)."""
    name = getattr(model.kernels, "__name__", None)
    return name is not None and name in sys.modules


def passes_for(model) -> BoundPasses:
    """The passes bound to ``model``'s compiled kernels."""
    if not is_compiled(model):
        raise TypeError("planning needs a compiled Model (its kernels must be a module)")
    name = model.kernels.__name__
    if name not in _bound:
        _bound[name] = BoundPasses(kernel_table(model.kernels))
    return _bound[name]
