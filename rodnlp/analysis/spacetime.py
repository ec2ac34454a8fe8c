"""The rod's periodic motions as one space-time system: Fourier collocation in time on the
static collocation mesh in s, solved by Newton with preconditioned GMRES.

A periodic motion of period T = 2 pi / omega is sampled at M = 2 H + 1 equally spaced phases
theta_m = 2 pi m / M.  At each phase the state w_m satisfies the equations of motion of
:mod:`rodnlp.analysis.dynamics` (the static collocation equations G with the stage terms of
inertia, rotary inertia and drag on the relative velocity), the velocities and accelerations
of the stages being those of the trigonometric interpolant through the M samples::

    v_m = omega sum_j D_mj q_j,     a_m = omega^2 sum_j (D^2)_mj q_j

(D the Fourier differentiation matrix in theta).  This is collocation in time with the
trigonometric polynomials of degree H: for a smooth periodic motion its error falls faster
than any power of 1/H (spectral), which is why it is used here rather than Gauss collocation
on a mesh in time: near the flutter onset the motion is nearly one harmonic, and a few
harmonics resolve it to the static mesh's accuracy (measured in :mod:`rodnlp.analysis.cycles`).

The unknowns are the M states, omega and C_Y; two more equations fix the phase (the first
harmonic's sine coefficient of one tip coordinate vanishes) and either C_Y or the amplitude
(that first harmonic's cosine coefficient), so a branch of cycles can be followed in its
amplitude from the Hopf point through folds in C_Y.

The Newton step is solved by GMRES on the whole bordered system, preconditioned by the
cycle-averaged Jacobian, which is diagonal in the harmonics: one sparse LU per harmonic
0..H of ``J_s + (i k omega)^2 M + i k omega C`` (complex, n_w unknowns each).  Near the onset
the motion's Jacobian hardly varies along the cycle, and GMRES converges in a few iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolveError, Stage
from ..model.scene import Dynamics
from ..numerics.newton import FastFunction
from ..numerics.problem import Problem
from .dynamics import stage_function, stage_params

__all__ = ["SpaceTime", "fourier_differentiation", "NewtonReport", "solve_cycle", "floquet"]

PRECONDITIONER_SHIFT = 0.01
"""Real shift (times omega) of the preconditioner's harmonic blocks."""


def fourier_differentiation(M: int) -> np.ndarray:
    """The (M, M) differentiation matrix in theta of the trigonometric interpolant through M
    (odd) equally spaced samples on [0, 2 pi)."""
    if M % 2 == 0:
        raise ValueError("M must be odd")
    j = np.arange(M)
    diff = j[:, None] - j[None, :]
    with np.errstate(divide="ignore"):
        D = 0.5 * (-1.0) ** diff / np.sin(np.pi * diff / M)
    D[diff == 0] = 0.0
    return D


@dataclass
class NewtonReport:
    """How one Newton solve of a cycle went."""

    iterations: int
    gmres: int
    residual: float
    preconditioner: object = field(default=None, repr=False)
    """The preconditioner used (a function of an (n_w, M) residual), for the next solve."""


def _stage_jacobians(n: int, L) -> ca.Function:
    """(z, a, v, par) -> (terms, d/dz, d/da, d/dv) of one stage (the accelerations and
    velocities given)."""
    f = stage_function(n, L)
    z, a, v, par = ca.SX.sym("z", n), ca.SX.sym("a", 9), ca.SX.sym("v", 9), ca.SX.sym("par", 8)
    out = f(z, a, v, ca.SX.zeros(2), par)[0]
    return ca.Function("cycle_stage", [z, a, v, par],
                       [out, ca.jacobian(out, z), ca.jacobian(out, a), ca.jacobian(out, v)])


def _static_jacobian(pb: Problem) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """The nonzeros of dG/dw as a function of (w, p), with their (rows, cols)."""
    tr = pb.tr
    J = ca.jacobian(tr.g_sym, tr.w_sym)
    sps = J.sparsity()
    rows, cols = sps.get_triplet()
    f = ca.Function("static_jacobian_nz", [tr.w_sym, tr.p_sym], [J.nz[:]])
    return f, np.asarray(rows), np.asarray(cols)


