"""Solving and verifying one point: the layer under :func:`rodnlp.solve` and continuation.

From a start w0, :func:`solve_from` runs the chosen solver on the square collocation
system G(w, p) = 0 and verifies the answer (finite, collocation residual small, material
frame orthonormal at the mesh nodes); a failure raises :class:`rodnlp.SolveError` saying
what failed and what to try.  :func:`finish` adds the error estimate (a degree d + 1 solve
on the same mesh), refines the mesh until it meets ``tol`` and wraps the answer in an
:class:`~rodnlp.equilibrium.Equilibrium`.  Also here: the cold start, resampling onto
another mesh, mapping between model variants, lifting to the 3-D model with weight, and
the derivatives of G that continuation and sensitivities share.
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import equations as M
from .collocation import OUTPUTS, Discretisation, Transcription, param_vector, transcription
from ..errors import AccuracyWarning, InputError, SolveError, SolverStatus, Stage
from .newton import FastFunction, condensed_newton
from ..model.scene import Scene

__all__ = ["primary", "corrector_method", "METHODS", "RESIDUAL_TOL", "ORTHO_TOL", "MAX_INTERVALS", "DEFAULT_TOL",
           "check_method", "check_disc", "check_tol", "solve_from", "solve_verified", "refine",
           "relative_error", "ERROR_KEYS",
           "finer", "straight_guess", "resample", "to_variant", "lift", "full_variant",
           "det_sign", "param_jacobians", "g_and_dparam", "param_index", "CONTINUABLE"]

METHODS = ("auto", "newton", "rootfinder", "ipopt")
"""Solvers of the square collocation system.

``newton``: Newton's method with the collocation stages condensed out per interval
(:mod:`rodnlp.newton`), the fastest for the 3-D model; ``rootfinder``: CasADi's
``rootfinder('newton')`` with a sparse LU of the whole system; ``ipopt``: IPOPT (MUMPS)
with a zero objective; ``auto``: ``newton`` for the 3-D model and ``rootfinder`` for the
planar one (4 states, where a general sparse LU is cheaper), then IPOPT from the same
start if that fails.
All solve the same equations to the same answer (tests/test_models.py)."""

RESIDUAL_TOL = 1e-9
"""Largest accepted collocation residual, relative to 1 + max |state|."""
ORTHO_TOL = 1e-4
"""Largest accepted deviation of the discrete frame from orthonormality at the mesh nodes.

The deviation is a discretisation error (it is of the size of the error of the tips), so
this bound only rejects garbage; with ``tol`` set, the mesh is refined until the
deviation is below ``tol`` too."""
MAX_INTERVALS = 384
"""Mesh refinement (for ``tol`` or a failed orthonormality check) stops here."""
DEFAULT_TOL = 1e-8
"""Default target of the estimated relative error of R and the tip coordinates."""
CONTINUABLE = ("cauchy", "lam", "eta", "weight", "psi0", "root_stiffness")
"""Scene parameters a continuation can vary, in the order of :data:`rodnlp.model.PARAMS`."""


ERROR_KEYS = ("R", "x_tip", "y_tip", "z_tip")
"""The outputs whose relative error the accuracy target (``tol``) is about."""


def relative_error(values, error) -> float:
    """Largest error of R and the tip coordinates relative to max(|value|, 1e-3).

    The one error norm of rodnlp: ``tol``, ``Equilibrium.max_error`` and the mesh
    refinement all use it.  NaN when there is no estimate.
    """
    if not error:
        return math.nan
    return max(error[k] / max(abs(values[k]), 1e-3) for k in ERROR_KEYS)


def check_method(method: str) -> str:
    """``method`` if it is one of :data:`METHODS`, else an InputError."""
    if method not in METHODS:
        raise InputError(f"`method` must be one of {', '.join(METHODS)}, got {method!r}.",
                         argument="method")
    return method


def check_disc(disc) -> Discretisation:
    """``disc`` (default ``Discretisation()``) if it is a Discretisation, else an InputError."""
    if disc is None:
        return Discretisation()
    if not isinstance(disc, Discretisation):
        raise InputError(f"`disc` must be a rodnlp.Discretisation, got {type(disc).__name__}.",
                         argument="disc")
    return disc


def check_tol(tol: float | None) -> float | None:
    """``tol`` as a float in [1e-13, 0.1], or None; else an InputError."""
    if tol is None:
        return None
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 1e-13 <= tol <= 1e-1:
        raise InputError(f"`tol` must be a number in [1e-13, 0.1] or None, got {tol!r}.",
                         argument="tol")
    return float(tol)


# ---------------------------------------------------------------------------
# The solvers of one transcription, built once
# ---------------------------------------------------------------------------
def _label(tr: Transcription) -> str:
    return tr.variant.name.replace("+", "_")


@functools.lru_cache(maxsize=64)
def rootfinder(tr: Transcription) -> ca.Function:
    """CasADi's Newton rootfinder (line search, sparse LU) on G(w, p) = 0, built once."""
    opts = {"abstol": 1e-13, "abstolStep": 1e-13, "max_iter": 40,
            "error_on_fail": False, "line_search": True}
    return ca.rootfinder("newton_" + _label(tr), "newton", tr.G, opts)


