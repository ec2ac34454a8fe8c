"""The simultaneous design method: one IPOPT NLP whose unknowns are the design variables and
every operating point's collocation unknowns, the equilibria being equality constraints.

With a stability constraint each point also carries the eigenpair of its lowest undamped
mode as unknowns (J x + omega^2 M x = 0); after the solve the tracked mode is checked to be
still the lowest (divergence first) and every equilibrium to be stable, flutter included; if
not, the lowest mode at the optimum is tracked from there and the NLP solved again, up to
:data:`MAX_RETRACKS` times.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import SolveError, SolverStatus
from ...numerics.cache import ThreadCache
from ...numerics.problem import Problem
from ...options import IpoptOptions, Options, ipopt_settings
from .points import StartResult, initial_point, lowest_modes, retracked, tracked, verified_stable
from .problem import Rows, design_problem, parameters
from .spec import DesignSpec

__all__ = ["SimultaneousNLP", "build", "solve_start", "MAX_RETRACKS", "NLPS"]

MAX_RETRACKS = 5
"""Solves of one start with a stability constraint: the first, then re-tracking the mode that
is lowest (or unstable) at the previous optimum."""
NLPS = ThreadCache("design NLPs", maxsize=16)
"""Built simultaneous NLPs, by structure (problem, points, design variables, constraint shapes,
objective, tolerance, stability): bounds, scene values and weights are runtime inputs, so one
built NLP serves a Pareto study or a repeated design."""


@dataclass(frozen=True)
class SimultaneousNLP:
    """A built design NLP and its row bookkeeping."""

    solver: ca.Function
    rows: Rows
    n_x: int


def build(pb: Problem, spec: DesignSpec, tol: float, ipopt: IpoptOptions) -> SimultaneousNLP:
    """The simultaneous NLP of a design (built once per structure and thread, :data:`NLPS`)."""
    key = (pb, len(spec.ops), spec.names, spec.shapes, spec.kind, spec.out_name, spec.specimen is not None,
           tol, spec.dynamics, spec.lengths, ipopt)

    def make() -> SimultaneousNLP:
        sym = design_problem(pb, spec)
        # AMF ordering: 1.5x faster than MUMPS's automatic choice on these KKT systems, whose
        # design columns couple every collocation block (studies/bench_design.py); with the
        # tracked eigenpairs METIS is 4x faster than AMF
        opts = ipopt_settings(ipopt, tol=tol, constr_viol_tol=1e-10, max_iter=500,
                              mumps_pivot_order=5 if spec.stab else 2)
        solver = ca.nlpsol("design", "ipopt", {"x": sym.x, "p": sym.p, "f": sym.f, "g": sym.g}, opts)
        return SimultaneousNLP(solver, sym.rows, int(sym.x.numel()))

    return NLPS.get(key, make)


def _ipopt(nlp: SimultaneousNLP, x0, P, bounds) -> tuple[SolverStatus, int, dict]:
    lbx, ubx, lbg, ubg = bounds
    sol = nlp.solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    st = nlp.solver.stats()
    out = {k: sol[k].full().ravel() for k in ("x", "g", "lam_g", "lam_x")}
    out["f"] = float(sol["f"])
    return SolverStatus.parse(st["return_status"]), int(st["iter_count"]), out


NUDGE = 0.02
"""Fraction of the way to the box's centre a start is moved when IPOPT declares it locally
infeasible (its restoration phase stalled): R3's omega_1 >= 2 design from psi0 = 85 ended so
with numpy 2.4.6 / scipy 1.17.1 while 84 and 86 converged to the same optimum (measured)."""


def solve_start(nlp: SimultaneousNLP, pb: Problem, spec: DesignSpec, x0d, bounds, disc,
                options: Options) -> list[StartResult]:
    """One start, and once more from the start nudged towards the box's centre if IPOPT ended
    it "infeasible" (a local verdict of its restoration phase, not a proof)."""
    out = _solve_start(nlp, pb, spec, x0d, bounds, disc, options)
    if out and out[-1].status == SolverStatus.INFEASIBLE:
        nudged = [x + NUDGE * (0.5 * (spec.vary[k][0] + spec.vary[k][1]) - x) for k, x in zip(spec.names, x0d)]
        out += _solve_start(nlp, pb, spec, nudged, bounds, disc, options)
    return out


def _solve_start(nlp: SimultaneousNLP, pb: Problem, spec: DesignSpec, x0d, bounds, disc,
                 options: Options) -> list[StartResult]:
    """One start: the forward solves at the start design, the NLP, and (with a stability
    constraint) the re-tracking of the lowest mode.  Every solve is one StartResult."""
    try:
        x0, xref = initial_point(pb, spec, x0d, disc, options)
    except SolveError as e:
        return [StartResult.failed(e)]
    out = []
    for _ in range(MAX_RETRACKS if spec.stab else 1):
        if spec.kind == "max":
            x0 = np.concatenate([x0, [0.0]])
        status, iters, sol = _ipopt(nlp, x0, parameters(pb, spec, xref), bounds)
        verified, why = (None, "")
        if spec.stab and status.ok:
            verified, why = verified_stable(pb, spec, sol["x"], options)
        out.append(StartResult(status, iters, sol["x"], sol["f"], sol["g"], sol["lam_g"], sol["lam_x"], xref,
                               verified, why))
        if not (spec.stab and status.ok):
            break
        # the tracked eigenpair must still be the lowest mode at the optimum (divergence
        # first): if another mode came lower, or the optimum is not verified stable, track
        # that one from the optimum and solve again
        xs = sol["x"]
        nxt = lowest_modes(pb, spec, xs)
        if verified and all(abs(a - b) <= 1e-6 * max(1.0, abs(b)) for a, b in zip(nxt[0], tracked(pb, spec, xs))):
            break
        x0, xref = retracked(pb, spec, xs, nxt), nxt[1]
    return out
