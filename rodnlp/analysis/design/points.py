"""The equilibria of a design: the forward solves that start it, the re-verified equilibria of
its optimum with their stability, and the tracked modes of a stability-constrained design."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...errors import SolveError, SolverStatus
from ...numerics.point import solve_from, solve_verified, to_variant
from ...numerics.problem import Problem
from ...options import Options
from ..forward import finish, solve
from ..stability import lowest_mode, stability_at
from .spec import DesignSpec, design_values, scale, with_design

__all__ = ["StartResult", "initial_point", "verified_equilibria", "verified_stable", "lowest_modes", "tracked",
           "retracked", "point_states"]


@dataclass(frozen=True)
class StartResult:
    """How one start of a design ended (either method).

    ``x`` is the full vector of the simultaneous NLP (design on the scaled axis, every point's
    collocation unknowns, tracked eigenpairs, epigraph variable); ``g`` its constraint values;
    ``lam_g`` / ``lam_x`` the multipliers in IPOPT's convention (grad f + J^T lam_g + lam_x = 0).
    """

    status: SolverStatus
    iterations: int
    x: np.ndarray = field(repr=False)
    f: float
    g: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    xref: list | None = field(default=None, repr=False)
    verified: bool | None = None
    """With a stability constraint: whether every equilibrium of the optimum is stable."""
    advice: str = ""
    """Why a start failed before or during its solve (its SolveError's message)."""

    @classmethod
    def failed(cls, error: SolveError) -> "StartResult":
        z = np.zeros(0)
        return cls(SolverStatus.OTHER, 0, z, float("nan"), z, z, z, advice=str(error))


def point_states(pb: Problem, spec: DesignSpec, x: np.ndarray) -> list[np.ndarray]:
    """Every operating point's collocation unknowns in an NLP vector."""
    nd, nw = len(spec.names), pb.n_w
    return [x[nd + i * nw: nd + (i + 1) * nw] for i in range(len(spec.ops))]


def initial_point(pb: Problem, spec: DesignSpec, x0d, disc, options: Options):
    """Forward solves at the start design, on the design's model: the NLP's warm start (and,
    with a stability constraint, the lowest mode of each point: eigenvectors, omega^2, and the
    eigenvectors again as the normalising references).  Returns (x0, xref or None)."""
    parts = [np.array([scale(k, float(v)) for k, v in zip(spec.names, x0d)])]
    dv = dict(zip(spec.names, x0d))
    ws = []
    for sc in spec.ops:
        sci = with_design(sc, dv)
        eq = solve(sci, disc=disc, error_estimate=False, tol=None, check_stability=False, options=options)
        if eq.variant == pb.variant:
            w = np.asarray(eq.w)
        else:  # the design may need a larger model than this scene alone
            w, _ = solve_from(pb, sci, to_variant(eq.problem, eq.w, pb, sci.psi0), "auto", options=options)
        ws.append(w)
        parts.append(np.asarray(w))
    if spec.dynamics is None:
        return np.concatenate(parts), None
    modes = [lowest_mode(pb, with_design(sc, dv), w, spec.dynamics) for sc, w in zip(spec.ops, ws)]
    vecs = [v for _, v in modes]
    return np.concatenate(parts + vecs + [np.array([om2 for om2, _ in modes])]), vecs


def verified_equilibria(pb: Problem, spec: DesignSpec, dsol: dict, x: np.ndarray, options: Options) -> list:
    """The equilibria at the optimum, re-verified, with error estimates and their stability."""
    eqs = []
    for sc, wi in zip(spec.ops, point_states(pb, spec, x)):
        sci = with_design(sc, dsol)
        pbi, wv, stats = solve_verified(pb, sci, wi, "auto", options=options)
        eq = finish(pbi, sci, wv, stats, method="auto", error_estimate=True, tol=None, options=options)
        st = stability_at(eq.problem, sci, np.asarray(eq.w), spec.check_dynamics, options.stability)
        eqs.append(eq.replace(stability=st))
    return eqs


def verified_stable(pb: Problem, spec: DesignSpec, x: np.ndarray, options: Options) -> tuple[bool, str]:
    """Are the equilibria of an NLP solution stable (eigenvalue solves with the constraint's
    dynamics)?  (verdict, why not)."""
    dv = design_values(x, spec.names, spec.vary)
    for i, (sc, wi) in enumerate(zip(spec.ops, point_states(pb, spec, x))):
        try:
            st = stability_at(pb, with_design(sc, dv), wi, spec.dynamics, options.stability)
        except SolveError as e:
            return False, f"the stability at point {i} could not be determined: {e}"
        if not st.stable:
            return False, f"point {i} is unstable ({st.kind})"
    return True, ""


def tracked(pb: Problem, spec: DesignSpec, x: np.ndarray) -> list[float]:
    """omega^2 of the tracked modes in an NLP vector."""
    K = len(spec.ops)
    off = len(spec.names) + 2 * K * pb.n_w
    return [float(v) for v in x[off: off + K]]


def lowest_modes(pb: Problem, spec: DesignSpec, x: np.ndarray):
    """(omega^2 list, eigenvector list) of the lowest modes at the design in the NLP vector x."""
    dv = design_values(x, spec.names, spec.vary)
    om2s, vecs = [], []
    for sc, wi in zip(spec.ops, point_states(pb, spec, x)):
        om2, v = lowest_mode(pb, with_design(sc, dv), wi, spec.dynamics)
        om2s.append(om2)
        vecs.append(v)
    return om2s, vecs


def retracked(pb: Problem, spec: DesignSpec, x: np.ndarray, modes) -> np.ndarray:
    """The NLP vector x with the tracked eigenpairs replaced by the given ones."""
    om2s, vecs = modes
    nd, K = len(spec.names), len(spec.ops)
    return np.concatenate([x[: nd + K * pb.n_w]] + list(vecs) + [np.array(om2s)])
