"""The solvers, by name, and ``auto``, which asks them in order.

    from ipu.runtime.solvers import Budget, solver
    hsvi = solver("hsvi")
    solution = hsvi.solve(model, hsvi.settings({"seed": 0}), Budget(time_limit=30))

Adding a solver is one module with a :class:`Solver` subclass and one line in
``REGISTRY`` (and, if ``auto`` should consider it, a place in ``AUTO_ORDER``).
"""

from __future__ import annotations

import contextlib

from .base import Budget, Offer, Solution, Solver, SolverRefused
from .baselines import GreedyBaseline, RandomBaseline
from .constrained_exact import ConstrainedExactSolver
from .exact import ExactSolver
from .hsvi import HSVISolver
from .online import OnlineSolver
from .pgi import CPGISolver, PGISolver

REGISTRY: dict[str, Solver] = {s.name: s for s in (
    PGISolver(), CPGISolver(), ConstrainedExactSolver(), ExactSolver(), HSVISolver(),
    OnlineSolver(), RandomBaseline(), GreedyBaseline())}

# What auto asks, in order; the first that takes the task and solves it within its
# limits plans it. PGI takes any task, so the search always ends.
AUTO_ORDER = ("cexact", "cpgi", "exact", "hsvi", "online", "pgi")

__all__ = ["AUTO_ORDER", "REGISTRY", "Budget", "Offer", "Solution", "Solver",
           "SolverRefused", "names", "solve_auto", "solver"]


def names() -> tuple[str, ...]:
    return tuple(REGISTRY)


def solver(name: str) -> Solver:
    """The registered solver called ``name``; KeyError naming the known ones."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise KeyError(f"no solver '{name}'; known: {', '.join(REGISTRY)}") from None


def solve_auto(model, options: dict, budget: Budget, progress_for=None):
    """(solver, settings, solution, reason): the first solver of AUTO_ORDER that offers
    to take ``model`` and solves it. ``reason`` is why it was chosen: its own offer when
    it is the first that applies, else why the one before it declined or stopped.
    ``progress_for(solver)`` is a context manager yielding that solver's progress
    callback (or None)."""
    progress_for = progress_for or (lambda s: contextlib.nullcontext())
    reason = None
    for name in AUTO_ORDER:
        candidate = REGISTRY[name]
        offer = candidate.offer(model)
        if not offer.takes:
            reason = offer.reason if offer.applies else reason
            continue
        settings = candidate.auto_settings(candidate.settings(options))
        try:
            with progress_for(candidate) as progress:
                solution = candidate.solve(model, settings, budget, progress)
        except SolverRefused as exc:
            if name == AUTO_ORDER[-1]:
                raise
            reason = exc.fallback
            continue
        return candidate, settings, solution, reason or offer.reason
    raise AssertionError("the last solver of AUTO_ORDER takes every task")
