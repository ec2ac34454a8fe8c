"""Branch points, branch switching, pseudo-arclength continuation and critical maps.

Everything here runs on the continuation engine of :mod:`rodnlp.analysis.continuation` and
returns :class:`~rodnlp.results.Branch` results (one table row per point, special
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
import numpy as np
from ..numerics.blas import blas_limited
from ..lazy import pandas as pd

from ..checks import choice, flag, real, reals, whole
from ..errors import warn, ContinuationWarning, InputError, SolveError
from ..limits import MAX_GRID, MAX_POINTS
from ..model import equations as M
from ..model.scene import Dynamics, Scene
from ..numerics.collocation import Discretisation
from ..numerics.point import full_variant, lift, solve_from
from ..numerics.problem import get_problem
from ..options import DEFAULT, Options, check_options
from ..output import Progress
from ..results import BifurcationDiagram, Branch, SpecialPoint
from .continuation import Path, PathPoint
from .follow import side_direction, with_stability
from .forward import solve
from .switching import locate_branch_point, point_row, switch_branch

__all__ = ["branch_points", "bifurcation_diagram", "arclength", "critical_map", "with_stability"]


def _check_monotonic(cauchy) -> np.ndarray:
    if isinstance(cauchy, (list, tuple, np.ndarray)) and len(cauchy) > MAX_POINTS:
        raise InputError(f"`cauchy` has {len(cauchy)} points; a branch has at most {MAX_POINTS}.", argument="cauchy")
    pts = np.asarray(reals("cauchy", cauchy, lo=0.0, lo_open=True), float)
    if pts.ndim != 1 or pts.size < 2 or pts.min() <= 0 or not (
            np.all(np.diff(pts) > 0) or np.all(np.diff(pts) < 0)):
        raise InputError("`cauchy` must be monotonic positive values (at least two).",
                         argument="cauchy")
    return pts


def _follow(path: Path, pts, branch: int = 0) -> Branch:
    """Natural continuation of ``path`` (already started at pts[0]) over the points."""
    pb = path.pb
    rows = [point_row(pb, path.scene_at(path.last.x), path.param, path.last.w, path.last.sign, 0,
                      math.nan, branch)]
    states = [path.last.w]
    for c in pts[1:]:
        w, st = path.natural_to(float(c))
        rows.append(point_row(pb, path.base.replace(cauchy=float(c)), path.param, w, path.last.sign,
                              st.iterations, math.nan, branch))
        states.append(w)
    special = tuple(s.replace(branch=branch) for s in path.special)
    return Branch(path.param, pd.DataFrame(rows), special, tuple(states), pb)


@blas_limited
def branch_points(scene: Scene, cauchy, *, disc: Discretisation | None = None,
                  full_model: bool = False, stability: bool = True,
                  dynamics: Dynamics | None = None, options: Options | None = None) -> Branch:
    """Follow ``scene`` over the C_Y points (monotonic) and locate every branch point.

    The path stays on the branch connected to its first point (it does not switch at
    branch points; :func:`bifurcation_diagram` does).  Returns a :class:`Branch` (rows:
    cauchy, outputs, test_function = sign of det J, iterations, and with ``stability`` the
    columns stable, n_unstable, growth; special: the branch points with their bracket,
    located to ``bp_rtol`` in ln C_Y, the state there for switching, and any change of
    stability no branch point explains, e.g. flutter).
    """
    opts = check_options(options)
    _check_scene(scene)
    pts = _check_monotonic(cauchy)
    stability = flag("stability", stability)
    first = solve(scene.replace(cauchy=float(pts[0])), disc=disc, error_estimate=False, tol=None,
                  full_model=full_model, follow="connected", check_stability=False, options=opts)
    path = Path(first.problem, scene, method="auto", refine=False, track_sign=True, options=opts)
    path.start(float(pts[0]), first.w)
    br = _follow(path, pts)
    return with_stability(br, scene, dynamics, options=opts) if stability else br


def follow_switched(pb, scene: Scene, bp: SpecialPoint, direction: int, cauchy_to: float, points: int,
                    branch: int, stability: bool = True, dynamics: Dynamics | None = None,
                    options: Options = DEFAULT) -> Branch:
    """The branch leaving the branch point ``bp`` of a C_Y branch along +-phi, followed to
    ``cauchy_to`` in ``points`` log-spaced steps (see :func:`rodnlp.analysis.switching.switch_branch`)."""
    starts = switch_branch(pb, scene, bp.value, bp.w, direction, options=options)
    path = Path(pb, scene, method="auto", refine=False, track_sign=True, options=options)
    rows, states = [], []
    for c, w in starts:
        path.extend(c, w)
        rows.append(point_row(pb, scene.replace(cauchy=c), "cauchy", w, path.last.sign, 0, math.nan,
                              branch))
        states.append(w)
    c2 = starts[-1][0]
    special: tuple = ()
    if c2 < cauchy_to:
        rest = _follow(path, np.concatenate([[c2], np.geomspace(c2 * 1.0001, cauchy_to, points)]), branch)
        rows += rest.table.iloc[1:].to_dict("records")
        states += list(rest.states[1:])
        special = rest.special
    br = Branch("cauchy", pd.DataFrame(rows), special, tuple(states), pb)
    return with_stability(br, scene, dynamics, branch, options) if stability else br


@blas_limited
def bifurcation_diagram(scene: Scene, lo: float = 0.1, hi: float = 1000.0, points: int = 80, *,
                        disc: Discretisation | None = None, stability: bool = True,
                        dynamics: Dynamics | None = None, options: Options | None = None,
                        progress: bool | None = None) -> BifurcationDiagram:
    """The primary branch over [lo, hi] with its branch points, and the two branches that
    leave the first one (ids 1: side +1, the tip goes to y > 0; 2: side -1), each followed to
    ``hi``; with ``stability`` every row says whether it is stable (and flutter points are
    located), as in :func:`branch_points`.  ``progress``: a bar over the three branches
    (default: on a terminal)."""
    opts = check_options(options)
    _check_scene(scene)
    lo = real("lo", lo, lo=0.0, lo_open=True)
    hi = real("hi", hi, lo=lo, lo_open=True, what="above lo")
    points = whole("points", points, lo=2, hi=MAX_POINTS)
    stability = flag("stability", stability)
    with Progress(3, progress, "rodnlp branch", unit="branch") as bar:
        prim = branch_points(scene, np.geomspace(lo, hi, points), disc=disc, stability=stability,
                             dynamics=dynamics, options=opts)
        out = [prim]
        bps = [sp for sp in prim.special if sp.kind == "branch point"]
        bar.update(1 if bps else 3, "primary")
        for bp in bps[:1]:
            for bid, side in ((1, 1), (2, -1)):
                direction = side_direction(prim.problem, scene, bp.value, bp.w, side)
                out.append(follow_switched(prim.problem, scene, bp, direction, hi, 60, bid,
                                           stability, dynamics, opts))
                bar.update(1, f"side {side:+d}")
    return BifurcationDiagram(tuple(out))


# ---------------------------------------------------------------------------
# Pseudo-arclength continuation in any scene parameter
# ---------------------------------------------------------------------------
ARCLENGTH_PARAMS = ("cauchy", "lam", "eta", "weight", "psi0")


@blas_limited
def arclength(scene: Scene, param: str, start: float, stop: float, *, ds: float = 0.05,
              ds_max: float = 0.5, max_steps: int = 2000, disc: Discretisation | None = None,
              start_w: np.ndarray | None = None, ds_first: float | None = None,
              stability: bool = True, dynamics: Dynamics | None = None,
              options: Options | None = None) -> Branch:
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
    opts = check_options(options)
    _check_scene(scene)
    choice("param", param, ARCLENGTH_PARAMS)
    start, stop = real("start", start), real("stop", stop)
    for name, v in (("start", start), ("stop", stop)):
        try:
            scene.with_value(param, v)
        except InputError as e:
            raise InputError(f"`{name}`: {e}", argument=name) from None
    if start == stop:
        raise InputError(f"`start` and `stop` are both {start:g}: nothing to continue.", argument="stop")
    ds_max = real("ds_max", ds_max, lo=0.0, hi=10.0, lo_open=True)
    ds = real("ds", ds, lo=0.0, hi=ds_max, lo_open=True, what="at most ds_max")
    if ds_first is not None:
        ds_first = real("ds_first", ds_first, lo=0.0, hi=10.0, lo_open=True)
    max_steps = whole("max_steps", max_steps, lo=1, hi=MAX_POINTS)
    stability = flag("stability", stability)
    sc0 = scene.with_value(param, start)
    if start_w is None:
        eq0 = solve(sc0, disc=disc, error_estimate=False, tol=None, full_model=True, positions=False,
                    follow="connected", check_stability=False, options=opts)
        pb, w0 = lift(eq0, options=opts) if eq0.variant.positions else (eq0.problem, np.array(eq0.w))
    else:   # a point of a previous arclength run (3-D model with weight, same mesh)
        pb = get_problem(full_variant(M.variant_for(sc0), positions=True), disc or Discretisation())
        try:
            w = np.asarray(start_w, float)
        except (TypeError, ValueError):
            w = None
        if w is None or w.shape != (pb.n_w,) or not np.all(np.isfinite(w)):
            raise InputError(f"`start_w` must be a state of an earlier arclength run on the same mesh (a "
                             f"vector of {pb.n_w} finite numbers, e.g. branch.states[-1]).", argument="start_w")
        w0, _ = solve_from(pb, sc0, w, "auto", options=opts)
    path = Path(pb, scene, param, method="auto", refine=False, track_sign=True, options=opts)
    path.start(start, w0)
    p0 = path.last
    pts = path.arclength_to(stop, ds=ds, ds_max=ds_max, max_steps=max_steps, first_step=ds_first)
    _land(path, p0, pts, path.x_of(stop))
    rows, states = [], []
    for k, pt in enumerate([p0] + pts):
        step = 0.0 if k == 0 else pt.step
        rows.append(point_row(pb, path.scene_at(pt.x), param, pt.w, pt.sign, pt.iterations, step))
        states.append(pt.w)
    br = Branch(param, pd.DataFrame(rows), tuple(path.special), tuple(states), pb)
    if (path.last.x - path.x_of(stop)) * (path.x_of(stop) - path.x_of(start)) < 0:
        warn(f"arclength stopped after max_steps = {max_steps} steps at {param} = "
             f"{rows[-1][param]:.6g}, short of stop = {stop:g}; raise max_steps or ds_max, or "
             f"continue from the last row (start_w=branch.states[-1]).", ContinuationWarning)
    return with_stability(br, scene, dynamics, options=opts) if stability else br


def _land(path: Path, p0: PathPoint, pts: list, xs: float) -> None:
    """Replace the last point, past the stop, by the solution at the stop itself (solved from
    the interpolation of the last two points, which bracket it); kept as is if that fails."""
    if not pts:
        return
    prev, last = (pts[-2] if len(pts) > 1 else p0), pts[-1]
    if not (last.x - xs) * (prev.x - xs) < 0:
        return
    t = (xs - prev.x) / (last.x - prev.x)
    try:
        w, st = solve_from(path.pb, path.scene_at(xs), prev.w + t * (last.w - prev.w), "auto",
                           options=path.options)
    except SolveError:
        return
    pts[-1] = PathPoint(xs, w, path.sign_at(w, xs), st.iterations, last.step)


def _check_scene(scene) -> Scene:
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.", argument="scene")
    return scene


# ---------------------------------------------------------------------------
# Critical maps: the first branch point tracked over (lam, eta)
# ---------------------------------------------------------------------------
@blas_limited
def critical_map(lams, etas, *, psi0: float = 90.0, weight: float = 0.0, cauchy_max: float = 1000.0,
                 disc: Discretisation | None = None, options: Options | None = None,
                 progress: bool | None = None) -> pd.DataFrame:
    """The critical Cauchy number (first branch point of the primary branch) over a grid
    (``progress``: a bar over the cells, default on a terminal).

    For each lam, the first eta is found by a sweep in C_Y up to ``cauchy_max`` and
    bisection; the branch point is then tracked along eta: the next value is located by
    stepping up from a point below the previous one (c*/2.5, where det J must still have the
    unloaded rod's sign) in x1.2 steps warm-started from the previous critical solution until
    det J flips, then bisection; where that tracking fails (a solve on the way does not
    converge, or the sign below is not the unloaded one) a full sweep is made.  ``NaN`` where
    no branch point exists up to ``cauchy_max``.  Columns lam, eta, cauchy_crit, how.
    """
    opts = check_options(options)
    lams = reals("lams", lams, lo=0.0, hi=1.0, lo_open=True)
    etas = reals("etas", etas, lo=0.0, hi=1e6, lo_open=True)
    if len(lams) * len(etas) > MAX_GRID:
        raise InputError(f"a critical map of {len(lams)} x {len(etas)} cells; at most {MAX_GRID}.", argument="lams")
    cauchy_max = real("cauchy_max", cauchy_max, lo=0.1, hi=1e7, lo_open=True,
                      what="the search starts at C_Y = 0.1")
    Scene(cauchy=cauchy_max, psi0=psi0, weight=weight)        # psi0 and weight checked by name
    rows = []
    with Progress(len(lams) * len(etas), progress, "rodnlp critical", unit="cell") as bar:
        for lam in lams:
            _critical_row(rows, lam, etas, psi0, weight, cauchy_max, disc, opts, bar)
    return pd.DataFrame(rows)


def _critical_row(rows, lam, etas, psi0, weight, cauchy_max, disc, opts, bar) -> None:
    """The cells of one lam of a critical map, eta tracked from cell to cell."""
    prev = None          # (c*, problem, w at c*)
    s0 = None            # sign of det J of the unloaded rod
    for eta in etas:
        bar.update()
        sc = Scene(cauchy=1.0, lam=float(lam), eta=float(eta), weight=weight, psi0=psi0)
        got, how = None, "swept"
        if prev is not None:
            got = _track(sc, prev, cauchy_max, s0, opts)
            how = "tracked"
        if got is None:
            how = "swept"
            br = branch_points(sc, np.geomspace(0.1, cauchy_max, 40), disc=disc, stability=False, options=opts)
            s0 = br.table.test_function.iloc[0]
            got = (br.special[0].value, br.problem, br.special[0].w) if br.special else None
        if got is None:
            rows.append(dict(lam=lam, eta=eta, cauchy_crit=math.nan, how="none below max"))
            prev = None
            continue
        c, pb, w = got
        rows.append(dict(lam=lam, eta=eta, cauchy_crit=c, how=how))
        prev = (c, pb, w)


def _track(sc: Scene, prev, cauchy_max, s0, opts: Options):
    """Re-locate the first branch point near the previous one: from c*/2.5 (where det J must
    still have the unloaded sign) step up by x1.2 until the sign flips, then bisect.  None
    when that cannot be done (the caller then sweeps)."""
    c0, pb, w0 = prev
    path = Path(pb, sc, method="auto", refine=False, track_sign=True, options=opts)
    c = c0 / 2.5
    try:
        w, _ = solve_from(pb, sc.replace(cauchy=c), w0, "auto", options=opts)
    except SolveError:
        return None
    path.start(c, w)
    if path.last.sign != s0:
        return None
    while c < cauchy_max:
        c_new = min(c * 1.2, cauchy_max)
        try:
            w_new, _ = solve_from(pb, sc.replace(cauchy=c_new), path.last.w, "auto", options=opts)
        except SolveError:
            return None
        new = PathPoint(path.x_of(c_new), w_new, pb.det_sign(w_new, pb.params(sc.replace(cauchy=c_new))))
        if new.sign != path.last.sign:
            try:
                bp = locate_branch_point(path, path.last, new)
            except SolveError:
                return None
            return bp.value, pb, bp.w
        path.push(new)
        c = c_new
    return None
