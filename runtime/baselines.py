"""Baselines: the thesis' random useful-action policy and a greedy one-step policy."""

from __future__ import annotations

import numpy as np

from . import passes
from .execute import ModelWorld
from .bound_passes import passes_for
from .simulate import SIMULATION_STEPS, oracle_mask, summarize
from .tracking import ParticleBelief


def simulate_random(model, episodes: int, seed: int, max_steps: int = 100_000):
    """The random baseline runs until a terminal state (the thesis let it run on), or
    until the task's horizon when it has one."""
    S0 = model.sample_initial(episodes, seed + 7919)
    out = passes_for(model).random_episodes(S0, model.n_actions, oracle_mask(model),
                                             float(model.discount), seed + 104729,
                                             model.n_uniforms, max_steps)
    return summarize(model, *out)


def simulate_greedy(model, episodes: int, seed: int, particles: int = 300,
                    max_steps: int | None = None):
    """Greedy one-step: track the belief with particles and take the action with the
    best expected immediate reward (ties broken at random); no questions, no graph.
    Where reward comes only at the end (box stacking) it acts at random until one
    action can finish the task, then takes it: the baseline that shows what planning
    ahead is worth."""
    p = passes_for(model)
    S0 = model.sample_initial(episodes, seed + 7919)
    limit = max_steps or model.horizon or SIMULATION_STEPS
    gamma, is_oracle = float(model.discount), oracle_mask(model)
    disc, steps = np.zeros(episodes), np.zeros(episodes, np.int64)
    final, kept = np.zeros(episodes, np.int64), np.ones(episodes, np.bool_)
    rng = np.random.default_rng([seed, 31])
    for e in range(episodes):
        belief = ParticleBelief(model, particles, seed + e)
        world = ModelWorld(model, S0[e], seed + 104729 + e)
        for k in range(limit):
            S, W = belief.particles()
            q = p.expected_rewards(S, W, model.n_actions, is_oracle, seed + e, k,
                                   model.n_uniforms)
            if not np.isfinite(q).any():
                final[e] = passes.STUCK
                break
            ties = np.flatnonzero(q >= q.max() - 1e-12)
            a = int(ties[rng.integers(len(ties))])
            obs, r, status = world.step(a)
            disc[e] += gamma ** k * r
            steps[e] += 1
            if not model.kernels.constraint(world.state, k + 1):
                kept[e] = False
            belief.update(a, obs)
            if status != passes.RUNNING:
                final[e] = status
                break
    return summarize(model, disc, steps, final, kept, np.zeros(episodes, np.int64))
