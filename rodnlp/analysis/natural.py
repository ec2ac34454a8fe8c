"""Natural-parameter continuation in any scene parameter (:func:`continue_in`): the branch
connected to the start, det J's sign tracked so that branch points are located and named as a
sweep names them, and a warning where the branch is unstable past one."""

from __future__ import annotations

import numpy as np

from ..checks import flag
from ..errors import warn, InputError, StabilityWarning
from ..lazy import pandas as pd
from ..model.scene import Dynamics, Scene
from ..numerics.blas import blas_limited
from ..numerics.collocation import Discretisation
from ..numerics.point import CONTINUABLE, DEFAULT_TOL, Warm, check_disc, check_method, check_tol, full_variant, lift
from ..options import Options, check_options
from ..results import Branch, SpecialKind
from .continuation import Path
from .follow import with_stability
from .forward import checked_points, finish, solve
from .stability import check_dynamics, stability_at

__all__ = ["continue_in"]


@blas_limited
def continue_in(scene: Scene, param: str, values, *, disc: Discretisation | None = None,
                method: str = "auto", error_estimate: bool = True, tol: float | None = DEFAULT_TOL,
                stability: bool = True, dynamics: Dynamics | None = None,
                options: Options | None = None) -> Branch:
    """Natural-parameter continuation in any scene parameter, one row per value.

    Like :func:`sweep`, but the varied field is ``param`` (one of cauchy, lam, eta, weight,
    psi0, root_stiffness, or lam[i] / eta[i] of a graded rod), e.g. psi0 from 0 to 90 at fixed
    C_Y.  The 3-D model with weight terms is used when the path leaves what the first scene's
    reduced model can represent.  Returns a :class:`rodnlp.Branch` (``.table``: one row per
    value, the columns of a sweep row and, with ``stability``, ``stable``, ``n_unstable`` and
    ``growth`` from an eigenvalue solve at every row under ``dynamics`` (default: the scene's
    own, else ``Dynamics()``, the small-damping limit); ``.states``; ``.special``: branch points
    crossed and changes of stability located between rows).
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.", argument="scene")
    opts = check_options(options)
    segment = isinstance(param, str) and "[" in param and scene.breaks
    if param not in CONTINUABLE and not segment:
        raise InputError(f"`param` must be one of {', '.join(CONTINUABLE)} (or lam[i] / eta[i] of "
                         f"a graded rod), got {param!r}.", argument="param")
    if scene.breaks and param in ("lam", "eta"):
        raise InputError(f"a graded rod has one `{param}` per segment: continue in {param}[i] "
                         "(segment i of its breaks).", argument="param")
    if segment:
        scene.with_value(param, 0.5)          # checks the name and the segment index
    vals = checked_points(param.split("[")[0], values)
    if param == "root_stiffness" and scene.rigid_root:
        raise InputError("continuing in `root_stiffness` needs a spring root to start from.", argument="param")
    disc, method, tol = check_disc(disc), check_method(method), check_tol(tol)
    error_estimate, stability = flag("error_estimate", error_estimate), flag("stability", stability)
    dyn = check_dynamics(dynamics, scene=scene)
    base = scene.with_value(param, float(vals[0]))
    first = solve(base, disc=disc, method=method, error_estimate=False, tol=tol, check_stability=False,
                  options=opts)
    pb, w = first.problem, first.w
    if param.split("[")[0] in ("lam", "psi0", "weight") and first.variant != full_variant(first.variant):
        pb, w = lift(first, options=opts)
    # det J's sign is tracked, as a sweep's is: a branch point is located and named, never
    # stepped over onto another branch
    path = Path(pb, base, param, method=method, refine=tol is not None, track_sign=pb.variant.spatial, options=opts)
    path.start(float(vals[0]), w)
    rows, states, problems, warm = [], [], [], Warm()
    for i, v in enumerate(vals):
        sc = base.with_value(param, float(v))
        w, stats = (path.last.w, first.stats) if i == 0 else path.natural_to(float(v))
        eq = finish(path.pb, sc, w, stats, method=method, error_estimate=error_estimate, tol=tol, options=opts,
                    warm=warm)
        path.rebase(eq.problem, eq.w)
        rows.append(eq.row())
        states.append(np.array(eq.w))
        problems.append(eq.problem)
    table = pd.DataFrame(rows)
    table.attrs["halvings"] = path.halvings
    br = Branch(param, table, tuple(path.special), tuple(states), path.pb)
    if not stability:
        return br
    if all(pb_ is path.pb for pb_ in problems):      # one mesh: changes between rows are located too
        out = with_stability(br, base, dyn, options=opts, values=vals)
        out.table.attrs.update(table.attrs)
        return _said_connected(out)
    sts = [stability_at(pb_, base.with_value(param, float(v)), w_, dyn, opts.stability)
           for pb_, v, w_ in zip(problems, vals, states)]      # the mesh was refined on the way
    for col in ("stable", "n_unstable", "growth"):
        table[col] = [getattr(st, col) for st in sts]
    if len(set(table["stable"])) > 1:
        warn("continue_in refined the mesh on the way, so the changes of stability between its rows are not "
             "located (each row carries its own verdict); give a finer `disc` to locate them.", StabilityWarning)
    return _said_connected(br)


def _said_connected(br: Branch) -> Branch:
    """Warn where the branch continue_in stays on (the one connected to its start) is unstable past
    a branch point it crossed: a sweep in C_Y would have switched onto the stable branch there."""
    bps = [s for s in br.special if s.kind == SpecialKind.BRANCH_POINT]
    if bps and "stable" in br.table and not bool(br.table["stable"].iloc[-1]):
        bp = bps[0]
        warn(f"continue_in keeps to the branch connected to its start: it crossed a branch point at {br.param} = "
             f"{bp.value:.8g}, past which its rows are unstable (stable False; the equilibria are not where a "
             "real rod goes).  rodnlp.sweep follows the stable branch through a branch point in C_Y; "
             "rodnlp.branch_points and rodnlp.bifurcation_diagram give the branches that leave it.", StabilityWarning)
    return br
