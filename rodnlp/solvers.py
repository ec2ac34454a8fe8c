"""Solving the collocation system: Newton or IPOPT, verification, error estimate.

The public entry point is :func:`solve`.  A returned :class:`Equilibrium` has always
been verified (finite, collocation residual small, material frame orthonormal); any
failure raises :class:`rodnlp.SolveError` saying what failed and what to try.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import model as M
from .collocation import OUTPUTS, Discretisation, Transcription, param_vector, transcription
from .errors import InputError, SolveError
from .scene import Scene

__all__ = ["Equilibrium", "solve", "METHODS", "AccuracyWarning"]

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
RAMP_FROM = 1.0
"""A cold solve above this C_Y ramps the load up from it (see :func:`solve`)."""
DEFAULT_TOL = 1e-8
"""Default target of the estimated relative error of R and the tip coordinates."""


class AccuracyWarning(UserWarning):
    """The error estimate exceeds the requested tolerance at the finest mesh allowed."""


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise InputError(f"`method` must be one of {', '.join(METHODS)}, got {method!r}.")
    return method


def _check_disc(disc) -> Discretisation:
    if disc is None:
        return Discretisation()
    if not isinstance(disc, Discretisation):
        raise InputError(f"`disc` must be a rodnlp.Discretisation, got {type(disc).__name__}.")
    return disc


# ---------------------------------------------------------------------------
# Low level: one solve of G(w, p) = 0 from a start w0
# ---------------------------------------------------------------------------
@dataclass
class _Attempt:
    w: np.ndarray | None
    method: str
    iterations: int
    status: str
    residual: float


def _residual(tr: Transcription, w: np.ndarray, p: np.ndarray) -> float:
    """Max collocation residual relative to 1 + max |w| (a scale-free measure)."""
    g = tr.G(w, p).full().ravel()
    if not np.all(np.isfinite(g)):
        return math.inf
    return float(np.max(np.abs(g)) / (1.0 + np.max(np.abs(w))))


def _run(tr: Transcription, w0: np.ndarray, p: np.ndarray, method: str) -> _Attempt:
    if method == "newton":
        r = tr.newton()(w0, p)
        w, it, status = r.w, r.iterations, r.status
    elif method == "rootfinder":
        rf = tr.rootfinder()
        w = rf(w0, p).full().ravel()
        st = rf.stats()
        it, status = int(st.get("iter_count", -1)), str(st.get("return_status", "?"))
    else:
        solver = tr.ipopt()
        sol = solver(x0=w0, p=p, lbg=0.0, ubg=0.0)
        w = sol["x"].full().ravel()
        st = solver.stats()
        it, status = int(st.get("iter_count", -1)), str(st.get("return_status", "?"))
    res = _residual(tr, w, p) if np.all(np.isfinite(w)) else math.inf
    # Accept on the verified residual, not on the solver's own flag: Newton may stop at
    # max_iter with a solution that is exact to rounding when the states are large.
    return _Attempt(w if res <= RESIDUAL_TOL else None, method, it, status, res)


def _attempt(tr: Transcription, w0: np.ndarray, p: np.ndarray, method: str) -> list[_Attempt]:
    """Try the method(s); the last attempt in the list is the one that counts."""
    if method == "auto":
        # the planar model has 4 states: there CasADi's sparse LU beats the condensation
        # overhead (2x in studies/speed_vs_error.py); the 3-D model is 2-3x faster condensed
        order = ("newton" if tr.variant.spatial else "rootfinder", "ipopt")
    else:
        order = (method,)
    tries = []
    for m in order:
        a = _run(tr, w0, p, m)
        tries.append(a)
        if a.w is not None:
            break
    return tries


# ---------------------------------------------------------------------------
# Starting guesses and resampling
# ---------------------------------------------------------------------------
def straight_guess(tr: Transcription, p: np.ndarray) -> np.ndarray:
    """w of the straight rod carrying only its own weight (the cold start)."""
    st = np.array([M.straight_state(tr.variant, s, p) for s in tr.points()])
    return tr.pack(st, 0.0)


def dense_states(tr: Transcription, w: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Collocation polynomial of the states at arclengths ``s``, shape (len(s), n_state)."""
    full, _ = tr._basis
    X = tr.states(w)
    d = tr.disc.degree
    k, t = tr.locate(s)
    L = np.stack([P(t) for P in full], axis=1)              # (m, d+1)
    idx = k[:, None] * (d + 1) + np.arange(d + 1)[None, :]  # (m, d+1)
    return np.einsum("mr,mrn->mn", L, X[idx])


