"""Counter-based random numbers for kernels: u(seed, a, b, c) in [0, 1).

A uniform number is a pure function of its coordinates (particle, depth, draw), so
candidates compared in one backward pass see the same random numbers (common random
numbers), and a run is reproducible from its seed whatever the thread schedule.
"""

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_SCALE = 1.0 / 9007199254740992.0      # 2**-53


@njit(cache=True, inline="always")
def splitmix(x):
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


@njit(cache=True, inline="always")
def uniform(seed, a, b, c):
    x = splitmix(np.uint64(seed) ^ splitmix(np.uint64(a)))
    x = splitmix(x ^ np.uint64(b))
    x = splitmix(x ^ np.uint64(c))
    return float(x >> np.uint64(11)) * _SCALE


@njit(cache=True)
def fill_uniforms(u, seed, a, b):
    for j in range(u.shape[0]):
        u[j] = uniform(seed, a, b, j)
