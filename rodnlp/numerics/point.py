"""Solving and verifying one point: the layer under :func:`rodnlp.solve` and continuation.

From a start w0, :func:`solve_from` runs the chosen solver on the square collocation
system G(w, p) = 0 of a :class:`~rodnlp.numerics.problem.Problem` and verifies the answer
(finite, collocation residual small, material frame orthonormal at the mesh nodes); a
failure raises :class:`rodnlp.SolveError` saying what failed and what to try, with the last
iterate.  :func:`refine` adds the error estimate (a degree d + 1 solve on the same mesh) and
refines the mesh until it meets ``tol``.  Also here: the cold start, resampling onto another
mesh, mapping between model variants, lifting to the 3-D model with weight, and the
derivatives of G that continuation and sensitivities share.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..checks import real
from ..errors import warn, AccuracyWarning, InputError, SolveError, SolverStatus, Stage
from ..model import equations as M
from ..model.layout import SCENE_PARAMS, parse_segment
from ..model.scene import Scene
from ..options import DEFAULT, Options
from .collocation import OUTPUTS, Discretisation
from .problem import Problem

__all__ = ["SolveStats", "Warm", "primary", "corrector_method", "METHODS", "DEFAULT_TOL", "check_method",
           "check_disc", "check_tol", "solve_from", "solve_verified", "refine", "relative_error",
           "ERROR_KEYS", "finer", "straight_guess", "resample", "to_variant", "lift", "full_variant",
           "g_and_dparam", "coordinate", "parameter", "CONTINUABLE", "OUTPUTS"]

METHODS = ("auto", "newton", "rootfinder", "ipopt")
"""Solvers of the square collocation system.

``newton``: Newton's method with the collocation stages condensed out per interval
(:mod:`rodnlp.numerics.newton`), the fastest for the 3-D model; ``rootfinder``: CasADi's
``rootfinder('newton')`` with a sparse LU of the whole system; ``ipopt``: IPOPT (MUMPS)
with a zero objective; ``auto``: ``newton`` for the 3-D model and ``rootfinder`` for the
planar one (4 states, where a general sparse LU is cheaper), then IPOPT from the same
start if that fails.
All solve the same equations to the same answer (tests/test_models.py)."""

DEFAULT_TOL = 1e-8
"""Default target of the estimated relative error of R and the tip coordinates."""
CONTINUABLE = SCENE_PARAMS
"""Scene parameters a continuation can vary (and, for a graded rod, lam[i] / eta[i])."""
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
    return None if tol is None else real("tol", tol, lo=1e-13, hi=1e-1, what="or None")


# ---------------------------------------------------------------------------
# One verified solve
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SolveStats:
    """How one equilibrium was solved and verified."""

    method: str
    """The solver that produced the answer (newton, rootfinder or ipopt)."""
    iterations: int
    """Iterations of every solver tried (and, after mesh refinement or a ramp, of every solve)."""
    status: SolverStatus
    """How that solver ended."""
    residual: float
    """Max collocation residual relative to 1 + max |w| (verified below NewtonOptions.residual_tol)."""
    orthonormality: float
    """Largest deviation of the discrete frame from orthonormal at the mesh nodes."""
    cpu_s: float
    """CPU seconds of the solve (error estimate and refinements included; building apart)."""
    det_sign: float | None = None
    """Sign of det J (the branch-point test function) from the last Newton factorisation,
    made at the final iterate or an earlier one; None for the other solvers."""
    factorisations: int | None = None
    """Newton's Jacobian factorisations (None for the other solvers)."""
    ramp_steps: int | None = None
    """Continuation steps of the load ramp of a cold solve (None without a ramp)."""

    def replace(self, **changes) -> "SolveStats":
        return replace(self, **changes)


class Warm:
    """Factorisations a caller keeps between its own solves, one per problem.

    A solve given a Warm starts with chord steps on the factorisation kept for its problem
    (if it still contracts) and leaves its own there; a sweep keeps one for the error estimate
    of its points.  Nothing is kept between calls that do not share a Warm.
    """

    def __init__(self) -> None:
        self._kept: dict = {}

    def get(self, pb: Problem):
        return self._kept.get(pb)

    def put(self, pb: Problem, factors) -> None:
        if factors is not None:
            self._kept[pb] = factors


@dataclass(frozen=True)
class _Attempt:
    w: np.ndarray | None
    last: np.ndarray = field(repr=False)
    method: str
    iterations: int
    status: SolverStatus
    residual: float
    det_sign: float | None
    factorisations: int | None = None


