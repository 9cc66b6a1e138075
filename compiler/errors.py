"""Errors of the semantic checks, one class per kind so tests can assert on them."""

from ipu.dsl.errors import TaskError, TaskErrors, TaskWarning


class CheckError(TaskError):
    """A task file that parses but does not make sense."""


class UnknownNameError(CheckError):
    pass


class TypeMismatchError(CheckError):
    pass


class DomainError(CheckError):
    pass


class ArityError(CheckError):
    pass


class DerivedRecursionError(CheckError):
    pass


class ParameterError(CheckError):
    pass


class PriorError(CheckError):
    pass


class GroundingError(CheckError):
    pass


class ConstraintError(CheckError):
    pass


class EffectError(CheckError):
    pass


class CascadeError(CheckError):
    """A use of a declaration that already failed; the failure itself is reported."""


class CheckWarning(TaskWarning):
    pass


def _identity(err: TaskError) -> tuple:
    return type(err), err.message, err.span


class Diagnostics:
    """Collects a pass's errors so a person sees all of them in one run."""

    def __init__(self):
        self.errors: list[TaskError] = []
        self.warnings: list[TaskWarning] = []
        self._seen: set = set()

    def error(self, err: TaskError) -> None:
        # A derived expression used in several places fails once per use; say it once.
        if isinstance(err, CascadeError) or _identity(err) in self._seen:
            return
        self._seen.add(_identity(err))
        self.errors.append(err)

    def warn(self, message: str, span=None, hint=None) -> None:
        self.warnings.append(CheckWarning(message, span, hint))

    def raise_if_any(self) -> None:
        if len(self.errors) == 1:
            raise self.errors[0]
        if self.errors:
            raise TaskErrors(self.errors)