@functools.lru_cache(maxsize=64)
def ipopt(tr: Transcription) -> ca.Function:
    """IPOPT (MUMPS) on the same equations with a zero objective, built once."""
    nlp = {"x": tr.w_sym, "p": tr.p_sym, "f": 0, "g": tr.g_sym}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-11,
            "ipopt.max_iter": 200, "ipopt.mumps_permuting_scaling": 0,
            "ipopt.mumps_scaling": 0, "error_on_fail": False}
    return ca.nlpsol("ipopt_" + _label(tr), "ipopt", nlp, opts)


@dataclass(frozen=True)
class _Attempt:
    w: np.ndarray | None
    method: str
    iterations: int
    status: SolverStatus
    residual: float
    det_sign: float | None
    factorisations: int | None = None


def _run(tr: Transcription, w0: np.ndarray, p: np.ndarray, method: str, reuse: bool = False) -> _Attempt:
    sign = nfac = None
    if method == "newton":
        r = condensed_newton(tr)(w0, p, reuse=reuse)
        w, it, status, sign, nfac = r.w, r.iterations, r.status, r.det_sign, r.factorisations
    elif method == "rootfinder":
        rf = rootfinder(tr)
        w = rf(w0, p).full().ravel()
        st = rf.stats()
        it, status = int(st.get("iter_count", -1)), SolverStatus.parse(st.get("return_status"))
    else:
        solver = ipopt(tr)
        sol = solver(x0=w0, p=p, lbg=0.0, ubg=0.0)
        w = sol["x"].full().ravel()
        st = solver.stats()
        it, status = int(st.get("iter_count", -1)), SolverStatus.parse(st.get("return_status"))
    if method == "newton" and np.all(np.isfinite(w)):
        # Newton's last residual is max |G(w)| of the returned w from the same G (through
        # the fast buffers): the same figure as tr.residual, without a second evaluation
        res = r.residual / (1.0 + float(np.max(np.abs(w))))
    else:
        res = tr.residual(w, p) if np.all(np.isfinite(w)) else math.inf
    # Accept on the verified residual, not on the solver's own flag: Newton may stop at
    # max_iter with a solution that is exact to rounding when the states are large.
    return _Attempt(w if res <= RESIDUAL_TOL else None, method, it, status, res, sign, nfac)


def primary(tr: Transcription) -> str:
    """The first solver ``auto`` tries: the planar model has 4 states, where CasADi's sparse
    LU beats the condensation overhead (2x in studies/speed_vs_error.py); the 3-D model is
    2-3x faster condensed."""
    return "newton" if tr.variant.spatial else "rootfinder"


def corrector_method(tr: Transcription, method: str) -> str:
    """The solver of a continuation corrector: ``auto`` without the IPOPT fallback.  From a
    close predictor IPOPT rarely succeeds where Newton failed, and its 200 iterations made a
    failed step 15x dearer; a failed step is halved instead."""
    return primary(tr) if method == "auto" else method


def _attempts(tr: Transcription, w0: np.ndarray, p: np.ndarray, method: str,
              reuse: bool = False) -> list[_Attempt]:
    """Try the method(s); the last attempt in the list is the one that counts."""
    order = (primary(tr), "ipopt") if method == "auto" else (method,)
    tries = []
    for m in order:
        a = _run(tr, w0, p, m, reuse)
        tries.append(a)
        if a.w is not None:
            break
    return tries


def _fail_message(scene: Scene, tries: list[_Attempt]) -> str:
    parts = "; ".join(f"{a.method}: {a.status} after {a.iterations} iterations, "
                      f"residual {a.residual:.1e}" for a in tries)
    return (f"the equilibrium solve did not converge at C_Y = {scene.cauchy:g} "
            f"(lam = {scene.lam:g}, eta = {scene.eta:g}, W = {scene.weight:g}, "
            f"psi0 = {scene.psi0:g}) [{parts}]. Try a sweep from a smaller C_Y "
            "(rodnlp.sweep), method='ipopt', or a finer Discretisation.")