def _run(pb: Problem, w0: np.ndarray, p: np.ndarray, method: str, options: Options,
         warm: Warm | None) -> _Attempt:
    sign = nfac = None
    if method == "newton":
        r = pb.newton(w0, p, options=options.newton, start=warm.get(pb) if warm is not None else None)
        if warm is not None:
            warm.put(pb, r.factors)
        w, it, status, sign, nfac = r.w, r.iterations, r.status, r.det_sign, r.factorisations
    elif method == "rootfinder":
        rf = pb.rootfinder(options.newton)
        w = rf(w0, p).full().ravel()
        st = rf.stats()
        it, status = int(st.get("iter_count", -1)), SolverStatus.parse(st.get("return_status"))
    else:
        solver = pb.ipopt(options.ipopt)
        sol = solver(x0=w0, p=p, lbg=0.0, ubg=0.0)
        w = sol["x"].full().ravel()
        st = solver.stats()
        it, status = int(st.get("iter_count", -1)), SolverStatus.parse(st.get("return_status"))
    if method == "newton" and np.all(np.isfinite(w)):
        # Newton's last residual is max |G(w)| of the returned w from the same G (through
        # the fast buffers): the same figure as tr.residual, without a second evaluation
        res = r.residual / (1.0 + float(np.max(np.abs(w))))
    else:
        res = pb.tr.residual(w, p) if np.all(np.isfinite(w)) else math.inf
    # Accept on the verified residual, not on the solver's own flag: Newton may stop at
    # max_iter with a solution that is exact to rounding when the states are large.
    ok = res <= options.newton.residual_tol
    return _Attempt(w if ok else None, w, method, it, status, res, sign, nfac)


def primary(pb: Problem) -> str:
    """The first solver ``auto`` tries: the planar model has 4 states, where CasADi's sparse
    LU beats the condensation overhead (2x in studies/speed_vs_error.py); the 3-D model is
    2-3x faster condensed."""
    return "newton" if pb.variant.spatial else "rootfinder"


def corrector_method(pb: Problem, method: str) -> str:
    """The solver of a continuation corrector: ``auto`` without the IPOPT fallback.  From a
    close predictor IPOPT rarely succeeds where Newton failed, and its 200 iterations made a
    failed step 15x dearer; a failed step is halved instead."""
    return primary(pb) if method == "auto" else method


def _fail_message(scene: Scene, tries: list[_Attempt]) -> str:
    parts = "; ".join(f"{a.method}: {a.status} after {a.iterations} iterations, "
                      f"residual {a.residual:.1e}" for a in tries)
    return (f"the equilibrium solve did not converge at C_Y = {scene.cauchy:g} "
            f"(lam = {scene.lam:g}, eta = {scene.eta:g}, W = {scene.weight:g}, "
            f"psi0 = {scene.psi0:g}) [{parts}]. Try a sweep from a smaller C_Y "
            "(rodnlp.sweep), method='ipopt', or a finer Discretisation.")


def solve_from(pb: Problem, scene: Scene, w0: np.ndarray, method: str, *, options: Options = DEFAULT,
               warm: Warm | None = None) -> tuple[np.ndarray, SolveStats]:
    """Solve G(w, p(scene)) = 0 from w0 and verify; return (w, stats) or raise SolveError
    (its ``iterate`` the last iterate of the last solver tried).

    ``warm``: Newton starts on the factorisation kept there for ``pb`` and leaves its own
    (see :class:`Warm`); det_sign is then not of this point.
    """
    p = pb.params(scene)
    if method == "newton" or (method == "auto" and pb.variant.spatial):
        pb.newton                      # built once per problem; not part of the solve time
    elif method in ("rootfinder", "auto"):
        pb.rootfinder(options.newton)
    t0 = time.process_time()
    order = (primary(pb), "ipopt") if method == "auto" else (method,)
    tries = []
    for m in order:
        tries.append(_run(pb, w0, p, m, options, warm))
        if tries[-1].w is not None:
            break
    a = tries[-1]
    if a.w is None:
        raise SolveError(_fail_message(scene, tries), stage=a.method, scene=scene, iterate=a.last,
                         details={"tries": [{"method": t.method, "iterations": t.iterations,
                                             "status": t.status, "residual": t.residual}
                                            for t in tries]})
    ortho = pb.tr.orthonormality(a.w)
    if not ortho <= options.newton.ortho_tol:
        raise SolveError(
            f"the solution at C_Y = {scene.cauchy:g} failed verification: the material frame "
            f"is orthonormal only to {ortho:.1e} (limit {options.newton.ortho_tol:g}). The mesh is too "
            "coarse for this load; use more intervals or a higher degree (rodnlp.Discretisation).",
            stage=Stage.VERIFICATION, scene=scene, iterate=a.w, details={"orthonormality": ortho})
    stats = SolveStats(a.method, sum(t.iterations for t in tries), a.status, a.residual, ortho,
                       time.process_time() - t0, a.det_sign, a.factorisations)
    return a.w, stats


