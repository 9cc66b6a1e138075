"""Consistency checks of a Model: what every task must satisfy before anyone plans on it.

>>> problems = check_model(model)           # doctest: +SKIP
>>> assert not problems, "\\n".join(problems) # doctest: +SKIP

In the spirit of POMDPs.jl's checkers: priors are distributions, initial states lie in
their domains and offer a legal action, and on sampled transitions the next state stays
in its domains, observations are symbols of the alphabet, rewards are finite, no model
fault happens, and the observation likelihoods of every symbol sum to 1 with the
observed symbol possible. Works on any object with the Model interface
(docs/internals.md); checks needing the task IR or obs_likelihood are skipped without.
"""

from __future__ import annotations

import math

import numpy as np

RUNNING = 0
TOLERANCE = 1e-9


def check_model(model, transitions: int = 300, particles: int = 32, seed: int = 0,
                max_problems: int = 20) -> list[str]:
    """A list of problems (empty when the model is consistent)."""
    problems: list[str] = []
    problems += _check_priors(model)
    states = model.sample_initial(particles, seed)
    problems += _check_initial(model, states)
    if not problems:
        problems += _check_transitions(model, states, transitions, seed, max_problems)
    return problems[:max_problems]


def _domains(model):
    """(lo, hi) per object slot, or None when the model has no task IR."""
    task = getattr(model, "task", None)
    if task is None:
        return None
    return [task.objects[o].domains[p] for o, p in model.layout.slots]


def _check_priors(model) -> list[str]:
    values, cum, length = model.prior_tables()
    names, doms, out = model.layout.names, _domains(model), []
    for slot in range(len(model.layout.slots)):
        n = int(length[slot])
        if n < 1:
            out.append(f"{names[slot]}: the prior has no value")
            continue
        probs = np.diff(np.concatenate([[0.0], cum[slot, :n]]))
        if abs(cum[slot, n - 1] - 1.0) > 1e-6 or (probs < -TOLERANCE).any():
            out.append(f"{names[slot]}: the prior is not a distribution "
                       f"(cumulative {cum[slot, :n].tolist()})")
        if doms is not None:
            lo, hi = doms[slot]
            bad = [int(v) for v in values[slot, :n] if not lo <= v <= hi]
            if bad:
                out.append(f"{names[slot]}: prior values {bad} outside {lo}..{hi}")
    return out


def _check_initial(model, states) -> list[str]:
    out, lay = [], model.layout
    for s in states:
        out += _state_problems(model, s, "an initial state")
        if s[lay.status] != RUNNING or s[lay.t] != 0:
            out.append(f"an initial state is not running at t = 0: {model.describe_state(s)}")
        if not any(model.kernels.legal(s, a) for a in range(model.n_actions)):
            out.append(f"no action is legal in the initial state {model.describe_state(s)}")
        if out:
            break
    return out


def _state_problems(model, s, what) -> list[str]:
    doms = _domains(model)
    if doms is None:
        return []
    return [f"{what} has {model.layout.names[i]} = {int(s[i])}, outside {lo}..{hi}"
            for i, (lo, hi) in enumerate(doms) if not lo <= s[i] <= hi]


def _check_transitions(model, states, transitions, seed, max_problems) -> list[str]:
    """Random legal walks from the initial states; every step is checked."""
    rng = np.random.Generator(np.random.PCG64(seed + 1))
    k, out, done = model.kernels, [], 0
    likelihood = getattr(k, "obs_likelihood", None)
    i, s = 0, states[0].copy()
    while done < transitions and len(out) < max_problems:
        legal = [a for a in range(model.n_actions) if k.legal(s, a)]
        if not legal:
            i, s = i + 1, states[(i + 1) % len(states)].copy()
            continue
        a = int(rng.choice(legal))
        nxt = np.zeros_like(s)
        obs, reward, status = k.step(s, a, nxt, rng.random(model.n_uniforms))
        done += 1
        where = f"{model.describe_action(a)} in {model.describe_state(s)}"
        if status < 0:
            out.append(f"{where}: model fault: {model.fault_message(status)}")
        else:
            out += _step_problems(model, where, nxt, obs, reward, status)
            if likelihood is not None and not out:
                out += _likelihood_problems(model, likelihood, where, s, a, nxt, obs)
        if status == RUNNING:
            s = nxt
        else:
            i, s = i + 1, states[(i + 1) % len(states)].copy()
    return out


def _step_problems(model, where, nxt, obs, reward, status) -> list[str]:
    out = _state_problems(model, nxt, f"after {where}, the next state")
    if not 0 <= obs < model.n_obs:
        out.append(f"{where}: observation {obs} is not a symbol (0..{model.n_obs - 1})")
    if not math.isfinite(reward):
        out.append(f"{where}: the reward is {reward}")
    if status not in (0, 1, 2, 3):
        out.append(f"{where}: status {status} is not running, goal, risk or horizon")
    return out


def _likelihood_problems(model, likelihood, where, s, a, nxt, obs) -> list[str]:
    probs = np.array([likelihood(s, a, nxt, o) for o in range(model.n_obs)])
    if (probs < 0).any():
        o = int(np.flatnonzero(probs < 0)[0])
        return [f"{where}: P(o={o}) is {probs[o]} (a fault: {model.fault_message(probs[o])})"]
    out = []
    if abs(probs.sum() - 1.0) > 1e-6:
        out.append(f"{where}: observation probabilities sum to {probs.sum()!r}, not 1")
    if probs[obs] <= 0:
        out.append(f"{where}: the observed symbol {model.describe_obs(obs)} has probability 0")
    return out


__all__ = ["check_model"]
