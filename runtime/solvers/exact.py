"""The exact optimum: memoised search over the sets of hidden values consistent with
what was seen (deterministic tasks), or the layered search over enumerated outcomes
(stochastic tasks with a horizon)."""

from __future__ import annotations

from dataclasses import dataclass

from .base import Budget, Offer, Solution, Solver, SolverRefused, ignored_constraints

# auto tries the exact search up to this many beliefs before it moves on. With branch
# and bound box stacking's 10 boxes need 30,786 (a few seconds; PGI's plan is 28% worse
# after about 100 s), each box multiplying them by about 2.3, so this leaves room for
# three boxes more; a belief costs 0.1-0.3 ms on a 2-core machine, so a task that
# passes the limit is given up after one to three minutes, not after the ten that the
# earlier limit of 3,000,000 (sized for the search without a bound) took.
AUTO_EXACT_BELIEFS = 500_000
# ... and a stochastic task with a horizon for this many seconds (its outcomes are
# enumerated in Python: a task of 100,000 beliefs takes about a minute)
AUTO_EXACT_SECONDS = 30.0


@dataclass
class ExactSettings:
    max_beliefs: int | None = None          # None: the search's own size limit
    time_limit: float | None = None         # seconds (the stochastic search only)


class ExactSolver(Solver):
    name = "exact"
    summary = ("the exact optimum for small tasks (deterministic ones, or stochastic ones "
               "with a horizon)")
    settings_type = ExactSettings
    progress_kind = "none"

    def offer(self, model) -> Offer:
        if model.task.constraints:
            return Offer(False, "the exact solver plans for reward alone", applies=False)
        if model.n_uniforms and model.horizon is None:
            return Offer(False, "the task's steps draw random numbers", applies=False)
        if model.n_uniforms:
            return Offer(True, f"the task has a horizon of {model.horizon}: the optimum, "
                         f"when the search over its outcomes ends within "
                         f"{AUTO_EXACT_SECONDS:g} s")
        return Offer(True, "the task is deterministic given its hidden values: the "
                     f"optimum, when the search needs at most {AUTO_EXACT_BELIEFS:,} beliefs")

    def auto_settings(self, settings: ExactSettings) -> ExactSettings:
        return ExactSettings(AUTO_EXACT_BELIEFS, AUTO_EXACT_SECONDS)

    def solve(self, model, settings: ExactSettings, budget: Budget, progress=None
              ) -> Solution:
        from ..exact import ExactRefused, exact_graph, solve_exact
        try:
            result = solve_exact(model, settings.max_beliefs, settings.time_limit)
            graph = exact_graph(result, model)
        except ExactRefused as exc:
            raise SolverRefused(str(exc), exc.hint,
                                f"the exact search stopped: {exc}") from None
        notes = [f"the exact optimum over {result.beliefs:,} beliefs"]
        if model.task.constraints:
            notes.append(ignored_constraints(model, "the exact solver"))
        return Solution(graph, result.value, 1, True, notes, value_method="exact")
