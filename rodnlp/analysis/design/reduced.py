"""The reduced-space design method: SLSQP over the design variables alone.

At each new design every operating point's equilibrium is solved by warm condensed Newton
from the last design's state (the step split up to 16 times if a solve fails), and the
gradients are exact: d/d design = partial + dF/dw_i dw_i/d design, with dw_i/d design =
-J_i^{-1} dG_i/d design from one condensed factorisation per point (the implicit function
theorem).  The multipliers of the result come from the KKT conditions on the active set
(least squares), in IPOPT's convention, so both methods report the same tables.  No
stability constraints (the tracked eigenpair needs the simultaneous NLP).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import SolveError, SolverStatus, Stage
from ...numerics.cache import ThreadCache
from ...numerics.newton import FastFunction
from ...numerics.point import corrector_method, solve_from
from ...numerics.problem import Problem
from ...options import Options
from .points import StartResult, point_states
from .problem import Rows, design_problem
from .spec import DesignSpec, design_values, with_design

__all__ = ["Reduced", "build", "solve_start", "REDUCED"]

REDUCED = ThreadCache("reduced designs", maxsize=16)
"""Built reduced-space problems, by structure (as the simultaneous NLPs)."""
_SLSQP_STATUS = {0: SolverStatus.SUCCESS, 4: SolverStatus.INFEASIBLE,
                 8: SolverStatus.LINE_SEARCH_FAILED, 9: SolverStatus.MAX_ITERATIONS}


@dataclass(frozen=True)
class Reduced:
    """The reduced form of a design problem."""

    fun: FastFunction
    """(x, p) -> f, the inequality rows of g, df/dx, dg/dx and dG_i/d design per point."""
    ineq: np.ndarray
    """Rows of the full g that are inequalities (the rest are the collocation equations)."""
    rows: Rows
    n_x: int


def build(pb: Problem, spec: DesignSpec) -> Reduced:
    """The reduced problem of a design (built once per structure and thread, :data:`REDUCED`)."""
    key = (pb, len(spec.ops), spec.names, spec.shapes, spec.kind, spec.out_name, spec.specimen is not None,
           spec.lengths)

    def make() -> Reduced:
        sym = design_problem(pb, spec)
        ineq = [j for j, e in enumerate(sym.rows.equality) if not e]
        gi = sym.g[ineq] if ineq else ca.SX(0, 1)
        outs = [sym.f, gi, ca.jacobian(sym.f, sym.x), ca.jacobian(gi, sym.x)] + \
            [ca.jacobian(G, sym.design) for G in sym.equilibria]
        fun = FastFunction(ca.Function("reduced_design", [sym.x, sym.p], outs))
        return Reduced(fun, np.array(ineq, int), sym.rows, int(sym.x.numel()))

    return REDUCED.get(key, make)


class _Evaluation:
    """The equilibria at the last design, and f, g and their exact gradients at a design."""

    def __init__(self, red: Reduced, pb: Problem, spec: DesignSpec, x0: np.ndarray, P: np.ndarray,
                 options: Options) -> None:
        self.red, self.pb, self.spec, self.P, self.options = red, pb, spec, P, options
        self.nd = len(spec.names)
        self.ws = [np.array(w) for w in point_states(pb, spec, x0)]
        self.last = np.array(x0[:self.nd])
        self.method = corrector_method(pb, "auto")
        self.cache: dict = {}

    def equilibria(self, xd: np.ndarray) -> None:
        """Solve every point at design xd from the last design, in up to 16 steps."""
        spec, base = self.spec, self.last
        for n in (1, 2, 4, 8, 16):
            cur = list(self.ws)
            try:
                for s in range(1, n + 1):
                    dv = design_values(base + (xd - base) * s / n, spec.names, spec.vary)
                    cur = [solve_from(self.pb, with_design(sc, dv), w, self.method, options=self.options)[0]
                           for sc, w in zip(spec.ops, cur)]
            except SolveError:
                continue
            self.ws[:], self.last = cur, np.array(xd)
            return
        raise SolveError("the reduced-space design could not solve the equilibria at the design "
                         f"{design_values(xd, spec.names, spec.vary)} even in 16 steps from the last one; "
                         "try method='simultaneous'.", stage=Stage.NEWTON)

    def _not_finite(self, f, g, df, dg, xd) -> str:
        """Which constraint (or the objective) is not a finite number at the design xd."""
        spec = self.spec
        bad = [j for j in range(g.size) if not (np.isfinite(g[j]) and np.all(np.isfinite(dg[j])))]
        labels = self.red.rows.labels(list(spec.constraints))
        named = [labels[self.red.ineq[j]] for j in bad if labels[self.red.ineq[j]] is not None]
        what = (f"constraint {named[0][0]!r}" + (f" at point {named[0][1]}" if named[0][1] is not None else "")
                if named else "the objective")
        return (f"{what} evaluates to NaN or infinity (or its derivative does) at the design "
                f"{design_values(xd, spec.names, spec.vary)}; write it so that it stays finite over the "
                "bounds of `vary` (a log of a negative number, a division by zero, an overflowing exp).")

    def __call__(self, z: np.ndarray):
        """(f, g, df/dz, dg/dz, full x) at z = design (and t)."""
        key = z.tobytes()
        if key in self.cache:
            return self.cache[key]
        nd, nw, spec = self.nd, self.pb.n_w, self.spec
        xd = z[:nd]
        self.equilibria(xd)
        xs = np.concatenate([xd, *self.ws, z[nd:]])
        out = self.red.fun(xs, self.P)
        f, g = float(out[0].ravel()[0]), out[1].ravel().copy()
        df, dg = out[2].ravel().copy(), out[3].T.reshape(g.size, xs.size).copy()
        if not (np.isfinite(f) and np.all(np.isfinite(g)) and np.all(np.isfinite(df)) and np.all(np.isfinite(dg))):
            raise SolveError(self._not_finite(f, g, df, dg, xd), stage=Stage.NEWTON)
        jf, jg = np.zeros(z.size), np.zeros((g.size, z.size))
        jf[:nd], jg[:, :nd] = df[:nd], dg[:, :nd]
        if z.size > nd:                               # the epigraph variable t
            jf[nd:], jg[:, nd:] = df[-1:], dg[:, -1:]
        dv = design_values(xd, spec.names, spec.vary)
        for i, sc in enumerate(spec.ops):
            Gd = out[4 + i].T.reshape(nw, nd)
            dW = self.pb.newton.solve_linear(self.ws[i], self.pb.params(with_design(sc, dv)), -Gd).x
            sl = slice(nd + i * nw, nd + (i + 1) * nw)
            jf[:nd] += df[sl] @ dW
            jg[:, :nd] += dg[:, sl] @ dW
        self.cache.clear()
        self.cache[key] = (f, g, jf, jg, xs)
        return self.cache[key]


def _multipliers(red: Reduced, z, bounds, g, jf, jg, lo_g, hi_g, fin_lo, fin_hi, xs, nd):
    """(lam_g, lam_x) in IPOPT's convention (grad f + J^T lam_g + lam_x = 0), least squares on the
    active set."""
    act = (fin_lo & (g - lo_g < 1e-7)) | (fin_hi & (hi_g - g < 1e-7))
    lbz = np.array([b[0] if b[0] is not None else -np.inf for b in bounds])
    ubz = np.array([b[1] if b[1] is not None else np.inf for b in bounds])
    bact = (z - lbz < 1e-7) | (ubz - z < 1e-7)
    A = np.hstack([jg[act].T, np.eye(z.size)[:, bact]])
    lam = np.linalg.lstsq(A, -jf, rcond=None)[0] if A.size else np.zeros(0)
    lam_g = np.zeros(len(red.rows.rows))
    lam_g[red.ineq[act]] = lam[: int(act.sum())]
    lam_x = np.zeros(xs.size)
    idx = np.flatnonzero(bact)
    lam_x[np.where(idx < nd, idx, xs.size - 1)] = lam[int(act.sum()):]
    return lam_g, lam_x


def solve_start(red: Reduced, pb: Problem, spec: DesignSpec, x0: np.ndarray, P: np.ndarray, bounds, tol: float,
                options: Options) -> StartResult:
    """The reduced-space design from the full start x0 (module docstring); SolveError if the
    equilibria cannot be followed."""
    from scipy.optimize import minimize
    lbx, ubx, lbg, ubg = bounds
    nd = len(spec.names)
    ev = _Evaluation(red, pb, spec, x0, P, options)
    lo_g, hi_g = lbg[red.ineq], ubg[red.ineq]
    fin_lo, fin_hi = np.isfinite(lo_g), np.isfinite(hi_g)
    cons = [{"type": "ineq",
             "fun": lambda z: np.concatenate([ev(z)[1][fin_lo] - lo_g[fin_lo], hi_g[fin_hi] - ev(z)[1][fin_hi]]),
             "jac": lambda z: np.vstack([ev(z)[3][fin_lo], -ev(z)[3][fin_hi]])}]
    z0 = np.array(x0[:nd], float)
    zb = list(zip(lbx[:nd], ubx[:nd]))
    if spec.kind == "max":                 # t starts at the worst point, feasible
        epi = [j for j, r in enumerate(red.ineq) if red.rows.rows[r] is None]
        z0 = np.concatenate([z0, [max(-ev(np.concatenate([z0, [0.0]]))[1][epi])]])
        zb.append((None, None))
    res = minimize(lambda z: ev(z)[0], z0, jac=lambda z: ev(z)[2], bounds=zb,
                   constraints=cons if (fin_lo.any() or fin_hi.any()) else (), method="SLSQP",
                   options={"ftol": min(1e-12, tol * 1e-2), "maxiter": 300})
    z = np.clip(res.x, [b[0] if b[0] is not None else -np.inf for b in zb],
                [b[1] if b[1] is not None else np.inf for b in zb])
    f, g, jf, jg, xs = ev(z)
    status = _SLSQP_STATUS.get(int(res.status), SolverStatus.OTHER)
    viol = max([0.0] + list(lo_g[fin_lo] - g[fin_lo]) + list(g[fin_hi] - hi_g[fin_hi]))
    if viol > 1e-8:
        status = SolverStatus.INFEASIBLE
    lam_g, lam_x = _multipliers(red, z, zb, g, jf, jg, lo_g, hi_g, fin_lo, fin_hi, xs, nd)
    g_full = np.zeros(len(red.rows.rows))
    g_full[red.ineq] = g
    return StartResult(status, int(res.nit), xs, f, g_full, lam_g, lam_x)
