"""Branch points, branch switching, pseudo-arclength continuation and critical maps.

Everything here runs on the continuation engine of :mod:`rodnlp.continuation` and
returns :class:`~rodnlp.continuation.Branch` results (one table row per point, special
points with kind, location and bracket).

* :func:`branch_points` -- natural continuation in C_Y watching the sign of det J (J the
  collocation Jacobian, from the condensed factorisation); where it flips between two
  points and the two sides join continuously, a real eigenvalue crossed zero: a branch
  point, located by bisection in ln C_Y.
* :func:`bifurcation_diagram` -- the primary branch and the two branches leaving its first
  branch point (switching from the null vector of J, amplitude-controlled corrector).
* :func:`arclength` -- pseudo-arclength continuation in any scene parameter through folds.
* :func:`critical_map` -- the first branch point tracked over (lam, eta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ..lazy import pandas as pd

from ..model import equations as M
from ..numerics.collocation import Discretisation, param_vector, transcription
from .continuation import (Branch, Path, PathPoint, SpecialPoint, locate_branch_point, point_row,
                           switch_branch)
from ..numerics.point import det_sign, full_variant, lift, solve_from
from ..errors import InputError, SolveError
from .follow import side_direction, stability_along
from ..model.scene import Dynamics, Scene
from .forward import solve

__all__ = ["branch_points", "bifurcation_diagram", "BifurcationDiagram", "arclength", "critical_map",
           "with_stability", "det_sign"]


def _check_monotonic(cauchy) -> np.ndarray:
    pts = np.asarray(cauchy, float)
    if pts.ndim != 1 or pts.size < 2 or pts.min() <= 0 or not (
            np.all(np.diff(pts) > 0) or np.all(np.diff(pts) < 0)):
        raise InputError("`cauchy` must be monotonic positive values (at least two).",
                         argument="cauchy")
    return pts


def _follow(path: Path, pts, branch: int = 0) -> Branch:
    """Natural continuation of ``path`` (already started at pts[0]) over the points."""
    tr = path.tr
    rows = [point_row(tr, path.scene_at(path.last.x), path.param, path.last.w, path.last.sign, 0,
                      math.nan, branch)]
    states = [path.last.w]
    for c in pts[1:]:
        w, st = path.natural_to(float(c))
        rows.append(point_row(tr, path.base.replace(cauchy=float(c)), path.param, w, path.last.sign,
                              st["iterations"], math.nan, branch))
        states.append(w)
    special = tuple(SpecialPoint(s.kind, s.param, s.value, s.lo, s.hi, s.w, branch) for s in path.special)
    return Branch(path.param, pd.DataFrame(rows), special, tuple(states), tr)


def with_stability(branch: Branch, scene: Scene, dynamics: Dynamics | None = None,
                   branch_id: int = 0) -> Branch:
    """The branch with columns ``stable``, ``n_unstable``, ``growth`` (an eigenvalue solve of the
    linearised dynamics at every row) and, among its special points, the changes of stability
    no branch point explains (flutter), located by a bracketed secant /
    extrapolation search on the margin of the least stable mode (numerics.bracket_change)."""
    values = branch.table[branch.param].to_numpy()
    sts, found = stability_along(branch.transcription, scene, branch.param, values, branch.states,
                                 dynamics=dynamics, known=branch.special)
    t = branch.table.copy()
    t["stable"] = [st.stable for st in sts]
    t["n_unstable"] = [st.n_unstable for st in sts]
    t["growth"] = [st.growth for st in sts]
    special = branch.special + tuple(SpecialPoint(f.kind, f.param, f.value, f.lo, f.hi, branch=branch_id)
                                     for f in found)
    return Branch(branch.param, t, special, branch.states, branch.transcription)


def branch_points(scene: Scene, cauchy, *, disc: Discretisation | None = None,
                  full_model: bool = False, stability: bool = True,
                  dynamics: Dynamics | None = None) -> Branch:
    """Follow ``scene`` over the C_Y points (monotonic) and locate every branch point.

    The path stays on the branch connected to its first point (it does not switch at
    branch points; :func:`bifurcation_diagram` does).  Returns a :class:`Branch` (rows:
    cauchy, outputs, test_function = sign of det J, iterations, and with ``stability`` the
    columns stable, n_unstable, growth; special: the branch points with their bracket,
    located to 1e-10 in ln C_Y, the state there for switching, and any change of stability
    no branch point explains, e.g. flutter).
    """
    pts = _check_monotonic(cauchy)
    first = solve(scene.replace(cauchy=float(pts[0])), disc=disc, error_estimate=False, tol=None,
                  full_model=full_model, follow="connected", check_stability=False)
    path = Path(first.transcription, scene, method="auto", refine=False, track_sign=True)
    path.start(float(pts[0]), first.w)
    br = _follow(path, pts)
    return with_stability(br, scene, dynamics) if stability else br


@dataclass(frozen=True)
class BifurcationDiagram:
    """The primary branch (id 0) and the branches switched onto at its first branch point."""

    branches: tuple

    def table(self) -> pd.DataFrame:
        """All branches' rows in one table (column ``branch``)."""
        return pd.concat([b.table for b in self.branches], ignore_index=True)

    def special_table(self) -> pd.DataFrame:
        """The special points of every branch (column ``branch``)."""
        return pd.concat([b.special_table() for b in self.branches], ignore_index=True)

    @property
    def primary(self) -> Branch:
        return self.branches[0]


