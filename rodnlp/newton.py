"""Newton's method on the collocation system with the stage unknowns condensed out.

The square system of :mod:`rodnlp.collocation` has, per interval k, the node state X_k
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
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import lapack

from . import model as M

__all__ = ["CondensedNewton", "NewtonResult", "FastFunction"]


class FastFunction:
    """Evaluate a CasADi Function into preallocated numpy arrays (no DM round trip).

    Converting DM outputs with ``.full()`` cost more than the whole Newton step here
    (6 ms of 10 at N = 24, d = 5); the Function buffer API writes straight into numpy
    memory.  Outputs are densified; each result array has the transposed (C-order) shape
    of the column-major CasADi matrix, i.e. ``(ncol, nrow)``.
    """

    def __init__(self, f: ca.Function) -> None:
        ins = f.mx_in()
        outs = [ca.densify(o) for o in f.call(ins)]
        self.f = ca.Function(f.name() + "_dense", ins, outs)
        self.buf, self.trigger = self.f.buffer()
        self.args = [np.zeros(self.f.size_in(i)[::-1]) for i in range(self.f.n_in())]
        self.res = [np.zeros(self.f.size_out(i)[::-1]) for i in range(self.f.n_out())]
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))

    def __call__(self, *args) -> list[np.ndarray]:
        for dst, a in zip(self.args, args):
            dst[...] = np.reshape(a, dst.shape)
        self.trigger()
        return self.res


@dataclass
class NewtonResult:
    w: np.ndarray
    iterations: int
    success: bool
    status: str
    residual: float


class CondensedNewton:
    """Newton solver for one Transcription; built once, called with (w0, p)."""

    def __init__(self, tr, *, abstol: float = 1e-13, steptol: float = 1e-13,
                 max_iter: int = 40) -> None:
        self.tr = tr
        v, d, N, n = tr.variant, tr.disc.degree, tr.disc.intervals, tr.variant.n_state
        self.d, self.N, self.n = d, N, n
        self.abstol, self.steptol, self.max_iter = abstol, steptol, max_iter
        x = ca.SX.sym("x", n)
        z = ca.SX.sym("z", d * n)
        h = ca.SX.sym("h")
        p = ca.SX.sym("p", len(M.PARAMS))
        a = ca.SX.sym("a")
        f = ca.Function("rhs", [x, p], [M.rhs(v, x, p)])
        X = [x] + [z[j * n:(j + 1) * n] for j in range(d)]
        R = ca.vertcat(*[sum(float(tr.C[r, j]) * X[r] for r in range(d + 1)) - h * f(X[j + 1], p)
                         for j in range(d)])
        interval = ca.Function("interval", [x, z, h, p],
                               [R, ca.jacobian(R, x), ca.jacobian(R, z)])
        self.intervals = FastFunction(interval.map(N, "serial"))
        self.G = FastFunction(tr.G)
        alpha = a if v.spring else 0
        root = M.root_bc(v, x, alpha, p)
        outs = [root, ca.jacobian(root, x), ca.jacobian(root, a)]
        if v.spring:
            spr = M.root_alpha_residual(v, x, a, p)
            outs += [spr, ca.jacobian(spr, x), ca.jacobian(spr, a)]
        self.root = FastFunction(ca.Function("root", [x, a, p], outs))
        self.m0 = int(root.numel()) + (1 if v.spring else 0)      # rows at s = 0
        self.m1 = n + (1 if v.spring else 0) - self.m0            # rows at s = 1
        self.Dz = np.asarray(tr.D[1:])
        self.D0 = float(tr.D[0])
        self.h = tr.h.reshape(1, N)
        # layout of the condensed unknowns: [alpha?] + X_0 .. X_N
        self.off = 1 if v.spring else 0
        self.size = self.off + (N + 1) * n
        self.kl = self.ku = 2 * n + self.off
        # rows of G: root conditions, per interval (d n collocation, n continuity), tip, spring
        nr = int(root.numel())
        base = nr + np.arange(N)[:, None] * (d + 1) * n
        self._rows_root = np.arange(nr)
        self._rows_colloc = base + np.arange(d * n)[None, :]
        self._rows_cont = base + d * n + np.arange(n)[None, :]
        self._rows_tip = nr + N * (d + 1) * n + np.arange(self.m1)
        self._rows_spring = np.array([tr.n_w - 1]) if v.spring else np.array([], int)
        # banded positions of the continuity blocks: rows i0 + k n + m, columns off + k n + c
        i0 = self.m0
        k, m, c = np.meshgrid(np.arange(N), np.arange(n), np.arange(n), indexing="ij")
        self._phi_rows = (i0 + k * n + m).ravel()
        self._phi_cols = (self.off + k * n + c).ravel()
        kk, mm = np.meshgrid(np.arange(N), np.arange(n), indexing="ij")
        self._eye_rows = (i0 + kk * n + mm).ravel()
        self._eye_cols = (self.off + (kk + 1) * n + mm).ravel()

    # -- helpers ------------------------------------------------------------
    def _split(self, w: np.ndarray):
        d, N, n = self.d, self.N, self.n
        S = self.tr.states(w)                                   # (N (d+1) + 1, n)
        blocks = S[: N * (d + 1)].reshape(N, d + 1, n)
        Xn = np.vstack([blocks[:, 0, :], S[-1:]])               # (N + 1, n) node states
        Z = blocks[:, 1:, :]                                    # (N, d, n)
        alpha = float(w[-1]) if self.off else 0.0
        return Xn, Z, alpha

    def _join(self, Xn, Z, alpha):
        N, d, n = self.N, self.d, self.n
        blocks = np.concatenate([Xn[:N, None, :], Z], axis=1).reshape(N * (d + 1), n)
        return self.tr.pack(np.vstack([blocks, Xn[-1:]]), alpha)

    def _residual_norm(self, w, p) -> float:
        g = self.G(w, p)[0]
        self._g_last = g.ravel().copy()
        return float(np.max(np.abs(g))) if np.all(np.isfinite(g)) else np.inf

    # -- one Newton step ----------------------------------------------------
    def step(self, w: np.ndarray, p: np.ndarray, g: np.ndarray | None = None) -> np.ndarray:
        """The full Newton correction of w: the solution of J dw = -G(w) on the whole system."""
        if g is None:
            g = self.G(w, p)[0].ravel()
        return self.solve_linear(w, p, -np.asarray(g).reshape(-1, 1))[:, 0]

    def solve_linear(self, w: np.ndarray, p: np.ndarray, rhs: np.ndarray, rcond: bool = False,
                     detsign: bool = False):
        """Solve J(w, p) X = rhs for the collocation Jacobian J = dG/dw, by condensation.

        ``rhs`` has shape (n_w, m), rows in the order of G; the result (n_w, m) is in the
        order of w.  One batched factorisation serves all m columns (sensitivities use this
        with the m = 6 columns of -dG/dp).  With ``rcond`` it returns (X, rcond), rcond the
        LAPACK 1-norm reciprocal condition estimate of the condensed matrix, equilibrated
        by rows and columns: it vanishes
        where J is singular (folds, branch points), because the condensed matrix is the
        Schur complement of J for the well-conditioned stage blocks.  With ``detsign`` it
        returns (X, sign) with sign = sign(det J) up to a factor fixed by the layout (the
        same along a branch): the product of the signs of det J_Z,k and of the condensed
        matrix; it flips where a real eigenvalue crosses zero (folds, branch points).
        """
        d, N, n, off = self.d, self.N, self.n, self.off
        m = rhs.shape[1]
        Xn, Z, alpha = self._split(w)
        P = np.tile(np.asarray(p, float).reshape(-1, 1), (1, N))
        _, JX, JZ = self.intervals(Xn[:N], Z.reshape(N, d * n), self.h, P.T)
        # column-major CasADi blocks -> (N, rows, cols)
        JX = JX.reshape(N, n, d * n).transpose(0, 2, 1)
        JZ = JZ.reshape(N, d * n, d * n).transpose(0, 2, 1)
        rc = rhs[self._rows_colloc]                                    # (N, dn, m)
        sol = np.linalg.solve(JZ, np.concatenate([rc, -JX], axis=2))
        zsign = float(np.prod(np.linalg.slogdet(JZ)[0])) if detsign else 1.0
        a_k, A_k = sol[:, :, :m], sol[:, :, m:]                        # (N, dn, m), (N, dn, n)
        Dz = self.Dz
        Phi = self.D0 * np.eye(n)[None] + np.einsum("j,kjmn->kmn", Dz, A_k.reshape(N, d, n, n))
        phi = np.einsum("j,kjnc->knc", Dz, a_k.reshape(N, d, n, m)) + rhs[self._rows_cont]

        # banded condensed system, unknowns u = [dalpha?, dX_0, ..., dX_N]
        size, kl, ku = self.size, self.kl, self.ku
        # LAPACK band storage with kl spare rows on top for the LU fill-in
        ab = np.zeros((2 * kl + ku + 1, size))
        b = np.zeros((size, m))
        top = kl + ku

        def put(row: int, col: int, val) -> None:
            ab[top + row - col, col] = val

        outs = self.root(Xn[0], alpha, p)
        # root outputs: residual (1, r), Jacobian wrt X_0 stored (n, r), wrt alpha (1, r)
        blocks = [(outs[1].T, outs[2].ravel(), self._rows_root)]
        if off:
            blocks.append((outs[4].T, outs[5].ravel(), self._rows_spring))
        i = 0
        for jx, ja, rows in blocks:
            for q in range(jx.shape[0]):
                for c in np.flatnonzero(jx[q]):
                    put(i, off + c, jx[q, c])
                if off:
                    put(i, 0, ja[q])
                b[i] = rhs[rows[q]]
                i += 1
        # continuity rows: dX_{k+1} - Phi_k dX_k = phi_k
        ab[top + self._phi_rows - self._phi_cols, self._phi_cols] = -Phi.ravel()
        ab[top + self._eye_rows - self._eye_cols, self._eye_cols] = 1.0
        b[i: i + N * n] = phi.reshape(N * n, m)
        i += N * n
        # tip rows: the first m1 states of X_N vanish
        for q in range(self.m1):
            put(i + q, off + N * n + q, 1.0)
            b[i + q] = rhs[self._rows_tip[q]]
        if rcond:
            # Equilibrate rows and columns first, so that the condition estimate measures
            # nearness to singularity, not the spread of the state magnitudes (forces grow
            # like C_Y).  The solution is unscaled afterwards.
            bi, j = np.nonzero(ab)
            i = bi - top + j
            mag = np.abs(ab[bi, j])
            rs = np.zeros(size)
            np.maximum.at(rs, i, mag)
            rs = 1.0 / np.where(rs > 0, rs, 1.0)
            cs = np.zeros(size)
            np.maximum.at(cs, j, mag * rs[i])
            cs = 1.0 / np.where(cs > 0, cs, 1.0)
            ab[bi, j] *= rs[i] * cs[j]
            b *= rs[:, None]
            anorm = float(np.abs(ab).sum(axis=0).max())
        lu, piv, info = lapack.dgbtrf(ab, kl, ku, overwrite_ab=True)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular condensed Jacobian (dgbtrf info {info})")
        u, info = lapack.dgbtrs(lu, kl, ku, b, piv, overwrite_b=True)
        if rcond:
            u = u * cs[:, None]
        dalpha = u[0] if off else np.zeros(m)
        dX = u[off:].reshape(N + 1, n, m)
        dZ = (a_k + np.einsum("kmn,knc->kmc", A_k, dX[:N])).reshape(N, d, n, m)
        blocks_w = np.concatenate([dX[:N, None], dZ], axis=1).reshape(N * (d + 1), n, m)
        out = np.concatenate([blocks_w, dX[N:]], axis=0).reshape(-1, m)
        out = np.vstack([out, dalpha.reshape(1, m)]) if off else out
        if detsign:
            diag = lu[kl + ku]
            swaps = int(np.count_nonzero(piv != np.arange(size)))
            sign = zsign * float(np.prod(np.sign(diag))) * (-1.0) ** swaps
            return out, sign
        if not rcond:
            return out
        rc, _ = lapack.dgbcon(kl, ku, lu, piv, anorm)
        return out, float(rc)

    def __call__(self, w0: np.ndarray, p: np.ndarray) -> NewtonResult:
        w = np.array(w0, dtype=float)
        p = np.asarray(p, dtype=float)
        res = self._residual_norm(w, p)
        for it in range(1, self.max_iter + 1):
            if res <= self.abstol:
                return NewtonResult(w, it - 1, True, "success", res)
            try:
                dw = self.step(w, p, self._g_last)
            except (np.linalg.LinAlgError, ValueError):
                return NewtonResult(w, it, False, "singular_jacobian", res)
            if not np.all(np.isfinite(dw)):
                return NewtonResult(w, it, False, "singular_jacobian", res)
            t = 1.0
            while True:
                w_new = w + t * dw
                res_new = self._residual_norm(w_new, p)
                if res_new < (1.0 - 1e-4 * t) * res or t < 1e-3 or \
                        np.max(np.abs(t * dw)) <= self.steptol * (1.0 + np.max(np.abs(w))):
                    break
                t *= 0.5
            w, res_old, res = w_new, res, res_new
            scale = 1.0 + np.max(np.abs(w))
            small = np.max(np.abs(t * dw))
            if small <= self.steptol * scale:
                return NewtonResult(w, it, True, "step_small", res)
            # A full step this small leaves an error of order |dw|^2 (quadratic
            # convergence): accept it without one more Jacobian if the residual agrees.
            if t == 1.0 and small <= 1e-8 * scale and res <= 1e-11 * scale:
                return NewtonResult(w, it, True, "converged", res)
            if t < 1e-3 and res_new >= res_old:
                return NewtonResult(w, it, False, "line_search_failed", res)
        return NewtonResult(w, self.max_iter, False, "max_iteration_reached", res)