class SpaceTime:
    """The space-time system of the periodic motions of one problem and dynamics, M phases.

    Built once per (problem, M) and kept on the problem; parameters (C_Y, the scene) enter
    at each call.
    """

    def __init__(self, pb: Problem, dyn: Dynamics, M: int, q_idx: np.ndarray) -> None:
        cn, tr = pb.newton, pb.tr
        self.pb, self.dyn, self.M = pb, dyn, M
        N, d, n = cn.N, cn.d, cn.n
        K = N * d
        self.N, self.d, self.n, self.K, self.n_w = N, d, n, K, tr.n_w
        blocks = (np.arange(N)[:, None] * (d + 1) + np.arange(1, d + 1)[None, :]).reshape(K)
        self.zidx = blocks[:, None] * n + np.arange(n)[None, :]           # (K, n) w-indices of stage states
        self.qloc = np.asarray(q_idx)
        self.qglob = self.zidx[:, self.qloc]                               # (K, 9)
        self.rows = cn.rows_colloc.reshape(N, d, n).reshape(K, n)          # their collocation rows
        self.D = fourier_differentiation(M)
        self.D2 = self.D @ self.D
        self.theta = 2 * np.pi * np.arange(M) / M
        memo = pb.memo
        key = ("spacetime", M)
        if key not in memo:
            # the symbolic Jacobians once per problem (each is a large SX graph: rebuilt per M
            # they held a gigabyte by 15 harmonics, measured), their maps per M
            if ("spacetime_jacobians",) not in memo:
                memo[("spacetime_jacobians",)] = (*_static_jacobian(pb), _stage_jacobians(n, pb.layout.state))
            jf, jr, jc, sf = memo[("spacetime_jacobians",)]
            memo[key] = (FastFunction(tr.G.map(M)), FastFunction(jf.map(M)), jr, jc,
                         FastFunction(sf.map(K * M, "serial")))
        self.Gm, self.Jm, self.jr, self.jc, self.stage = memo[key]
        self.nnz = self.jr.size
        # the block-diagonal static Jacobian: CSR structure once, data permuted in at each call
        m = np.repeat(np.arange(M), self.nnz)
        r = np.tile(self.jr, M) + m * self.n_w
        c = np.tile(self.jc, M) + m * self.n_w
        pattern = sp.csr_matrix((np.arange(1, r.size + 1, dtype=float), (r, c)), shape=(M * self.n_w,) * 2)
        self._bd_perm = pattern.data.astype(np.int64) - 1
        self._bd = pattern
        self.i_cauchy = pb.layout.params.index("cauchy")

    # -- the system -------------------------------------------------------------------------
    def params(self, p0: np.ndarray, cy: float) -> tuple[np.ndarray, np.ndarray]:
        """(p, stage parameters) at C_Y = cy (the rest of the scene from p0)."""
        p = np.array(p0, float)
        p[self.i_cauchy] = cy
        return p, stage_params(self.pb, p, cy, self.dyn)

    def _stage_args(self, W: np.ndarray, om: float):
        Q = W[self.qglob]                                                  # (K, 9, M)
        A = om * om * Q @ self.D2.T
        V = om * Q @ self.D.T
        Z = W[self.zidx]

        def tm(x):                       # (K, c, M) -> (M K, c), row m K + k
            return x.transpose(2, 0, 1).reshape(self.M * self.K, -1)
        return tm(Z), tm(A), tm(V), Q

    def residual(self, W: np.ndarray, om: float, p: np.ndarray, par: np.ndarray) -> np.ndarray:
        """F (n_w, M): the equations of motion at every phase."""
        M, K, n = self.M, self.K, self.n
        F = self.Gm(W.T, np.tile(p, (M, 1)))[0].T.copy()           # (n_w, M)
        z, a, v, _ = self._stage_args(W, om)
        out = self.stage(z, a, v, np.tile(par.T, (M, 1)))[0]               # (M K, n)
        F[self.rows] += out.reshape(M, K, n).transpose(1, 2, 0)
        return F

    def linearise(self, W: np.ndarray, om: float, p: np.ndarray, par: np.ndarray) -> dict:
        """The Jacobian's parts at (W, omega): the block-diagonal static Jacobian and the stage
        Jacobians (with respect to z, a, v) at every stage and phase."""
        M, K, n = self.M, self.K, self.n
        nz = self.Jm(W.T, np.tile(p, (M, 1)))[0]                      # (M, nnz)
        bd = self._bd.copy()
        bd.data = nz.ravel()[self._bd_perm]
        z, a, v, Q = self._stage_args(W, om)
        res = self.stage(z, a, v, np.tile(par.T, (M, 1)))
        Jz = res[1].reshape(M * K, n, n).transpose(0, 2, 1).copy()
        Ja = res[2].reshape(M * K, 9, n).transpose(0, 2, 1).copy()
        Jv = res[3].reshape(M * K, 9, n).transpose(0, 2, 1).copy()
        return dict(bd=bd, nz=nz, Jz=Jz, Ja=Ja, Jv=Jv, Q=Q, om=om)

    def apply(self, L: dict, dW: np.ndarray, dom: float, shift: float = 0.0) -> np.ndarray:
        """J (dW, d omega): the linearised equations of motion, (n_w, M); with ``shift``
        sigma, those of a perturbation dW(theta) e^{sigma t} (Hill's form, d omega = 0)."""
        M, K, n, om = self.M, self.K, self.n, L["om"]
        y = (L["bd"] @ dW.T.ravel()).reshape(M, self.n_w).T
        dQ = dW[self.qglob]
        Q = L["Q"]
        dA = om * om * dQ @ self.D2.T + (2 * om * dom) * Q @ self.D2.T
        dV = om * dQ @ self.D.T + dom * Q @ self.D.T
        if shift:
            dA = dA + 2 * om * shift * dQ @ self.D.T + shift * shift * dQ
            dV = dV + shift * dQ

        def tm(x):
            return x.transpose(2, 0, 1).reshape(M * K, -1)
        dout = (np.einsum("kij,kj->ki", L["Jz"], tm(dW[self.zidx])) + np.einsum("kij,kj->ki", L["Ja"], tm(dA))
                + np.einsum("kij,kj->ki", L["Jv"], tm(dV)))
        y = y.astype(np.result_type(y, dout), copy=False)
        y[self.rows] += dout.reshape(M, K, n).transpose(1, 2, 0)
        return y

    def inertia_terms(self, L: dict, dQ: np.ndarray, dQt: np.ndarray) -> np.ndarray:
        """(n_w, M): the stage terms of accelerations dQ and velocities dQt, (K, 9, M) each."""
        M, K, n = self.M, self.K, self.n

        def tm(x):
            return x.transpose(2, 0, 1).reshape(M * K, -1)
        dout = np.einsum("kij,kj->ki", L["Ja"], tm(dQ)) + np.einsum("kij,kj->ki", L["Jv"], tm(dQt))
        out = np.zeros((self.n_w, M), dtype=dout.dtype)
        out[self.rows] = dout.reshape(M, K, n).transpose(1, 2, 0)
        return out

    def preconditioner(self, L: dict, shift: complex = 0.0):
        """The inverse of the cycle-averaged Jacobian, harmonic by harmonic (a function of an
        (n_w, M) residual); ``shift`` as in :meth:`apply`.  A real shift keeps the harmonics
        conjugate (H + 1 factorisations), a complex one needs all M."""
        M, K, n, om = self.M, self.K, self.n, L["om"]
        H = (M - 1) // 2
        real = np.isreal(shift)
        nzbar = L["nz"].mean(axis=0)
        Jz = L["Jz"].reshape(M, K, n, n).mean(axis=0)
        Ja = L["Ja"].reshape(M, K, n, 9).mean(axis=0)
        Jv = L["Jv"].reshape(M, K, n, 9).mean(axis=0)
        r_st = np.broadcast_to(self.rows[:, :, None], (K, n, n)).ravel()
        c_st = np.broadcast_to(self.zidx[:, None, :], (K, n, n)).ravel()
        ks = np.fft.fftfreq(M, 1.0 / M).astype(int)           # 0, 1, .., H, -H, .., -1
        lus = {}
        for k in (ks[:H + 1] if real else ks):
            s = 1j * k * om + shift
            if real and k == 0:
                s = float(np.real(s))
            B = Jz.astype(np.result_type(Jz, s))
            B[:, :, self.qloc] += s * s * Ja + s * Jv
            A = sp.csc_matrix((np.concatenate([nzbar.astype(B.dtype), B.ravel()]),
                               (np.concatenate([self.jr, r_st]), np.concatenate([self.jc, c_st]))),
                              shape=(self.n_w, self.n_w))
            try:                  # w is ordered along s: the natural order keeps the band
                lus[int(k)] = spla.splu(A, permc_spec="NATURAL")
            except RuntimeError as e:                 # an exactly singular harmonic block
                raise np.linalg.LinAlgError(str(e)) from None

        def real_solve(R: np.ndarray) -> np.ndarray:
            X = np.fft.fft(R, axis=1)
            Y = np.empty_like(X)
            Y[:, 0] = lus[0].solve(np.ascontiguousarray(X[:, 0].real))
            for k in range(1, H + 1):
                Y[:, k] = lus[k].solve(np.ascontiguousarray(X[:, k]))
                Y[:, M - k] = np.conj(Y[:, k])
            return np.fft.ifft(Y, axis=1).real

        def solve(R: np.ndarray) -> np.ndarray:
            # (no closure refers to itself: a reference cycle kept every solve's LU factors alive
            # until Python's collector ran -- 80 MB per cycle at 15 harmonics, measured)
            if real:                                  # a complex residual, real shift: by parts
                return real_solve(R) if not np.iscomplexobj(R) else real_solve(R.real) + 1j * real_solve(R.imag)
            X = np.fft.fft(R, axis=1)
            Y = np.empty_like(X)
            for i, k in enumerate(ks):
                Y[:, i] = lus[int(k)].solve(np.ascontiguousarray(X[:, i]))
            return np.fft.ifft(Y, axis=1)
        return solve


