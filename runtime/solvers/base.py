"""What every solver is: one object with a name, a settings type, a check of whether
it can take a task, and one verb, ``solve(model, settings, budget, progress)``.

In the manner of POMDPs.jl's ``solve(solver, problem)``: a front end names a solver (or
asks ``auto``, which asks the registered solvers in order), builds its settings from
whatever options it has, and gets a :class:`Solution` back. Nothing here knows the
command line.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

from ..graph import PolicyGraph


@dataclass(frozen=True)
class Budget:
    """How much a solve may spend. ``time_limit`` in seconds (None: the solver's own
    default, or none); ``trials`` caps the search's trials instead of its time, so the
    same budget gives the same plan on any machine."""

    time_limit: float | None = None
    trials: int | None = None


class SolverRefused(Exception):
    """A task or setting this solver cannot serve: ``message``, ``hint``, and
    ``fallback``, the reason ``auto`` gives when it moves on to the next solver."""

    def __init__(self, message: str, hint: str | None = None, fallback: str | None = None):
        super().__init__(message, hint)
        self.message, self.hint = message, hint
        self.fallback = fallback or message


@dataclass
class Solution:
    """A solver's answer: the policy graph in the model's own symbols and what the solver
    knows of its worth. ``estimate`` is the honest value (runtime.evaluation.PlanValue)
    where the solver's own figure is a fitted one; ``value_method`` says how ``value``
    was found when there is no estimate ("exact", or None)."""

    graph: PolicyGraph
    value: float
    iterations: int
    converged: bool
    notes: list[str] = field(default_factory=list)
    constraint_value: float | None = None
    estimate: Any = None
    value_method: str | None = None
    steps_name: str = "iterations"          # what ``iterations`` counts, for people
    # how to say whether the search converged (True) or not (False), for people: a
    # local search like PGI stops improving, which is not the optimum
    stop_words: tuple[str, str] = ("converged", "not converged")


@dataclass(frozen=True)
class Offer:
    """Whether a solver takes a task under ``auto``: ``takes``, and ``reason``, which
    says why it was chosen or why not. ``applies`` is False where the solver is simply
    not for this kind of task, so its refusal is not worth repeating."""

    takes: bool
    reason: str
    applies: bool = True


Progress = Callable[..., None]


class Solver:
    """The interface. A subclass sets ``name``, ``summary`` and ``settings_type`` (a
    dataclass whose field names are the options a front end fills in) and implements
    ``solve``; ``offer`` is what ``auto`` asks."""

    name: ClassVar[str]
    summary: ClassVar[str]                   # one line for --help and the docs
    settings_type: ClassVar[type]
    progress_kind: ClassVar[str] = "iterations"     # "iterations" | "trials" | "none"
    # what its policy file holds: "graph" (a policy graph to follow), "baseline" (a rule
    # ipu simulate applies at every step) or "online" (a search at every step)
    kind: ClassVar[str] = "graph"

    def settings(self, options: dict) -> Any:
        """This solver's settings from a front end's options: the fields of
        ``settings_type`` that ``options`` names, the defaults for the rest."""
        names = {f.name for f in dataclasses.fields(self.settings_type)}
        return self.settings_type(**{k: v for k, v in options.items() if k in names})

    def offer(self, model) -> Offer:
        """What ``auto`` should make of this solver for ``model``."""
        return Offer(False, f"{self.name} is not chosen automatically", applies=False)

    def auto_settings(self, settings) -> Any:
        """The settings ``auto`` solves with (a solver may cap itself so that auto can
        move on)."""
        return settings

    def solve(self, model, settings, budget: Budget, progress: Progress | None = None
              ) -> Solution:
        raise NotImplementedError


def require_a_legal_start(model, settings) -> None:
    """SolverRefused when no action is legal at the start (``settings``: PGI's, whose
    particles and seed sample it): there is nothing to plan, whichever the solver."""
    from ..pgi import SettingsError, require_a_legal_action
    try:
        require_a_legal_action(model, settings)
    except SettingsError as exc:
        raise SolverRefused(str(exc), exc.hint) from None


def ignored_constraints(model, solver: str) -> str:
    """The note of a solver that plans for reward alone on a task with constraints."""
    n = len(model.task.constraints)
    return (f"the task has {n} constraint{'s' * (n != 1)} and {solver} plans for reward "
            "alone, so they were ignored; plan with --solver cpgi to keep them")
