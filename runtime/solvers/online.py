"""The online planner as a solver: nothing is planned ahead but the first step; the
policy file records the search's settings, and every step of a trial or a simulated
episode searches again from the tracked belief (runtime/online.py)."""

from __future__ import annotations

import numpy as np

from ..graph import PolicyGraph
from ..online import OnlineSettings
from ..pgi import SettingsError
from .base import Budget, Offer, Solution, Solver, SolverRefused, ignored_constraints


class OnlineSolver(Solver):
    name = "online"
    summary = ("an anytime belief-tree search from the current belief at every step "
               "(PO-UCT over the task's compiled kernels), for tasks of any size")
    settings_type = OnlineSettings
    progress_kind = "none"
    kind = "online"

    def offer(self, model) -> Offer:
        if model.task.constraints:
            return Offer(False, "the online search plans for reward alone", applies=False)
        if float(model.discount) >= 1 and model.horizon is None:
            return Offer(False, "a trial may never end and the discount is 1",
                         applies=False)
        if not model.n_uniforms:
            # deterministic tasks past the exact search: PGI's graph (docs/planning.md)
            return Offer(False, "the task is deterministic", applies=False)
        return Offer(True, "no offline solver takes the task: the online search plans "
                     "every step from the current belief")

    def solve(self, model, settings: OnlineSettings, budget: Budget, progress=None
              ) -> Solution:
        from ..online import OnlinePlanner
        from ..particles import initial_particles
        try:
            planner = OnlinePlanner(model, settings)
        except SettingsError as exc:
            raise SolverRefused(str(exc), exc.hint or "see ipu plan --help") from None
        S, W = initial_particles(model, settings.particles, settings.seed)
        first = planner.search(S, W, 0, settings.seed)
        graph = PolicyGraph(np.full((1, 1), first.action, np.int32),
                            np.zeros((1, 1, model.n_obs), np.int32), np.zeros((1, 1)),
                            np.ones((1, 1)))
        budget_text = (f"{settings.trials_per_step:,} simulations" if settings.trials_per_step
                       else f"{settings.time_per_step:g} s")
        notes = [f"online: a search of {budget_text} at every step from the tracked "
                 f"belief; the first step's search ran {first.trials:,} simulations "
                 f"({first.seconds:.2f} s), its value estimate is the root's mean return"]
        if model.task.constraints:
            notes.append(ignored_constraints(model, "the online search"))
        return Solution(graph, first.value, first.trials, False, notes,
                        value_method="search estimate",
                        stop_words=("searched", "searched"), steps_name="simulations")