def solve_cycle(stm: SpaceTime, W: np.ndarray, om: float, cy: float, p0: np.ndarray, j_star: int,
                closure: tuple | None = None, *, tol: float = 1e-10, max_iter: int = 20,
                preconditioner=None) -> tuple:
    """Newton on the bordered space-time system from (W, omega, C_Y).

    ``closure`` (a, c, b): the last equation ``a A + c C_Y = b``, A the first harmonic's cosine
    coefficient of the state entry ``j_star`` (the amplitude): (0, 1, C) holds C_Y, (1, 0, A)
    the amplitude, other pairs a pseudo-arclength step in (A, C_Y).  None: C_Y held at ``cy``.
    ``preconditioner``: one from an earlier solve of the same system (a report's), else one is
    built at the first iterate.
    Returns (W, omega, C_Y, NewtonReport); raises SolveError if Newton does not converge.
    """
    a_co, c_co, b_co = (0.0, 1.0, cy) if closure is None else (float(v) for v in closure)
    if a_co == 0.0:
        cy = b_co / c_co
    M, n_w = stm.M, stm.n_w
    cs, sn = np.cos(stm.theta) * 2 / M, np.sin(stm.theta) * 2 / M
    gm_total, prev, P = 0, math.inf, preconditioner
    size = n_w * M
    for it in range(1, max_iter + 1):
        p, par = stm.params(p0, cy)
        F = stm.residual(W, om, p, par)
        e1 = float(sn @ W[j_star])
        e2 = a_co * float(cs @ W[j_star]) + c_co * cy - b_co
        r = max(float(np.max(np.abs(F))), abs(e1), abs(e2))
        if not np.isfinite(r):
            break
        scale = 1.0 + float(np.max(np.abs(W)))
        if r <= tol * scale:
            return W, om, cy, NewtonReport(it - 1, gm_total, r, P)
        if it > 4 and r > 0.5 * prev and r < 1e3 * tol * scale:      # at the rounding floor
            return W, om, cy, NewtonReport(it - 1, gm_total, r, P)
        prev = r
        L = stm.linearise(W, om, p, par)
        free_c = a_co != 0.0
        if free_c:
            dc = 1e-6 * max(abs(cy), 1.0)
            p2, par2 = stm.params(p0, cy + dc)
            Fc = (stm.residual(W, om, p2, par2) - F) / dc
        try:
            # one per solve at most (the averaged Jacobian moves little between Newton steps,
            # and along a family: reused from a neighbour, 14 GMRES iterations either way); a small
            # shift keeps the first harmonic's block regular at the onset itself (where the
            # averaged Jacobian is singular: the critical mode); GMRES absorbs both
            P = P if P is not None else stm.preconditioner(L, PRECONDITIONER_SHIFT * om)
        except np.linalg.LinAlgError:
            break

        def op(x):
            dW = x[:size].reshape(M, n_w).T
            y = stm.apply(L, dW, x[size]).T.ravel()
            if free_c:
                y = y + Fc.T.ravel() * x[size + 1]
            last = a_co * (cs @ dW[j_star]) + c_co * x[size + 1] if free_c else x[size + 1]
            return np.concatenate([y, [sn @ dW[j_star], last]])

        def pre(x):
            return np.concatenate([P(x[:size].reshape(M, n_w).T).T.ravel(), x[size:]])

        b = -np.concatenate([F.T.ravel(), [e1, e2]])
        count = [0]

        def cb(_):
            count[0] += 1
        A = spla.LinearOperator((size + 2, size + 2), matvec=op, dtype=float)
        Pm = spla.LinearOperator((size + 2, size + 2), matvec=pre, dtype=float)
        # inexact Newton: the linear solve no finer than the step needs (1e-4 of the residual,
        # or what reaches tol)
        eta = min(1e-4, max(1e-11, 0.1 * tol * scale / r))
        x, info = spla.gmres(A, b, M=Pm, rtol=eta, atol=0.0, restart=60, maxiter=4, callback=cb,
                             callback_type="pr_norm")
        gm_total += count[0]
        dW, dom, dcy = x[:size].reshape(M, n_w).T, float(x[size]), float(x[size + 1])
        for _ in range(6):                 # damped if it would leave the model (C_Y <= 0, say)
            if cy + dcy > 0 and om + dom > 0:
                pn, parn = stm.params(p0, cy + dcy)
                rn = float(np.max(np.abs(stm.residual(W + dW, om + dom, pn, parn))))
                if np.isfinite(rn) and rn < 2 * r:
                    break
            dW, dom, dcy = 0.5 * dW, 0.5 * dom, 0.5 * dcy
        W, om, cy = W + dW, om + dom, cy + dcy
    raise SolveError(f"the periodic orbit's Newton solve did not converge (residual {prev:.2e}); start "
                     "nearer the flutter onset or use more harmonics.", stage=Stage.NEWTON)


