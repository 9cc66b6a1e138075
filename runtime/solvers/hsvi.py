"""Heuristic search value iteration over the task's flat model, with both bounds: the
optimum within a certified gap for stochastic tasks of up to 10^6 states."""

from __future__ import annotations

from dataclasses import dataclass

from .base import Budget, Offer, Solution, Solver, SolverRefused, ignored_constraints

# auto plans a stochastic task with HSVI when `ipu check` bounds its state space by this
# many states: 10^4.7 when the reference interpreter must enumerate them (about a
# millisecond a state), 10^6 when the compiled kernels can, as they can when the effects
# draw no random numbers (RockSample(11,11): 10^5.7, 270,336 flat states in 4 s)
AUTO_LOG10_STATES = 4.7
AUTO_COMPILED_LOG10_STATES = 6.0


@dataclass
class HSVISettings:
    seed: int = 0
    particles: int = 1000        # the prior's particles that measure each node's reach


class HSVISolver(Solver):
    name = "hsvi"
    summary = ("heuristic search value iteration over the flat model, with the optimum's "
               "upper bound (stochastic tasks of up to 1,000,000 states, 100,000 when "
               "their effects draw random numbers)")
    settings_type = HSVISettings
    progress_kind = "trials"

    def offer(self, model) -> Offer:
        from ipu.compiler.reference import effects_draw
        if not model.n_uniforms:
            return Offer(False, "the task is deterministic", applies=False)
        log10 = model.task.stats.get("state_space_log10", float("inf"))
        if not 0 < model.discount < 1:
            return Offer(False, f"the task's steps draw random numbers and its discount is "
                         f"{model.discount:g}: hsvi needs one below 1")
        limit = AUTO_LOG10_STATES if effects_draw(model.task) else AUTO_COMPILED_LOG10_STATES
        if log10 > limit:
            return Offer(False, "the task's steps draw random numbers and it has about "
                         f"10^{log10:.1f} states, too many for the flat model")
        return Offer(True, f"the task's steps draw random numbers and it has at most about "
                     f"10^{log10:.1f} states: point-based search over its flat model, "
                     "with the optimum's upper bound")

    def solve(self, model, settings: HSVISettings, budget: Budget, progress=None
              ) -> Solution:
        from ipu.compiler.errors import CheckError

        from ..hsvi import DEFAULT_TIME_LIMIT, MEMORY_BUDGET, gap_text, plan_hsvi
        if not 0 < model.discount < 1:
            raise SolverRefused(f"hsvi needs a discount below 1, not {model.discount:g}",
                                "plan with --solver pgi")
        limit = budget.time_limit
        if limit is None:
            limit = float("inf") if budget.trials else DEFAULT_TIME_LIMIT
        try:
            graph, result = plan_hsvi(model, limit, settings.seed, settings.particles,
                                      progress, max_trials=budget.trials or 100_000_000)
        except CheckError as exc:
            raise SolverRefused(f"hsvi needs the flat model: {exc.message}",
                                "plan with --solver pgi",
                                f"the flat model is too big: {exc.message}") from None
        notes = [f"HSVI bounds after {result.trials:,} trials: {gap_text(result)}; the "
                 f"policy is worth the lower bound exactly ({graph.width:,} nodes)"]
        if result.timed_out:
            notes.append(f"stopped at the time limit ({limit:g} s) before the gap closed")
        elif result.out_of_memory:
            notes.append(f"stopped at the memory budget of the bounds "
                         f"({MEMORY_BUDGET / 2**30:g} GiB) before the gap closed")
        elif not result.converged:
            notes.append(f"stopped after the {budget.trials:,} trials --trials allows, "
                         "before the gap closed")
        if model.task.constraints:
            notes.append(ignored_constraints(model, "hsvi"))
        return Solution(graph, result.lower, result.trials, result.converged, notes,
                        steps_name="trials")