def solve_from(tr: Transcription, scene: Scene, w0: np.ndarray, method: str, *,
               reuse: bool = False) -> tuple[np.ndarray, dict]:
    """Solve G(w, p(scene)) = 0 from w0 and verify; return (w, stats) or raise SolveError.

    ``reuse``: Newton starts from the factors of its previous solve on ``tr`` (see
    :class:`rodnlp.newton.CondensedNewton`); det_sign is then not of this point.

    ``stats``: method, iterations, status, residual, orthonormality, cpu_s, det_sign (from
    the last Newton factorisation, made at the final iterate or an earlier one; None for the
    other solvers) and factorisations (Newton's Jacobian factorisations; None for the other
    solvers).
    """
    p = param_vector(scene)
    if method == "newton" or (method == "auto" and tr.variant.spatial):
        condensed_newton(tr)  # built once per transcription; not part of the solve time
    elif method in ("rootfinder", "auto"):
        rootfinder(tr)
    t0 = time.process_time()
    tries = _attempts(tr, w0, p, method, reuse)
    a = tries[-1]
    if a.w is None:
        raise SolveError(_fail_message(scene, tries), stage=a.method, scene=scene,
                         details={"tries": [{"method": t.method, "iterations": t.iterations,
                                             "status": t.status, "residual": t.residual}
                                            for t in tries]})
    ortho = tr.orthonormality(a.w)
    if not ortho <= ORTHO_TOL:
        raise SolveError(
            f"the solution at C_Y = {scene.cauchy:g} failed verification: the material frame "
            f"is orthonormal only to {ortho:.1e} (limit {ORTHO_TOL:g}). The mesh is too coarse "
            "for this load; use more intervals or a higher degree (rodnlp.Discretisation).",
            stage=Stage.VERIFICATION, scene=scene, details={"orthonormality": ortho, "w": a.w})
    stats = {"method": a.method, "iterations": sum(t.iterations for t in tries),
             "status": a.status, "residual": a.residual, "orthonormality": ortho,
             "cpu_s": time.process_time() - t0, "det_sign": a.det_sign,
             "factorisations": a.factorisations}
    return a.w, stats


def finer(tr: Transcription) -> Transcription | None:
    """The same model on twice as many intervals, or None past MAX_INTERVALS."""
    d = tr.disc
    if 2 * d.intervals > MAX_INTERVALS:
        return None
    return transcription(tr.variant, Discretisation(d.degree, 2 * d.intervals, d.grading, d.breaks))


def solve_verified(tr: Transcription, scene: Scene, w0: np.ndarray, method: str,
                   refine: bool = True) -> tuple[Transcription, np.ndarray, dict]:
    """:func:`solve_from`, doubling the mesh intervals (if ``refine``) while the answer fails
    the orthonormality check.  Returns the transcription it ended on too."""
    while True:
        try:
            w, stats = solve_from(tr, scene, w0, method)
            return tr, w, stats
        except SolveError as e:
            nxt = finer(tr) if e.stage == Stage.VERIFICATION and refine else None
            if nxt is None:
                raise
            w0, tr = resample(tr, e.details["w"], nxt), nxt


def _estimate_error(tr: Transcription, w: np.ndarray, scene: Scene, values: dict,
                    method: str) -> dict:
    """|outputs(d) - outputs(d + 1)| on the same mesh, the d + 1 solve warm-started from w
    (and, along a sweep, from the factors of the previous point's d + 1 solve: the
    resampled w is off by the discretisation error only, so chord steps on those factors
    usually converge without a factorisation)."""
    ref = transcription(tr.variant, tr.disc.refined())
    w_ref, _ = solve_from(ref, scene, resample(tr, w, ref), method, reuse=True)
    vr = ref.values(w_ref, param_vector(scene))
    return {k: abs(values[k] - vr[k]) for k in OUTPUTS}