def floquet(stm: SpaceTime, L: dict, n: int = 8, shifts: tuple | None = None) -> np.ndarray:
    """The Floquet exponents sigma of the cycle linearised in ``L`` with the largest real parts
    (Hill's method: perturbations dW(theta) e^{sigma t} of the collocated cycle, a quadratic
    eigenproblem in sigma solved by shift-invert Arnoldi on its companion form, each
    application a GMRES solve of the shifted space-time system).  Every exponent has copies
    sigma + i k omega; each is reduced to the strip |Im sigma| <= omega / 2, where its copy is
    best resolved.  Two shifts cover that strip near the imaginary axis: 0.05 omega (the
    phase's exponent 0, the real ones) and 0.05 omega + i omega / 4 (the upper half; the lower
    is its conjugate) -- one real shift alone missed an exponent -0.017 + 4.07i of R3's
    cycle at C_Y = 490 behind five more damped ones (measured).  About ``n`` per shift."""
    om = L["om"]
    shifts = (0.05 * om, 0.05 * om + 0.25j * om) if shifts is None else shifts
    found: list = []
    for s0 in shifts:
        for sg in _exponents(stm, L, n, complex(s0)):
            if not any(abs(sg - f) < 1e-6 * om for f in found):
                found.append(sg)
                if abs(sg.imag) > 1e-9 * om and not any(abs(np.conj(sg) - f) < 1e-6 * om for f in found):
                    found.append(np.conj(sg))
    return np.array(found)