def follow_switched(tr, scene: Scene, bp: SpecialPoint, direction: int, cauchy_to: float, points: int,
                    branch: int, stability: bool = True, dynamics: Dynamics | None = None) -> Branch:
    """The branch leaving the branch point ``bp`` of a C_Y branch along +-phi, followed to
    ``cauchy_to`` in ``points`` log-spaced steps (see :func:`rodnlp.continuation.switch_branch`)."""
    starts = switch_branch(tr, scene, bp.value, bp.w, direction)
    path = Path(tr, scene, method="auto", refine=False, track_sign=True)
    rows, states = [], []
    for c, w in starts:
        path.extend(c, w)
        rows.append(point_row(tr, scene.replace(cauchy=c), "cauchy", w, path.last.sign, 0, math.nan,
                              branch))
        states.append(w)
    c2 = starts[-1][0]
    special: tuple = ()
    if c2 < cauchy_to:
        rest = _follow(path, np.concatenate([[c2], np.geomspace(c2 * 1.0001, cauchy_to, points)]), branch)
        rows += rest.table.iloc[1:].to_dict("records")
        states += list(rest.states[1:])
        special = rest.special
    br = Branch("cauchy", pd.DataFrame(rows), special, tuple(states), tr)
    return with_stability(br, scene, dynamics, branch) if stability else br


def bifurcation_diagram(scene: Scene, lo: float = 0.1, hi: float = 1000.0, points: int = 80, *,
                        disc: Discretisation | None = None, stability: bool = True,
                        dynamics: Dynamics | None = None) -> BifurcationDiagram:
    """The primary branch over [lo, hi] with its branch points, and the two branches that
    leave the first one (ids 1: side +1, the tip goes to y > 0; 2: side -1), each followed to
    ``hi``; with ``stability`` every row says whether it is stable (and flutter points are
    located), as in :func:`branch_points`."""
    prim = branch_points(scene, np.geomspace(lo, hi, points), disc=disc, stability=stability,
                         dynamics=dynamics)
    out = [prim]
    bps = [sp for sp in prim.special if sp.kind == "branch point"]
    for bp in bps[:1]:
        for bid, side in ((1, 1), (2, -1)):
            direction = side_direction(prim.transcription, scene, bp.value, bp.w, side)
            out.append(follow_switched(prim.transcription, scene, bp, direction, hi, 60, bid,
                                       stability, dynamics))
    return BifurcationDiagram(tuple(out))


# ---------------------------------------------------------------------------
# Pseudo-arclength continuation in any scene parameter
# ---------------------------------------------------------------------------
ARCLENGTH_PARAMS = ("cauchy", "lam", "eta", "weight", "psi0")


