"""Small scalar searches shared by continuation, bifurcation, stability and reproduction."""

from __future__ import annotations

import math

import numpy as np
from collections.abc import Callable

__all__ = ["bisect", "bracket_change", "golden_section"]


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


def bracket_change(probe: Callable[[float], tuple[bool, float]], a: float, b: float, ha: float,
                   hb: float, *, tol: float) -> tuple[float, float]:
    """Shrink the bracket [a, b] of a change of some property, helped by a measure h whose
    size is continuous across the change (the largest growth rate across a flutter, say).

    ``probe(x)`` returns (whether x is on a's side, h(x)).  Brent's method (scipy's brentq)
    runs on h signed by the side (negative on a's side, whatever probe says h is), so the
    bracket always contains the change and a wrong or flat h costs only bisection steps;
    where h is smooth it takes a handful of probes against log2(width/tol) for bisection.
    Infinite h at an end (a quasi-static torsional mode) means plain bisection; an infinite
    or huge one inside counts as 1e3, zero as 1e-12.  Stops when the
    bracket is at most ``tol`` wide; returns the final (a', b'), a' on a's side.
    """
    from scipy.optimize import brentq

    ends = [a, b]

    def size(h: float) -> float:
        h = abs(h)
        return 1e3 if not math.isfinite(h) else max(min(h, 1e3), 1e-12)

    def f(x: float) -> float:
        if x == ends[0]:
            return -size(ha)
        if x == ends[1]:
            return size(hb)
        on_left, h = probe(x)
        ends[0 if on_left else 1] = x
        return -size(h) if on_left else size(h)

    lo, hi = min(a, b), max(a, b)
    if hi - lo > tol and math.isfinite(ha) and math.isfinite(hb):
        try:
            brentq(f, lo, hi, xtol=0.25 * tol, rtol=4 * np.finfo(float).eps, maxiter=200)
        except RuntimeError:
            pass
    while abs(ends[1] - ends[0]) > tol:     # brentq stops on its own estimate; make sure
        m = 0.5 * (ends[0] + ends[1])
        if probe(m)[0]:
            ends[0] = m
        else:
            ends[1] = m
    return ends[0], ends[1]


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