def resample(src: Transcription, w: np.ndarray, dst: Transcription) -> np.ndarray:
    """Interpolate a solution of ``src`` onto the points of ``dst`` (same variant)."""
    if src.variant != dst.variant:
        raise InputError("cannot resample between different model variants "
                         f"({src.variant.name} -> {dst.variant.name}).")
    X = dense_states(src, w, dst.points())
    return dst.pack(X, float(w[-1]) if src.variant.spring else 0.0)


def to_variant(src: Transcription, w: np.ndarray, dst: Transcription) -> np.ndarray:
    """Map a solution of ``src`` onto another model variant ``dst`` (any mesh): every state
    by its physical value at dst's points (phi = atan2(c31, c33) for the planar model;
    positions carried over, y = 0 from a planar model).  A start for a Newton solve on dst."""
    X = dense_states(src, w, dst.points())
    q = M.physical(src.variant, X.T)
    m = X.shape[0]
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
            p = _positions(src, w, dst.points())
            pos = np.stack([p["x"], p["y"], p["z"]], axis=1)
        S = np.hstack([S, pos if dst.variant.spatial else pos[:, [0, 2]]])
    alpha = float(w[-1]) if src.variant.spring else 0.0
    return dst.pack(S, alpha)


# ---------------------------------------------------------------------------
# The solution object
# ---------------------------------------------------------------------------
@dataclass
class Equilibrium:
    """A verified equilibrium of the rod.

    Attributes
    ----------
    scene : Scene
        The loading case.
    variant : rodnlp.model.Variant
        The model that was solved (the smallest exact one for the scene by default).
    disc : Discretisation
        The collocation settings.
    w : ndarray, shape (n_w,)
        The NLP unknowns, interval by interval (see :mod:`rodnlp.collocation`).
    values : dict
        Outputs R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s (NOTES.md units).
    error : dict
        Estimated absolute error of each output: the difference from a solve of degree
        d + 1 on the same mesh (empty if the estimate was switched off).
    stats : dict
        method, iterations, solver status, residual, orthonormality, cpu time.
    """

    scene: Scene
    variant: M.Variant
    disc: Discretisation
    w: np.ndarray
    values: dict
    stats: dict
    error: dict = field(default_factory=dict)

    # named outputs ---------------------------------------------------------
    @property
    def R(self) -> float:
        """Reconfiguration number, integral of sin(theta)^3 over s (Eq. 20)."""
        return self.values["R"]

    @property
    def x_tip(self) -> float:
        """Tip X coordinate / L (downstream)."""
        return self.values["x_tip"]

    @property
    def y_tip(self) -> float:
        """Tip Y coordinate / L (out of plane)."""
        return self.values["y_tip"]

    @property
    def z_tip(self) -> float:
        """Tip Z coordinate / L (along the undeformed rod)."""
        return self.values["z_tip"]

    @property
    def root_torque(self) -> float:
        """Root torque M(0) . e_Z in units (EI)_y / L."""
        return self.values["root_torque"]

    @property
    def root_twist(self) -> float:
        """Twist at the root tau(0) L."""
        return self.values["root_twist"]

    @property
    def alpha_s(self) -> float:
        """Root rotation of the spring (rad); 0 for a rigid clamp."""
        return self.values["alpha_s"]

    @property
    def max_error(self) -> float:
        """Largest estimated relative error over R and the tip coordinates (nan if none)."""
        if not self.error:
            return math.nan
        return max(self.error[k] / max(abs(self.values[k]), 1e-3)
                   for k in ("R", "x_tip", "y_tip", "z_tip"))

    @property
    def transcription(self) -> Transcription:
        return transcription(self.variant, self.disc)

    # dense output ----------------------------------------------------------
    def profile(self, s: np.ndarray | int | None = None) -> pd.DataFrame:
        """Physical quantities along the rod as a DataFrame, one row per arclength.

        Parameters
        ----------
        s : array_like or int, optional
            Arclengths in [0, 1], or a number of equally spaced points.  Default:
            every collocation point and mesh node.

        Returns
        -------
        DataFrame with columns s, x, y, z, N_x, N_y, T, kappa_x, kappa_y, tau,
        c11 ... c33 (rows of the frame e_x, e_y, e_z), sin_theta and M_Z.
        States are the collocation polynomials; x, y, z are their exact integrals of e_z.
        """
        tr = self.transcription
        if s is None:
            s = tr.points()
        elif np.isscalar(s):
            s = np.linspace(0.0, 1.0, int(s))
        s = np.asarray(s, dtype=float)
        if s.ndim != 1 or np.any(~np.isfinite(s)) or np.any(s < 0) or np.any(s > 1):
            raise InputError("`s` must be a 1-D array of arclengths in [0, 1].")
        X = dense_states(tr, self.w, s)
        q = M.physical(self.variant, X.T)
        cols = {"s": s}
        cols.update(_positions(tr, self.w, s))
        for name in ("N_x", "N_y", "T", "kappa_x", "kappa_y", "tau",
                     "c11", "c12", "c13", "c21", "c22", "c23", "c31", "c32", "c33"):
            v = np.asarray(q[name], dtype=float)
            cols[name] = np.broadcast_to(v, s.shape).copy()
        cols["sin_theta"] = np.sqrt(cols["c32"] ** 2 + cols["c33"] ** 2)
        p = param_vector(self.scene)
        cols["M_Z"] = (cols["kappa_x"] / p[1] * cols["c13"] + cols["kappa_y"] * cols["c23"]
                       + cols["tau"] / p[2] * cols["c33"])
        return pd.DataFrame(cols)

    def row(self) -> dict:
        """Scene, outputs, error estimates and statistics as one flat dict (a sweep row)."""
        r = dict(self.scene.as_dict())
        r.update(self.values)
        for k, v in self.error.items():
            r[f"err_{k}"] = v
        r.update(model=self.variant.name, degree=self.disc.degree, intervals=self.disc.intervals,
                 method=self.stats["method"],
                 iterations=self.stats["iterations"], residual=self.stats["residual"],
                 orthonormality=self.stats["orthonormality"], cpu_s=self.stats["cpu_s"])
        return r

    def summary(self) -> str:
        """A readable multi-line summary."""
        sc = self.scene
        lines = [f"rodnlp equilibrium  (model {self.variant.name}, degree {self.disc.degree}, "
                 f"{self.disc.intervals} intervals)",
                 f"  C_Y = {sc.cauchy:g}  lambda = {sc.lam:g}  eta = {sc.eta:g}  W = {sc.weight:g}  "
                 f"psi0 = {sc.psi0:g} deg  k_s L/(EI)_y = {sc.root_stiffness:g}"]
        for k in OUTPUTS:
            if k == "alpha_s" and sc.rigid_root:
                continue
            err = f"   (est. error {self.error[k]:.1e})" if k in self.error else ""
            lines.append(f"  {k:<12s} = {self.values[k]: .12g}{err}")
        st = self.stats
        lines.append(f"  solved by {st['method']} in {st['iterations']} iterations, "
                     f"residual {st['residual']:.1e}, frame orthonormal to "
                     f"{st['orthonormality']:.1e}, {1e3 * st['cpu_s']:.1f} ms CPU")
        return "\n".join(lines)

    def __repr__(self) -> str:
        v = self.values
        return (f"Equilibrium(R={v['R']:.6g}, x_tip={v['x_tip']:.6g}, y_tip={v['y_tip']:.6g}, "
                f"z_tip={v['z_tip']:.6g}, model={self.variant.name!r})")


