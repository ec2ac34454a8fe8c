"""Branch points on a solution branch, and switching onto the branches that leave them.

Detection: along a continuation in C_Y the sign of det J (J the collocation Jacobian,
from the condensed factorisation, :meth:`rodnlp.newton.CondensedNewton.solve_linear`)
is watched; where it flips between two points a real eigenvalue crossed zero.  The
point is located by bisection in ln C_Y.  On a branch followed in the natural parameter
the flip is a branch point (a fold would stop the natural continuation instead).

Switching at a pitchfork: the null vector phi of J at the located point is found by
inverse iteration; each new branch starts from w* +- eps phi with an amplitude condition
phi . (w - w*) = eps (C_Y free, bordered Newton), then is followed in C_Y.

Also here: pseudo-arclength continuation in any scene parameter through folds
(:func:`arclength`) and critical maps of the first branch point over (lam, eta)
(:func:`critical_map`).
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
from .solvers import Equilibrium, _residual, solve, solve_w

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
    r.update(test_function=sign, iterations=iters, step=math.nan)
    return r


def _solved_sign(tr, sc: Scene, w0: np.ndarray) -> tuple[np.ndarray, float]:
    """Newton solve of ``sc`` from w0, and the sign of det J there."""
    w, _ = solve_w(tr, sc, w0, "auto")
    return w, det_sign(tr, w, param_vector(sc))


def _bisect_sign(tr, scene, param, a, b, rtol):
    """Bisection on the sign of det J in the continuation coordinate x of ``param`` between
    a and b = (x, w, sign), each midpoint solved from the interpolated states.  Returns
    (x*, w*, lo, hi) with the final bracket [lo, hi] of width <= rtol max(1, |lo|)."""
    (xa, wa, sa), (xb, wb, _) = a, b
    while abs(xb - xa) > rtol * max(1.0, min(abs(xa), abs(xb))):
        xm = 0.5 * (xa + xb)
        wm, sm = _solved_sign(tr, scene.replace(**{param: _value(param, xm)}), 0.5 * (wa + wb))
        if sm == sa:
            xa, wa = xm, wm
        else:
            xb, wb = xm, wm
    return 0.5 * (xa + xb), 0.5 * (wa + wb), min(xa, xb), max(xa, xb)


def _bisect(tr, scene, a, b, rtol):
    """:func:`_bisect_sign` in ln C_Y for points a, b = (C_Y, w, sign); returns (C*, w*, lo, hi)."""
    x, w, lo, hi = _bisect_sign(tr, scene, "cauchy", (math.log(a[0]), a[1], a[2]),
                                (math.log(b[0]), b[1], b[2]), rtol)
    return math.exp(x), w, math.exp(lo), math.exp(hi)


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


# ---------------------------------------------------------------------------
# Pseudo-arclength continuation in any scene parameter
# ---------------------------------------------------------------------------
_LOG_PARAMS = ("cauchy", "eta")


def _coord(param: str, v: float) -> float:
    return math.log(v) if param in _LOG_PARAMS else float(v)


def _value(param: str, x: float) -> float:
    return math.exp(x) if param in _LOG_PARAMS else float(x)


def _g_and_dparam(tr, scene: Scene, param: str, x: float, w: np.ndarray):
    """G(w) and dG/dx for the continuation coordinate x of ``param``."""
    from .sensitivity import _jacobians
    sc = scene.replace(**{param: _value(param, x)})
    p = param_vector(sc)
    g = tr.G(w, p).full().ravel()
    Gp = _jacobians(tr)(w, p)[0].T          # (n_w, 6)
    j = {"cauchy": 0, "lam": 1, "eta": 2, "weight": 3, "psi0": 4}[param]
    dg = Gp[:, j].copy()
    if param in _LOG_PARAMS:
        dg *= _value(param, x)              # d/d ln(v) = v d/dv
    if param == "psi0":
        dg *= math.pi / 180.0
    return g, dg, p


def _arc_corrector(tr, scene, param, u_pred, t, w_scale, max_iter=12):
    """Newton on G = 0 and <t, u - u_pred> = 0 (bordered); u = (w, x)."""
    w, x = u_pred[0].copy(), u_pred[1]
    tw, tx = t
    n = tr.n_w
    for it in range(1, max_iter + 1):
        g, dg, p = _g_and_dparam(tr, scene, param, x, w)
        ab = tr.newton().solve_linear(w, p, np.stack([-g, -dg], axis=1))
        a, b = ab[:, 0], ab[:, 1]
        N = np.dot(tw, (w - u_pred[0]) / w_scale) / n + tx * (x - u_pred[1])
        dx = -(N + np.dot(tw, a / w_scale) / n) / (np.dot(tw, b / w_scale) / n + tx)
        dw = a + b * dx
        w, x = w + dw, x + dx
        if np.max(np.abs(dw)) < 1e-10 * (1 + np.max(np.abs(w))) and abs(dx) < 1e-12 * (1 + abs(x)):
            if _residual(tr, w, param_vector(scene.replace(**{param: _value(param, x)}))) < 1e-9:
                return w, x, it
    return None


def arclength(scene: Scene, param: str, start: float, stop: float, *, ds: float = 0.05,
              ds_max: float = 0.5, max_steps: int = 2000, disc=None,
              start_w: np.ndarray | None = None, ds_first: float | None = None,
              ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Pseudo-arclength continuation of the equilibria of ``scene`` in ``param`` from
    ``start`` until ``param`` passes ``stop``; turning points are passed.

    The continuation coordinate is ln(param) for cauchy and eta, param itself otherwise
    (psi0 in degrees).  Arclength: ds^2 = |dw|^2 / n_w (w scaled by its size at the start)
    + dx^2.  Secant predictor, bordered Newton corrector, step doubled-and-halved between
    ds/64 and ds_max.  Folds (the parameter's direction reverses) and branch points (det J
    changes sign without that) are located by bisection in the arclength step.

    Returns (branch table, special points table).
    """
    if param not in ("cauchy", "lam", "eta", "weight", "psi0"):
        raise InputError(f"`param` must be one of cauchy, lam, eta, weight, psi0, got {param!r}.")
    sc0 = scene.replace(**{param: start})
    if start_w is None:
        eq0 = solve(sc0, disc=disc, error_estimate=False, tol=None, full_model=True, positions=False)
        from .sensitivity import lift
        tr, w0 = lift(eq0) if eq0.variant.positions else (eq0.transcription, eq0.w)
    else:   # a point of a previous arclength run (3-D model with weight, same mesh)
        from .collocation import Discretisation, transcription
        from .model import Variant
        tr = transcription(Variant(spatial=True, weight=True, spring=not sc0.rigid_root, positions=True),
                           disc or Discretisation())
        w0, _ = solve_w(tr, sc0, np.asarray(start_w, float), "auto")
    w_scale = np.maximum(1.0, np.abs(w0))
    x0, x_stop = _coord(param, start), _coord(param, stop)
    direction = 1.0 if x_stop > x0 else -1.0
    # first step: natural parameter, to get a secant
    x1 = x0 + direction * (ds_first or ds)
    w1, _ = solve_w(tr, scene.replace(**{param: _value(param, x1)}), w0, "auto")
    pts = [(w0, x0), (w1, x1)]
    signs = [det_sign(tr, w0, param_vector(sc0)),
             det_sign(tr, w1, param_vector(scene.replace(**{param: _value(param, x1)})))]
    rows = [_arc_row(tr, scene, param, w0, x0, signs[0], 0, 0.0, 0),
            _arc_row(tr, scene, param, w1, x1, signs[1], 0, ds, 0)]
    special = []
    pending = None
    h = ds
    for _ in range(max_steps):
        (wa, xa), (wb, xb) = pts[-2], pts[-1]
        sec_w, sec_x = (wb - wa) / w_scale, xb - xa
        norm = math.sqrt(np.dot(sec_w, sec_w) / tr.n_w + sec_x ** 2)
        tw, tx = sec_w / norm, sec_x / norm
        got = None
        while got is None:
            u_pred = (wb + h * tw * w_scale, xb + h * tx)
            got = _arc_corrector(tr, scene, param, u_pred, (tw, tx), w_scale)
            if got is None:
                h *= 0.5
                if h < ds / 64:
                    raise SolveError(f"pseudo-arclength continuation in {param} stalled at "
                                     f"{param} = {_value(param, xb):.6g}; try a smaller ds.",
                                     stage="continuation", scene=scene)
        w, x, it = got
        s = det_sign(tr, w, param_vector(scene.replace(**{param: _value(param, x)})))
        new_tx = x - xb
        # det J also flips at a fold, one step before the parameter's direction reverses:
        # a flip counts as a branch point only if no reversal follows it
        if np.sign(new_tx) != np.sign(sec_x):
            pending = None
            special.append(_locate_fold(tr, scene, param, pts[-1], (tw, tx), w_scale, h))
        elif pending is not None:
            special.append(pending)
            pending = None
        if s != signs[-1] and np.sign(new_tx) == np.sign(sec_x):
            pending = _locate_bp(tr, scene, param, (wb, xb, signs[-1]), (w, x, s))
        pts.append((w, x))
        signs.append(s)
        rows.append(_arc_row(tr, scene, param, w, x, s, it, h, 0))
        if (x - x_stop) * direction >= 0:
            break
        h = min(ds_max, h * 1.5) if it <= 3 else (h * 0.7 if it > 6 else h)
    if pending is not None:
        special.append(pending)
    return pd.DataFrame(rows), pd.DataFrame(special, columns=["kind", param, "lo", "hi"])


