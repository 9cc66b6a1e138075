"""Baselines: the thesis' random useful-action policy."""

from __future__ import annotations

from .planner import planner_for
from .simulate import oracle_mask, summarize


def simulate_random(model, episodes: int, seed: int, max_steps: int = 100_000):
    """The random baseline runs until a terminal state (the thesis let it run on), or
    until the task's horizon when it has one."""
    S0 = model.sample_initial(episodes, seed + 7919)
    out = planner_for(model).random_episodes(S0, model.n_actions, oracle_mask(model),
                                             float(model.discount), seed + 104729,
                                             model.n_uniforms, max_steps)
    return summarize(*out, has_goal=bool(getattr(model, "has_goal", True)))