def _positions(tr: Transcription, w: np.ndarray, s: np.ndarray) -> dict:
    """x, y, z at arclengths s: exact integrals of the collocation e_z (or position states)."""
    X = tr.states(w)
    d, N = tr.disc.degree, tr.disc.intervals
    q = M.physical(tr.variant, X.T)
    ez = np.stack([np.broadcast_to(np.asarray(q[c], dtype=float), (X.shape[0],))
                   for c in ("c31", "c32", "c33")], axis=1)
    # node positions by quadrature, then the partial integral inside each interval
    gauss = np.array([[k * (d + 1) + j for j in range(1, d + 1)] for k in range(N)])
    incr = tr.h[:, None] * np.einsum("j,kjc->kc", tr.B, ez[gauss])
    nodes = np.vstack([np.zeros(3), np.cumsum(incr, axis=0)])
    _, integ = tr._basis
    k, t = tr.locate(s)
    I = np.stack([P(t) for P in integ], axis=1)                    # (m, d)
    pos = nodes[k] + tr.h[k][:, None] * np.einsum("mj,mjc->mc", I, ez[gauss[k]])
    return {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}


def _orthonormality(tr: Transcription, w: np.ndarray) -> float:
    if not tr.variant.spatial:
        return 0.0  # the planar frame is built from an angle: orthonormal by construction
    # At the mesh nodes (order 2d); the Gauss-point values are only order d + 1.
    X = tr.states(w)[:: tr.disc.degree + 1]
    ex, ez = X[:, 6:9], X[:, 9:12]
    dev = np.concatenate([np.abs(np.sum(ex * ex, 1) - 1), np.abs(np.sum(ez * ez, 1) - 1),
                          np.abs(np.sum(ex * ez, 1))])
    return float(dev.max())


