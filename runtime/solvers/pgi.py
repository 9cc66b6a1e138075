"""Policy graph improvement (the thesis' planner) and its constrained variant, as
solvers: a graph of length x width nodes improved from particles of the prior."""

from __future__ import annotations

import dataclasses

from ..pgi import PGISettings, SettingsError, plan_pgi
from .base import Budget, Offer, Solution, Solver, SolverRefused, ignored_constraints


class PGISolver(Solver):
    name = "pgi"
    summary = "policy graph improvement, for reward (the thesis' planner)"
    settings_type = PGISettings

    def settings(self, options: dict) -> PGISettings:
        return dataclasses.replace(super().settings(options), objective="reward")

    def offer(self, model) -> Offer:
        # the last resort of auto: it plans any task, however large
        return Offer(True, "no other solver takes the task")

    def solve(self, model, settings: PGISettings, budget: Budget, progress=None) -> Solution:
        from ..evaluation import plan_value
        if budget.time_limit is not None and settings.time_limit is None:
            settings = dataclasses.replace(settings, time_limit=budget.time_limit)
        try:
            settings.validate()
        except SettingsError as exc:
            raise SolverRefused(str(exc), exc.hint or "see ipu plan --help") from None
        try:
            result = plan_pgi(model, settings, progress)
        except SettingsError as exc:              # a task these settings cannot plan
            raise SolverRefused(str(exc), exc.hint or "see ipu plan --help") from None
        notes = self.notes(model, settings, result)
        honest = plan_value(model, result, settings)
        if settings.objective == "reward" and not model.task.constraints:
            notes += _gap_notes(model, result, honest.value)
        return Solution(result.graph, honest.value, result.iterations, result.converged,
                        notes, self.constraint_value(result), honest,
                        stop_words=("stopped improving", "still improving"))

    def notes(self, model, settings, result) -> list[str]:
        notes = []
        if model.task.constraints:
            notes.append(ignored_constraints(model, "pgi"))
        return notes + _result_notes(settings, result)

    def constraint_value(self, result) -> float | None:
        return None


class CPGISolver(PGISolver):
    name = "cpgi"
    summary = "constrained policy graph improvement: constraints first, reward to break ties"

    def settings(self, options: dict) -> PGISettings:
        settings = Solver.settings(self, options)
        return settings if "objective" in options else dataclasses.replace(
            settings, objective="constraint")

    def offer(self, model) -> Offer:
        n = len(model.task.constraints)
        if not n:
            return Offer(False, "the task has no constraints", applies=False)
        return Offer(True, f"the task has {n} constraint{'s' * (n != 1)}, which only the "
                     "constrained planner keeps")

    def notes(self, model, settings, result) -> list[str]:
        return _result_notes(settings, result)

    def constraint_value(self, result) -> float | None:
        return result.constraint_value


def _result_notes(settings: PGISettings, result) -> list[str]:
    notes = []
    if result.fell_back:
        notes.append(f"no graph found keeps the constraints in any trial (after "
                     f"{result.restarts} fresh start{'s' * (result.restarts != 1)}); the "
                     "plan is the best by reward, and the constraints were not shown "
                     "impossible")
    elif result.restarts:
        notes.append(f"the first graph{'s' * (result.restarts != 1)} kept the constraints "
                     f"in no trial: {result.restarts} fresh start"
                     f"{'s' * (result.restarts != 1)} before one did")
    if result.evaluation == "exact":
        notes.append("node values computed exactly over the task's flat model")
    if result.timed_out:
        notes.append(f"stopped at the time limit ({settings.time_limit:g} s) after "
                     f"{result.iterations} iterations with the best graph so far")
    return notes


# A PGI plan's distance from the optimum is said where the optimum is cheap to know:
# the exact search of a deterministic task within this many beliefs, or HSVI's upper
# bound after this many trials where PGI valued its nodes over the flat model.
GAP_EXACT_BELIEFS = 20_000
GAP_HSVI_TRIALS = 300


def _gap_notes(model, result, value: float) -> list[str]:
    """How far below the optimum the plan is, when that is known cheaply; else none
    (PGI's search stopping is a local optimum, not the optimum)."""
    from ..exact import ExactRefused, solve_exact
    if not model.n_uniforms:
        try:
            optimum = solve_exact(model, GAP_EXACT_BELIEFS).value
        except ExactRefused:
            return []
        return [f"the exact optimum is {optimum:.4f}: this plan is "
                f"{_share(optimum - value, optimum)} below it"]
    if result.evaluation != "exact" or not 0 < model.discount < 1:
        return []
    from ipu.compiler.errors import CheckError

    from ..hsvi import plan_hsvi
    try:
        _, bounds = plan_hsvi(model, float("inf"), max_trials=GAP_HSVI_TRIALS)
    except CheckError:
        return []
    return [f"HSVI bounds the optimum by {bounds.upper:.4f}: this plan is at most "
            f"{_share(bounds.upper - value, bounds.upper)} below it"]


def _share(gap: float, of: float) -> str:
    gap = max(gap, 0.0)
    return f"{100 * gap / abs(of):.2f}%" if of else f"{gap:.4g}"
