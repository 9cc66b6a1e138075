"""The planning passes bound to one task's kernels.

The passes (runtime/passes.py) are compiled once for all tasks and take the task's
kernel table as their first argument; ``planner_for(model)`` returns them with the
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


class Planner:
    """The entry points of runtime/passes.py with one task's kernel table bound."""

    def __init__(self, table):
        self.kernel_table = table
        for name in ENTRY_POINTS:
            setattr(self, name, partial(getattr(passes, name), table))


_bound: dict[str, Planner] = {}


def is_compiled(model) -> bool:
    """Whether ``model``'s kernels are a generated module (not the interpreter)."""
    name = getattr(model.kernels, "__name__", None)
    return name is not None and name in sys.modules


def planner_for(model) -> Planner:
    """The passes bound to ``model``'s compiled kernels."""
    if not is_compiled(model):
        raise TypeError("planning needs a compiled Model (its kernels must be a module)")
    name = model.kernels.__name__
    if name not in _bound:
        _bound[name] = Planner(kernel_table(model.kernels))
    return _bound[name]


def _signatures() -> dict:
    """The argument types each entry point is called with (Python ints are int64,
    bools boolean; states int32, graphs int32, weights float64, all C-contiguous)."""
    from numba import types
    i64, f64, flag = types.int64, types.float64, types.boolean
    table, states, weights = types.int64[::1], types.int32[:, ::1], types.float64[::1]
    action, edges, mask = types.int32[:, ::1], types.int32[:, :, ::1], types.int64[::1]
    memo = types.DictType(types.int64, types.UniTuple(types.float64, 2))
    return {
        "forward": (table, states, weights, action, edges, flag, i64, f64, i64, i64),
        "improve_node": (table, states, weights, i64, i64, action, edges, f64, flag, i64,
                         i64, i64, i64, i64, flag, i64, memo),
        "step_all": (table, states, i64, i64, i64),
        "_legal_all": (table, states, i64),
        "filter_step": (table, states, weights, i64, i64, i64, i64, i64),
        "expected_rewards": (table, states, weights, i64, mask, i64, i64, i64),
        "episodes": (table, states, action, edges, flag, f64, i64, i64, mask, i64),
        "random_episodes": (table, states, i64, mask, f64, i64, i64, i64),
    }


def exact_signatures() -> dict:
    """The argument types of runtime/exact_search.py's entry points."""
    from numba import types
    i64, f64 = types.int64, types.float64
    memo = types.DictType(types.UniTuple(i64, 2), types.UniTuple(f64, 2))
    return {
        "solve": (types.int64[::1], types.int32[:, ::1], types.float64[::1], f64, i64, i64,
                  i64, memo, types.int64[::1], types.int64[:, ::1], types.int64[::1],
                  types.int64[::1], types.int64[:, ::1]),
    }


def flat_build_signature() -> tuple:
    """The argument types of runtime/flat_build.py's compiled search."""
    from numba import types
    i64, vec = types.int64, types.int64[::1]
    return (vec, types.int32[:, ::1], i64, vec, vec, i64, i64, i64, types.boolean, i64, i64)


def compile_passes() -> None:
    """Compile every entry point now (or load it from numba's cache), so that the first
    plan of any task compiles only that task's kernels."""
    from . import exact_search, flat_build, hsvi
    for name, signature in _signatures().items():
        getattr(passes, name).compile(signature)
    for name, signature in exact_signatures().items():
        getattr(exact_search, name).compile(signature)
    flat_build._explore.compile(flat_build_signature())
    hsvi.warm_up()


if __name__ == "__main__":
    import time
    start = time.perf_counter()
    compile_passes()
    print(f"ipu: planning passes ready ({time.perf_counter() - start:.1f} s)")
