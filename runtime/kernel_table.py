"""A task's kernels as a table of function addresses, so that one compiled copy of the
planning passes serves every task.

numba compiles a jitted function for the globals it calls; passes that called a task's
``step`` by name had to be compiled again for every task (tens of seconds on a fresh
cache). Here a task's four kernels travel as an int64 array of addresses instead, and
the passes call them through numba's first-class function type. The array is a plain
argument, so the passes compile once, are cached beside this package, and a call from
Python costs what any array argument costs.

``step(kernels, s, a, out, u)`` and its siblings are what the passes call;
``kernel_table`` builds the table for a compiled Model, each kernel compiled for the
signature the passes are typed for (a kernel compiled to another one is refused:
calling it would be undefined behaviour).
"""

from __future__ import annotations

import warnings

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.errors import NumbaError, NumbaExperimentalFeatureWarning
from numba.experimental.function_type import _get_jit_address, _get_wrapper_address
from numba.extending import intrinsic

# numba calls its first-class function type experimental; the passes use the one part
# of it that is stable (calling a compiled function through its address).
warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)

_state = types.int32[::1]
SIGNATURES = {
    "step": types.Tuple((types.int64, types.float64, types.int64))(
        _state, types.int64, _state, types.float64[::1]),
    "legal": types.boolean(_state, types.int64),
    "constraint": types.boolean(_state, types.int64),
    "obs_likelihood": types.float64(_state, types.int64, _state, types.int64),
}
NAMES = tuple(SIGNATURES)            # the table holds (jit address, C address) per name
# numba's cache of runtime/passes.py is keyed on that file alone: a change to the
# signatures or intrinsics here must come with a change there (its cache is dropped).


def _function_maker(signature):
    """An intrinsic turning (jit address, C address) into a callable of ``signature``."""
    fnty = types.FunctionType(signature)

    @intrinsic
    def as_function(typingctx, jit_addr, c_addr):
        def codegen(context, builder, sig, args):
            pointer = context.get_value_type(types.voidptr)
            function = cgutils.create_struct_proxy(fnty)(context, builder)
            function.jit_addr = builder.inttoptr(args[0], pointer)
            function.c_addr = builder.inttoptr(args[1], pointer)
            function.py_addr = ir.Constant(pointer, None)
            return function._getvalue()
        return fnty(types.int64, types.int64), codegen

    return as_function


_as_step = _function_maker(SIGNATURES["step"])
_as_legal = _function_maker(SIGNATURES["legal"])
_as_constraint = _function_maker(SIGNATURES["constraint"])
_as_obs_likelihood = _function_maker(SIGNATURES["obs_likelihood"])


@njit(cache=True)
def step(kernels, s, a, out, u):
    return _as_step(kernels[0], kernels[1])(s, a, out, u)


@njit(cache=True)
def legal(kernels, s, a):
    return _as_legal(kernels[2], kernels[3])(s, a)


@njit(cache=True)
def constraint(kernels, s, t):
    return _as_constraint(kernels[4], kernels[5])(s, t)


@njit(cache=True)
def obs_likelihood(kernels, s, a, s_next, o):
    return _as_obs_likelihood(kernels[6], kernels[7])(s, a, s_next, o)


PROPERTY_SIGNATURES = {"property_value": types.boolean(_state, _state, types.int64),
                       "after_value": types.boolean(_state, types.int64, _state, types.int64,
                                                    types.int64)}
_as_property = _function_maker(PROPERTY_SIGNATURES["property_value"])
_as_after = _function_maker(PROPERTY_SIGNATURES["after_value"])


@njit(cache=True)
def property_value(table, s, pre, k):
    """The task's property_value kernel through a table from ``property_table``."""
    return _as_property(table[0], table[1])(s, pre, k)


@njit(cache=True)
def after_value(table, pre, a, s, o, k):
    """The task's after_value kernel through a table from ``property_table``."""
    return _as_after(table[2], table[3])(pre, a, s, o, k)


class KernelSignatureError(TypeError):
    """A task's kernel compiled to a signature the passes cannot call."""


def kernel_table(kernels) -> np.ndarray:
    """The int64 address table of a compiled kernels module (each kernel compiled for
    the passes' signature on first use, and cached with the task)."""
    return _table(kernels, SIGNATURES)


def property_table(kernels) -> np.ndarray:
    """The address table of the task's property kernels (for `ipu test`)."""
    return _table(kernels, PROPERTY_SIGNATURES)


def _table(kernels, signatures: dict) -> np.ndarray:
    table = []
    for name, expected in signatures.items():
        dispatcher = getattr(kernels, name)
        try:
            # compiles for `expected` if needed; refuses an existing compilation whose
            # return value is represented otherwise (a literal True is a boolean)
            dispatcher.get_compile_result(expected)
        except NumbaError as exc:
            raise KernelSignatureError(
                f"kernel {name} cannot be called by the planning passes as {expected}: "
                f"{str(exc).splitlines()[0]}") from None
        table += [_get_jit_address(dispatcher, expected),
                  _get_wrapper_address(dispatcher, expected)]
    return np.array(table, np.int64)
