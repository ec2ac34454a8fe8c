"""Small scalar searches shared by continuation, bifurcation, stability and reproduction."""

from __future__ import annotations

import math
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

    ``probe(x)`` returns (whether x is on a's side, h(x)).  The bracket always holds the
    change; h only chooses where to probe, so a wrong or flat h costs bisection steps:

    * h informative on both sides (a transversal crossing: a damped Hopf point, a real
      eigenvalue through zero): the secant through the last two probes if it stays in
      the bracket, else through the bracket ends (regula falsi, with the Illinois halving
      of an end that stays);
    * h flat on one side (another mode leads there, or the neutral pair of an undamped
      rod before it collides): extrapolation from the two probes nearest the change on the
      other side, both as h linear in x and as h^2 linear in x (a Krein collision, where
      the growth rate rises like sqrt(x - x*)); the two estimates straddle the change for
      any power law in between, so both are probed (and, where the linear one falls
      outside the bracket, a point a tenth of the way back to the growing side, so the
      next fit is made close to the change);
    * otherwise, or when the bracket did not halve in three probes, bisection.

    Each probe is kept 0.45 tol inside the bracket (so a good estimate next to an end
    closes it).  Infinite h (a quasi-static torsional mode) counts as no information.  Stops when the bracket is at most ``tol`` wide;
    returns the final (a', b'), a' on a's side.
    """
    sides: tuple[list, list] = ([(a, abs(ha))], [(b, abs(hb))])   # probes per side, nearest last

    def flat(pts: list) -> bool:
        return len(pts) >= 2 and abs(pts[-1][1] - pts[-2][1]) <= 1e-2 * max(pts[-1][1], pts[-2][1])

    def usable(pts: list, n: int) -> bool:
        return len(pts) >= n and all(math.isfinite(h) and h > 0 for _, h in pts[-n:])

    def plan() -> list[float]:
        A, B = sides
        (xa, ga), (xb, gb) = A[-1], B[-1]
        if usable(A, 1) and usable(B, 1) and not flat(A) and not flat(B) \
                and 1e-3 <= ga / gb <= 1e3:
            (x1, f1), (x2, f2) = recent[-2:]
            if f1 != f2:                                      # secant through the last two
                x = x2 - f2 * (x2 - x1) / (f2 - f1)
                if min(xa, xb) < x < max(xa, xb):
                    return [x]
            ga, gb = ga * weight[0], gb * weight[1]
            return [xa + ga * (xb - xa) / (ga + gb)]
        for grow, other in ((A, B), (B, A)):
            if usable(grow, 2) and (flat(other) or not usable(other, 1)
                                    or other[-1][1] < 1e-3 * grow[-1][1]):
                (x1, h1), (x2, h2) = grow[-1], grow[-2]
                if h1 == h2:
                    return []
                xl = x1 - h1 * (x2 - x1) / (h2 - h1)                # h linear in x
                xs = x1 - h1 * h1 * (x2 - x1) / (h2 * h2 - h1 * h1)  # h^2 linear in x
                if min(xa, xb) <= xl <= max(xa, xb):
                    return [xl, xs]
                # h is more curved than linear (sqrt-like): also probe just on the growing
                # side, so that the next fit uses a point close to the change
                return [xs, xs + 0.1 * (x1 - xs)]
        return []

    widths = [abs(b - a)]
    weight, last = [1.0, 1.0], None        # Illinois: an end kept twice counts half
    recent = [(a, -abs(ha)), (b, abs(hb))]  # signed h of the probes, newest last
    while abs(sides[1][-1][0] - sides[0][-1][0]) > tol:
        xa, xb = sides[0][-1][0], sides[1][-1][0]
        lo, hi = min(xa, xb), max(xa, xb)
        xs = [min(max(x, lo + 0.45 * tol), hi - 0.45 * tol) for x in plan()
              if math.isfinite(x) and lo <= x <= hi]        # estimates outside are wrong
        if not xs or (len(widths) > 3 and widths[-1] > 0.5 * widths[-4]):
            xs = [0.5 * (xa + xb)]
        for x in sorted(xs, key=lambda x: abs(x - xb)):
            xa, xb = sides[0][-1][0], sides[1][-1][0]
            if not min(xa, xb) < x < max(xa, xb):
                continue
            on_a, h = probe(x)
            s = 0 if on_a else 1
            sides[s].append((x, abs(h)))
            weight[s] = 1.0
            recent.append((x, abs(h) if s else -abs(h)))
            if last == s:
                weight[1 - s] *= 0.5
            last = s
            widths.append(abs(sides[1][-1][0] - sides[0][-1][0]))
    return sides[0][-1][0], sides[1][-1][0]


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
