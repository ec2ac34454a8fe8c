"""Newton's method on the collocation system with the stage unknowns condensed out.

The square system of :mod:`rodnlp.numerics.collocation` has, per interval k, the node state X_k
(n unknowns) and the stage values Z_k at the d Gauss points (d n unknowns), joined by
the collocation equations R_k(X_k, Z_k) = 0 (d n) and continuity
X_{k+1} = D_0 X_k + sum_j D_j Z_kj (n).  Linearised, each interval's stage correction
follows from its own node correction,

    dZ_k = a_k + A_k dX_k,    [a_k | A_k] = -J_Z,k^{-1} [R_k | J_X,k]   (d n x d n solves),

so continuity becomes dX_{k+1} = Phi_k dX_k + phi_k, and with the boundary conditions
only the (N + 1) n node corrections remain: a block-banded system solved by LAPACK's
banded LU with partial pivoting (stable, unlike shooting through the Phi_k products).
The d n x d n solves of all intervals are one batched numpy call.  This is the same
Newton step as on the full system (same equations, same Jacobian), at a fraction of the
cost of a general sparse LU of the whole system.  A backtracking line search on the
max-norm of the residual guards the first iterations.

The linear algebra has one contract: :meth:`CondensedNewton.factorise` returns a
:class:`CondensedLU` of J (optionally with the stage blocks shifted, for the eigenvalue
solves of :mod:`rodnlp.analysis.stability`), which solves any number of right-hand sides and
reports the condition estimate and the sign of det J when asked;
:meth:`CondensedNewton.solve_linear` wraps one factorisation and one solve in a
:class:`LinearSolution`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import lapack

from ..errors import SolverStatus
from ..model.layout import LOCAL_PARAMS
from ..options import NewtonOptions
from .kernels import CollocationKernels, FastFunction

NEWTON_DEFAULTS = NewtonOptions()

__all__ = ["CondensedNewton", "CondensedLU", "LinearSolution", "NewtonResult", "FastFunction"]


@dataclass(frozen=True)
class NewtonResult:
    """The end of one Newton run: the iterate, iterations, status and max-norm residual."""

    w: np.ndarray
    iterations: int
    success: bool
    status: SolverStatus
    residual: float
    det_sign: float | None = None
    """Sign of det J at the last factorised iterate (None if no step was taken): with chord
    steps that iterate may be the starting guess, so a caller that needs the sign at w
    itself confirms it (:meth:`rodnlp.analysis.continuation.Path.make_exact`)."""
    factorisations: int = 0
    """Jacobian factorisations made (the steps that reused one are chord steps)."""
    factors: "CondensedLU | None" = field(default=None, repr=False, compare=False)
    """The factorisation the iteration ended with (to start a later solve on, ``start``)."""


@dataclass(frozen=True)
class LinearSolution:
    """The solution of J X = rhs, shape (n_w, m), with the figures asked for.

    ``rcond`` is the LAPACK 1-norm reciprocal condition estimate of the condensed matrix
    after row and column equilibration (None unless asked); ``det_sign`` the sign of det J
    up to a factor fixed by the layout.
    """

    x: np.ndarray
    rcond: float | None = None
    det_sign: float | None = None


class CondensedLU:
    """One condensed factorisation of J = dG/dw (or of J with shifted stage blocks).

    Built by :meth:`CondensedNewton.factorise`; :meth:`solve` takes any number of
    right-hand sides.  The stage blocks J_Z,k are solved together with the first
    right-hand side (one LAPACK ``dgesv`` per interval); later ones reuse their LU factors.
    """

    def __init__(self, cn: "CondensedNewton", stage_lu: list, A_k: np.ndarray, a0: np.ndarray | None,
                 band: np.ndarray, piv: np.ndarray, scale: tuple[np.ndarray, np.ndarray] | None,
                 anorm: float | None, det_sign: float, jump: np.ndarray | None = None) -> None:
        self._cn, self._stage_lu, self._A, self._a0 = cn, stage_lu, A_k, a0
        self._jump = jump
        """Continuity factors (N, n) of a graded rod (None: all 1)."""
        self._lu, self._piv, self._scale, self._anorm = band, piv, scale, anorm
        self.det_sign = det_sign
        """Sign of det J, up to a factor fixed by the layout (the same along a branch): the
        product of the signs of det J_Z,k and of the condensed matrix, read off their LU
        factors; it flips where a real eigenvalue of J crosses zero."""

    @functools.cached_property
    def rcond(self) -> float:
        """Reciprocal 1-norm condition estimate of the equilibrated condensed matrix.

        It vanishes where J is singular (folds, branch points): the condensed matrix is
        the Schur complement of J for the well-conditioned stage blocks.  Only available
        when the factorisation was made with ``equilibrate=True``.
        """
        if self._anorm is None:
            raise RuntimeError("rcond needs a factorisation made with equilibrate=True")
        cn = self._cn
        rc, _ = lapack.dgbcon(cn.kl, cn.ku, self._lu, self._piv, self._anorm)
        return float(rc)

    def _stage(self, rc: np.ndarray) -> np.ndarray:
        """J_Z,k^{-1} rc_k for all intervals from the stored LU factors; rc shape (N, d n, m)."""
        out = np.empty_like(rc)
        for k, (lu, piv) in enumerate(self._stage_lu):
            out[k], _ = lapack.dgetrs(lu, piv, rc[k])
        return out

    def solve(self, rhs: np.ndarray, *, _a_k: np.ndarray | None = None) -> np.ndarray:
        """Solve J X = rhs; ``rhs`` shape (n_w,) or (n_w, m) in the row order of G, the result
        in the order of w with the same shape."""
        vec = rhs.ndim == 1
        rhs = rhs.reshape(-1, 1) if vec else rhs
        cn = self._cn
        N, d, n, off, m = cn.N, cn.d, cn.n, cn.off, rhs.shape[1]
        a_k = self._stage(rhs[cn.rows_colloc]) if _a_k is None else _a_k     # (N, dn, m)
        phi = np.einsum("j,kjnc->knc", cn.Dz, a_k.reshape(N, d, n, m))
        if self._jump is not None:
            phi = self._jump[:, :, None] * phi
        phi = phi + rhs[cn.rows_cont]
        b = np.zeros((cn.size, m))
        i = 0
        for rows in (cn.rows_root, cn.rows_spring):
            b[i: i + rows.size] = rhs[rows]
            i += rows.size
        b[i: i + N * n] = phi.reshape(N * n, m)
        i += N * n
        b[i: i + cn.m1] = rhs[cn.rows_tip]
        if self._scale is not None:
            b *= self._scale[0][:, None]
        u, info = lapack.dgbtrs(self._lu, cn.kl, cn.ku, b, self._piv, overwrite_b=True)
        if self._scale is not None:
            u = u * self._scale[1][:, None]
        dalpha = u[0] if off else np.zeros(m)
        dX = u[off:].reshape(N + 1, n, m)
        dZ = (a_k + np.einsum("kmn,knc->kmc", self._A, dX[:N])).reshape(N, d, n, m)
        blocks_w = np.concatenate([dX[:N, None], dZ], axis=1).reshape(N * (d + 1), n, m)
        out = np.concatenate([blocks_w, dX[N:]], axis=0).reshape(-1, m)
        out = np.vstack([out, dalpha.reshape(1, m)]) if off else out
        return out[:, 0] if vec else out

    def restricted(self, rows: np.ndarray, cols: np.ndarray):
        """The map v -> (J^{-1} F v) restricted to some stage unknowns, built once.

        F puts, in every interval k, the entries v_k (shape (r, m)) into the collocation
        rows ``rows`` of the interval's stage block (indices in [0, d n)); the result keeps,
        in every interval, the stage unknowns ``cols`` (indices in [0, d n)), shape
        (N, c, m).  The eigenvalue solves of :mod:`rodnlp.analysis.stability` act only on such
        stage-local terms (inertia, damping), so their Arnoldi vectors live on these few
        unknowns and each application costs one banded back-substitution.
        """
        cn = self._cn
        N, d, n = cn.N, cn.d, cn.n
        rows, cols = np.asarray(rows), np.asarray(cols)
        unit = np.zeros((d * n, rows.size))
        unit[rows, np.arange(rows.size)] = 1.0
        S = self._stage(np.broadcast_to(unit, (N, d * n, rows.size)).copy())       # (N, dn, r)
        S_phi = np.einsum("j,kjnr->knr", cn.Dz, S.reshape(N, d, n, rows.size))      # (N, n, r)
        if self._jump is not None:
            S_phi = self._jump[:, :, None] * S_phi
        S_sel, A_sel = S[:, cols, :], self._A[:, cols, :]
        i0 = cn.m0                                            # first continuity row
        lu, piv, kl, ku, off, size = self._lu, self._piv, cn.kl, cn.ku, cn.off, cn.size
        if self._scale is not None:
            raise RuntimeError("restricted solves need a factorisation without equilibration")

        def apply(v: np.ndarray) -> np.ndarray:
            # batched matmul, not einsum: these small products are the hot path of the
            # eigenvalue solves (about 40 applications per stability check)
            m = v.shape[2]
            b = np.zeros((size, m))
            b[i0: i0 + N * n] = np.matmul(S_phi, v).reshape(N * n, m)
            u, _ = lapack.dgbtrs(lu, kl, ku, b, piv, overwrite_b=True)
            dX = u[off:off + N * n].reshape(N, n, m)
            return np.matmul(S_sel, v) + np.matmul(A_sel, dX)

        return apply

    def first_solution(self, rhs: np.ndarray) -> np.ndarray:
        """Solve for the right-hand side the factorisation was made with (no stage inverse)."""
        return self.solve(rhs, _a_k=self._a0)


class CondensedNewton:
    """Newton solver and condensed linear algebra for one Transcription; built once.

    The Jacobian blocks are those of the transcription's own interval function
    (:attr:`rodnlp.numerics.collocation.Transcription.collocation`) and root conditions,
    differentiated here: the discrete equations are written once.  It keeps no state between
    calls: a caller that wants the next solve to start on this one's factorisation passes it
    back (``start``), so the same call gives the same answer and iteration count whatever ran
    before.  Its evaluation buffers are reused by every call, so one object serves one thread
    (:mod:`rodnlp.numerics.cache`).
    """

    def __init__(self, tr, *, compile_after: int | None | str = "hot") -> None:
        self.tr = tr
        d, N, n = tr.disc.degree, tr.disc.intervals, tr.variant.n_state
        self.d, self.N, self.n = d, N, n
        x = ca.SX.sym("x", n)
        p = ca.SX.sym("p", len(LOCAL_PARAMS))
        a = ca.SX.sym("a")
        self.kernels = CollocationKernels(tr, compile_after=compile_after)
        """The residual and the interval Jacobians, compiled once hot (:mod:`rodnlp.numerics.kernels`;
        ``compile_after`` Jacobian evaluations, 0 at once, None never; "hot": :data:`~.kernels.HOT`)."""
        self.G = self.kernels.G
        spring = tr.variant.spring
        rr = tr.root(x, a, p)
        root = rr[:tr.n_root]
        outs = [root, ca.jacobian(root, x), ca.jacobian(root, a)]
        if spring:
            spr = rr[tr.n_root:]
            outs += [spr, ca.jacobian(spr, x), ca.jacobian(spr, a)]
        self.root = FastFunction(ca.Function("root", [x, a, p], outs))
        self.m0 = int(root.numel()) + (1 if spring else 0)        # rows at s = 0
        self.m1 = n + (1 if spring else 0) - self.m0            # rows at s = 1
        self.Dz = np.asarray(tr.D[1:])
        self.D0 = float(tr.D[0])
        # layout of the condensed unknowns: [alpha?] + X_0 .. X_N
        self.off = 1 if spring else 0
        self.size = self.off + (N + 1) * n
        self.kl = self.ku = 2 * n + self.off
        # rows of G: root conditions, per interval (d n collocation, n continuity), tip, spring
        nr = int(root.numel())
        base = nr + np.arange(N)[:, None] * (d + 1) * n
        self.rows_root = np.arange(nr)
        self.rows_colloc = base + np.arange(d * n)[None, :]
        self.rows_cont = base + d * n + np.arange(n)[None, :]
        self.rows_tip = nr + N * (d + 1) * n + np.arange(self.m1)
        self.rows_spring = np.array([tr.n_w - 1]) if spring else np.array([], int)
        # banded positions of the continuity blocks: rows i0 + k n + m, columns off + k n + c
        i0 = self.m0
        k, m, c = np.meshgrid(np.arange(N), np.arange(n), np.arange(n), indexing="ij")
        self._phi_rows = (i0 + k * n + m).ravel()
        self._phi_cols = (self.off + k * n + c).ravel()
        kk, mm = np.meshgrid(np.arange(N), np.arange(n), indexing="ij")
        self._eye_rows = (i0 + kk * n + mm).ravel()
        self._eye_cols = (self.off + (kk + 1) * n + mm).ravel()

    # -- helpers ------------------------------------------------------------
    def split(self, w: np.ndarray):
        """(node states (N+1, n), stage states (N, d, n), alpha) of a vector w."""
        d, N, n = self.d, self.N, self.n
        S = self.tr.states(w)                                   # (N (d+1) + 1, n)
        blocks = S[: N * (d + 1)].reshape(N, d + 1, n)
        Xn = np.vstack([blocks[:, 0, :], S[-1:]])               # (N + 1, n) node states
        Z = blocks[:, 1:, :]                                    # (N, d, n)
        alpha = float(w[-1]) if self.off else 0.0
        return Xn, Z, alpha

    def _residual(self, w, p) -> tuple[float, np.ndarray]:
        """(max-norm, a copy of the residual G(w)): the iterate's record is the caller's, so a
        refused trial point never stands in for the iterate (the kernels reuse their arrays)."""
        g = self.G(w, p)[0].ravel().copy()
        return (float(np.max(np.abs(g))) if np.all(np.isfinite(g)) else np.inf), g

    # -- the linear algebra -------------------------------------------------
    def factorise(self, w: np.ndarray, p: np.ndarray, rhs: np.ndarray | None = None, *,
                  equilibrate: bool = False, stage_shift: np.ndarray | None = None) -> CondensedLU:
        """Condensed LU factorisation of J(w, p) = dG/dw.

        Parameters
        ----------
        rhs : ndarray (n_w, m), optional
            A first right-hand side, solved with the stage blocks in the same batched call
            (the cheapest path; :meth:`CondensedLU.first_solution` returns its solution).
        equilibrate : bool
            Scale rows and columns of the condensed matrix first, so that ``rcond`` measures
            nearness to singularity and not the spread of the state magnitudes (forces grow
            like C_Y).  Solutions are unscaled afterwards.
        stage_shift : ndarray (N, d n, d n), optional
            Added to the stage blocks J_Z,k: the factorisation is then of J + S with S
            acting within each interval's stage unknowns and rows (the inertia and damping
            terms of :mod:`rodnlp.analysis.stability` live there).
        """
        d, N, n, off = self.d, self.N, self.n, self.off
        Xn, Z, alpha = self.split(w)
        P, jump = self.kernels.interval_params(p)                 # (N, 6), (N, n) continuity factors
        jump = jump if self.tr.segments > 1 else None
        _, JX, JZ = self.kernels.jacobians(Xn[:N], Z.reshape(N, d * n), P)
        if stage_shift is not None:
            JZ = JZ + stage_shift
        m = 0 if rhs is None else rhs.shape[1]
        stacked = -JX if rhs is None else np.concatenate([rhs[self.rows_colloc], -JX], axis=2)
        # one dgesv per interval: as fast as numpy's batched solve here, and it keeps the LU
        # factors (for further right-hand sides) and the sign of each det J_Z,k
        sol = np.empty_like(stacked)
        stage_lu = []
        diag = np.empty((N, d * n))
        pivs = np.empty((N, d * n), dtype=np.int32)
        for k in range(N):
            lu_k, piv_k, sol[k], info = lapack.dgesv(JZ[k], stacked[k])
            if info != 0:
                raise np.linalg.LinAlgError(f"singular stage block {k} (dgesv info {info})")
            stage_lu.append((lu_k, piv_k))
            diag[k], pivs[k] = lu_k.diagonal(), piv_k
        flips = int(np.count_nonzero(diag < 0)) + int(np.count_nonzero(pivs != np.arange(d * n)))
        a0, A_k = (sol[:, :, :m], sol[:, :, m:]) if m else (None, sol)
        Phi = self.D0 * np.eye(n)[None] + np.einsum("j,kjmn->kmn", self.Dz, A_k.reshape(N, d, n, n))
        if jump is not None:
            Phi = jump[:, :, None] * Phi

        # banded condensed matrix, unknowns u = [dalpha?, dX_0, ..., dX_N], in LAPACK band
        # storage with kl spare rows on top for the LU fill-in
        size, kl, ku = self.size, self.kl, self.ku
        ab = np.zeros((2 * kl + ku + 1, size))
        top = kl + ku

        def put(row: int, col: int, val) -> None:
            ab[top + row - col, col] = val

        outs = self.root(Xn[0], alpha, P[0])
        # root outputs: residual (1, r), Jacobian wrt X_0 stored (n, r), wrt alpha (1, r)
        blocks = [(outs[1].T, outs[2].ravel())]
        if off:
            blocks.append((outs[4].T, outs[5].ravel()))
        i = 0
        for jx, ja in blocks:
            q, c = np.nonzero(jx)
            ab[top + i + q - (off + c), off + c] = jx[q, c]
            if off:
                ab[top + i + np.arange(ja.size), 0] = ja
            i += jx.shape[0]
        # continuity rows: dX_{k+1} - Phi_k dX_k = phi_k
        ab[top + self._phi_rows - self._phi_cols, self._phi_cols] = -Phi.ravel()
        ab[top + self._eye_rows - self._eye_cols, self._eye_cols] = 1.0
        i += N * n
        # tip rows: the first m1 states of X_N vanish
        for q in range(self.m1):
            put(i + q, off + N * n + q, 1.0)
        scale, anorm = None, None
        if equilibrate:
            bi, j = np.nonzero(ab)
            r = bi - top + j
            mag = np.abs(ab[bi, j])
            rs = np.zeros(size)
            np.maximum.at(rs, r, mag)
            rs = 1.0 / np.where(rs > 0, rs, 1.0)
            cs = np.zeros(size)
            np.maximum.at(cs, j, mag * rs[r])
            cs = 1.0 / np.where(cs > 0, cs, 1.0)
            ab[bi, j] *= rs[r] * cs[j]
            scale = (rs, cs)
            anorm = float(np.abs(ab).sum(axis=0).max())
        lu, piv, info = lapack.dgbtrf(ab, kl, ku, overwrite_ab=True)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular condensed Jacobian (dgbtrf info {info})")
        flips += int(np.count_nonzero(lu[kl + ku] < 0)) + int(np.count_nonzero(piv != np.arange(size)))
        return CondensedLU(self, stage_lu, A_k, a0, lu, piv, scale, anorm, -1.0 if flips % 2 else 1.0,
                           jump)

    def solve_linear(self, w: np.ndarray, p: np.ndarray, rhs: np.ndarray, *,
                     rcond: bool = False) -> LinearSolution:
        """Solve J(w, p) X = rhs for the collocation Jacobian J = dG/dw, by condensation.

        ``rhs`` has shape (n_w, m), rows in the order of G; the solution (n_w, m) is in the
        order of w.  One batched factorisation serves all m columns (sensitivities use this
        with the m = 6 columns of -dG/dp).  ``rcond`` adds the condition estimate (see
        :meth:`factorise`); the sign of det J comes with every factorisation.
        """
        fac = self.factorise(w, p, rhs, equilibrate=rcond)
        return LinearSolution(fac.first_solution(rhs), fac.rcond if rcond else None, fac.det_sign)

    def step(self, w: np.ndarray, p: np.ndarray, g: np.ndarray | None = None) -> np.ndarray:
        """The full Newton correction of w: the solution of J dw = -G(w) on the whole system."""
        if g is None:
            g = self.G(w, p)[0].ravel()
        return self.solve_linear(w, p, -np.asarray(g).reshape(-1, 1)).x[:, 0]

    def __call__(self, w0: np.ndarray, p: np.ndarray, *, options: NewtonOptions = NEWTON_DEFAULTS,
                 start: CondensedLU | None = None) -> NewtonResult:
        """Newton's method with the Jacobian kept while it still contracts (chord steps).

        A factorisation costs about 15 back-substitutions here (1.4 ms against 0.09 ms at
        N = 24, d = 5), so after a fresh Newton step the same factors are reused: the
        chord iteration contracts by theta = |dw_k| / |dw_{k-1}|, about |dw_0| times a
        curvature constant from a good predictor.  The Jacobian is refactorised at the
        current iterate when theta exceeds ``options.theta_max`` or a chord step does not
        lower the residual; fresh steps keep the backtracking line search.  A chord step is
        accepted as the last one when the error left after it, theta / (1 - theta) |dw|,
        is below 1e-15 of the solution's scale (a fresh one, as before, when |dw| <= 1e-8
        of it: the error left is then of order |dw|^2).  The residual is verified by
        the caller either way.

        ``start``: begin with chord steps on a factorisation the caller kept (of another
        point of a sweep, say; :attr:`NewtonResult.factors` of an earlier call): the first
        step must cut the residual by ``theta_max``, else the Jacobian is factorised here.
        The sign of det J is then from that other point: use it only where no sign is needed
        (the error estimate's d + 1 solve).
        """
        w = np.array(w0, dtype=float)
        p = np.asarray(p, dtype=float)
        res, g = self._residual(w, p)    # the iterate's residual: every fresh step solves J(w) dw = -G(w)
        sign = None
        fac, last = start, None         # factors kept for chord steps; |dw| of the last step
        stale = start is not None
        it = nfac = 0
        theta_max = options.theta_max

        def done(ok: bool, status: SolverStatus) -> NewtonResult:
            return NewtonResult(w, it, ok, status, res, sign, nfac, fac)

        while it < options.max_iter:
            if res <= options.abstol:
                return done(True, SolverStatus.SUCCESS)
            rhs = -g.reshape(-1, 1)
            chord = fac is not None
            try:
                if chord:
                    dw = fac.solve(rhs)[:, 0]
                else:
                    fac = self.factorise(w, p, rhs)
                    nfac += 1
                    dw = fac.first_solution(rhs)[:, 0]
                    sign = fac.det_sign
            except (np.linalg.LinAlgError, ValueError):
                it += 1
                return done(False, SolverStatus.SINGULAR_JACOBIAN)
            if not np.all(np.isfinite(dw)):
                if chord:
                    fac = None
                    continue
                it += 1
                return done(False, SolverStatus.SINGULAR_JACOBIAN)
            size = float(np.max(np.abs(dw)))
            scale = 1.0 + np.max(np.abs(w))
            if chord:
                w_new = w + dw
                if stale:                   # factors from elsewhere: judged by the residual
                    res_new, g_new = self._residual(w_new, p)
                    theta = res_new / res if res > 0 else np.inf
                    stale = False
                else:
                    theta = size / last if last else np.inf
                    res_new, g_new = self._residual(w_new, p) if theta <= theta_max else (np.inf, None)
                if not (res_new < res and theta <= theta_max):
                    fac = None              # refactorise here; the chord step is dropped
                    continue
                t = 1.0
            else:
                t = 1.0
                while True:
                    w_new = w + t * dw
                    res_new, g_new = self._residual(w_new, p)
                    if res_new < (1.0 - 1e-4 * t) * res or t < 1e-3 or \
                            t * size <= options.steptol * scale:
                        break
                    t *= 0.5
            it += 1
            w, res_old, res, g = w_new, res, res_new, g_new
            scale = 1.0 + np.max(np.abs(w))
            small = t * size
            if small <= options.steptol * scale:
                return done(True, SolverStatus.STEP_SMALL)
            left = theta / (1.0 - theta) * small if chord else small
            bound = 1e-15 if chord else 1e-8
            if t == 1.0 and left <= bound * scale and res <= 1e-11 * scale:
                return done(True, SolverStatus.CONVERGED)
            if t < 1e-3 and res_new >= res_old:
                return done(False, SolverStatus.LINE_SEARCH_FAILED)
            last = small
            if t < 1.0:
                fac = None                  # a damped step: the next one fresh
        return done(False, SolverStatus.MAX_ITERATIONS)
