"""The fixed numba source of every kernel module: helpers and task-independent kernels.

This file is not imported by the compiler: ``codegen_prelude`` reads it as text and
copies its functions into the generated module (``kernels.py``), the helpers decorated
with ``@inner`` only when the task's code calls them, the kernels decorated with ``@jit``
always. Each function is copied with the comment lines right above it, and every call
``fault(f, fid)`` is spelled out in place (see ``codegen_prelude.inline_faults``).

It is kept a real module so that editors, linters and tests see these functions as
code: the names the generated module defines before this text have stand-ins below.
"""

import math

import numpy as np
from numba import njit

# ---------------------------------------------------------------- stand-ins (never copied)

# The generated module's decorators: `jit` for kernels (cached there), `inner` for
# pieces that only kernels call.
jit = njit(error_model="numpy")
inner = njit(error_model="numpy")

# The generated module's state layout and tables; these values only let the file import.
N_SLOTS, T, Q, ST, QUESTIONS = 0, 0, 1, 2, 0
FAULT = ST
LO = np.zeros(1, np.int64)
HI = np.zeros(1, np.int64)


@njit(error_model="numpy")
def fault(f, fid):
    """Record fault `fid` in the fault register `f` unless an earlier one is there."""
    if f[FAULT] >= 0:
        f[FAULT] = -1 - fid


@njit(error_model="numpy")
def step(s, a, out, u):
    """The generated module's step kernel."""
    return 0, 0.0, np.int64(0)


@njit(error_model="numpy")
def starts(s):
    """The generated module's start-condition kernel."""
    return True


# ---------------------------------------------------------------- helpers


@inner
def put(s, slot, v, f, fid):
    """Write v unless it lies outside the slot's domain (then: fault, no write)."""
    if v < LO[slot] or v > HI[slot]:
        fault(f, fid)
    else:
        s[slot] = v


@inner
def checked_prob(p, f, fid):
    """p when it is a probability; else a fault (and 0.0 in its place)."""
    if not (0.0 <= p <= 1.0):
        fault(f, fid)
        return 0.0
    return p


@inner
def div(a, b, f, fid):
    """a / b; where Python raises on b == 0, record a fault (any value will do then)."""
    if b == 0:
        fault(f, fid)
        return a / (b + 1)
    return a / b


@inner
def floordiv(a, b, f, fid):
    """a // b with Python's rounding towards minus infinity (numba's too)."""
    if b == 0:
        fault(f, fid)
        return a // (b + 1)
    return a // b


@inner
def mod(a, b, f, fid):
    """a % b with the sign of b, as in Python."""
    if b == 0:
        fault(f, fid)
        return a % (b + 1)
    return a % b


@inner
def ipow(a, k):
    """a ** k for an int a and a constant int k >= 0, exactly (in int64)."""
    r = 1
    for _ in range(k):
        r *= a
    return r


@inner
def fpow(a, b, f, fid):
    """a ** b in floats; Python raises for 0 ** negative and on overflow, and has no
    real value for a negative base with a fractional exponent: those are faults."""
    x = float(a)
    y = float(b)
    if x == 0.0 and y < 0.0:
        fault(f, fid)
        return 0.0
    if x < 0.0 and math.isfinite(y) and y != math.floor(y):
        fault(f, fid)
        return 0.0
    r = x ** y
    if math.isinf(r) and math.isfinite(x) and math.isfinite(y):
        fault(f, fid)
    return r


@inner
def sqrt_(x, f, fid):
    if x < 0:
        fault(f, fid)
        return 0.0
    return math.sqrt(x)


@inner
def log_(x, f, fid):
    if x <= 0:
        fault(f, fid)
        return 0.0
    return math.log(x)


@inner
def exp_(x, f, fid):
    """math.exp; Python raises OverflowError where the result is infinite."""
    r = math.exp(x)
    if math.isinf(r) and not math.isinf(x):
        fault(f, fid)
    return r


@inner
def floor_(x, f, fid):
    """int(math.floor(x)); infinities, NaN and values beyond int64 are faults."""
    if not (-9.2e18 < x < 9.2e18):
        fault(f, fid)
        return 0
    return np.int64(math.floor(x))


@inner
def ceil_(x, f, fid):
    if not (-9.2e18 < x < 9.2e18):
        fault(f, fid)
        return 0
    return np.int64(math.ceil(x))


@inner
def round_(x, f, fid):
    """Half up: floor(x + 0.5), the same in every back end."""
    y = x + 0.5
    if not (-9.2e18 < y < 9.2e18):
        fault(f, fid)
        return 0
    return np.int64(math.floor(y))


@inner
def int_(x, f, fid):
    """int(x): truncation towards zero."""
    if not (-9.2e18 < x < 9.2e18):
        fault(f, fid)
        return 0
    return np.int64(math.trunc(x))


@inner
def index(values, i, f, fid):
    if i < 0 or i >= values.shape[0]:
        fault(f, fid)
        return values[0]
    return values[i]


@inner
def vindex(v, lo, n, f, fid):
    """The index of observed value v in the channel's values lo..lo+n-1."""
    i = v - lo
    if i < 0 or i >= n:
        fault(f, fid)
        return 0
    return i


@inner
def min2(a, b):
    return b if b < a else a


@inner
def max2(a, b):
    return b if b > a else a


@inner
def pick_uniform(n, x):
    """interpret.pick over n values of probability 1/n each."""
    p = 1.0 / n
    acc = 0.0
    for i in range(n):
        acc += p
        if x < acc:
            return i
    return n - 1


@inner
def pick_noisy(true, n, accuracy, x):
    """interpret.pick over interpret.noisy(true, n, accuracy)."""
    if n == 1:
        return 0
    wrong = (1.0 - accuracy) / (n - 1)
    acc = 0.0
    for i in range(n):
        acc += accuracy if i == true else wrong
        if x < acc:
            return i
    return n - 1


@inner
def lik_noisy(true, n, accuracy, i):
    """interpret.noisy(true, n, accuracy)[i]."""
    if n == 1:
        return 1.0
    if i == true:
        return accuracy
    return (1.0 - accuracy) / (n - 1)


# ---------------------------------------------------------------- kernels


# sample_initial(out, u, prior_values, prior_cum, prior_len): one particle of the initial
# belief, one uniform number per slot, picked as interpret.pick does. The prior tables
# are arguments so that knowledge kept across trials can replace PRIOR_*.
@jit
def sample_initial(out, u, prior_values, prior_cum, prior_len):
    for slot in range(N_SLOTS):
        x = u[slot]
        n = prior_len[slot]
        j = n - 1                  # the last value takes the rounding slack
        for k in range(n):
            if x < prior_cum[slot, k]:
                j = k
                break
        out[slot] = prior_values[slot, j]
    out[T] = 0
    out[Q] = QUESTIONS
    out[ST] = 0


# Batch kernels: loops over particles, for planners and the Python helpers.
@jit
def step_many(states, a, out, u, obs, rew, status):
    for i in range(states.shape[0]):
        obs[i], rew[i], status[i] = step(states[i], a, out[i], u[i])


@jit
def step_each(states, actions, out, u, obs, rew, status):
    for i in range(states.shape[0]):
        obs[i], rew[i], status[i] = step(states[i], actions[i], out[i], u[i])


@jit
def sample_many(out, u, prior_values, prior_cum, prior_len):
    for i in range(out.shape[0]):
        sample_initial(out[i], u[i], prior_values, prior_cum, prior_len)


@jit
def starts_many(states, ok):
    for i in range(states.shape[0]):
        ok[i] = starts(states[i])
