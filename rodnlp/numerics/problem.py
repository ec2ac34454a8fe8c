"""The discrete problem of one model variant on one discretisation, and the solvers it owns.

A :class:`Problem` is built once per (variant, discretisation) and serves every scene of that
variant (the scene's values are the NLP parameters): it owns its
:class:`~rodnlp.numerics.collocation.Transcription`, the condensed Newton solver, CasADi's
rootfinder and IPOPT on the same equations (each built on first use, per set of options), the
parameter derivatives the continuation and the sensitivities need, and the inertia operator of
the stability constraint of a design.  :func:`get_problem` keeps built problems in a bounded
per-thread cache (:mod:`rodnlp.numerics.cache`); a problem holds no state between solves.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..model import equations as M
from ..options import IpoptOptions, NewtonOptions, ipopt_settings
from .cache import ThreadCache
from .collocation import Discretisation, Transcription
from .newton import CondensedNewton, FastFunction

__all__ = ["Problem", "get_problem", "PROBLEMS"]

PROBLEMS = ThreadCache("problems", maxsize=32)
"""Built problems, by (variant, discretisation): a sweep that refines its mesh, its error
estimate (degree d + 1) and the 3-D model its stability checks need use a handful."""


class Problem:
    """The discrete problem of ``variant`` on ``disc`` with its solvers (module docstring).

    Attributes
    ----------
    variant : rodnlp.model.equations.Variant
    disc : Discretisation
    tr : Transcription
        The collocation system (equations, layout, dense output).
    """

    def __init__(self, variant: M.Variant, disc: Discretisation) -> None:
        self.variant, self.disc = variant, disc
        self.tr = Transcription(variant, disc)
        self._rootfinders: dict = {}
        self._ipopts: dict = {}
        self._mass: dict = {}
        self.memo: dict = {}
        """Values computed once per problem by the analyses (the stability check's reference
        sign of det J, say)."""

    def __repr__(self) -> str:
        d = self.disc
        return f"Problem({self.variant.name}, degree {d.degree}, {d.intervals} intervals)"

    # -- the shape of the problem ---------------------------------------------------------------
    @property
    def layout(self):
        """Where states and parameters sit (:class:`rodnlp.model.layout.Layout`)."""
        return self.tr.layout

    @property
    def n_w(self) -> int:
        return self.tr.n_w

    def params(self, scene) -> np.ndarray:
        """The NLP parameter vector of a scene."""
        return self.tr.layout.params.vector(scene)

    def other(self, variant: M.Variant | None = None, disc: Discretisation | None = None) -> "Problem":
        """The problem of another variant and/or discretisation (from the cache)."""
        return get_problem(variant or self.variant, disc or self.disc)

    # -- solvers --------------------------------------------------------------------------------
    @cached_property
    def newton(self) -> CondensedNewton:
        """The condensed Newton solver (options are given per call)."""
        return CondensedNewton(self.tr)

    def rootfinder(self, options: NewtonOptions) -> ca.Function:
        """CasADi's Newton rootfinder (line search, sparse LU) on G(w, p) = 0."""
        key = (options.abstol, options.steptol, options.max_iter)
        if key not in self._rootfinders:
            opts = {"abstol": options.abstol, "abstolStep": options.steptol, "max_iter": options.max_iter,
                    "error_on_fail": False, "line_search": True}
            self._rootfinders[key] = ca.rootfinder("newton_" + self._label, "newton", self.tr.G, opts)
        return self._rootfinders[key]

    def ipopt(self, options: IpoptOptions) -> ca.Function:
        """IPOPT (MUMPS) on the same equations with a zero objective."""
        if options not in self._ipopts:
            tr = self.tr
            nlp = {"x": tr.w_sym, "p": tr.p_sym, "f": 0, "g": tr.g_sym}
            opts = ipopt_settings(options, tol=1e-12, constr_viol_tol=1e-11, max_iter=200)
            self._ipopts[options] = ca.nlpsol("ipopt_" + self._label, "ipopt", nlp, opts)
        return self._ipopts[options]

    @property
    def _label(self) -> str:
        return self.variant.name.replace("+", "_")

    # -- derivatives ----------------------------------------------------------------------------
    @cached_property
    def derivatives(self) -> FastFunction:
        """(dG/dp, dy/dw, dy/dp) as a fast numpy function of (w, p); y the outputs.  Each result
        is transposed (CasADi column-major): use ``.T`` for shapes (n_w, n_p), (7, n_w), (7, n_p)."""
        tr = self.tr
        y = tr.outputs(tr.w_sym, tr.p_sym)
        f = ca.Function("param_jacobians", [tr.w_sym, tr.p_sym],
                        [ca.jacobian(tr.g_sym, tr.p_sym), ca.jacobian(y, tr.w_sym),
                         ca.jacobian(y, tr.p_sym)])
        return FastFunction(f)

    def det_sign(self, w: np.ndarray, p: np.ndarray) -> float:
        """Sign of det J at (w, p), up to a factor fixed by the layout (the same along a branch)."""
        return self.newton.factorise(w, p).det_sign

    def mass_action(self, dynamics) -> ca.Function:
        """The inertia term of the undamped dynamics as a CasADi function ``Mx(w, x, p)`` (n_w,),
        on the 3-D model with position states: in the collocation rows of every stage,
        ``h_k e_i . x_r`` (force rows) and ``h_k j_i theta_i(x) / B_i`` (curvature rows, B =
        (1/lam, 1, 1/eta) of the interval's own segment), so that the undamped eigenproblem
        reads ``J(w) x + omega^2 Mx(w, x) = 0`` (the stability constraint of a design)."""
        if dynamics not in self._mass:
            self._mass[dynamics] = _mass_action(self, dynamics)
        return self._mass[dynamics]


