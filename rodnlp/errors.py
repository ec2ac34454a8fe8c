"""Exception types raised by rodnlp.

Every error a user can meet is one of these, so that a caller can catch
``rodnlp.RodnlpError`` and never has to know about CasADi or IPOPT internals.
"""

from __future__ import annotations


class RodnlpError(Exception):
    """Base class of every error raised by rodnlp."""


class InputError(RodnlpError, ValueError):
    """An argument is invalid (wrong type, NaN, out of range, unknown name).

    The message names the argument, the value received and what was expected.
    """


class SolveError(RodnlpError, RuntimeError):
    """An equilibrium solve did not converge, or its answer failed verification.

    Attributes
    ----------
    stage : str
        What failed: ``"newton"``, ``"ipopt"``, ``"verification"`` or ``"continuation"``.
    scene : object
        The scene that was being solved (may be ``None``).
    details : dict
        Solver statistics and residual figures, for diagnosis.
    """

    def __init__(self, message: str, *, stage: str, scene: object = None,
                 details: dict | None = None) -> None:
        super().__init__(message)
        self.stage = stage
        self.scene = scene
        self.details = dict(details or {})
