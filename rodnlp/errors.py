"""Exception and warning types, and the typed statuses they carry.

Every error a user can meet is one of these, so that a caller can catch
``rodnlp.RodnlpError`` and never has to know about CasADi or IPOPT internals.  What
failed is a :class:`Stage`, how a solver ended a :class:`SolverStatus`; both are string
enumerations (``err.stage == "verification"`` holds), so they print and compare as the
plain words the messages use.
"""

from __future__ import annotations

import inspect
import os
import warnings
from enum import Enum

__all__ = ["warn", "ContinuationWarning", "RodnlpError", "InputError", "SolveError", "Stage", "SolverStatus", "StrEnum",
           "AccuracyWarning", "StabilityWarning"]


class StrEnum(str, Enum):
    """A string enumeration that formats as its value (like ``enum.StrEnum`` of 3.11)."""

    __str__ = str.__str__
    __format__ = str.__format__


class Stage(StrEnum):
    """What failed in a :class:`SolveError`."""

    NEWTON = "newton"
    """The condensed Newton iteration (:mod:`rodnlp.numerics.newton`)."""
    ROOTFINDER = "rootfinder"
    """CasADi's Newton rootfinder."""
    IPOPT = "ipopt"
    """IPOPT, in a forward solve or in a design."""
    VERIFICATION = "verification"
    """A converged answer failed the checks (frame orthonormality)."""
    CONTINUATION = "continuation"
    """A continuation path: step halving exhausted, a fold, a corrector that diverged."""
    SWITCHING = "switching"
    """Switching onto a branch that leaves a branch point."""
    STABILITY = "stability"
    """The eigenvalue solve of the linearised dynamics."""
    REFERENCE = "solve_bvp"
    """The independent scipy reference solver (tests and studies)."""


class SolverStatus(StrEnum):
    """How a solver of the collocation system (or of a design NLP) ended.

    Newton statuses are rodnlp's own; the IPOPT ones are IPOPT's return statuses, so that
    they can be compared and printed without string literals scattered in the code.
    """

    SUCCESS = "success"
    STEP_SMALL = "step_small"
    CONVERGED = "converged"
    SINGULAR_JACOBIAN = "singular_jacobian"
    LINE_SEARCH_FAILED = "line_search_failed"
    MAX_ITERATIONS = "max_iteration_reached"
    SOLVE_SUCCEEDED = "Solve_Succeeded"
    SOLVED_TO_ACCEPTABLE_LEVEL = "Solved_To_Acceptable_Level"
    INFEASIBLE = "Infeasible_Problem_Detected"
    MAXIMUM_ITERATIONS_EXCEEDED = "Maximum_Iterations_Exceeded"
    RESTORATION_FAILED = "Restoration_Failed"
    ERROR_IN_STEP_COMPUTATION = "Error_In_Step_Computation"
    INVALID_NUMBER = "Invalid_Number_Detected"
    NOT_ENOUGH_DEGREES_OF_FREEDOM = "Not_Enough_Degrees_Of_Freedom"
    INVALID_OPTION = "Invalid_Option"
    USER_INTERRUPT = "User_Requested_Stop"
    OTHER = "other"

    @classmethod
    def parse(cls, text: object) -> "SolverStatus":
        """The status named by a solver's own status string (``OTHER`` if unknown)."""
        try:
            return cls(str(text))
        except ValueError:
            return cls.OTHER

    @property
    def ok(self) -> bool:
        """True for the statuses that report a converged solution."""
        return self in (SolverStatus.SUCCESS, SolverStatus.STEP_SMALL, SolverStatus.CONVERGED,
                        SolverStatus.SOLVE_SUCCEEDED, SolverStatus.SOLVED_TO_ACCEPTABLE_LEVEL)


class RodnlpError(Exception):
    """Base class of every error raised by rodnlp."""


class InputError(RodnlpError, ValueError):
    """An argument is invalid (wrong type, NaN, out of range, unknown name).

    The message names the argument, the value received and what was expected.

    Attributes
    ----------
    argument : str or None
        The name of the offending argument, field or key (e.g. ``"lam"``), so that a
        caller (a file reader, the CLI) can point at it without parsing the message.
    """

    def __init__(self, message: str, *, argument: str | None = None) -> None:
        super().__init__(message)
        self.argument = argument


class SolveError(RodnlpError, RuntimeError):
    """An equilibrium solve did not converge, or its answer failed verification.

    Attributes
    ----------
    stage : Stage
        What failed (compares equal to its value, e.g. ``"verification"``).
    scene : object
        The scene that was being solved (may be ``None``).
    details : dict
        Solver statistics and residual figures, for diagnosis.
    iterate : ndarray or None
        The last iterate of the solver that failed (the NLP unknowns w, in the layout of the
        problem it was solving), or the last accepted state of a continuation that stalled;
        None where nothing was iterated.
    partial : object or None
        What was computed before the failure, where it is worth keeping (a
        :class:`rodnlp.Simulation` to the time its step limit was reached), else None.
    """

    def __init__(self, message: str, *, stage: Stage | str, scene: object = None,
                 details: dict | None = None, iterate=None) -> None:
        super().__init__(message)
        self.stage = Stage(stage)
        self.scene = scene
        self.details = dict(details or {})
        self.iterate = iterate
        self.partial = None


class AccuracyWarning(UserWarning):
    """The error estimate exceeds the requested tolerance at the finest mesh allowed."""


class ContinuationWarning(UserWarning):
    """A continuation stopped before its target (``max_steps`` reached): the rows returned end
    short of ``stop``."""


class PerformanceWarning(UserWarning):
    """The answers are right but slower than they could be (the collocation kernels run in
    CasADi's virtual machine: no C compiler, say); issued once per process."""


class StabilityWarning(UserWarning):
    """The equilibrium returned is unstable (the message names the branch point and the
    stable alternative, where there is one)."""


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warn(message: str, category: type[Warning]) -> None:
    """Issue a warning attributed to the first caller outside the rodnlp package (the user's
    line, however deep inside rodnlp it was raised)."""
    level, f = 2, inspect.currentframe().f_back
    while f is not None and os.path.abspath(f.f_code.co_filename).startswith(_PACKAGE_DIR):
        f, level = f.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)