def arclength(scene: Scene, param: str, start: float, stop: float, *, ds: float = 0.05,
              ds_max: float = 0.5, max_steps: int = 2000, disc: Discretisation | None = None,
              start_w: np.ndarray | None = None, ds_first: float | None = None,
              stability: bool = True, dynamics: Dynamics | None = None) -> Branch:
    """Pseudo-arclength continuation of the equilibria of ``scene`` in ``param`` from
    ``start`` until ``param`` passes ``stop``; turning points are passed.

    The continuation coordinate is ln(param) for cauchy and eta, param itself otherwise
    (psi0 in degrees).  Arclength: ds^2 = |dw|^2 / n_w (w scaled by its size at the start)
    + dx^2.  Secant predictor, bordered Newton corrector, step doubled-and-halved between
    ds/64 and ds_max.  Folds (the parameter's direction reverses) and branch points (det J
    changes sign without that) are located by golden section and bisection.  Every state
    is on the 3-D model with weight terms and position states (``start_w`` restarts from a
    state of an earlier run, e.g. ``branch.states[-1]``).

    Returns a :class:`Branch` (``step``: the arclength step that reached each row; with
    ``stability`` also stable, n_unstable, growth, as in :func:`branch_points`).
    """
    if param not in ARCLENGTH_PARAMS:
        raise InputError(f"`param` must be one of {', '.join(ARCLENGTH_PARAMS)}, got {param!r}.",
                         argument="param")
    sc0 = scene.with_value(param, start)
    if start_w is None:
        eq0 = solve(sc0, disc=disc, error_estimate=False, tol=None, full_model=True, positions=False,
                    follow="connected", check_stability=False)
        tr, w0 = lift(eq0) if eq0.variant.positions else (eq0.transcription, np.array(eq0.w))
    else:   # a point of a previous arclength run (3-D model with weight, same mesh)
        v = full_variant(M.variant_for(sc0), positions=True)
        tr = transcription(v, disc or Discretisation())
        w0, _ = solve_from(tr, sc0, np.asarray(start_w, float), "auto")
    path = Path(tr, scene, param, method="auto", refine=False, track_sign=True)
    path.start(start, w0)
    p0 = path.last
    pts = path.arclength_to(stop, ds=ds, ds_max=ds_max, max_steps=max_steps, first_step=ds_first)
    rows, states = [], []
    for k, pt in enumerate([p0] + pts):
        step = 0.0 if k == 0 else pt.step
        rows.append(point_row(tr, path.scene_at(pt.x), param, pt.w, pt.sign, pt.iterations, step))
        states.append(pt.w)
    br = Branch(param, pd.DataFrame(rows), tuple(path.special), tuple(states), tr)
    return with_stability(br, scene, dynamics) if stability else br


# ---------------------------------------------------------------------------
# Critical maps: the first branch point tracked over (lam, eta)
# ---------------------------------------------------------------------------
def critical_map(lams, etas, *, psi0: float = 90.0, weight: float = 0.0, cauchy_max: float = 1000.0,
                 disc: Discretisation | None = None) -> pd.DataFrame:
    """The critical Cauchy number (first branch point of the primary branch) over a grid.

    For each lam, the first eta is found by a sweep in C_Y up to ``cauchy_max`` and
    bisection; the branch point is then tracked along eta: the next value is located by
    stepping up from a point below the previous one (c*/2.5, where det J must still have the
    unloaded rod's sign) in x1.2 steps warm-started from the previous critical solution until
    det J flips, then bisection; otherwise a full sweep is made.  ``NaN`` where no branch point
    exists up to ``cauchy_max``.  Columns lam, eta, cauchy_crit, how.
    """
    rows = []
    for lam in lams:
        prev = None          # (c*, transcription, w at c*)
        s0 = None            # sign of det J of the unloaded rod
        for eta in etas:
            sc = Scene(cauchy=1.0, lam=float(lam), eta=float(eta), weight=weight, psi0=psi0)
            got, how = None, "swept"
            if prev is not None:
                got = _track(sc, prev, cauchy_max, s0)
                how = "tracked"
            if got is None:
                how = "swept"
                br = branch_points(sc, np.geomspace(0.1, cauchy_max, 40), disc=disc, stability=False)
                s0 = br.table.test_function.iloc[0]
                got = (br.special[0].value, br.transcription, br.special[0].w) if br.special else None
            if got is None:
                rows.append(dict(lam=lam, eta=eta, cauchy_crit=math.nan, how="none below max"))
                prev = None
                continue
            c, tr, w = got
            rows.append(dict(lam=lam, eta=eta, cauchy_crit=c, how=how))
            prev = (c, tr, w)
    return pd.DataFrame(rows)


def _track(sc: Scene, prev, cauchy_max, s0):
    """Re-locate the first branch point near the previous one: from c*/2.5 (where det J must
    still have the unloaded sign) step up by x1.2 until the sign flips, then bisect."""
    c0, tr, w0 = prev
    path = Path(tr, sc, method="auto", refine=False, track_sign=True)
    c = c0 / 2.5
    try:
        w, _ = solve_from(tr, sc.replace(cauchy=c), w0, "auto")
    except SolveError:
        return None
    path.start(c, w)
    if path.last.sign != s0:
        return None
    while c < cauchy_max:
        c_new = min(c * 1.2, cauchy_max)
        try:
            w_new, _ = solve_from(tr, sc.replace(cauchy=c_new), path.last.w, "auto")
        except SolveError:
            return None
        new = PathPoint(path.x_of(c_new), w_new, det_sign(tr, w_new, param_vector(sc.replace(cauchy=c_new))))
        if new.sign != path.last.sign:
            bp = locate_branch_point(path, path.last, new)
            return bp.value, tr, bp.w
        path.push(new)
        c = c_new
    return None