def finer(pb: Problem, options: Options = DEFAULT) -> Problem | None:
    """The same model on twice as many intervals, or None past ``options.newton.max_intervals``."""
    d = pb.disc
    if 2 * d.intervals > options.newton.max_intervals:
        return None
    return pb.other(disc=Discretisation(d.degree, 2 * d.intervals, d.grading, d.breaks))


def solve_verified(pb: Problem, scene: Scene, w0: np.ndarray, method: str, refine: bool = True,
                   options: Options = DEFAULT) -> tuple[Problem, np.ndarray, SolveStats]:
    """:func:`solve_from`, doubling the mesh intervals (if ``refine``) while the answer fails
    the orthonormality check.  Returns the problem it ended on too."""
    while True:
        try:
            w, stats = solve_from(pb, scene, w0, method, options=options)
            return pb, w, stats
        except SolveError as e:
            nxt = finer(pb, options) if e.stage == Stage.VERIFICATION and refine else None
            if nxt is None:
                raise
            w0, pb = resample(pb, e.iterate, nxt), nxt


def _estimate_error(pb: Problem, w: np.ndarray, scene: Scene, values: dict, method: str,
                    options: Options, warm: Warm | None) -> dict:
    """|outputs(d) - outputs(d + 1)| on the same mesh, the d + 1 solve warm-started from w
    (and, along a sweep, from the factors of the previous point's d + 1 solve kept in
    ``warm``: the resampled w is off by the discretisation error only, so chord steps on those
    factors usually converge without a factorisation)."""
    ref = pb.other(disc=pb.disc.refined())
    w_ref, _ = solve_from(ref, scene, resample(pb, w, ref), method, options=options, warm=warm)
    vr = ref.tr.values(w_ref, ref.params(scene))
    return {k: abs(values[k] - vr[k]) for k in OUTPUTS}


def refine(pb: Problem, scene: Scene, w: np.ndarray, stats: SolveStats, *, method: str,
           error_estimate: bool, tol: float | None, options: Options = DEFAULT, warm: Warm | None = None):
    """Estimate the error of a verified w and refine the mesh until it meets ``tol``.

    Returns (pb, w, stats, values, error) on the problem it ended on (error {} without the
    estimate).  With ``tol`` set (and the estimate on), the intervals are doubled while the
    estimated relative error exceeds ``tol``, up to ``max_intervals``; if that is not enough,
    the answer is returned with its estimate and an AccuracyWarning.
    """
    p = pb.params(scene)
    values = pb.tr.values(w, p)
    if not error_estimate:
        return pb, w, stats, values, {}
    t0 = time.process_time()
    iters = stats.iterations
    while True:
        err = _estimate_error(pb, w, scene, values, method, options, warm)
        if tol is None or (relative_error(values, err) <= tol and stats.orthonormality <= tol):
            break
        nxt = finer(pb, options)
        if nxt is None:
            warn(f"at C_Y = {scene.cauchy:g} the estimated relative error "
                 f"{relative_error(values, err):.1e} exceeds tol = {tol:g} even with "
                 f"{pb.disc.intervals} intervals; raise the degree or loosen tol.",
                 AccuracyWarning)
            break
        sign = stats.det_sign
        pb, w, stats = solve_verified(nxt, scene, resample(pb, w, nxt), method, options=options)
        stats = stats.replace(det_sign=stats.det_sign or sign)
        iters += stats.iterations
        values = pb.tr.values(w, p)
    stats = stats.replace(iterations=iters, cpu_s=stats.cpu_s + time.process_time() - t0)
    return pb, w, stats, values, err


# ---------------------------------------------------------------------------
# Starting guesses, resampling, model variants
# ---------------------------------------------------------------------------
def straight_guess(pb: Problem, p: np.ndarray) -> np.ndarray:
    """w of the straight rod carrying only its own weight (the cold start)."""
    st = np.array([M.straight_state(pb.variant, s, p) for s in pb.tr.points()])
    return pb.tr.pack(st, 0.0)