# ---------------------------------------------------------------------------
# Solving with verification and (if needed) continuation from a small load
# ---------------------------------------------------------------------------
def _fail_message(scene: Scene, tries: list[_Attempt]) -> str:
    parts = "; ".join(f"{a.method}: {a.status} after {a.iterations} iterations, "
                      f"residual {a.residual:.1e}" for a in tries)
    return (f"the equilibrium solve did not converge at C_Y = {scene.cauchy:g} "
            f"(lam = {scene.lam:g}, eta = {scene.eta:g}, W = {scene.weight:g}, "
            f"psi0 = {scene.psi0:g}) [{parts}]. Try a sweep from a smaller C_Y "
            "(rodnlp.sweep), method='ipopt', or a finer Discretisation.")


def solve_w(tr: Transcription, scene: Scene, w0: np.ndarray, method: str) -> tuple[np.ndarray, dict]:
    """Solve from w0 and verify; return (w, stats) or raise SolveError."""
    p = param_vector(scene)
    if method == "newton" or (method == "auto" and tr.variant.spatial):
        tr.newton()  # built once per transcription; not part of the solve time
    elif method in ("rootfinder", "auto"):
        tr.rootfinder()
    t0 = time.process_time()
    tries = _attempt(tr, w0, p, method)
    a = tries[-1]
    if a.w is None:
        raise SolveError(_fail_message(scene, tries), stage=a.method, scene=scene,
                         details={"tries": [vars(t) | {"w": None} for t in tries]})
    ortho = _orthonormality(tr, a.w)
    if not ortho <= ORTHO_TOL:
        raise SolveError(
            f"the solution at C_Y = {scene.cauchy:g} failed verification: the material frame "
            f"is orthonormal only to {ortho:.1e} (limit {ORTHO_TOL:g}). The mesh is too coarse "
            "for this load; use more intervals or a higher degree (rodnlp.Discretisation).",
            stage="verification", scene=scene, details={"orthonormality": ortho, "w": a.w})
    stats = {"method": a.method, "iterations": sum(t.iterations for t in tries),
             "status": a.status, "residual": a.residual, "orthonormality": ortho,
             "cpu_s": time.process_time() - t0}
    return a.w, stats


def _values(tr: Transcription, w: np.ndarray, scene: Scene) -> dict:
    y = tr.outputs(w, param_vector(scene)).full().ravel()
    return {k: float(v) for k, v in zip(OUTPUTS, y)}


def _estimate_error(tr: Transcription, w: np.ndarray, scene: Scene, values: dict,
                    method: str) -> dict:
    """|outputs(d) - outputs(d + 1)| on the same mesh, the d + 1 solve warm-started from w."""
    ref = transcription(tr.variant, tr.disc.refined())
    w_ref, _ = solve_w(ref, scene, resample(tr, w, ref), method)
    vr = _values(ref, w_ref, scene)
    return {k: abs(values[k] - vr[k]) for k in OUTPUTS}


def relative_error(values: dict, error: dict) -> float:
    """Largest error of R and the tip coordinates relative to max(|value|, 1e-3)."""
    return max(error[k] / max(abs(values[k]), 1e-3) for k in ("R", "x_tip", "y_tip", "z_tip"))


def finer(tr: Transcription) -> Transcription | None:
    """The same model on twice as many intervals, or None past MAX_INTERVALS."""
    d = tr.disc
    if 2 * d.intervals > MAX_INTERVALS:
        return None
    return transcription(tr.variant, Discretisation(d.degree, 2 * d.intervals, d.grading))


def solve_verified(tr: Transcription, scene: Scene, w0: np.ndarray, method: str,
                   refine: bool = True) -> tuple[Transcription, np.ndarray, dict]:
    """solve_w, refining the mesh (if ``refine``) when the answer fails the orthonormality check."""
    while True:
        try:
            w, stats = solve_w(tr, scene, w0, method)
            return tr, w, stats
        except SolveError as e:
            nxt = finer(tr) if e.stage == "verification" and refine else None
            if nxt is None:
                raise
            w0, tr = resample(tr, e.details["w"], nxt), nxt


