"""Branch points on a solution branch, and switching onto the branches that leave them.

Detection: along a continuation in C_Y the sign of det J (J the collocation Jacobian,
from the condensed factorisation, :meth:`rodnlp.newton.CondensedNewton.solve_linear`)
is watched; where it flips between two points a real eigenvalue crossed zero.  The
point is located by bisection in ln C_Y.  On a branch followed in the natural parameter
the flip is a branch point (a fold would stop the natural continuation instead).

Switching at a pitchfork: the null vector phi of J at the located point is found by
inverse iteration; each new branch starts from w* +- eps phi with an amplitude condition
phi . (w - w*) = eps (C_Y free, bordered Newton), then is followed in C_Y.

This is the first part of issue #7 (pseudo-arclength continuation through folds, the
two-parameter critical maps and the ``branch``/``critical`` commands are still to come).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pandas as pd

from .collocation import OUTPUTS, param_vector
from .continuation import _Marcher
from .errors import InputError, SolveError
from .scene import Scene
from .solvers import Equilibrium, _residual, finish, solve, solve_w

__all__ = ["branch_points", "switch_branch", "det_sign", "bifurcation_diagram"]


def det_sign(eq_or_tr, w=None, p=None) -> float:
    """Sign of det J at a solution (up to a factor fixed by the layout)."""
    if isinstance(eq_or_tr, Equilibrium):
        tr, w, p = eq_or_tr.transcription, eq_or_tr.w, param_vector(eq_or_tr.scene)
    else:
        tr = eq_or_tr
    _, s = tr.newton().solve_linear(w, p, np.zeros((tr.n_w, 1)), detsign=True)
    return s


def _gc(tr):
    """G and dG/dC_Y as a fast numpy function of (w, p)."""
    if not hasattr(tr, "_gc_fast"):
        from .newton import FastFunction
        tr._gc_fast = FastFunction(ca.Function("Gc", [tr._w, tr._p],
                                               [tr._g, ca.jacobian(tr._g, tr._p[0])]))
    return tr._gc_fast


def branch_points(scene: Scene, cauchy, *, rtol: float = 1e-10, disc=None, full_model: bool = False):
    """Follow ``scene`` over the C_Y points and locate every sign change of det J.

    Returns (rows, special): rows is a list of dicts (one per point: cauchy, outputs,
    test function), special a list of dicts (kind, cauchy, bracket, equilibrium).
    """
    pts = np.asarray(cauchy, float)
    if pts.ndim != 1 or pts.size < 2 or pts.min() <= 0 or not (
            np.all(np.diff(pts) > 0) or np.all(np.diff(pts) < 0)):
        raise InputError("`cauchy` must be monotonic positive values (at least two).")
    first = solve(scene.replace(cauchy=float(pts[0])), disc=disc, error_estimate=False, tol=None,
                  full_model=full_model)
    tr = first.transcription
    m = _Marcher(tr, scene, "auto", refine=False)
    m.start(float(pts[0]), first.w)
    rows, special = [], []
    prev = (float(pts[0]), first.w, det_sign(tr, first.w, param_vector(first.scene)))
    rows.append(_row(tr, scene.replace(cauchy=float(pts[0])), first.w, prev[2], 0))
    for c in pts[1:]:
        w, st = m.advance(float(c))
        s = det_sign(tr, w, param_vector(scene.replace(cauchy=float(c))))
        rows.append(_row(tr, scene.replace(cauchy=float(c)), w, s, st["iterations"]))
        if s != prev[2]:
            a, b = sorted([prev, (float(c), w, s)], key=lambda t: t[0])
            cs, ws, lo, hi = _bisect(tr, scene, a, b, rtol)
            special.append(dict(kind="branch point", cauchy=cs, lo=lo, hi=hi, w=ws))
        prev = (float(c), w, s)
    return tr, rows, special


def _row(tr, sc, w, sign, iters) -> dict:
    y = tr.outputs(w, param_vector(sc)).full().ravel()
    r = {"cauchy": sc.cauchy}
    r.update({k: float(v) for k, v in zip(OUTPUTS, y)})
    r.update(test_function=sign, iterations=iters)
    return r


def _bisect(tr, scene, a, b, rtol):
    """Bisection in ln C_Y on the sign of det J between points a and b = (c, w, sign)."""
    (ca_, wa, sa), (cb, wb, sb) = a, b
    while math.log(cb / ca_) > rtol:
        cm = math.sqrt(ca_ * cb)
        t = math.log(cm / ca_) / math.log(cb / ca_)
        w0 = (1 - t) * wa + t * wb
        wm, _ = solve_w(tr, scene.replace(cauchy=cm), w0, "auto")
        sm = det_sign(tr, wm, param_vector(scene.replace(cauchy=cm)))
        if sm == sa:
            ca_, wa = cm, wm
        else:
            cb, wb = cm, wm
    return math.sqrt(ca_ * cb), 0.5 * (wa + wb), ca_, cb


def null_vector(tr, w, p, iterations: int = 6) -> np.ndarray:
    """Null vector of J at a (located) singular point by inverse iteration, max-norm 1."""
    rng = np.random.default_rng(1)
    x = rng.standard_normal(tr.n_w)
    for _ in range(iterations):
        x = tr.newton().solve_linear(w, p, x.reshape(-1, 1))[:, 0]
        x /= np.max(np.abs(x))
    return x


def switch_branch(tr, scene: Scene, c_star: float, w_star: np.ndarray, direction: int, *,
                  eps: float = 1e-3, cauchy_to: float = 1000.0, points: int = 60):
    """Start on the branch leaving the branch point (c*, w*) along +-phi and follow it to
    ``cauchy_to``.  Returns rows like :func:`branch_points` (test function included)."""
    p_star = param_vector(scene.replace(cauchy=c_star))
    phi = direction * null_vector(tr, w_star, p_star)
    phin = phi / np.dot(phi, phi)
    # Amplitude continuation: phi . (w - w*) = a, C_Y free, with a growing until the new
    # branch is well separated from the old one (C_Y >= 1.1 C*); only then in C_Y, where
    # the two branches are too close near C* for a natural-parameter corrector to tell apart.
    starts, amps, amp, w, c = [], [], eps, w_star + eps * phi, c_star
    while True:
        w, c = _amplitude_point(tr, scene, w_star, phin, amp, w, c)
        starts.append((c, w))
        if c >= 1.1 * c_star and len(starts) >= 2:
            break
        if len(starts) > 40:
            raise SolveError(f"the branch leaving C_Y = {c_star:g} does not rise in C_Y (it may be "
                             "subcritical); following it needs pseudo-arclength continuation.",
                             stage="continuation", scene=scene)
        amps.append(amp)
        amp *= 1.6
        if len(starts) >= 2:   # secant predictor in the amplitude
            (ca1, wa1), (ca2, wa2) = starts[-2], starts[-1]
            f = (amp - amps[-1]) / (amps[-1] - amps[-2])
            w, c = wa2 + f * (wa2 - wa1), ca2 + f * (ca2 - ca1)
    if starts[1][0] <= starts[0][0]:
        raise SolveError(f"the branch leaving C_Y = {c_star:g} turns back (subcritical); "
                         "following it needs pseudo-arclength continuation (not yet in rodnlp).",
                         stage="continuation", scene=scene)
    (c1, w1), (c2, w2) = starts[-2], starts[-1]
    m = _Marcher(tr, scene, "auto", refine=False)
    m.hist = [(c1, w1), (c2, w2)]
    rows = [_row(tr, scene.replace(cauchy=c), w, det_sign(tr, w, param_vector(scene.replace(cauchy=c))), 0)
            for c, w in starts]
    if c2 >= cauchy_to:
        return rows
    for c in np.geomspace(c2 * 1.0001, cauchy_to, points):
        w, st = m.advance(float(c))
        sc = scene.replace(cauchy=float(c))
        rows.append(_row(tr, sc, w, det_sign(tr, w, param_vector(sc)), st["iterations"]))
    return rows


def _amplitude_point(tr, scene, w_star, phin, amp, w, c):
    """Bordered Newton on G(w, C_Y) = 0, phin . (w - w*) = amp."""
    for _ in range(30):
        p = param_vector(scene.replace(cauchy=c))
        g, gc = _gc(tr)(w, p)
        g, gc = g.ravel(), gc.ravel()
        res = np.dot(phin, w - w_star) - amp
        ab = tr.newton().solve_linear(w, p, np.stack([-g, -gc], axis=1))
        a, b = ab[:, 0], ab[:, 1]
        dc = -(res + np.dot(phin, a)) / np.dot(phin, b)
        w, c = w + a + b * dc, c + dc
        if np.max(np.abs(a + b * dc)) < 1e-11 * (1 + np.max(np.abs(w))) and abs(dc) < 1e-12 * c:
            break
    if _residual(tr, w, param_vector(scene.replace(cauchy=c))) > 1e-9:
        raise SolveError(f"the amplitude-controlled corrector did not converge near C_Y = {c:g}; "
                         "try a smaller eps.", stage="continuation", scene=scene)
    return w, c


def bifurcation_diagram(scene: Scene, lo: float = 0.1, hi: float = 1000.0, points: int = 80, *,
                        disc=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The primary branch over [lo, hi] with its branch points, and the two branches that
    leave the first one.  Returns (branches, special_points) tables."""
    tr, rows, special = branch_points(scene, np.geomspace(lo, hi, points), disc=disc)
    frames = [pd.DataFrame(rows).assign(branch=0)]
    for k, sp in enumerate(special[:1]):
        for j, direction in enumerate((1, -1)):
            new = switch_branch(tr, scene, sp["cauchy"], sp["w"], direction, cauchy_to=hi)
            frames.append(pd.DataFrame(new).assign(branch=1 + 2 * k + j))
    sp_tab = pd.DataFrame([{k: v for k, v in s.items() if k != "w"} | {"branch": 0} for s in special],
                          columns=["kind", "cauchy", "lo", "hi", "branch"])
    return pd.concat(frames, ignore_index=True), sp_tab