def refine(tr: Transcription, scene: Scene, w: np.ndarray, stats: dict, *, method: str,
           error_estimate: bool, tol: float | None):
    """Estimate the error of a verified w and refine the mesh until it meets ``tol``.

    Returns (tr, w, stats, values, error) on the mesh it ended on (error {} without the
    estimate).  With ``tol`` set (and the estimate on), the intervals are doubled while the
    estimated relative error exceeds ``tol``, up to MAX_INTERVALS; if that is not enough,
    the answer is returned with its estimate and an AccuracyWarning.
    """
    p = param_vector(scene)
    values = tr.values(w, p)
    if not error_estimate:
        return tr, w, stats, values, {}
    t0 = time.process_time()
    iters = stats["iterations"]
    while True:
        err = _estimate_error(tr, w, scene, values, method)
        if tol is None or (relative_error(values, err) <= tol and stats["orthonormality"] <= tol):
            break
        nxt = finer(tr)
        if nxt is None:
            warnings.warn(f"at C_Y = {scene.cauchy:g} the estimated relative error "
                          f"{relative_error(values, err):.1e} exceeds tol = {tol:g} even with "
                          f"{tr.disc.intervals} intervals; raise the degree or loosen tol.",
                          AccuracyWarning, stacklevel=4)
            break
        sign = stats.get("det_sign")
        tr, w, stats = solve_verified(nxt, scene, resample(tr, w, nxt), method)
        stats["det_sign"] = stats.get("det_sign") or sign
        iters += stats["iterations"]
        values = tr.values(w, p)
    stats = dict(stats, iterations=iters, cpu_s=stats["cpu_s"] + time.process_time() - t0)
    return tr, w, stats, values, err


# ---------------------------------------------------------------------------
# Starting guesses, resampling, model variants
# ---------------------------------------------------------------------------
def straight_guess(tr: Transcription, p: np.ndarray) -> np.ndarray:
    """w of the straight rod carrying only its own weight (the cold start)."""
    st = np.array([M.straight_state(tr.variant, s, p) for s in tr.points()])
    return tr.pack(st, 0.0)


def resample(src: Transcription, w: np.ndarray, dst: Transcription) -> np.ndarray:
    """Interpolate a solution of ``src`` onto the points of ``dst`` (same variant)."""
    if src.variant != dst.variant:
        raise InputError("cannot resample between different model variants "
                         f"({src.variant.name} -> {dst.variant.name}); use to_variant.",
                         argument="dst")
    X = src.dense(w, dst.points())
    return dst.pack(X, float(w[-1]) if src.variant.spring else 0.0)


def to_variant(src: Transcription, w: np.ndarray, dst: Transcription, psi0: float = 0.0) -> np.ndarray:
    """Map a solution of ``src`` onto another model variant ``dst`` (any mesh): every state
    by its physical value at dst's points (phi = atan2(c31, c33) for the planar model;
    positions carried over, y = 0 from a planar model).  A start for a Newton solve on dst.

    ``psi0`` (degrees): the scene's angle of incidence.  The planar model of an isotropic rod
    (lam = 1) leaves the section's orientation out; on the 3-D model its material frame is
    turned about the tangent by psi0 (the root frame of NOTES.md), so the shear forces and
    curvatures turn with it: N_x = N_xp cos psi0, N_y = -N_xp sin psi0, kappa_x = kappa_yp
    sin psi0, kappa_y = kappa_yp cos psi0, e_x = cos psi0 e_xp + sin psi0 e_Y.
    """
    if src.variant == dst.variant:
        return resample(src, w, dst) if src is not dst else np.array(w, dtype=float)
    X = src.states(w) if src.disc == dst.disc else src.dense(w, dst.points())
    q = dict(M.physical(src.variant, X.T))
    m = X.shape[0]
    if not src.variant.spatial and dst.variant.spatial and psi0:
        c, s_ = math.cos(math.radians(psi0)), math.sin(math.radians(psi0))
        nx, ky = np.asarray(q["N_x"], float), np.asarray(q["kappa_y"], float)
        exp_ = [np.asarray(q[k], float) for k in ("c11", "c12", "c13")]
        eyp = [np.asarray(q[k], float) for k in ("c21", "c22", "c23")]
        q.update(N_x=nx * c, N_y=-nx * s_, kappa_x=ky * s_, kappa_y=ky * c,
                 c11=exp_[0] * c + eyp[0] * s_, c12=exp_[1] * c + eyp[1] * s_, c13=exp_[2] * c + eyp[2] * s_)
    cols = []
    for k in dst.variant.core_states:
        if k == "phi":
            cols.append(np.arctan2(np.asarray(q["c31"], float), np.asarray(q["c33"], float)))
        else:
            cols.append(np.broadcast_to(np.asarray(q[k], float), (m,)))
    S = np.stack(cols, axis=1)
    if dst.variant.positions:
        k0 = len(src.variant.core_states)
        if src.variant.positions:
            pos = X[:, k0:] if src.variant.spatial else np.stack([X[:, k0], np.zeros(m), X[:, k0 + 1]], 1)
        else:
            p = src.positions(w, dst.points())
            pos = np.stack([p["x"], p["y"], p["z"]], axis=1)
        S = np.hstack([S, pos if dst.variant.spatial else pos[:, [0, 2]]])
    alpha = float(w[-1]) if src.variant.spring else 0.0
    return dst.pack(S, alpha)


