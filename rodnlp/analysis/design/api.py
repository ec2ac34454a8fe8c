"""Inverse design: choose the stiffness ratios (and optionally psi0, k_s) that minimise drag.

:func:`design` checks the problem (:mod:`.spec`), builds it once for its structure
(:mod:`.problem`: the symbols; :mod:`.simultaneous`: one IPOPT NLP over the design and every
point's collocation unknowns; :mod:`.reduced`: SLSQP over the design alone with exact
implicit-function gradients), runs it from several starts, and returns the best optimum with
its re-verified equilibria, their stability and the multipliers (:mod:`.result`).
"""

from __future__ import annotations

import time

import numpy as np

from ...numerics.blas import blas_limited
from ...errors import SolveError, Stage, StabilityWarning, warn
from ...model.scene import Dynamics, Scene, Specimen
from ...numerics.collocation import Discretisation
from ...numerics.point import check_disc
from ...numerics.problem import get_problem
from ...options import Options, check_options
from ...output import Progress
from . import reduced, simultaneous
from .points import StartResult, initial_point, verified_equilibria
from .problem import design_variant, parameters
from .result import DesignResult, DesignStats, bound_table, constraint_table, infeasible_message
from .spec import check_design_tol, check_starts, design_values, specify, starts as start_points

__all__ = ["design", "DesignResult"]


def _run_starts(spec, pb, disc, n_starts, seed, tol, opts, progress=None):
    """Every start of the design by its method; the StartResults and the row bookkeeping."""
    if spec.method == "reduced":
        red = reduced.build(pb, spec)
        rows, n_x = red.rows, red.n_x
    else:
        nlp = simultaneous.build(pb, spec, tol, opts.ipopt)
        rows, n_x = nlp.rows, nlp.n_x
    lbg, ubg = rows.bounds(list(spec.constraints))
    lbx, ubx = np.full(n_x, -np.inf), np.full(n_x, np.inf)
    lbx[:len(spec.names)], ubx[:len(spec.names)] = spec.bounds()
    bounds = (lbx, ubx, lbg, ubg)
    results: list[StartResult] = []
    with Progress(n_starts, progress, "rodnlp design", unit="start") as bar:
        for x0d in start_points(spec, n_starts, seed):
            results += _one_start(spec, pb, red if spec.method == "reduced" else nlp, x0d, bounds, disc, tol, opts)
            bar.update()
    return results, rows, lbg, ubg


def _one_start(spec, pb, built, x0d, bounds, disc, tol, opts) -> list:
    """The StartResults of one start (a stability-constrained simultaneous start may re-track)."""
    if spec.method == "simultaneous":
        return simultaneous.solve_start(built, pb, spec, x0d, bounds, disc, opts)
    try:
        x0, _ = initial_point(pb, spec, x0d, disc, opts)
        if spec.kind == "max":
            x0 = np.concatenate([x0, [0.0]])
        return [reduced.solve_start(built, pb, spec, x0, parameters(pb, spec), bounds, tol, opts)]
    except SolveError as e:
        return [StartResult.failed(e)]


FLAT_TOL = 1e-9
"""A design variable x is a flat direction of the optimum when no output of any operating point
moves with it: |d output / d ln x| <= FLAT_TOL max(1, |output|) for every output and point."""


def flat_directions(eqs, dsol: dict, opts) -> tuple:
    """The design variables that change none of the equilibria (to first order, exact
    derivatives): along them the optimum is not unique (eta of a segment without fibre,
    lam = 1, where the section bends alike both ways and never twists)."""
    from ..sensitivity import sensitivities
    flat = []
    sens = [sensitivities(eq, options=opts) for eq in eqs]
    for k, v in dsol.items():
        if any(k not in s.jacobian.columns for s in sens):
            continue
        scale = abs(v) if k != "psi0" else 1.0
        if all(abs(float(s.jacobian.at[o, k])) * scale <= FLAT_TOL * max(1.0, abs(s.values[o]))
               for s in sens for o in s.jacobian.index if np.isfinite(s.jacobian.at[o, k])) and \
                not any(s.singular for s in sens):
            flat.append(k)
    return tuple(flat)


