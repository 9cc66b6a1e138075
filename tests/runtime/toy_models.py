"""Hand-written models with known answers, for testing planners apart from the compiler."""

from types import SimpleNamespace

import numpy as np
from numba import njit


@njit(cache=True)
def _tiger_step(s, a, out, u):
    out[:] = s
    out[1] = s[1] + 1
    if a == 0:
        heard = s[0] if u[0] < 0.85 else 1 - s[0]
        return heard, -1.0, 0
    reward = -100.0 if a - 1 == s[0] else 10.0
    out[0] = 0 if u[0] < 0.5 else 1
    return (0 if u[1] < 0.5 else 1), reward, 0


@njit(cache=True)
def _always(s, a):
    return True


@njit(cache=True)
def _no_constraint(s, t):
    return True


def tiger():
    """The classic Tiger POMDP (gamma 0.95): state [tiger side, t, questions, status]."""
    def sample_initial(n, seed):
        rng = np.random.default_rng(seed)
        s = np.zeros((n, 4), np.int32)
        s[:, 0] = rng.integers(0, 2, n)
        return s
    kernels = SimpleNamespace(step=_tiger_step, legal=_always, constraint=_no_constraint)
    return SimpleNamespace(kernels=kernels, n_actions=3, n_obs=2, n_uniforms=2,
                           discount=0.95, horizon=None, has_goal=False, state_size=4,
                           sample_initial=sample_initial,
                           action_names=["listen", "open-left", "open-right"],
                           obs_names=["hear-left", "hear-right"])
