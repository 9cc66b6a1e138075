"""Typed errors of the arm (and of the world methods the arm drives).

Each carries a stable `.code` for callers that report rather than branch on the class, the
body it concerns (or None) and a human-readable message.
"""

from __future__ import annotations


class ArmError(Exception):
    """A command the arm cannot carry out; nothing was moved when it is raised."""

    code = "arm_error"

    def __init__(self, message: str, body: str | None = None, code: str | None = None):
        super().__init__(message)
        self.message = message
        self.body = body
        if code is not None:
            self.code = code

    def __str__(self) -> str:
        return self.message


class Unreachable(ArmError):
    """The target x (or x + width) lies outside the arm's reach."""

    code = "unreachable"


class Collision(ArmError):
    """The body cannot be lowered onto the target spot."""

    code = "collision"


class NotFound(ArmError):
    """No body has that name."""

    code = "not_found"


class NotMovable(ArmError):
    """The body is fixed (the foundation)."""

    code = "not_movable"


class NotHeld(ArmError):
    """A carrying motion was asked of a body the arm does not hold."""

    code = "not_held"