def _exponents(stm: SpaceTime, L: dict, n: int, s0: complex) -> list:
    M, n_w, om = stm.M, stm.n_w, L["om"]
    s0 = s0.real if s0.imag == 0 else s0
    dt = complex if np.iscomplexobj(s0) else float
    nx, nq = n_w * M, stm.K * 9 * M
    P = stm.preconditioner(L, s0)

    def J0(x):
        return stm.apply(L, x.reshape(M, n_w).T, 0.0, s0).T.ravel()
    Aop = spla.LinearOperator((nx, nx), matvec=J0, dtype=dt)
    Pop = spla.LinearOperator((nx, nx), matvec=lambda x: P(x.reshape(M, n_w).T).T.ravel(), dtype=dt)

    def qpart(x):                                 # (K, 9, M) stage q of a state (n_w M,)
        return x.reshape(M, n_w).T[stm.qglob]

    def B(z):
        x, y = z[:nx], z[nx:].reshape(stm.K, 9, M)
        dQ = qpart(x)
        # sigma coefficient of J(sigma): a gets 2 omega D q, v gets q; sigma^2 goes through y
        b1 = stm.inertia_terms(L, 2 * om * dQ @ stm.D.T + y, dQ)
        return np.concatenate([-b1.T.ravel(), dQ.ravel()])

    def shifted_inverse(r):
        r1, r2 = r[:nx], r[nx:].reshape(stm.K, 9, M)
        rhs = r1 - s0 * stm.inertia_terms(L, r2, np.zeros_like(r2)).T.ravel()
        x, info = spla.gmres(Aop, rhs, M=Pop, rtol=1e-9, atol=0.0, restart=60, maxiter=6)
        return np.concatenate([x, (r2 + s0 * qpart(x)).ravel()])

    op = spla.LinearOperator((nx + nq, nx + nq), matvec=lambda z: shifted_inverse(B(z)), dtype=dt)
    v0 = np.random.default_rng(3).standard_normal(nx + nq).astype(dt)
    nu = spla.eigs(op, k=n, which="LM", v0=v0, ncv=max(2 * n + 1, 20), tol=1e-7, return_eigenvectors=False)
    sig = s0 + 1.0 / nu
    im = (sig.imag + 0.5 * om) % om - 0.5 * om
    return list(sig.real + 1j * im)
