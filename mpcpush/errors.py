"""One family of exceptions: every error mpcpush raises derives from :class:`MpcpushError`."""

from __future__ import annotations

from typing import Any


class MpcpushError(Exception):
    """Base class of every error raised by mpcpush."""


class ScenarioError(MpcpushError, ValueError):
    """An input (scenario field, option, argument) is invalid.

    Attributes:
        field: dotted name of the bad field, e.g. ``"timing.single_support"``.
        value: the value that was given.
    """

    def __init__(self, field: str, value: Any, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field}={value!r}: {reason}")


class PlannerNotFound(MpcpushError, KeyError):
    """An unknown planner name, or a planner whose optional dependency is missing."""

    def __init__(self, name: str, known: list[str], hint: str = "") -> None:
        self.name = name
        self.known = known
        msg = f"unknown planner {name!r}; known planners: {', '.join(known)}"
        if hint:
            msg = f"planner {name!r} is not available: {hint}"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class SolverError(MpcpushError, RuntimeError):
    """A solve failed: singular or ill-conditioned system, infeasible or failed QP.

    Attributes:
        solver: name of the planner or QP solver that failed.
        problem: the data of the failed solve (matrices, vectors), for inspection.
    """

    def __init__(self, solver: str, reason: str, problem: Any = None) -> None:
        self.solver = solver
        self.reason = reason
        self.problem = problem
        super().__init__(f"{solver}: {reason}")


class ModelError(MpcpushError, ValueError):
    """An invalid robot or scene model, or a request the model cannot serve (a missing frame,
    body, sensor or joint); the message names the bad value."""


class ControlError(MpcpushError, ValueError):
    """A controller or whole-body component got an invalid parameter or reference; the message
    names the bad value and its unit."""


class ChannelError(MpcpushError, KeyError):
    """A log channel that is not logged, or not described in ``mpcpush.jobs.log.CHANNELS``."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])
