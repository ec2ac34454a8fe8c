"""Small scalar searches shared by continuation, bifurcation, stability and reproduction."""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["bisect", "golden_section"]


def bisect(left: Callable[[float], bool], a: float, b: float, *, tol: float) -> tuple[float, float]:
    """Shrink the bracket [a, b] (either order) of a change of some property by bisection.

    ``left(x)`` says whether x is on a's side of the change; it may solve something and
    keep what it found (the callers warm-start each solve from the nearer bracket end).
    Stops when the bracket is at most ``tol`` wide.  Returns the final (a', b'), a' on a's
    side.
    """
    while abs(b - a) > tol:
        m = 0.5 * (a + b)
        if left(m):
            a = m
        else:
            b = m
    return a, b


def golden_section(f: Callable[[float], float], a: float, b: float, *, tol: float,
                   maximise: bool = False) -> float:
    """Location of the minimum (or maximum) of a unimodal f on [a, b], to within ``tol``."""
    sign = -1.0 if maximise else 1.0
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = sign * f(c), sign * f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = sign * f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = sign * f(d)
    return 0.5 * (a + b)
