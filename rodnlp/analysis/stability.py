"""Vibration and stability of an equilibrium: the dynamic Kirchhoff rod linearised about it.

Model (derivation in ``docs/model.md``, "Dynamics about an equilibrium").  In the units of the static problem (lengths
L, forces (EI)_y/L^2, moments (EI)_y/L) and the time unit ``T = sqrt(mu L^4 / (EI)_y)``
(mu the mass per unit length), the balance laws with inertia are

    N' + f = r_tt,        M' + e_z x N = d/dt (J omega),

J = diag(j_x, j_y, j_z) in the material frame, the section's mass moments of inertia per
unit length in units of mu L^2.  The fluid force is the quasi-steady Taylor drag on the
relative velocity, ``f = C_Y |n(e_X - eps v)| n(e_X - eps v) + W e_Z`` with
``n(a) = a - (a . e_z) e_z``, v = r_t and eps = L / (U T).  Linearised about a static
state, a perturbation ~ exp(sigma t) obeys

    (J_s - sigma^2 M - sigma C) dw = 0,

J_s the Jacobian of the static collocation equations of the 3-D model with position states
(so sigma = 0 is exactly the det J test function of the branch points), M the inertia:
``r_tt . e_i`` in the force rows and ``j_i theta_i / B_i`` in the curvature rows (theta
the small rotation of the section, B = (1/lam, 1, 1/eta)), and C the fluid damping
``sqrt(C_Y M_a) e_i . D n(r_t)`` in the force rows, ``D = |n0| I + n0 n0^T / |n0|``,
n0 = n(e_X).  The damping is fixed by one group, the **mass number**
``M_a = rho C_D d L / (2 mu)`` (fluid to structure mass per unit length; C_Y eps =
sqrt(C_Y M_a)); ``M_a = 0`` is the undamped rod.  Weight is a dead load: it enters only
through the rotation of the frame, which J_s already holds.

Both M and C act only on the stage unknowns of each collocation interval, so the
eigenvalues nearest 0 are found by shift-invert Arnoldi (ARPACK) on the few stage
unknowns they touch, each step one banded back-substitution of the condensed factorisation
of J_s (:meth:`rodnlp.numerics.newton.CondensedLU.restricted`).

Stability: no eigenvalue with positive real part among the computed ones (undamped: no
real sigma^2 > 0 and no complex sigma^2), cross-checked with the sign of det J_s, whose
parity counts the real positive eigenvalues.  With ``j_z = 0`` (quasi-static torsion,
the default for a Scene) a torsional mode can have an infinite growth rate (its eigenvalue
leaves through infinity when the twist of the section at frozen centreline is itself
unstable); the parity check catches it and reports it as ``quasi-static torsion``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..numerics.blas import blas_limited
from ..checks import arclengths, whole
from ..limits import MAX_MODES
from ..errors import warn, AccuracyWarning, InputError, SolveError, Stage
from ..lazy import pandas as pd
from ..model import equations as M
from ..model.scene import Dynamics, Scene, Segments, Specimen
from ..numerics.point import full_variant, solve_from, straight_guess, to_variant
from ..numerics.problem import Problem
from ..options import StabilityOptions, check_options
from ..results import Equilibrium, Stability

__all__ = ["Modes", "check_dynamics", "modes", "stability", "stability_at", "lowest_mode", "linear_modes",
           "MODE_KINDS", "LIMIT_DAMPING"]

MODE_KINDS = ("bending about e_x", "bending about e_y", "torsion", "coupled")
"""Kinds of mode, by the share of elastic energy: (1/lam) dkappa_x^2 (bending about e_x),
dkappa_y^2 (about e_y), (1/eta) dtau^2 (torsion); ``coupled`` when no share reaches 3/4."""
_DEFAULTS = StabilityOptions()
LIMIT_DAMPING = 3e-3
"""The fluid damping sqrt(C_Y M_a) that stands for the small-damping limit: the eigenvalues
move from the undamped ones by O(3e-3) at first order.  At psi0 = 0 with R3's weight the
growth of the flutter mode vanishes at C_Y = 481.41559 (481.41568 with a damping of 1e-2,
481.41559 with 1e-3 and 3e-4: converged), and the verdict with :data:`LIMIT_TOL_FACTOR`
changes at 481.4157; a real damping, M_a = 1e-6 (sqrt(C_Y M_a) = 0.022), gives 481.432."""
LIMIT_TOL_FACTOR = 1e-3
"""In the small-damping limit an eigenvalue is unstable above growth_tol LIMIT_TOL_FACTOR
max(1, |sigma|) (1e-10 by default: the growth of a paradox mode is first order in the
damping, ARPACK's error ~1e-11 |sigma|)."""


# ---------------------------------------------------------------------------
# The linearisation
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Linear:
    """J_s factorised, and the stage-local inertia and damping maps."""

    pb: Problem
    w: np.ndarray
    fac: object
    rows: np.ndarray            # stage-block rows M and C write (indices in [0, d n))
    cols: np.ndarray            # stage-block unknowns they read
    Mloc: np.ndarray            # (N, d nr, d nc) block-diagonal over the d stages, times h_k
    Cloc: np.ndarray
    det_sign: float
    E: np.ndarray = field(repr=False)       # (N, d, 3, 3) stage frames, rows e_x, e_y, e_z

    def damped(self, damp: float) -> "_Linear":
        """The same linearisation (one factorisation) with the fluid damping ``damp``."""
        return dataclasses.replace(self, Cloc=_damping_map(self.E, self.pb.tr.h, self.Mloc.shape, damp))


def _frames(Z: np.ndarray, L):
    """Rows e_x, e_y, e_z of the stage frames; Z (..., n) states of layout L (the 3-D model)."""
    ex, ez = Z[..., L.e_x], Z[..., L.e_z]
    return ex, np.cross(ez, ex), ez


def _blockdiag(B: np.ndarray) -> np.ndarray:
    """(N, d, nr, nc) stage blocks -> (N, d nr, d nc) block-diagonal."""
    N, d, nr, nc = B.shape
    out = np.zeros((N, d * nr, d * nc))
    for j in range(d):
        out[:, j * nr:(j + 1) * nr, j * nc:(j + 1) * nc] = B[:, j]
    return out


def _damping_map(E: np.ndarray, h: np.ndarray, shape: tuple, damp: float) -> np.ndarray:
    """The block-diagonal fluid damping ``damp e_i . D n(r_t)`` in the force rows (zero if
    ``damp`` is 0), the shape of the inertia map."""
    N, d = E.shape[:2]
    nr, nc = shape[1] // d, shape[2] // d
    Cb = np.zeros((N, d, nr, nc))
    if damp > 0:
        ez = E[..., 2, :]
        n0 = np.zeros_like(ez)
        n0[..., 0] = 1.0
        n0 = n0 - ez[..., 0:1] * ez
        nn = np.sqrt(ez[..., 1] ** 2 + ez[..., 2] ** 2 + M.DELTA)[..., None, None]
        D = nn * np.eye(3) + np.einsum("kji,kjl->kjil", n0, n0) / nn
        Pn = np.eye(3) - np.einsum("kji,kjl->kjil", ez, ez)
        Cb[:, :, 0:3, 0:3] = damp * np.einsum("kjab,kjbc,kjcd->kjad", E, D, Pn)
    return _blockdiag(Cb * h[:, None, None, None])


def _damping(scene: Scene, dyn: Dynamics) -> float:
    """sqrt(C_Y M_a), or the stand-in :data:`LIMIT_DAMPING` of the small-damping limit."""
    return LIMIT_DAMPING if dyn.damping_limit else math.sqrt(scene.cauchy * dyn.mass_number)


def _linearise(src: Problem, scene: Scene, w_src: np.ndarray, dyn: Dynamics) -> _Linear:
    pb = src.other(variant=full_variant(src.variant, positions=True))
    tr, L = pb.tr, pb.layout.state
    p = pb.params(scene)
    w = to_variant(src, np.asarray(w_src), pb, scene.psi0)
    cn = pb.newton
    g = cn.G(w, p)[0]
    if not np.max(np.abs(g)) <= 1e-11 * (1.0 + np.max(np.abs(w))):   # the mapping is exact; else polish
        w, _ = solve_from(pb, scene, w, "newton")
    fac = cn.factorise(w, p)
    N, d, n = cn.N, cn.d, cn.n
    Xn, Z, _ = cn.split(w)                                 # Z: (N, d, n)
    ex, ey, ez = _frames(Z, L)
    E = np.stack([ex, ey, ez], axis=-2)                    # (N, d, 3, 3): rows e_x, e_y, e_z
    rot = dyn.rotary

    def idx(sl):
        return list(range(sl.start, sl.stop))
    # rows: the force equations (and the curvature equations with rotary inertia); columns:
    # the positions (and e_x, e_z), so local columns 0:3 are x, y, z, 3:6 e_x, 6:9 e_z
    r_loc = np.array(idx(L.forces) + (idx(L.curvatures) if rot else []))
    c_loc = np.array(idx(L.positions) + (idx(L.e_x) + idx(L.e_z) if rot else []))
    nr, nc = r_loc.size, c_loc.size
    Mb = np.zeros((N, d, nr, nc))
    Mb[:, :, 0:3, 0:3] = E                                 # r_tt . e_i
    if rot:
        P = tr.interval_params(p)                          # a graded rod: each interval's own
        lam, eta = P[:, 1, None, None], P[:, 2, None, None]
        # theta_x = -e_y . d e_z, theta_y = e_x . d e_z, theta_z = e_y . d e_x; rows kappa: j_i theta_i / B_i
        Mb[:, :, 3, 6:9] = -lam * dyn.j_x * ey
        Mb[:, :, 4, 6:9] = dyn.j_y * ex
        Mb[:, :, 5, 3:6] = eta * dyn.j_z * ey
    Mloc = _blockdiag(Mb * tr.h[:, None, None, None])
    rows = (np.arange(d)[:, None] * n + r_loc[None, :]).ravel()
    cols = (np.arange(d)[:, None] * n + c_loc[None, :]).ravel()
    Cloc = _damping_map(E, tr.h, Mloc.shape, _damping(scene, dyn))
    return _Linear(pb, w, fac, rows, cols, Mloc, Cloc, fac.det_sign, E)


def _reference_sign(pb: Problem) -> float:
    """Sign of det J_s of the unloaded straight rod (stable) on this problem: the reference of
    the parity check (the layout factor of the sign; computed once per problem)."""
    if "reference_sign" not in pb.memo:
        br = pb.disc.breaks
        sc = Scene(cauchy=0.0, lam=Segments(br, [0.5] * (len(br) + 1)) if br else 0.5, eta=1.0,
                   weight=1.0, psi0=30.0, root_stiffness=1.0 if pb.variant.spring else math.inf)
        p = pb.params(sc)
        w, _ = solve_from(pb, sc, straight_guess(pb, p), "newton")
        pb.memo["reference_sign"] = pb.newton.factorise(w, p).det_sign
    return pb.memo["reference_sign"]


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Modes:
    """The eigenvalues of the linearised dynamics nearest 0, and their mode shapes.

    Attributes
    ----------
    table : DataFrame
        One row per mode, ordered by |sigma|: ``mode``, ``sigma_re``, ``sigma_im``,
        ``growth`` (= Re sigma), ``omega`` (= |Im sigma|), ``damping_ratio``
        (-Re sigma / |sigma|), ``kind`` (:data:`MODE_KINDS`, or ``divergence`` for a real
        eigenvalue with no oscillation is still classified by energy), the energy shares
        ``share_bx``, ``share_by``, ``share_t``, and ``frequency_hz`` for a specimen.
    eigenvalues : ndarray of complex, the sigma of the rows.
    stability : Stability
    dynamics : Dynamics
    """

    eq: Equilibrium
    dynamics: Dynamics
    table: pd.DataFrame
    eigenvalues: np.ndarray
    stability: Stability
    vectors: np.ndarray = field(repr=False)
    problem: Problem = field(repr=False)

    def plot(self, n: int | None = None, amplitude: float = 0.15, **kw):
        """Every mode's shape in 3-D, numbered from 1 (:func:`rodnlp.plot.modes`)."""
        from .. import plot
        return plot.modes(self, n=n, amplitude=amplitude, **kw)

    def __repr__(self) -> str:
        t = self.table
        low = (f"{t.frequency_hz.iloc[0]:.4g} Hz" if "frequency_hz" in t else f"omega {t.omega.iloc[0]:.4g}") \
            if len(t) else "none"
        return (f"Modes({len(t)} modes at C_Y = {self.eq.scene.cauchy:.6g}, lowest {low}; "
                f"{self.stability.verdict}; .table, .mode_shape(k), .plot())")

    def _repr_html_(self) -> str:
        from ..htmlrepr import card
        rows = [("C_Y", self.eq.scene.cauchy), ("modes", len(self.table))]
        return card("rodnlp Modes", rows, self.stability.verdict, self.table)

    def shape(self, mode: int = 0, s: np.ndarray | int = 101) -> pd.DataFrame:
        """Deprecated (it read like pandas' ``.shape``): ``shape(i)`` is ``mode_shape(i + 1)``,
        the mode in row ``i``."""
        import warnings
        warnings.warn("Modes.shape(i) is deprecated: use Modes.mode_shape(k), k the mode number "
                      "(1 = the lowest, the table's `mode` column); shape(i) = mode_shape(i + 1).",
                      FutureWarning, stacklevel=2)
        if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or not 0 <= mode < len(self.table):
            raise InputError(f"`mode` must be in [0, {len(self.table) - 1}], got {mode!r}.", argument="mode")
        return self.mode_shape(int(mode) + 1, s)

    def mode_shape(self, mode: int = 1, s: np.ndarray | int = 101) -> pd.DataFrame:
        """Shape of mode number ``mode`` (1 = the lowest |sigma|, as in the table's ``mode``
        column): centreline displacement (ux, uy, uz) and section rotation (theta_x,
        theta_y, theta_z, fixed frame) along s, real part, scaled to max |u| = 1 (max |theta|
        = 1 for a pure torsion mode)."""
        if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or not 1 <= mode <= len(self.table):
            raise InputError(f"`mode` must be a mode number in [1, {len(self.table)}], got {mode!r}.",
                             argument="mode")
        mode = int(mode) - 1
        s = arclengths("s", s)
        tr, L = self.problem.tr, self.problem.layout.state
        x = self.vectors[:, mode]
        # rotate the phase so that the largest displacement is real: the real part is then the
        # shape at the instant of largest excursion
        pos = tr.states(x)[:, L.positions].ravel()
        k = int(np.argmax(np.abs(pos))) if np.any(pos) else 0
        if abs(pos[k]) > 0:
            x = x * (np.conj(pos[k]) / abs(pos[k]))
        w0 = to_variant(self.eq.problem, np.asarray(self.eq.w), self.problem, self.eq.scene.psi0)
        out = {"s": s}
        for part, name in ((np.real, "re"), (np.imag, "im")):
            X = tr.dense(part(x), s)
            W = tr.dense(w0, s)
            ex, ey, ez = _frames(W, L)
            dex, dez = X[:, L.e_x], X[:, L.e_z]
            th = ((-np.sum(ey * dez, 1))[:, None] * ex + np.sum(ex * dez, 1)[:, None] * ey
                  + np.sum(ey * dex, 1)[:, None] * ez)
            out[name] = (X[:, L.positions], th)
        u, th = out["re"]
        if np.max(np.abs(u)) < 1e-9 * max(np.max(np.abs(th)), 1e-300):
            u, th = out["re"] if np.max(np.abs(out["re"][1])) >= np.max(np.abs(out["im"][1])) else out["im"]
            scale = np.max(np.abs(th))
        else:
            if np.max(np.abs(out["im"][0])) > np.max(np.abs(u)):
                u, th = out["im"]
            scale = np.max(np.abs(u))
        scale = scale if scale > 0 else 1.0
        cols = {"s": s}
        for i, k in enumerate("xyz"):
            cols[f"u{k}"] = u[:, i] / scale
        for i, k in enumerate("xyz"):
            cols[f"theta_{k}"] = th[:, i] / scale
        return pd.DataFrame(cols)


# ---------------------------------------------------------------------------
# The eigenvalue solve
# ---------------------------------------------------------------------------
def check_dynamics(dynamics, specimen=None, scene: Scene | None = None) -> Dynamics:
    """The dynamics to use (the one rule of every entry point): ``dynamics`` if it is a
    Dynamics; if None the scene's own (a specimen's scenes carry the specimen's), else the
    specimen's, else the default ``Dynamics()`` (no rotary inertia, the small-damping limit);
    InputError otherwise."""
    if dynamics is None:
        if scene is not None and scene.dynamics is not None:
            return scene.dynamics
        return specimen.dynamics() if specimen is not None else Dynamics()
    if not isinstance(dynamics, Dynamics):
        raise InputError(f"`dynamics` must be a rodnlp.Dynamics, got {type(dynamics).__name__}.",
                         argument="dynamics")
    return dynamics


def _eigs(lin: _Linear, n_modes: int, seed: int = 7):
    """The eigenvalues sigma nearest 0 of J_s - sigma^2 M - sigma C for about ``n_modes``
    modes, with the reduced vectors q (the stage unknowns M and C read), by shift-invert
    Arnoldi at 0.

    Undamped (C = 0): nu = 1 / sigma^2 are the eigenvalues of q -> R M q (R = the restricted
    J_s^{-1}), one per mode, sigma = +-nu^(-1/2).  Damped: the companion form on (q, sigma q),
    mu = 1/sigma, two eigenvalues per oscillating mode.
    """
    R = lin.fac.restricted(lin.rows, lin.cols)
    N, dr, dc = lin.Mloc.shape
    D = N * dc
    Ml, Cl = lin.Mloc, lin.Cloc
    damped = bool(np.any(Cl))

    def cols(z):
        z = np.asarray(z)
        cplx = np.iscomplexobj(z)
        return (np.stack([z.real, z.imag], axis=1) if cplx else z.reshape(-1, 1)), cplx

    def back(out, cplx):
        return out[:, 0] + 1j * out[:, 1] if cplx else out[:, 0]

    if damped:
        def op(z):
            zz, cplx = cols(z)
            q, y = zz[:D].reshape(N, dc, -1), zz[D:].reshape(N, dc, -1)
            f = np.matmul(Cl, q) + np.matmul(Ml, y)
            return back(np.concatenate([R(f).reshape(D, -1), zz[:D]], axis=0), cplx)
        size, k = 2 * D, 2 * n_modes + 2
    else:
        def op(z):
            zz, cplx = cols(z)
            f = np.matmul(Ml, zz.reshape(N, dc, -1))
            return back(R(f).reshape(D, -1), cplx)
        size, k = D, n_modes + 2
    L = spla.LinearOperator((size, size), matvec=op, dtype=float)
    k = min(k, size - 2)
    v0 = np.random.default_rng(seed).standard_normal(size)
    try:
        # tol 1e-11 (relative) and a 30-vector basis: half the cost of machine precision
        # with 20 vectors, the same stability verdicts and growth rates to 1e-9
        # ARPACK needs k + 1 < ncv <= size (a coarse mesh asked for many modes: k = size - 2)
        ev, V = spla.eigs(L, k=k, which="LM", v0=v0, ncv=min(size, max(2 * k + 1, 30)),
                          tol=1e-11, maxiter=5000)
    except spla.ArpackNoConvergence as e:
        raise SolveError(f"the eigenvalue solve (ARPACK) did not converge ({e}); try fewer modes "
                         "or a finer Discretisation.", stage=Stage.STABILITY) from None
    keep = np.abs(ev) > 1e-14 * np.max(np.abs(ev))
    ev, V = ev[keep], V[:D, keep]
    if damped:
        return 1.0 / ev, V
    # each nu gives the pair sigma = +-nu^(-1/2): keep both (the selection keeps one of each
    # conjugate pair, and both real ones of a divergence)
    sig = np.sqrt(1.0 / ev.astype(complex))
    return np.concatenate([sig, -sig]), np.concatenate([V, V], axis=1)


def _full_vectors(lin: _Linear, sig: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The full perturbations dw of the modes: dw = J_s^{-1} F (sigma C + sigma^2 M) q (one
    solve with the real and imaginary parts of every mode as right-hand sides)."""
    cn = lin.pb.newton
    N, dr, dc = lin.Mloc.shape
    qq = q.reshape(N, dc, -1)
    f = sig[None, None, :] * np.einsum("krc,kcm->krm", lin.Cloc, qq) + \
        (sig ** 2)[None, None, :] * np.einsum("krc,kcm->krm", lin.Mloc, qq)       # (N, dr, m)
    m = sig.size
    rhs = np.zeros((lin.pb.n_w, 2 * m))
    rhs[cn.rows_colloc[:, lin.rows]] = np.concatenate([f.real, f.imag], axis=2)
    x = lin.fac.solve(rhs)
    return x[:, :m] + 1j * x[:, m:]


def _shares(lin: _Linear, x: np.ndarray, scene: Scene) -> np.ndarray:
    """Elastic energy shares (bending about e_x, about e_y, torsion) of mode vectors x."""
    cn, tr, L = lin.pb.newton, lin.pb.tr, lin.pb.layout.state
    N, d, n = cn.N, cn.d, cn.n
    kx, ky, tz = (L.index(k) for k in ("kappa_x", "kappa_y", "tau"))
    P = tr.interval_params(lin.pb.params(scene))                 # each interval's lam, eta
    wq = tr.h[:, None] * tr.B[None, :]
    out = []
    for xi in x.T:
        S = tr.states(xi)[: N * (d + 1)].reshape(N, d + 1, n)[:, 1:, :]   # stage values
        e = np.array([np.sum(wq * np.abs(S[:, :, kx]) ** 2 / P[:, 1, None]),
                      np.sum(wq * np.abs(S[:, :, ky]) ** 2),
                      np.sum(wq * np.abs(S[:, :, tz]) ** 2 / P[:, 2, None])])
        out.append(e / e.sum() if e.sum() > 0 else e)
    return np.array(out).reshape(-1, 3)


@blas_limited
def modes(eq: Equilibrium, n: int = 6, *, dynamics: Dynamics | None = None,
          specimen: Specimen | None = None, options: StabilityOptions | None = None) -> Modes:
    """The lowest modes of vibration of the rod about an equilibrium, and its stability.

    Parameters
    ----------
    eq : Equilibrium
    n : int
        Number of modes (one per conjugate pair; a real eigenvalue is one mode), >= 1.
    dynamics : Dynamics, optional
        Rotary inertia and mass number.  Default: the scene's own (a specimen's scenes carry its
        solid circular section and M_a = rho C_D d L / (2 mu)); otherwise ``Dynamics()`` (no
        rotary inertia, quasi-static torsion, the small-damping limit).
    specimen : Specimen, optional
        Adds ``frequency_hz`` (omega / (2 pi T), T = sqrt(mu L^4 / (EI)_y)).  Default: the
        specimen whose scene ``eq`` solved (``specimen.scene(...)``), if any.
    options : StabilityOptions, optional
        The threshold of the verdict (``growth_tol``).

    Returns
    -------
    Modes

    Examples
    --------
    >>> import rodnlp
    >>> m = rodnlp.modes(rodnlp.solve(rodnlp.Scene(cauchy=0.0)), n=2)
    >>> round(float(m.table.omega[0]), 5)          # clamped-free beam, (beta_1 L)^2
    3.51602
    """
    rows, sig, st, x, pb, dyn = _checked_modes(eq, n, dynamics, specimen, options, True)
    return Modes(eq, dyn, pd.DataFrame(rows), sig, st, x, pb)


def _checked_modes(eq, n, dynamics, specimen, options, vectors: bool | str):
    """:func:`_modes` of an equilibrium after the checks of :func:`modes`' arguments; and the
    dynamics used."""
    if not isinstance(eq, Equilibrium):
        raise InputError(f"`eq` must be a rodnlp.Equilibrium, got {type(eq).__name__}.", argument="eq")
    n = whole("n", n, lo=1, hi=MAX_MODES)
    if specimen is not None and not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen, got {type(specimen).__name__}.",
                         argument="specimen")
    if specimen is not None:               # its units of time and dynamics: the same weight number
        specimen.check_solved(eq.scene, fields=("weight",))
    else:
        specimen = eq.scene.specimen
    opts = check_options(options, StabilityOptions)
    dyn = check_dynamics(dynamics, specimen, eq.scene)
    rows, sig, st, x, pb = _modes(eq.problem, eq.scene, np.asarray(eq.w), dyn, int(n),
                                  specimen.time_unit if specimen is not None else None, opts, vectors=vectors)
    if len(rows) < n:
        warn(f"{len(rows)} modes returned of the {n} asked for: the mesh of {eq.problem.disc.intervals} "
             "interval(s) resolves no more; solve on more intervals for higher modes.",
             AccuracyWarning)
    return rows, sig, st, x, pb, dyn


def _modes(src: Problem, scene: Scene, w: np.ndarray, dyn: Dynamics, n: int, T: float | None,
           opts: StabilityOptions = _DEFAULTS, vectors: bool | str = True, marginal: bool = True,
           lin: _Linear | None = None):
    """The modes computation on a raw solution (see :func:`modes`); ``vectors=False`` (a
    verdict only) skips the mode shapes and energy shares (``kind`` "unclassified");
    ``vectors="least"`` computes them for the least stable mode only (the one the verdict
    names: its row is then as :func:`modes` gives it); ``marginal=False`` skips the
    small-damping check of a stable undamped verdict; ``lin``: the linearisation at
    (w, scene) under ``dyn``, if already made."""
    lin = _linearise(src, scene, w, dyn) if lin is None else lin
    ref = _reference_sign(lin.pb)
    gtol = opts.growth_tol * (LIMIT_TOL_FACTOR if dyn.damping_limit else 1.0)
    k = n
    for _ in range(3):
        sig, q = _eigs(lin, k)
        sig, q = _select(sig, q)
        n_real_unstable = int(np.sum((np.abs(sig.imag) <= 1e-9 * np.abs(sig)) & _unstable(sig, gtol)))
        hidden = (lin.det_sign != ref) != (n_real_unstable % 2 == 1)
        if not hidden or dyn.j_z == 0.0:
            break
        k *= 2          # an unstable real eigenvalue beyond the computed ones: look further
    # the n modes nearest 0, and every unstable one found beyond them
    order = np.argsort(np.abs(sig), kind="stable")
    extra = [i for i in order[n:] if _unstable(sig[i:i + 1], gtol)[0]]
    order = np.concatenate([order[:n], np.array(extra, int)]).astype(int)
    sig, q = sig[order], q[:, order]
    x = _full_vectors(lin, sig, q) if vectors is True else None
    rows = []
    for i, s in enumerate(sig):
        r = dict(mode=i + 1, sigma_re=float(s.real), sigma_im=float(abs(s.imag)), growth=float(s.real),
                 omega=float(abs(s.imag)), damping_ratio=float(-s.real / abs(s)) if s != 0 else math.nan,
                 kind="unclassified", unstable=bool(_unstable(np.array([s]), gtol)[0]))
        if T is not None:
            r["frequency_hz"] = r["omega"] / (2 * math.pi * T)
        rows.append(r)
    if vectors is True:
        for r, sh in zip(rows, _shares(lin, x, scene)):
            _classify(r, sh)
    st = _stability(rows, hidden, dyn, gtol)
    if vectors == "least" and st.least_stable.get("mode", -1) >= 1:
        i = st.least_stable["mode"] - 1            # its row is the dict st.least_stable holds
        _classify(rows[i], _shares(lin, _full_vectors(lin, sig[i:i + 1], q[:, i:i + 1]), scene)[0])
    if st.stable and dyn.undamped and marginal:
        # neutrally stable undamped: is it stable under a small damping too? (else marginal)
        lim = _modes(src, scene, w, dyn.with_mass_number(None), n, None, opts, vectors=False,
                     lin=lin.damped(LIMIT_DAMPING))[2]
        if not lim.stable:
            st = dataclasses.replace(st, kind="marginal", marginal=True)
    return rows, sig, st, x, lin.pb            # rows, not a DataFrame: checks need no pandas


def _classify(row: dict, sh: np.ndarray) -> None:
    """A mode's kind and energy shares into its row (keys in the modes table's order)."""
    kind = MODE_KINDS[int(np.argmax(sh))] if sh.max() >= 0.75 else "coupled"
    unstable = row.pop("unstable")
    hz = row.pop("frequency_hz", None)
    row.update(kind=kind, unstable=unstable, share_bx=float(sh[0]), share_by=float(sh[1]), share_t=float(sh[2]))
    if hz is not None:
        row["frequency_hz"] = hz


def linear_modes(src: Problem, scene: Scene, w: np.ndarray, dyn: Dynamics, n: int = 6):
    """The linearised dynamics at a raw solution w of ``scene`` on ``src``, for a time
    integration that starts along a mode: (w on the 3-D problem with position states, the
    eigenvalues nearest 0 (and every unstable one), their full eigenvectors (columns), that
    problem)."""
    lin = _linearise(src, scene, w, dyn)
    _, sig, _, x, pb = _modes(src, scene, w, dyn, n, None, vectors=True, marginal=False, lin=lin)
    return np.asarray(lin.w), sig, x, pb


def stability_at(pb: Problem, scene: Scene, w: np.ndarray, dynamics: Dynamics | None = None,
                 options: StabilityOptions = _DEFAULTS) -> Stability:
    """:func:`stability` of a raw solution w of ``scene`` on ``pb`` (for continuation)."""
    return _modes(pb, scene, w, check_dynamics(dynamics, scene=scene), options.modes, None, options,
                  vectors=False)[2]


def _unstable(sig: np.ndarray, gtol: float) -> np.ndarray:
    return sig.real > gtol * np.maximum(1.0, np.abs(sig))


def _select(sig: np.ndarray, q: np.ndarray):
    """One eigenvalue of each conjugate pair (Im >= 0), real ones all; sorted by |sigma|."""
    real = np.abs(sig.imag) <= 1e-9 * np.maximum(1.0, np.abs(sig))
    keep = real | (sig.imag > 0)
    sig = np.where(real, sig.real + 0j, sig)
    sig, q = sig[keep], q[:, keep]
    o = np.argsort(np.abs(sig), kind="stable")
    return sig[o], q[:, o]


def _stability(rows: list[dict], hidden: bool, dyn: Dynamics, gtol: float) -> Stability:
    quasi_static = dyn.j_z == 0.0
    unstable = [r for r in rows if r["unstable"]]
    osc = [r["omega"] for r in rows if r["omega"] > gtol * max(1.0, abs(complex(r["sigma_re"], r["omega"])))]
    omega_1 = float(min(osc)) if osc else math.nan
    if hidden:
        # the parity of det J says an unstable real mode is missing from the computed ones:
        # with j_z = 0 the quasi-static torsional mode of infinite growth, otherwise one
        # beyond the modes computed
        kind = "quasi-static torsion" if quasi_static else "divergence"
        g = math.inf if quasi_static else math.nan
        least = {"mode": -1, "growth": g, "omega": 0.0, "kind": kind}
        return Stability(False, len(unstable) + 1, kind, g, least, omega_1, dyn, gtol)
    if not unstable:
        least = max(rows, key=lambda r: r["growth"]) if rows else {}
        return Stability(True, 0, "stable", float(least.get("growth", math.nan)), least, omega_1, dyn, gtol)
    worst = max(unstable, key=lambda r: r["growth"])
    kind = "flutter" if worst["omega"] > gtol * max(1.0, abs(worst["growth"])) else "divergence"
    return Stability(False, len(unstable), kind, float(worst["growth"]), worst, omega_1, dyn, gtol)


@blas_limited
def stability(eq: Equilibrium, *, n: int = 6, dynamics: Dynamics | None = None,
              specimen: Specimen | None = None, options: StabilityOptions | None = None) -> Stability:
    """Is the equilibrium stable?  The :class:`Stability` of :func:`modes` (``n`` modes; the
    same object, without the mode shapes of the modes it does not name)."""
    return _checked_modes(eq, n, dynamics, specimen, options, "least")[2]


def lowest_mode(pb: Problem, scene: Scene, w: np.ndarray, dynamics: Dynamics):
    """(omega^2, real eigenvector x on ``pb``) of the lowest undamped mode at (w, scene): the
    start of the eigenpair a design tracks.  ``pb`` is the 3-D model with positions."""
    _, sig, st, x, _ = _modes(pb, scene, w, dynamics.with_mass_number(0.0), 4, None, marginal=False)
    # the lowest in omega^2 = -sigma^2 among the modes whose sigma^2 is real (a divergence,
    # omega^2 < 0, comes first); a flutter pair has complex sigma^2 and cannot be tracked
    om2 = -(sig ** 2)
    real = np.abs(om2.imag) <= 1e-8 * np.maximum(1.0, np.abs(om2))
    cand = np.flatnonzero(real) if np.any(real) else np.arange(sig.size)
    i = int(cand[np.argmin(om2.real[cand])])
    v = x[:, i]
    k = int(np.argmax(np.abs(v)))
    v = np.real(v * np.conj(v[k]) / abs(v[k]))
    return float(-(sig[i] ** 2).real), v / np.max(np.abs(v))
