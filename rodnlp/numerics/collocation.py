"""Discretisation settings and the transcription of a model variant to an NLP.

Gauss-Legendre direct collocation.  On each mesh interval [s_k, s_k + h_k] the state is
the polynomial of degree d through the interval's start value X_k and its values
X_kj at the d Gauss points s_k + tau_j h_k; the ODE holds at the Gauss points,
continuity joins intervals, and the boundary conditions close the system:

    sum_r C[r, j] X_kr - h_k f(X_kj, p) = 0      (d n equations per interval)
    X_{k+1} - sum_r D[r] X_kr = 0                (n equations per interval)
    root conditions at s = 0, free-end conditions at s = 1, spring equation.

This is square (as many equations as unknowns).  The unknowns are ordered interval
by interval (X_0, X_01..X_0d, X_1, ...), so the Jacobian is block-banded.  All six
physical parameters enter as the CasADi parameter vector p (order
:data:`rodnlp.model.layout.LOCAL_PARAMS`), so one built transcription serves a whole sweep.

Gauss collocation of degree d converges at order 2d at the mesh nodes (and for the
quadrature outputs R and the tip), order d + 1 in between.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import equations as M
from ..model.layout import LOCAL_PARAMS, Layout, ParamLayout
from ..checks import real, reals, whole
from ..errors import InputError
from .kernels import FastFunction

__all__ = ["Discretisation", "Transcription", "OUTPUTS", "gauss_coefficients", "param_vector"]


@dataclass(frozen=True)
class Discretisation:
    """Collocation settings.

    The default (degree 5, 24 intervals, grading 3) was chosen from the work-precision
    measurements of ``studies/speed_vs_error.py`` and a 216-corner accuracy grid over the
    documented range: it keeps the relative error of R and the tips below 1e-8 over the
    documented range (C_Y 0.01-1e4, lam 0.01-1, eta 0.1-100, W 0-10, psi0 0-90 away from
    the psi0 = 90 bifurcation); the worst point measured was 5.9e-9 (eta = 100,
    C_Y = 1e4, psi0 = 85; tests/test_accuracy.py checks the corners).  The hardest
    corners have a twist boundary layer at the root: grading 2 left 8.8e-7 at eta = 100,
    C_Y = 1e4.
    """

    degree: int = 5
    """Collocation degree d (number of Gauss points per interval), 1..9; order 2d."""
    intervals: int = 24
    """Number of mesh intervals N, >= 1."""
    grading: float = 3.0
    """Mesh nodes s_k = (k/N)^grading; > 1 crowds intervals toward the root, 1 is uniform."""
    breaks: tuple = ()
    """Points of s where a graded rod's stiffness jumps (set from the scene by the solvers):
    the mesh puts a node on each, and the N intervals are shared among the segments in
    proportion to their length in the graded coordinate (k/N), at least one each."""

    def __post_init__(self) -> None:
        for name, lo, hi in (("degree", 1, 9), ("intervals", 1, 4000)):
            object.__setattr__(self, name, whole(name, getattr(self, name), lo=lo, hi=hi))
        object.__setattr__(self, "grading", real("grading", self.grading, lo=1.0, hi=4.0))
        br = tuple(reals("breaks", self.breaks, nonempty=False))
        if any(not 0.0 < b < 1.0 for b in br) or any(b >= c for b, c in zip(br, br[1:])):
            raise InputError(f"`breaks` must be increasing points inside (0, 1), got {list(br)}.",
                             argument="breaks")
        if len(br) + 1 > self.intervals:
            raise InputError(f"{len(br) + 1} segments need at least as many intervals, got "
                             f"{self.intervals}; raise `intervals`.", argument="intervals")
        object.__setattr__(self, "breaks", br)

    def mesh(self) -> np.ndarray:
        """Mesh nodes, shape (intervals + 1,), from 0 to 1 (a node on every break)."""
        if not self.breaks:
            k = np.arange(self.intervals + 1) / self.intervals
            return k ** self.grading
        u = np.array((0.0,) + tuple(b ** (1.0 / self.grading) for b in self.breaks) + (1.0,))
        share = np.diff(u) * self.intervals
        n = np.maximum(1, np.floor(share).astype(int))
        while n.sum() < self.intervals:                   # largest remainder first
            n[int(np.argmax(share - n))] += 1
        while n.sum() > self.intervals:
            n[int(np.argmax(np.where(n > 1, n - share, -np.inf)))] -= 1
        nodes = [u[0]]
        for a, b, m in zip(u[:-1], u[1:], n):
            nodes += list(a + (b - a) * np.arange(1, m + 1) / m)
        out = np.array(nodes) ** self.grading
        for b in self.breaks:                             # exactly on the breaks
            out[int(np.argmin(np.abs(out - b)))] = b
        out[-1] = 1.0
        return out

    def with_breaks(self, breaks: tuple) -> "Discretisation":
        """The same settings with the mesh cut at ``breaks`` (a scene's :attr:`Scene.breaks`).
        Breaks of the user's own that are not the scene's are refused, not dropped: the
        segments of the mesh are the rod's segments."""
        breaks = tuple(float(b) for b in breaks)
        if self.breaks and self.breaks != breaks:
            raise InputError(f"`disc.breaks` {list(self.breaks)} are not the rod's breaks {list(breaks)}: the "
                             "mesh's breaks are set from a graded scene (rodnlp.Segments); leave them out.",
                             argument="disc")
        return self if breaks == self.breaks else dataclasses.replace(self, breaks=breaks)

    def segment_of(self) -> np.ndarray:
        """The segment (0 = at the root) of every mesh interval."""
        mid = 0.5 * (self.mesh()[1:] + self.mesh()[:-1])
        return np.searchsorted(np.array(self.breaks), mid)

    @property
    def order(self) -> int:
        """Convergence order of the nodal values and the quadrature outputs, 2d."""
        return 2 * self.degree

    def refined(self) -> "Discretisation":
        """The discretisation used for the error estimate: one degree higher (at the highest
        degree, 9, twice the intervals: order 18, so the estimate still dominates the error)."""
        if self.degree < 9:
            return Discretisation(self.degree + 1, self.intervals, self.grading, self.breaks)
        return Discretisation(9, min(2 * self.intervals, 4000), self.grading, self.breaks)


def gauss_coefficients(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre collocation points and coefficients on [0, 1].

    Returns ``tau`` (d,), ``C`` (d+1, d), ``D`` (d+1,), ``B`` (d,) with the meaning of
    ``casadi.collocation_coeff``: on the nodes [0, tau_1..tau_d], the derivative at
    tau_j of the interpolant of values X_r is sum_r C[r, j] X_r (per unit interval),
    its value at 1 is sum_r D[r] X_r, and B are the quadrature weights.

    The points are ``casadi.collocation_points(d, "legendre")``.  The coefficients are
    computed here with the barycentric formulas (differentiation matrix with the
    negative-sum diagonal, weights from ``numpy.polynomial.legendre.leggauss``):
    ``casadi.collocation_coeff`` 3.8.2 loses digits as d grows (sum of B off by 3e-14
    at d = 5, column sums of C off by 1e-12 at d = 6), which showed up as 1e-11
    errors in R.  Here they are exact to a few ulps (tests/test_collocation.py).
    """
    tau = np.array(ca.collocation_points(degree, "legendre"), dtype=float)
    x, wq = np.polynomial.legendre.leggauss(degree)
    if not np.allclose((x + 1) / 2, tau, rtol=0, atol=1e-14):  # same points, or stop
        raise RuntimeError("casadi.collocation_points disagrees with Gauss-Legendre nodes")
    nodes = np.concatenate(([0.0], tau))
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    bw = 1.0 / np.prod(diff, axis=1)                      # barycentric weights
    Dm = (bw[None, :] / bw[:, None]) / diff               # Dm[j, r] = l_r'(x_j), j != r
    np.fill_diagonal(Dm, 0.0)
    np.fill_diagonal(Dm, -Dm.sum(axis=1))
    C = Dm[1:, :].T                                       # C[r, j] = l_r'(tau_j)
    t1 = bw / (1.0 - nodes)
    D = t1 / t1.sum()                                     # l_r(1)
    return tau, C, D, wq / 2.0


OUTPUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "alpha_s")


class Transcription:
    """The collocation system of one (variant, discretisation) pair: the discrete equations,
    their layout and the dense output of a solution.

    The equations of one interval are written once, :attr:`collocation` (the d n collocation
    residuals of one interval from its node state and stage values); the whole residual
    :attr:`G` maps them over the mesh, and the condensed Newton of :mod:`rodnlp.numerics.newton`
    differentiates the same function.

    Attributes
    ----------
    layout : rodnlp.model.layout.Layout
        Where the states and the parameters sit (``layout.state``, ``layout.params``).
    G : casadi.Function
        ``G(w, p) -> g``, the square residual, shapes (n_w,), (n_p,) -> (n_w,).
    collocation : casadi.Function
        ``collocation(x, z, h, pk) -> r``: one interval's collocation residuals, shapes (n,),
        (d n,), scalar, (6,) local parameters -> (d n,).
    root : casadi.Function
        ``root(x0, alpha, pk) -> r``: the root conditions (and, for a spring root, the spring
        equation last), pk the root segment's local parameters.
    outputs : casadi.Function
        ``outputs(w, p) -> [R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s]``.
    """

    def __init__(self, variant: M.Variant, disc: Discretisation) -> None:
        self.variant = variant
        self.disc = disc
        d, N, n = disc.degree, disc.intervals, variant.n_state
        self.tau, self.C, self.D, self.B = gauss_coefficients(d)
        self.mesh = disc.mesh()
        self.h = np.diff(self.mesh)
        self.n_w = (N * (d + 1) + 1) * n + (1 if variant.spring else 0)
        self.segments = len(disc.breaks) + 1
        self.segment = disc.segment_of()                         # segment of every interval
        self.layout = Layout(variant.layout, ParamLayout(self.segments))
        self.n_p = self.layout.params.size
        w = ca.SX.sym("w", self.n_w)
        p = ca.SX.sym("p", self.n_p)
        P_int = ca.horzcat(*[ca.vertcat(*self.layout.params.local(p, int(k))) for k in self.segment])
        jump = ca.horzcat(*[ca.vertcat(*col) for col in self.layout.jump_factors(p, self.segment)])
        p_root = P_int[:, 0]
        # One interval written once and mapped over the mesh (CasADi evaluates the map on
        # the symbols in C++): building costs about the same for any N, 10x less than
        # writing every interval out in Python at N = 24.
        xs = ca.SX.sym("x", n)
        zs = ca.SX.sym("z", d * n)
        pk = ca.SX.sym("pk", len(LOCAL_PARAMS))                  # one interval's parameters
        hk = ca.SX.sym("h")
        f = ca.Function("rhs", [xs, pk], [M.rhs(variant, xs, pk)], ["x", "p"], ["dxds"])
        X = [xs] + [zs[j * n:(j + 1) * n] for j in range(d)]
        R = ca.vertcat(*[sum(float(self.C[r, j]) * X[r] for r in range(d + 1)) - hk * f(X[j + 1], pk)
                         for j in range(d)])
        self.collocation = ca.Function("collocation", [xs, zs, hk, pk], [R], ["x", "z", "h", "p"], ["r"])
        a = ca.SX.sym("alpha")
        root = [M.root_bc(variant, xs, a if variant.spring else 0, pk)]
        if variant.spring:
            root.append(M.root_alpha_residual(variant, xs, a, pk))
        self.root = ca.Function("root", [xs, a, pk], [ca.vertcat(*root)], ["x0", "alpha", "p"], ["r"])
        self.n_root = int(root[0].numel())
        """Rows of the root conditions proper (the spring equation, if any, is the last row of G)."""

        blk, nxt, jk = ca.SX.sym("blk", (d + 1) * n), ca.SX.sym("next", n), ca.SX.sym("jump", n)
        Xk = [blk[r * n:(r + 1) * n] for r in range(d + 1)]
        Rk, posk = 0, [0, 0, 0]
        for j in range(1, d + 1):
            q = M.physical(variant, Xk[j])
            wq = hk * float(self.B[j - 1])
            Rk += wq * M.sin_theta(q) ** 3
            posk = [posk[i] + wq * q[c] for i, c in enumerate(("c31", "c32", "c33"))]
        # continuity; at a break the curvatures jump so that the moments are continuous
        res = [self.collocation(blk[:n], blk[n:], hk, pk),
               nxt - jk * sum(float(self.D[r]) * Xk[r] for r in range(d + 1))]
        interval = ca.Function("interval", [blk, nxt, hk, pk, jk],
                               [ca.vertcat(*res), ca.vertcat(Rk, *posk)]).map(N, "serial")

        alpha = w[-1] if variant.spring else 0
        m = N * (d + 1) * n
        blocks = ca.reshape(w[:m], (d + 1) * n, N)               # column k: X_k0 .. X_kd
        tipx = w[m: m + n]
        nexts = ca.horzcat(blocks[:n, 1:], tipx) if N > 1 else tipx
        G_int, quad = interval(blocks, nexts, ca.DM(self.h).T, P_int, jump)
        x0 = blocks[:n, 0]
        rootg = self.root(x0, alpha, p_root)
        g = [rootg[:self.n_root], ca.vec(G_int), M.tip_bc(variant, tipx)]
        if variant.spring:
            g.append(rootg[self.n_root:])
        g = ca.vertcat(*g)
        assert g.numel() == self.n_w, (g.numel(), self.n_w)  # internal invariant, not user input
        R = ca.sum2(quad[0, :])
        pos = [ca.sum2(quad[1 + i, :]) for i in range(3)]
        L = self.layout.state
        if L.positions is not None:
            k0 = L.positions.start
            pos = [tipx[k0], tipx[k0 + 1], tipx[k0 + 2]] if variant.spatial else \
                [tipx[k0], 0, tipx[k0 + 1]]
        outs = [R, pos[0], pos[1], pos[2],
                M.moment_about(variant, x0, p_root, axis=2),
                M.physical(variant, x0)["tau"], alpha]
        self.G = ca.Function("collocation_residual", [w, p], [g], ["w", "p"], ["g"])
        self.outputs = ca.Function("outputs", [w, p], [ca.vertcat(*[ca.SX(o) if isinstance(o, (int, float)) else o for o in outs])],
                                   ["w", "p"], ["y"])
        self.w_sym, self.p_sym, self.g_sym = w, p, g
        """The symbolic unknowns, parameters and residual (CasADi SX), for solvers and
        derivatives built on this transcription."""

    @property
    def tip(self) -> slice:
        """The entries of w holding the state at the free end (s = 1)."""
        n = self.variant.n_state
        start = self.disc.intervals * (self.disc.degree + 1) * n
        return slice(start, start + n)

    # -- parameters -----------------------------------------------------------
    def params(self, scene) -> np.ndarray:
        """The parameter vector p of a scene (:meth:`rodnlp.model.layout.ParamLayout.vector`)."""
        return self.layout.params.vector(scene)

    def interval_params(self, p: np.ndarray) -> np.ndarray:
        """The local parameters of every interval, shape (N, 6) (each its segment's lam, eta)."""
        pl = self.layout.params
        if not pl.graded:
            return np.tile(np.asarray(p, float)[:6], (self.disc.intervals, 1))
        by_segment = np.array([pl.local(np.asarray(p, float), s) for s in range(self.segments)], float)
        return by_segment[self.segment]

    def jumps(self, p: np.ndarray) -> np.ndarray:
        """Numeric continuity factors, shape (N, n) (:meth:`rodnlp.model.layout.Layout.jump_factors`)."""
        return np.array(self.layout.jump_factors(np.asarray(p, float), self.segment), float)

    def point_params(self, p: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The local parameters at arclengths ``s``, shape (len(s), 6): those of the segment
        each point lies in (a break belongs to the segment after it, as in :meth:`locate`)."""
        k, _ = self.locate(s)
        return self.interval_params(p)[k]

    # -- layout -------------------------------------------------------------
    def points(self) -> np.ndarray:
        """Arclength of every state block of w, in storage order, shape (N (d+1) + 1,)."""
        s = [self.mesh[k] + np.concatenate(([0.0], self.tau)) * self.h[k]
             for k in range(self.disc.intervals)]
        return np.concatenate(s + [[1.0]])

    def states(self, w: np.ndarray) -> np.ndarray:
        """The state blocks of ``w`` as an array of shape (N (d+1) + 1, n_state)."""
        n = self.variant.n_state
        m = self.disc.intervals * (self.disc.degree + 1) + 1
        return np.asarray(w[: m * n]).reshape(m, n)

    def pack(self, states: np.ndarray, alpha: float = 0.0) -> np.ndarray:
        """Inverse of :meth:`states`: build w from state blocks (and alpha_s)."""
        w = np.asarray(states, dtype=float).ravel()
        return np.concatenate([w, [alpha]]) if self.variant.spring else w

    # -- dense evaluation ---------------------------------------------------
    @functools.cached_property
    def basis(self):
        """Lagrange bases on [0, tau_1..tau_d] (states) and on tau_1..tau_d (derivatives)."""
        Poly = np.polynomial.Polynomial

        def lagrange(pts: np.ndarray, i: int) -> np.polynomial.Polynomial:
            others = np.delete(pts, i)
            P = Poly.fromroots(others) if others.size else Poly([1.0])
            return P / P(pts[i])

        nodes = np.concatenate(([0.0], self.tau))
        full = [lagrange(nodes, r) for r in range(len(nodes))]
        inner = [lagrange(self.tau, j) for j in range(len(self.tau))]
        return full, [P.integ() for P in inner]

    def locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interval index and local coordinate t in [0, 1] of each arclength in ``s``."""
        s = np.asarray(s, dtype=float)
        k = np.clip(np.searchsorted(self.mesh, s, side="right") - 1, 0, self.disc.intervals - 1)
        return k, (s - self.mesh[k]) / self.h[k]

    def dense(self, w: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The collocation polynomial of the states at arclengths ``s``, shape (len(s), n_state)."""
        full, _ = self.basis
        X = self.states(w)
        d = self.disc.degree
        k, t = self.locate(s)
        L = np.stack([P(t) for P in full], axis=1)              # (m, d+1)
        idx = k[:, None] * (d + 1) + np.arange(d + 1)[None, :]  # (m, d+1)
        return np.einsum("mr,mrn->mn", L, X[idx])

    def positions(self, w: np.ndarray, s: np.ndarray) -> dict:
        """x, y, z at arclengths ``s``: the exact integrals of the collocation polynomial of
        e_z (the quadrature collocation applies), each of shape (len(s),)."""
        X = self.states(w)
        d, N = self.disc.degree, self.disc.intervals
        q = M.physical(self.variant, X.T)
        ez = np.stack([np.broadcast_to(np.asarray(q[c], dtype=float), (X.shape[0],))
                       for c in ("c31", "c32", "c33")], axis=1)
        # node positions by quadrature, then the partial integral inside each interval
        gauss = np.array([[k * (d + 1) + j for j in range(1, d + 1)] for k in range(N)])
        incr = self.h[:, None] * np.einsum("j,kjc->kc", self.B, ez[gauss])
        nodes = np.vstack([np.zeros(3), np.cumsum(incr, axis=0)])
        _, integ = self.basis
        k, t = self.locate(s)
        I = np.stack([P(t) for P in integ], axis=1)                    # (m, d)
        pos = nodes[k] + self.h[k][:, None] * np.einsum("mj,mjc->mc", I, ez[gauss[k]])
        return {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}

    def orthonormality(self, w: np.ndarray) -> float:
        """Largest deviation of the discrete frame from orthonormal at the mesh nodes.

        At the nodes the frame is order 2d accurate; the Gauss-point values are only order
        d + 1.  The planar frame is built from an angle: orthonormal by construction (0).
        """
        if not self.variant.spatial:
            return 0.0
        X = self.states(w)[:: self.disc.degree + 1]
        L = self.layout.state
        ex, ez = X[:, L.e_x], X[:, L.e_z]
        dev = np.concatenate([np.abs(np.sum(ex * ex, 1) - 1), np.abs(np.sum(ez * ez, 1) - 1),
                              np.abs(np.sum(ex * ez, 1))])
        return float(dev.max())

    @functools.cached_property
    def _fast(self) -> tuple:
        # G and the outputs into numpy buffers (a DM round trip costs 4-20x the evaluation);
        # the transcription belongs to one thread's Problem, so do these buffers
        return FastFunction(self.G), FastFunction(self.outputs)

    def values(self, w: np.ndarray, p: np.ndarray) -> dict:
        """The outputs (:data:`OUTPUTS`) of a solution as a dict of floats."""
        y = self._fast[1](w, p)[0].ravel()
        return {k: float(v) for k, v in zip(OUTPUTS, y)}

    def residual_vector(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """G(w, p), the residual of every equation (by the transcription's own SX function,
        independent of the solver's kernels), a new array."""
        return self._fast[0](w, p)[0].ravel().copy()

    def residual(self, w: np.ndarray, p: np.ndarray) -> float:
        """Max collocation residual relative to 1 + max |w| (a scale-free measure; inf if
        not finite)."""
        g = self._fast[0](w, p)[0].ravel()
        if not np.all(np.isfinite(g)):
            return math.inf
        return float(np.max(np.abs(g)) / (1.0 + np.max(np.abs(w))))


def param_vector(scene) -> np.ndarray:
    """The NLP parameter vector of a scene (the layout of its segments)."""
    return ParamLayout(len(scene.breaks) + 1).vector(scene)
