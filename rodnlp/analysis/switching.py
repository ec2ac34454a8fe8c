"""Special points of a continuation path, and switching onto the branches leaving a pitchfork.

* :func:`locate_branch_point` -- bisection on the sign of det J between two points of a path;
* :func:`locate_fold` -- golden section on the parameter along one arclength step;
* :func:`switch_branch` -- the first points of the branch leaving a branch point along the
  null vector of J (amplitude-controlled bordered Newton), for natural continuation to take
  over;
* :func:`point_row` -- a branch-table row.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SolveError, Stage
from ..model.scene import Scene
from ..numerics.collocation import OUTPUTS
from ..numerics.point import g_and_dparam, solve_from
from ..numerics.problem import Problem
from ..numerics.search import bisect, golden_section
from ..options import DEFAULT, Options
from ..results import PointStatus, SpecialKind, SpecialPoint

__all__ = ["locate_branch_point", "locate_fold", "null_vector", "switch_branch", "point_row"]


def locate_branch_point(path, a, b, *, bracket_on_failure: bool = False) -> SpecialPoint:
    """Bisection on the sign of det J between two points of ``path`` (any order), each
    midpoint solved from the interpolated states, to a bracket of width ``bp_rtol`` max(1, |x|)
    in the continuation coordinate.  The state at the point is the mean of the bracket's.

    A midpoint solve that fails raises its SolveError, or with ``bracket_on_failure`` ends the
    search: the point is returned with status ``bracketed``, the bracket reached and the error."""
    point = type(a)                     # the path's own point type (PathPoint)
    if a.x > b.x:
        a, b = b, a
    ends = {"a": a, "b": b}

    def left(x: float) -> bool:
        lo, hi = ends["a"], ends["b"]
        sc = path.scene_at(x)
        w, _ = solve_from(path.pb, sc, 0.5 * (lo.w + hi.w), path.method, options=path.options)
        s = path.pb.det_sign(w, path.pb.params(sc))
        pt = point(x, w, s)
        if s == a.sign:
            ends["a"] = pt
            return True
        ends["b"] = pt
        return False

    tol = path.options.continuation.bp_rtol * max(1.0, min(abs(a.x), abs(b.x)))
    status, note = PointStatus.LOCATED, ""
    try:
        bisect(left, a.x, b.x, tol=tol)
    except SolveError as e:
        if not bracket_on_failure:
            raise
        status, note = PointStatus.BRACKETED, str(e)
    lo, hi = ends["a"].x, ends["b"].x
    w = 0.5 * (ends["a"].w + ends["b"].w)
    v = path.value_of
    return SpecialPoint(SpecialKind.BRANCH_POINT, path.param, v(0.5 * (lo + hi)), v(min(lo, hi)), v(max(lo, hi)),
                        w, status=status, precision=abs(hi - lo), note=note)


def locate_fold(path, strategy, base, t, h: float, h_back: float = 0.0) -> SpecialPoint:
    """Fold near ``base``, between ``h_back`` before it and one arclength step h after it along
    the tangent t (the parameter turned between the previous point and the next): the
    parameter's extremum, by golden section on the corrector's parameter along the step.
    (Searching after ``base`` only returned ``base`` itself where the extremum came before it.)"""
    tw, tx = t

    def at(s: float) -> float:
        got = strategy.correct(path, (base.w + s * tw * strategy.w_scale, base.x + s * tx), t)
        return got[1] if got is not None else math.nan

    tol = 1e-9 * h
    s_star = golden_section(at, -h_back, h, tol=tol, maximise=tx > 0)
    xf = at(s_star)
    v = path.value_of(xf)
    ok = math.isfinite(xf)
    return SpecialPoint(SpecialKind.FOLD, path.param, v, v, v, status=PointStatus.LOCATED if ok else
                        PointStatus.BRACKETED, precision=tol if ok else h,
                        note="" if ok else "the corrector failed at the fold's estimate")


def null_vector(pb: Problem, w: np.ndarray, p: np.ndarray, iterations: int = 6) -> np.ndarray:
    """Null vector of J at a (located) singular point by inverse iteration, max-norm 1."""
    fac = pb.newton.factorise(w, p)
    x = np.random.default_rng(1).standard_normal(pb.n_w)
    for _ in range(iterations):
        x = fac.solve(x)
        x /= np.max(np.abs(x))
    return x


def _amplitude_point(pb: Problem, scene, w_star, phin, amp, w, c, options: Options):
    """Bordered Newton on G(w, C_Y) = 0, phin . (w - w*) = amp."""
    cn = pb.newton
    for _ in range(30):
        g, gc, p = g_and_dparam(pb, scene, "cauchy", math.log(c), w)
        gc = gc / c                                       # d/dC_Y, not d/d ln C_Y
        res = np.dot(phin, w - w_star) - amp
        rhs = np.stack([-g, -gc], axis=1)
        ab = cn.factorise(w, p, rhs).first_solution(rhs)
        a, b = ab[:, 0], ab[:, 1]
        dc = -(res + np.dot(phin, a)) / np.dot(phin, b)
        w, c = w + a + b * dc, c + dc
        if np.max(np.abs(a + b * dc)) < 1e-11 * (1 + np.max(np.abs(w))) and abs(dc) < 1e-12 * c:
            break
    if pb.tr.residual(w, pb.params(scene.replace(cauchy=c))) > options.newton.residual_tol:
        raise SolveError(f"the amplitude-controlled corrector did not converge near C_Y = {c:g}; "
                         "try a smaller eps.", stage=Stage.SWITCHING, scene=scene, iterate=w)
    return w, c


def switch_branch(pb: Problem, scene: Scene, c_star: float, w_star: np.ndarray, direction: int,
                  *, eps: float = 1e-3, until: float | None = None,
                  options: Options = DEFAULT) -> list[tuple[float, np.ndarray]]:
    """The first points (C_Y, w) of the branch leaving the branch point (c*, w*) along
    +-phi (``direction`` +1 / -1), phi the null vector of J there.

    Amplitude continuation: phi . (w - w*) = a, C_Y free, with a growing x1.6 until the new
    branch is well separated from the old one (C_Y >= 1.1 C*, or ``until`` if smaller);
    natural continuation in C_Y takes over from there (near C* the two branches are too
    close for a natural-parameter corrector to tell apart).  Raises SolveError if the
    branch does not rise in C_Y (subcritical).
    """
    p_star = pb.params(scene.replace(cauchy=c_star))
    phi = direction * null_vector(pb, w_star, p_star)
    phin = phi / np.dot(phi, phi)
    stop = 1.1 * c_star if until is None else min(1.1 * c_star, until)
    starts, amps, amp, w, c = [], [], eps, w_star + eps * phi, c_star
    while True:
        w, c = _amplitude_point(pb, scene, w_star, phin, amp, w, c, options)
        starts.append((c, w))
        if c >= stop and len(starts) >= 2:
            break
        if len(starts) > 40:
            raise SolveError(f"the branch leaving C_Y = {c_star:g} does not rise in C_Y (it may be "
                             "subcritical); follow it with pseudo-arclength continuation.",
                             stage=Stage.SWITCHING, scene=scene, iterate=w)
        amps.append(amp)
        amp *= 1.6
        if len(starts) >= 2:   # secant predictor in the amplitude
            (ca1, wa1), (ca2, wa2) = starts[-2], starts[-1]
            f = (amp - amps[-1]) / (amps[-1] - amps[-2])
            w, c = wa2 + f * (wa2 - wa1), ca2 + f * (ca2 - ca1)
    if starts[1][0] <= starts[0][0]:
        raise SolveError(f"the branch leaving C_Y = {c_star:g} turns back (subcritical); "
                         "follow it with pseudo-arclength continuation (rodnlp.arclength).",
                         stage=Stage.SWITCHING, scene=scene, iterate=starts[-1][1])
    return starts


def point_row(pb: Problem, scene: Scene, param: str, w: np.ndarray, sign, iterations: int,
              step: float, branch: int = 0) -> dict:
    """A branch-table row: the parameter, the outputs, iterations, step, test function."""
    y = pb.tr.values(w, pb.params(scene))
    r = {param: _value(scene, param)}
    if param != "cauchy":
        r["cauchy"] = scene.cauchy
    r.update({k: y[k] for k in OUTPUTS})
    r.update(test_function=sign, iterations=iterations, step=step, branch=branch)
    return r


def _value(scene: Scene, param: str) -> float:
    """A scene's value of a continuation parameter (``lam[i]``: segment i's)."""
    if "[" in param:
        base, i = param[:-1].split("[")
        return scene.segment_values(base)[int(i)]
    return getattr(scene, param)