def full_variant(v: M.Variant, positions: bool | None = None) -> M.Variant:
    """The 3-D model with weight terms of the same root (and positions, unless changed)."""
    return M.Variant(spatial=True, weight=True, spring=v.spring,
                     positions=v.positions if positions is None else positions)


def lift(eq: Equilibrium, positions: bool | None = None) -> tuple[Transcription, np.ndarray]:
    """The solution on the 3-D model with weight terms (same mesh), re-solved there.

    Directions a reduced model cannot move in (psi0 and lam out of the plane, W from zero)
    exist on the lifted solution; derivatives, continuation in those parameters and the
    linearised dynamics work on it.
    """
    target = full_variant(eq.variant, positions)
    if eq.variant == target:
        return eq.transcription, np.array(eq.w)
    dst = transcription(target, eq.disc)
    w0 = to_variant(eq.transcription, eq.w, dst, eq.scene.psi0)
    w, _ = solve_from(dst, eq.scene, w0, "auto")
    return dst, w


# ---------------------------------------------------------------------------
# Derivatives shared by continuation, bifurcation and sensitivities
# ---------------------------------------------------------------------------
def det_sign(tr: Transcription, w: np.ndarray, p: np.ndarray) -> float:
    """Sign of det J at (w, p), up to a factor fixed by the layout (the same along a branch)."""
    return condensed_newton(tr).factorise(w, p).det_sign


@functools.lru_cache(maxsize=32)
def param_jacobians(tr: Transcription) -> FastFunction:
    """(dG/dp, dy/dw, dy/dp) as a fast numpy function of (w, p); y the outputs.  Each result
    is transposed (CasADi column-major): use ``.T`` for shapes (n_w, 6), (7, n_w), (7, 6)."""
    y = tr.outputs(tr.w_sym, tr.p_sym)
    f = ca.Function("param_jacobians", [tr.w_sym, tr.p_sym],
                    [ca.jacobian(tr.g_sym, tr.p_sym), ca.jacobian(y, tr.w_sym),
                     ca.jacobian(y, tr.p_sym)])
    return FastFunction(f)


_LOG_PARAMS = ("cauchy", "eta", "root_stiffness")


def param_index(param: str, segments: int = 1) -> int:
    """Column of a continuation parameter in the NLP parameter vector (``lam[i]`` / ``eta[i]``
    of a graded rod after the six scene parameters)."""
    if "[" in param:
        base, i = param[:-1].split("[")
        return len(CONTINUABLE) + int(i) + (segments if base == "eta" else 0)
    return CONTINUABLE.index(param)


def coordinate(param: str, value: float) -> float:
    """Continuation coordinate of a parameter value: ln for cauchy, eta and root_stiffness
    (they span decades; C_Y = 0 maps far below any real point), the value otherwise."""
    if param.split("[")[0] in _LOG_PARAMS:
        return math.log(value) if value > 0 else -50.0
    return float(value)


def parameter(param: str, x: float) -> float:
    """Inverse of :func:`coordinate`."""
    return math.exp(x) if param.split("[")[0] in _LOG_PARAMS else float(x)


def g_and_dparam(tr: Transcription, scene: Scene, param: str, x: float, w: np.ndarray):
    """G(w) and dG/dx at the continuation coordinate x of ``param``; returns (g, dg, p)."""
    sc = scene.with_value(param, parameter(param, x))
    p = param_vector(sc)
    g = tr.G(w, p).full().ravel()
    Gp = param_jacobians(tr)(w, p)[0].T                 # (n_w, n_p)
    j = param_index(param, tr.segments)
    dg = Gp[:, j].copy()
    if param.split("[")[0] in _LOG_PARAMS:
        dg *= parameter(param, x)                       # d/d ln(v) = v d/dv
    if param == "psi0":
        dg *= math.pi / 180.0
    if param == "root_stiffness":                       # p holds the compliance c = 1/k
        dg *= -p[5] ** 2
    return g, dg, p