def _arc_row(tr, scene, param, w, x, sign, iters, h, branch) -> dict:
    sc = scene.replace(**{param: _value(param, x)})
    r = _row(tr, sc, w, sign, iters)
    r.update({param: _value(param, x), "step": h, "branch": branch, "_w": w})
    return r


def _locate_bp(tr, scene, param, a, b, rtol: float = 1e-10):
    """A det-sign change between two points (w, x, sign) that is not a fold, located by
    :func:`_bisect_sign` in the continuation coordinate (ln for cauchy and eta)."""
    x, _, lo, hi = _bisect_sign(tr, scene, param, (a[1], a[0], a[2]), (b[1], b[0], b[2]), rtol)
    return dict(kind="branch point", **{param: _value(param, x)}, lo=_value(param, lo),
                hi=_value(param, hi))


def _locate_fold(tr, scene, param, base, t, w_scale, h):
    """Fold between the base point and one arclength step h further: the parameter's
    extremum, by golden-section search on the corrector's parameter along the step."""
    wb, xb = base
    tw, tx = t

    def at(s):
        got = _arc_corrector(tr, scene, param, (wb + s * tw * w_scale, xb + s * tx), (tw, tx), w_scale)
        return got[1] if got is not None else math.nan

    sign = 1.0 if tx > 0 else -1.0        # the parameter reaches a maximum (sign +) or minimum
    g = (math.sqrt(5) - 1) / 2
    a, b = 0.0, h
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = sign * at(c), sign * at(d)
    while b - a > 1e-9 * h:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = sign * at(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = sign * at(d)
    xf = at(0.5 * (a + b))
    return dict(kind="fold", **{param: _value(param, xf)}, lo=_value(param, xf), hi=_value(param, xf))


# ---------------------------------------------------------------------------
# Critical maps: the first branch point tracked over (lam, eta)
# ---------------------------------------------------------------------------
def critical_map(lams, etas, *, psi0: float = 90.0, weight: float = 0.0, cauchy_max: float = 1000.0,
                 disc=None) -> pd.DataFrame:
    """The critical Cauchy number (first branch point of the primary branch) over a grid.

    For each lam, the first eta is found by a sweep in C_Y up to ``cauchy_max`` and
    bisection; the branch point is then tracked along eta: the next value is located by
    stepping up from a point below the previous one (c*/2.5, where det J must still have the
    unloaded rod's sign) in x1.2 steps warm-started from the previous critical solution until
    det J flips, then bisection; otherwise a full sweep is made.  ``NaN`` where no branch point
    exists up to ``cauchy_max``.  Columns lam, eta, cauchy_crit, how.
    """
    rows = []
    for lam in lams:
        prev = None          # (c*, transcription, w at c*)
        s0 = None            # sign of det J of the unloaded rod
        for eta in etas:
            sc = Scene(cauchy=1.0, lam=float(lam), eta=float(eta), weight=weight, psi0=psi0)
            got, how = None, "swept"
            if prev is not None:
                got = _track(sc, prev, cauchy_max, disc, s0)
                how = "tracked"
            if got is None:
                how = "swept"
                tr, brow, sp = branch_points(sc, np.geomspace(0.1, cauchy_max, 40), disc=disc)
                s0 = brow[0]["test_function"]
                got = (sp[0]["cauchy"], tr, sp[0]["w"]) if sp else None
            if got is None:
                rows.append(dict(lam=lam, eta=eta, cauchy_crit=math.nan, how="none below max"))
                prev = None
                continue
            c, tr, w = got
            rows.append(dict(lam=lam, eta=eta, cauchy_crit=c, how=how))
            prev = (c, tr, w)
    return pd.DataFrame(rows)


def _track(sc: Scene, prev, cauchy_max, disc, s0):
    """Re-locate the first branch point near the previous one: from c*/2.5 (where det J must
    still have the unloaded sign) step up by x1.2 until the sign flips, then bisect."""
    c0, tr, w0 = prev
    c = c0 / 2.5
    try:
        w, s = _solved_sign(tr, sc.replace(cauchy=c), w0)
    except SolveError:
        return None
    if s != s0:
        return None
    while c < cauchy_max:
        c_new = min(c * 1.2, cauchy_max)
        try:
            w_new, s_new = _solved_sign(tr, sc.replace(cauchy=c_new), w)
        except SolveError:
            return None
        if s_new != s:
            cs, ws, _, _ = _bisect(tr, sc, (c, w, s), (c_new, w_new, s_new), 1e-10)
            return cs, tr, ws
        c, w = c_new, w_new
        if c >= cauchy_max:
            break
    return None