@blas_limited
def design(scene: Scene, vary: dict, *, operating_points: list[dict] | None = None,
           objective: str = "R", constraints: list[str] | tuple = (),
           specimen: Specimen | None = None, disc: Discretisation | None = None,
           starts: int = 3, weights: list[float] | None = None, tol: float = 1e-10,
           seed: int = 0, dynamics: Dynamics | None = None, method: str = "auto",
           options: Options | None = None, progress: bool | None = None) -> DesignResult:
    """Minimise drag over the design variables, the equilibria being equality constraints.

    Parameters
    ----------
    scene : Scene
        The base scene; its values of the varied fields are the first start.
    vary : dict
        ``{name: (lower, upper)}`` for names among lam, eta, psi0, root_stiffness (a graded
        rod's lam / eta: one pair for every segment, or a list of pairs, one per segment).
    operating_points : list of dict, optional
        Overrides of the base scene per point (``[{"cauchy": 30}, {"cauchy": 100}]``; ``{"U":
        20}`` with a specimen); default the base scene alone.
    objective : str
        ``"R"`` / ``"mean R"`` (weighted mean over the points), ``"max R"`` (the worst point);
        any output name instead of R, or ``drag`` for a specimen (N).
    constraints : list of str
        Like ``"z_tip >= 0.5"``, ``"abs(root_twist) <= 2"``, ``"z_tip[1] >= 0.6"`` (only at
        point 1), on design variables ``"1/lam - 1 <= 3"``; a graded rod's ``fibre``,
        ``"lam increasing"``; stability: ``"stable"`` or ``"omega_1 >= 2"`` (the lowest mode
        tracked as unknowns of the NLP; every optimum's stability is verified).  The language
        is :mod:`rodnlp.analysis.design.expressions`.
    specimen : Specimen or str, optional
        Makes ``drag`` and ``U`` available (a built-in one by name, "R3").
    disc : Discretisation, optional
    starts : int
        The base design, then deterministic quasi-random ones (at most ``MAX_STARTS``).
    weights : list of float, optional
        Of the mean objective (default equal).
    tol : float
        The optimiser's tolerance.
    seed : int
        Of the quasi-random starts.
    dynamics : Dynamics, optional
        Of the stability constraint and verdicts (default: the specimen's, or ``Dynamics()``).
    method : {"auto", "reduced", "simultaneous"}
        ``simultaneous``: one IPOPT NLP; ``reduced``: SLSQP over the design alone (no
        stability constraints); ``auto``: reduced without a stability constraint.
    options : Options, optional
        Solver tuning (IPOPT options pass through ``options.ipopt``).

    Returns
    -------
    DesignResult
        Each equilibrium carries its stability; an unstable optimum gives a StabilityWarning.

    Raises
    ------
    InputError
        Bad arguments (named).
    SolveError
        Every start failed or ended infeasible; the message gives each start's status, the
        constraint that could not be met and the advice of starts that failed early.
    """
    opts = check_options(options)
    spec = specify(scene, vary, operating_points=operating_points, objective=objective, constraints=constraints,
                   specimen=specimen, weights=weights, dynamics=dynamics, method=method)
    disc = check_disc(disc).with_breaks(scene.breaks)
    n_starts, tol = check_starts(starts), check_design_tol(tol)
    pb = get_problem(design_variant(spec), disc)
    t0 = time.process_time()
    results, rows, lbg, ubg = _run_starts(spec, pb, disc, n_starts, seed, tol, opts, progress)
    cpu = time.process_time() - t0
    tags = rows.labels(list(spec.constraints))
    ok = [r for r in results if r.status.ok]
    if not ok:
        raise SolveError(infeasible_message(results, tags, lbg, ubg), stage=Stage.IPOPT, scene=scene,
                         details={"statuses": [str(r.status) for r in results]})
    if spec.stab and any(r.verified for r in ok):     # with a stability constraint: a verified stable optimum
        ok = [r for r in ok if r.verified]
    best = min(ok, key=lambda r: r.f)
    dsol = design_values(best.x, spec.names, spec.vary)
    eqs = tuple(verified_equilibria(pb, spec, dsol, best.x, opts))
    ran = [r for r in results if r.g.size]
    stats = DesignStats(best.status, best.iterations, spec.method, cpu, len(ran),
                        tuple(r.f if r.status.ok else float("nan") for r in ran),
                        tuple(r.verified for r in ran) if spec.stab else None, pb.variant.name,
                        tuple(r.advice for r in results if not r.g.size))
    res = DesignResult(dsol, float(best.f), eqs, constraint_table(best, tags, list(spec.constraints), rows),
                       bound_table(best, spec.names, spec.vary, dsol), stats, flat_directions(eqs, dsol, opts))
    unstable = [i for i, e in enumerate(eqs) if e.stable is False]
    if unstable:
        warn(f"the optimal design's equilibria at operating point(s) {unstable} are unstable "
             f"({', '.join(str(eqs[i].stability.kind) for i in unstable)}); add the "
             "constraint 'stable' (or 'omega_1 >= margin') to require stability.",
             StabilityWarning)
    return res