def _mass_action(pb: Problem, dyn) -> ca.Function:
    tr, L = pb.tr, pb.layout.state
    if not (tr.variant.spatial and L.positions is not None):
        raise ValueError("mass_action needs the 3-D model with position states")   # internal use
    cn = pb.newton
    N, d, n = cn.N, cn.d, cn.n
    w = ca.SX.sym("w", tr.n_w)
    x = ca.SX.sym("x", tr.n_w)
    p = ca.SX.sym("p", tr.n_p)
    pl = pb.layout.params
    out = ca.SX.zeros(tr.n_w)
    kx, ky, tz = (L.index(k) for k in ("kappa_x", "kappa_y", "tau"))
    for k in range(N):
        hk = float(tr.h[k])
        lam, eta = (pl.local(p, int(tr.segment[k]))[i] for i in (1, 2))
        for j in range(d):
            base = (k * (d + 1) + j + 1) * n
            z, dz = w[base:base + n], x[base:base + n]
            ex, ez = z[L.e_x], z[L.e_z]
            ey = ca.cross(ez, ex)
            rows = cn.rows_colloc[k, j * n:(j + 1) * n]
            for i, e in enumerate((ex, ey, ez)):
                out[int(rows[i])] = hk * ca.dot(e, dz[L.positions])
            if dyn.rotary:
                dex, dez = dz[L.e_x], dz[L.e_z]
                out[int(rows[kx])] = hk * lam * dyn.j_x * (-ca.dot(ey, dez))
                out[int(rows[ky])] = hk * dyn.j_y * ca.dot(ex, dez)
                out[int(rows[tz])] = hk * eta * dyn.j_z * ca.dot(ey, dex)
    return ca.Function("mass_action", [w, x, p], [out], ["w", "x", "p"], ["Mx"])


def get_problem(variant: M.Variant, disc: Discretisation) -> Problem:
    """The problem of (variant, discretisation), built once per thread and kept
    (:data:`PROBLEMS`)."""
    return PROBLEMS.get((variant, disc), lambda: Problem(variant, disc))