def finish(tr: Transcription, scene: Scene, w: np.ndarray, stats: dict, *, method: str,
           error_estimate: bool, tol: float | None) -> Equilibrium:
    """Estimate the error of a verified w, refine the mesh until it meets ``tol``, wrap it.

    With ``tol`` set (and the estimate on), the intervals are doubled while the
    estimated relative error exceeds ``tol``, up to MAX_INTERVALS; if that is not
    enough, the answer is returned with its estimate and an AccuracyWarning.
    """
    values = _values(tr, w, scene)
    if not error_estimate:
        return Equilibrium(scene, tr.variant, tr.disc, w, values, stats, {})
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
                          AccuracyWarning, stacklevel=3)
            break
        tr, w, stats = solve_verified(nxt, scene, resample(tr, w, nxt), method)
        iters += stats["iterations"]
        values = _values(tr, w, scene)
    stats = dict(stats, iterations=iters, cpu_s=stats["cpu_s"] + time.process_time() - t0)
    return Equilibrium(scene, tr.variant, tr.disc, w, values, stats, err)


def _check_tol(tol: float | None) -> float | None:
    if tol is None:
        return None
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 1e-13 <= tol <= 1e-1:
        raise InputError(f"`tol` must be a number in [1e-13, 0.1] or None, got {tol!r}.")
    return float(tol)


def solve(scene: Scene, *, disc: Discretisation | None = None, method: str = "auto",
          guess: Equilibrium | None = None, error_estimate: bool = True,
          tol: float | None = DEFAULT_TOL, full_model: bool = False,
          positions: bool = False) -> Equilibrium:
    """Static equilibrium of the rod for one scene.

    Parameters
    ----------
    scene : Scene
        The loading case.
    disc : Discretisation, optional
        Collocation settings (default ``Discretisation()``: degree 5, 24 intervals graded toward the root).
    method : {"auto", "newton", "rootfinder", "ipopt"}
        ``newton``: Newton's method on the square collocation system with the stage
        unknowns condensed out; ``rootfinder``: CasADi's Newton rootfinder on it;
        ``ipopt``: IPOPT with a zero objective on the same equations; ``auto``
        (default): ``newton`` (``rootfinder`` for the planar model), then IPOPT from the
        same start if that fails.
    guess : Equilibrium, optional
        Warm start (same model variant and discretisation, or it is resampled).
        Without one, the straight rod is the start for C_Y <= 1; above that the load is
        ramped up from C_Y = 1 in steps of 1.5x (halved on failure), so that the answer is
        on the branch that grows continuously from the unloaded rod.
    error_estimate : bool
        Also solve with degree d + 1 on the same mesh and report the differences as
        ``eq.error`` (the error of the degree-d answer, which is returned).
    tol : float or None
        Target of the estimated relative error of R and the tips (relative to
        max(|value|, 1e-3)); the mesh intervals are doubled until it is met (default
        1e-8), and also when a solution fails the orthonormality check.  ``None`` keeps
        ``disc`` as given (a failed check then raises).
    full_model : bool
        Solve the full 3-D model with weight and position states whatever the scene
        (for checks; the default picks the smallest exact model).
    positions : bool
        Carry the centreline as states rather than computing it by quadrature.

    Returns
    -------
    Equilibrium

    Raises
    ------
    InputError
        Bad arguments.
    SolveError
        No converged, verified solution; the message says what to try.

    Examples
    --------
    >>> import rodnlp
    >>> eq = rodnlp.solve(rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0))
    >>> round(eq.R, 6) > 0
    True
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.")
    disc = _check_disc(disc)
    method = _check_method(method)
    tol = _check_tol(tol)
    variant = M.variant_for(scene, full=full_model, positions=positions)
    tr = transcription(variant, disc)
    if guess is not None and not isinstance(guess, Equilibrium):
        raise InputError(f"`guess` must be an Equilibrium, got {type(guess).__name__}.")
    if guess is not None and guess.variant == variant:
        w0 = guess.w if guess.disc == disc else resample(guess.transcription, guess.w, tr)
        tr, w, stats = solve_verified(tr, scene, w0, method, refine=tol is not None)
    elif scene.cauchy <= RAMP_FROM:
        tr, w, stats = solve_verified(tr, scene, straight_guess(tr, param_vector(scene)), method,
                                      refine=tol is not None)
    else:
        # Above small loads the equations have other, unphysical solutions (a soft spring
        # root wound round, say) that Newton from the straight rod can land on; ramping the
        # load from C_Y = RAMP_FROM keeps to the branch that grows from the unloaded rod.
        from .continuation import ramp
        tr, w, stats = ramp(tr, scene, method, refine=tol is not None)
    return finish(tr, scene, w, stats, method=method, error_estimate=error_estimate, tol=tol)