def resample(src: Problem, w: np.ndarray, dst: Problem) -> np.ndarray:
    """Interpolate a solution of ``src`` onto the points of ``dst`` (same variant)."""
    if src.variant != dst.variant:
        raise InputError("cannot resample between different model variants "
                         f"({src.variant.name} -> {dst.variant.name}); use to_variant.",
                         argument="dst")
    X = src.tr.dense(w, dst.tr.points())
    return dst.tr.pack(X, float(w[-1]) if src.variant.spring else 0.0)


def to_variant(src: Problem, w: np.ndarray, dst: Problem, psi0: float = 0.0) -> np.ndarray:
    """Map a solution of ``src`` onto another model variant ``dst`` (any mesh): every state
    by its physical value at dst's points (phi = atan2(c31, c33) for the planar model;
    positions carried over, y = 0 from a planar model).  A start for a Newton solve on dst.

    ``psi0`` (degrees): the scene's angle of incidence.  The planar model of an isotropic rod
    (lam = 1) leaves the section's orientation out; on the 3-D model its material frame is
    turned about the tangent by psi0 (the root frame R_Z(psi0)), so the shear forces and
    curvatures turn with it: N_x = N_xp cos psi0, N_y = -N_xp sin psi0, kappa_x = kappa_yp
    sin psi0, kappa_y = kappa_yp cos psi0, e_x = cos psi0 e_xp + sin psi0 e_Y.
    """
    if src.variant == dst.variant:
        return resample(src, w, dst) if src is not dst else np.array(w, dtype=float)
    X = src.tr.states(w) if src.disc == dst.disc else src.tr.dense(w, dst.tr.points())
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
        sp = src.layout.state.positions
        if sp is not None:
            pos = X[:, sp] if src.variant.spatial else np.stack([X[:, sp.start], np.zeros(m), X[:, sp.start + 1]], 1)
        else:
            p = src.tr.positions(w, dst.tr.points())
            pos = np.stack([p["x"], p["y"], p["z"]], axis=1)
        S = np.hstack([S, pos if dst.variant.spatial else pos[:, [0, 2]]])
    alpha = float(w[-1]) if src.variant.spring else 0.0
    return dst.tr.pack(S, alpha)


def full_variant(v: M.Variant, positions: bool | None = None) -> M.Variant:
    """The 3-D model with weight terms of the same root (and positions, unless changed)."""
    return M.Variant(spatial=True, weight=True, spring=v.spring,
                     positions=v.positions if positions is None else positions)


def lift(eq, positions: bool | None = None, options: Options = DEFAULT) -> tuple[Problem, np.ndarray]:
    """An equilibrium's solution on the 3-D model with weight terms (same mesh), re-solved there.

    Directions a reduced model cannot move in (psi0 and lam out of the plane, W from zero)
    exist on the lifted solution; derivatives, continuation in those parameters and the
    linearised dynamics work on it.
    """
    target = full_variant(eq.variant, positions)
    if eq.variant == target:
        return eq.problem, np.array(eq.w)
    dst = eq.problem.other(variant=target)
    w0 = to_variant(eq.problem, eq.w, dst, eq.scene.psi0)
    w, _ = solve_from(dst, eq.scene, w0, "auto", options=options)
    return dst, w


# ---------------------------------------------------------------------------
# Derivatives shared by continuation, bifurcation and sensitivities
# ---------------------------------------------------------------------------
_LOG_PARAMS = ("cauchy", "eta", "root_stiffness")


def log_coordinate(param: str) -> bool:
    """True for the parameters continued in their logarithm (cauchy, eta, root_stiffness)."""
    return parse_segment(param)[0] in _LOG_PARAMS


def coordinate(param: str, value: float) -> float:
    """Continuation coordinate of a parameter value: ln for cauchy, eta and root_stiffness
    (they span decades; C_Y = 0 maps far below any real point), the value otherwise."""
    if log_coordinate(param):
        return math.log(value) if value > 0 else -50.0
    return float(value)


def parameter(param: str, x: float) -> float:
    """Inverse of :func:`coordinate`."""
    return math.exp(x) if log_coordinate(param) else float(x)


def g_and_dparam(pb: Problem, scene: Scene, param: str, x: float, w: np.ndarray):
    """G(w) and dG/dx at the continuation coordinate x of ``param``; returns (g, dg, p)."""
    sc = scene.with_value(param, parameter(param, x))
    p = pb.params(sc)
    g = pb.tr.residual_vector(w, p)
    Gp = pb.derivatives(w, p)[0].T                      # (n_w, n_p)
    pl = pb.layout.params
    dg = Gp[:, pl.index(param)] * pl.factor(param, p)
    if log_coordinate(param):
        dg *= parameter(param, x)                       # d/d ln(v) = v d/dv
    return g, dg, p
