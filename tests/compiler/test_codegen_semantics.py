"""The arithmetic of generated code against Python's, operator by operator.

The helpers of the generated module (compiler/kernel_prelude.py, as
codegen_prelude.PRELUDE gives them) and numba's own `//`, `%` and
comparisons (used where a divisor is known not to be 0) must compute what
``evaluate.arithmetic`` and ``evaluate.builtin`` compute, faults included. The whole
chain is also checked end to end on tests/compiler/tasks/arithmetic.yaml (one of the
differential configurations).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from ipu.compiler.codegen_prelude import PRELUDE
from ipu.compiler.evaluate import EvalError, arithmetic, builtin
from ipu.compiler.interpret import noisy, pick

INT64 = st.integers(-(2 ** 62), 2 ** 62)
SMALL = st.integers(-50, 50)
FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)


@pytest.fixture(scope="module")
def h():
    """The prelude compiled with Python wrappers, so the tests can call it."""
    ns = {"np": np, "math": math, "FAULT": 0, "LO": np.array([-3]), "HI": np.array([3]),
          "inner": njit(error_model="numpy")}
    for text in PRELUDE.values():
        exec(text, ns)                      # our own fixed source text
    return type("Prelude", (), ns)


@njit(error_model="numpy")
def raw(a, b):
    return a // b, a % b, a / b, a < b, a == b


def python_or_fault(op, a, b):
    try:
        return arithmetic(op, a, b)
    except EvalError:
        return "fault"


def kernel_or_fault(fn, *args):
    f = np.zeros(1, np.int32)
    value = fn(*args, f, 7)
    return "fault" if f[0] == -8 else value


def same(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b and (not isinstance(a, float) or math.copysign(1, a) == math.copysign(1, b))


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.tuples(INT64, INT64), st.tuples(SMALL, SMALL)))
def test_integer_division_and_modulo(h, ab):
    a, b = ab
    for op, fn in (("//", h.floordiv), ("%", h.mod), ("/", h.div)):
        if op == "/" and max(abs(a), abs(b)) > 2 ** 53:
            continue            # Python divides big ints exactly; kernels in float64
        assert same(kernel_or_fault(fn, a, b), python_or_fault(op, a, b)), (op, a, b)
    if b != 0:                                      # the plain operators numba compiles
        q, r, _, lt, eq = raw(a, b)
        assert (q, r, lt, eq) == (a // b, a % b, a < b, a == b)


@settings(max_examples=400, deadline=None)
@given(FLOATS, FLOATS)
def test_float_division_and_modulo(h, a, b):
    for op, fn in (("//", h.floordiv), ("%", h.mod), ("/", h.div)):
        try:
            want = python_or_fault(op, a, b)
        except (OverflowError, ZeroDivisionError):
            continue                                 # Python raises outside EvalError
        assert same(kernel_or_fault(fn, a, b), want), (op, a, b)


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e6, 1e6), st.floats(-8, 8))
def test_powers(h, a, b):
    try:
        want = arithmetic("**", a, b)
        want = "fault" if isinstance(want, complex) else want
    except EvalError:
        want = "fault"
    assert same(kernel_or_fault(h.fpow, a, b), want), (a, b)


@given(SMALL, st.integers(0, 12))
def test_integer_powers(h, a, k):
    if abs(a ** k) < 2 ** 63:                        # kernels compute in int64
        assert h.ipow(a, k) == a ** k


@settings(max_examples=300, deadline=None)
@given(st.one_of(FLOATS, st.floats(-1e3, 1e3), st.sampled_from([0.5, -0.5, 1.5, -1.5, 2.5])))
def test_rounding(h, x):
    for name in ("floor", "ceil", "round", "int"):
        try:
            want = builtin(name, [x])
        except EvalError:
            want = "fault"
        except (OverflowError, ValueError):         # int() raises these in Python
            want = "fault"
        if not isinstance(want, str) and abs(want) >= 9.2e18:
            want = "fault"                          # beyond int64: a fault in kernels
        assert same(kernel_or_fault(getattr(h, name + "_"), x), want), (name, x)


@settings(max_examples=300, deadline=None)
@given(st.one_of(FLOATS, st.floats(-20, 800)))
def test_sqrt_log_exp(h, x):
    for name in ("sqrt", "log", "exp"):
        try:
            want = builtin(name, [x])
        except EvalError:
            want = "fault"
        assert same(kernel_or_fault(getattr(h, name + "_"), x), want), (name, x)


@given(FLOATS, FLOATS)
def test_min_max_keep_the_first_of_equals(h, a, b):
    assert same(h.min2(a, b), min(a, b)) and same(h.max2(a, b), max(a, b))


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 9), st.data())
def test_picks_follow_interpret_pick(h, n, data):
    true = data.draw(st.integers(0, n - 1))
    acc = data.draw(st.floats(0, 1))
    x = data.draw(st.one_of(st.floats(0, 1, exclude_max=True),
                            st.sampled_from([i / n for i in range(n)] + [acc])))
    assert h.pick_uniform(n, x) == pick([1.0 / n] * n, x)
    assert h.pick_noisy(true, n, acc, x) == pick(noisy(true, n, acc), x)
    for i in range(n):
        assert h.lik_noisy(true, n, acc, i) == noisy(true, n, acc)[i]


def test_put_checks_the_domain(h):
    s, f = np.zeros(1, np.int32), np.zeros(1, np.int32)
    h.put(s, 0, 3, f, 4)
    assert s[0] == 3 and f[0] == 0
    h.put(s, 0, 4, f, 4)
    assert s[0] == 3 and f[0] == -5
    h.put(s, 0, -9, f, 6)                            # the first fault is kept
    assert f[0] == -5


def test_index_and_value_index(h):
    values = np.array([10, 20, 30])
    assert kernel_or_fault(h.index, values, 2) == 30
    assert kernel_or_fault(h.index, values, 3) == "fault"
    assert kernel_or_fault(h.index, values, -1) == "fault"
    assert kernel_or_fault(h.vindex, 5, 3, 4) == 2
    assert kernel_or_fault(h.vindex, 7, 3, 4) == "fault"
