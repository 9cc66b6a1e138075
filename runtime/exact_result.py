"""What the exact solvers give back, and the refusals they share."""

from __future__ import annotations

from dataclasses import dataclass, field


class NotDeterministic(ValueError):
    pass


class ExactRefused(ValueError):
    """A task the exact solver will not take; ``hint`` says what to do instead."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.hint = hint


class TooBig(ExactRefused, MemoryError):
    """Past a size limit (a MemoryError too, for callers that caught that before)."""


@dataclass
class ExactResult:
    value: float
    policy: dict = field(repr=False)         # belief key -> (action, {obs: child key})
    root: tuple = ()
    beliefs: int = 0
    values: dict = field(default_factory=dict, repr=False)    # belief key -> its value
    chances: dict = field(default_factory=dict, repr=False)   # belief key -> {obs: P(obs)}
