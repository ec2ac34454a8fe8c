"""The forward solves: one equilibrium (:func:`solve`) and sweeps (:func:`sweep`; in another
parameter: :func:`rodnlp.analysis.natural.continue_in`).

A returned :class:`~rodnlp.results.Equilibrium` has always been verified (finite,
collocation residual small, material frame orthonormal); any failure raises
:class:`rodnlp.SolveError` saying what failed and what to try.  Sweeps are natural
continuation (:class:`rodnlp.analysis.continuation.Path`) on one built problem.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable, Iterable

import numpy as np

from ..numerics.blas import blas_limited
from ..checks import flag, reals
from ..errors import warn, InputError, SolveError, Stage, StabilityWarning
from ..lazy import pandas as pd
from ..limits import MAX_POINTS
from ..model import equations as M
from ..model.scene import Dynamics, Scene, Specimen
from ..numerics.collocation import Discretisation
from ..numerics.point import (DEFAULT_TOL, Warm, check_disc, check_method, check_tol, refine, solve_from, solve_verified, straight_guess, to_variant)
from ..numerics.problem import Problem, get_problem
from ..options import DEFAULT, Options, check_options
from ..output import RowWriter, progress_bar, table_meta
from ..targets import check_table_target
from ..output_lock import OutputLock
from ..results import BranchInfo, Equilibrium, SpecialKind, SpecialPoint
from .follow import Follower
from .snap import MAX_SNAPS, after_fold
from .stability import check_dynamics, stability_at

__all__ = ["solve", "sweep", "ramp", "finish", "sweep_target"]


def finish(pb: Problem, scene: Scene, w: np.ndarray, stats, *, method: str, error_estimate: bool,
           tol: float | None, branch=None, options: Options = DEFAULT, warm: Warm | None = None) -> Equilibrium:
    """The verified w as an :class:`Equilibrium`, with its error estimate and the mesh refined
    to meet ``tol`` (:func:`rodnlp.numerics.point.refine`)."""
    pb, w, stats, values, err = refine(pb, scene, w, stats, method=method, error_estimate=error_estimate,
                                       tol=tol, options=options, warm=warm)
    return Equilibrium(scene, pb, w, values, stats, err, branch)


def ramp(pb: Problem, scene: Scene, method: str, refine: bool = True, *, side: int = 1,
         dynamics: Dynamics | None = None, follow: str = "stable", options: Options = DEFAULT,
         start: float | None = None):
    """Reach a scene by continuation from C_Y = ``ramp_from`` (the cold start of :func:`solve`;
    ``start``: from that C_Y instead), following the stable branch
    (:class:`rodnlp.analysis.follow.Follower`): the rod at a small load is taken as stable (it
    hangs in tension, nearly straight), stability is checked after every branch point crossed,
    and past a pitchfork the ``side`` branch is taken.  Where Newton from the straight rod fails
    at the first load (a very soft spring root swings far at once), the ramp starts ten, then a
    hundred times lower.  Returns (pb, w, stats, follower)."""
    co = options.continuation
    c0 = min(co.ramp_from, scene.cauchy) if start is None else start
    for lower in range(3):
        start_scene = scene.replace(cauchy=c0)
        try:
            w, stats = solve_from(pb, start_scene, straight_guess(pb, pb.params(start_scene)), method, options=options)
            break
        except SolveError:
            if lower == 2:
                raise
            c0 /= 10.0
    fol = Follower(pb, scene, method=method, refine=refine, side=side, dynamics=dynamics, check_every=0,
                   switch=follow == "stable", options=options)
    fol.start(c0, w, check=False)
    fol.stable = True
    n = max(2, int(math.ceil(math.log(scene.cauchy / c0) / math.log(co.ramp_factor))))
    iters, cpu = stats.iterations, stats.cpu_s
    targets = np.geomspace(c0, scene.cauchy, n + 1)[1:]
    targets[-1] = scene.cauchy
    for c in targets:
        w, stats = _follow_to(fol, scene, float(c), method, options, "the branch from the unloaded rod")
        iters, cpu = iters + stats.iterations, cpu + stats.cpu_s
    return fol.pb, w, stats.replace(iterations=iters, cpu_s=cpu, ramp_steps=n + fol.path.halvings), fol


def _from_straight(pb: Problem, scene: Scene, method: str, refine: bool, options: Options):
    """(pb, w, stats) of the small-load ``scene`` by Newton from the straight rod, or None where
    that fails on a spring root (a very soft one swings far at once): :func:`solve` then ramps up
    to it from a tenth of its load, as a sweep would."""
    try:
        return solve_verified(pb, scene, straight_guess(pb, pb.params(scene)), method, refine=refine, options=options)
    except SolveError:
        if scene.cauchy == 0.0 or math.isinf(scene.root_stiffness):
            raise                                 # a clamped rod at a small load: nothing to ramp
        return None


def _locate_fold(path, target: float):
    """The fold a stalled natural continuation ran into: a short pseudo-arclength run from the
    last point finds the branch turning back (None if it does not)."""
    try:
        path.track_sign = True
        path.arclength_to(target, ds=0.002, ds_max=0.02, max_steps=40, first_step=1e-6)
    except (SolveError, np.linalg.LinAlgError):
        return None
    folds = [s for s in path.special if s.kind == SpecialKind.FOLD]
    return folds[0] if folds else None


def _past_fold(fol: Follower, scene: Scene, target: float, err: SolveError, method: str, options: Options,
               what: str = "the branch from the unloaded rod") -> None:
    """A ramp or sweep stalled on its way to ``target``.  If the branch folds there, the rod
    snaps: released at rest just past the fold it comes to rest on another stable equilibrium
    (:func:`rodnlp.analysis.snap.after_fold`), and ``fol`` goes on from there (its branch
    ``snapped``, a SNAP special point, a warning).  Raises the fold's error where the rod does
    not come to rest (or ``snap_time`` is 0), the continuation's own where there is no fold."""
    path = fol.path
    c_last, w_last = path.value_of(path.last.x), np.array(path.last.w)
    fold = _locate_fold(path, target)
    if fold is None:
        raise err
    where = (f"{what} folds at {scene.where(fold.value)}: it turns back there (located by pseudo-arclength from "
             f"{scene.where(c_last)}), so no equilibrium on it is beyond, and a slowly loaded rod snaps there")
    if options.continuation.snap_time == 0:
        raise SolveError(f"{where}; with rodnlp.Options(continuation=rodnlp.ContinuationOptions(snap_time=...)) "
                         "(rodnlp solve/sweep --snap-time) above 0 its motion is simulated to find where to.  Try "
                         "rodnlp.arclength(scene, 'cauchy', "
                         f"{c_last:.6g}, {scene.cauchy:.6g}) to follow the branch through the fold.",
                         stage=Stage.CONTINUATION, scene=scene.replace(cauchy=fold.value), iterate=w_last)
    sc_last = scene.replace(cauchy=c_last)
    w, stats = solve_from(fol.pb, sc_last, w_last, method, options=options)
    eq = finish(fol.pb, sc_last, w, stats, method=method, error_estimate=False, tol=None, options=options)
    try:
        pb_s, w_s, snap = after_fold(eq, fold.value, fol.dynamics, options, t_max=options.continuation.snap_time)
    except SolveError as e:
        raise SolveError(f"{where}; {e}", stage=Stage.CONTINUATION, scene=e.scene, iterate=w_last) from None
    sc = scene.replace(cauchy=snap.cauchy)
    w2, _ = solve_from(fol.pb, sc, to_variant(pb_s, w_s, fol.pb, scene.psi0), method, options=options)
    note = snap.describe(scene)
    fol.start(snap.cauchy, w2, check=True)
    fol.branch = BranchInfo(0, fold.value, False, True, note)
    fol.special.append(SpecialPoint(SpecialKind.SNAP, "cauchy", fold.value, fold.lo, fold.hi,
                                    branch=1, status=fold.status, precision=fold.precision, note=note))
    warn(f"{note}; the results beyond it are on the branch it snapped to.", StabilityWarning)


def _follow_to(fol: Follower, scene: Scene, c: float, method: str, options: Options, what: str):
    """fol.to(c), snapping past the folds on the way (at most MAX_SNAPS)."""
    for _ in range(MAX_SNAPS + 1):
        try:
            return fol.to(c)
        except SolveError as e:
            if e.stage != Stage.CONTINUATION:
                raise
            _past_fold(fol, scene, c, e, method, options, what)
    raise SolveError(f"{what} snapped {MAX_SNAPS} times on its way to {scene.where(c)}; rodnlp.simulate follows "
                     "the motion.", stage=Stage.CONTINUATION, scene=scene.replace(cauchy=c))


def _check_side(side) -> int:
    if isinstance(side, bool) or not isinstance(side, (int, float, np.integer, np.floating)) or side not in (1, -1):
        raise InputError(f"`side` must be +1 or -1 (the branch taken past a pitchfork), got {side!r}.",
                         argument="side")
    return int(side)


def _with_stability(eq: Equilibrium, dynamics: Dynamics, options: Options, context: str = "") -> Equilibrium:
    """eq with its stability verdict, and a StabilityWarning if it is unstable."""
    try:
        st = stability_at(eq.problem, eq.scene, np.asarray(eq.w), dynamics, options.stability)
    except (SolveError, np.linalg.LinAlgError) as e:
        # the equilibrium itself is verified; only its stability is unknown
        warn(f"the stability of the equilibrium at {eq.scene.where()} could not be "
             f"determined ({e}); eq.stability is None.", StabilityWarning)
        return eq
    eq = eq.replace(stability=st)
    if not st.stable:
        hint = {"flutter": "no stable equilibrium is near: the rod would oscillate (flutter)",
                "quasi-static torsion": "the twist of the section is unstable (with j_z = 0 its "
                                        "growth rate is infinite; give Dynamics(j_z=...) to resolve it)"}
        warn(f"the equilibrium at {eq.scene.where()} is unstable ({st.kind}, "
             f"{st.n_unstable} unstable mode(s), growth {st.growth:.3g}); "
             + (context or hint.get(st.kind, "a real rod would leave it")) + ".",
             StabilityWarning)
    return eq


def _model(scene: Scene, disc, full_model: bool, positions: bool) -> Problem:
    disc = check_disc(disc).with_breaks(scene.breaks)     # a graded rod: nodes on its breaks
    return get_problem(M.variant_for(scene, full=full_model, positions=positions), disc)


@blas_limited
def solve(scene: Scene, *, disc: Discretisation | None = None, method: str = "auto",
          guess: Equilibrium | None = None, error_estimate: bool = True,
          tol: float | None = DEFAULT_TOL, full_model: bool = False,
          positions: bool = False, side: int = 1, dynamics: Dynamics | None = None,
          check_stability: bool = True, follow: str = "stable", options: Options | None = None) -> Equilibrium:
    """Static equilibrium of the rod for one scene.

    Parameters
    ----------
    scene : Scene
        The loading case (dimensionless), or a specimen's (``rodnlp.specimen("R3").scene(U=20)``).
    disc : Discretisation, optional
        Collocation settings (default: degree 5, 24 intervals graded toward the root).
    method : {"auto", "newton", "rootfinder", "ipopt"}
        The solver of the collocation system (:data:`rodnlp.numerics.point.METHODS`); ``auto``
        tries the fastest for the model, then IPOPT from the same start.
    guess : Equilibrium, optional
        Warm start (resampled, or mapped onto this scene's model, as needed).  Without one the
        straight rod is the start for C_Y <= 1; above that the load is ramped up from C_Y = 1
        (steps of 1.5x, halved on failure, never jumping branches), so that the answer is the
        stable equilibrium a slowly increasing load reaches: the branch that grows from the
        unloaded rod while that is stable, and past a pitchfork where it loses stability the
        branch that leaves it on ``side``; past a fold, from where the rod's simulated snap
        comes to rest (``eq.branch.snapped``; ``ContinuationOptions.snap_time``).
    error_estimate : bool
        Also solve with degree d + 1 on the same mesh; the differences are ``eq.error``.
    tol : float or None
        Target of the estimated relative error of R and the tips (relative to max(|value|,
        1e-3)): the mesh intervals are doubled until it is met (default 1e-8), and also when a
        solution fails the orthonormality check.  ``None`` keeps ``disc`` as given.
    full_model, positions : bool
        Solve the full 3-D model with weight and position states whatever the scene (for
        checks); carry the centreline as states rather than by quadrature.
    side : {+1, -1}
        The branch taken past a pitchfork: +1 the one whose tip goes to y > 0.
    dynamics : Dynamics, optional
        Inertia and damping of the stability check (default: the scene's own, a specimen's
        for its scenes, else ``Dynamics()``, the small-damping limit).
    check_stability : bool
        Solve the eigenvalue problem of the linearised dynamics at the answer:
        ``eq.stability`` is its verdict, and an unstable answer gives a StabilityWarning.
    follow : {"stable", "connected"}
        ``"connected"`` keeps the ramp on the branch connected to the unloaded rod even where it
        is unstable (for a bifurcation diagram); the default switches.
    options : Options, optional
        Solver tuning (:class:`rodnlp.Options`).

    Returns
    -------
    Equilibrium

    Raises
    ------
    InputError
        Bad arguments.
    SolveError
        No converged, verified solution (or a snap to no rest); the message says what to try.

    Examples
    --------
    >>> import rodnlp
    >>> eq = rodnlp.solve(rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0))
    >>> round(eq.R, 6) > 0
    True
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.", argument="scene")
    opts = check_options(options)
    full_model, positions = flag("full_model", full_model), flag("positions", positions)
    pb = _model(scene, disc, full_model, positions)
    method, tol, side = check_method(method), check_tol(tol), _check_side(side)
    dyn = check_dynamics(dynamics, scene=scene)
    error_estimate, check_stability = flag("error_estimate", error_estimate), flag("check_stability", check_stability)
    if guess is not None and not isinstance(guess, Equilibrium):
        raise InputError(f"`guess` must be an Equilibrium, got {type(guess).__name__}.", argument="guess")
    if follow not in ("stable", "connected"):
        raise InputError(f"`follow` must be 'stable' or 'connected', got {follow!r}.", argument="follow")
    branch, context, refine_mesh = None, "", tol is not None
    if guess is not None:
        w0 = guess.w if guess.problem is pb else to_variant(guess.problem, guess.w, pb, scene.psi0)
        pb, w, stats = solve_verified(pb, scene, w0, method, refine=refine_mesh, options=opts)
        context = ("it was reached from the given guess; a cold solve (no guess) follows the "
                   "stable branch from the unloaded rod")
    elif scene.cauchy <= opts.continuation.ramp_from and (sol := _from_straight(pb, scene, method, refine_mesh, opts)):
        pb, w, stats = sol
    else:
        # Above small loads the equations have other, unphysical solutions (a soft spring root
        # wound round, say) that Newton from the straight rod can land on; ramping keeps to the branch.
        pb, w, stats, fol = ramp(pb, scene, method, refine=refine_mesh, side=side, dynamics=dyn, follow=follow,
                                 options=opts, start=scene.cauchy / 10.0 if scene.cauchy <= opts.continuation.ramp_from
                                 else None)
        branch = fol.branch
        lost = [c for c in fol.changes if c.kind != SpecialKind.RESTABILISED]
        if lost:
            context = (f"the branch from the unloaded rod lost stability at C_Y = {lost[-1].value:.6g} "
                       f"({lost[-1].kind}) and no stable branch leaves that point")
    eq = finish(pb, scene, w, stats, method=method, error_estimate=error_estimate, tol=tol, branch=branch,
                options=opts)
    return _with_stability(eq, dyn, opts, context) if check_stability else eq


def checked_points(name: str, values: Iterable[float] | None) -> np.ndarray:
    """The points of a sweep or continuation, checked (a 1-D list of real numbers)."""
    if values is None:
        raise InputError(f"`{name}` must be given: the points of the sweep.", argument=name)
    if isinstance(values, np.ndarray) and values.ndim != 1:
        raise InputError(f"`{name}` must be a 1-D sequence, got shape {values.shape}.", argument=name)
    if isinstance(values, (list, tuple, np.ndarray)) and len(values) > MAX_POINTS:
        raise InputError(f"`{name}` has {len(values)} points; a sweep has at most {MAX_POINTS}.", argument=name)
    arr = np.asarray(reals(name, values, lo=0.0), dtype=float)
    if arr.size > MAX_POINTS:
        raise InputError(f"`{name}` has {arr.size} points; a sweep has at most {MAX_POINTS}.", argument=name)
    return arr


def sweep_target(target, cauchy, speed, psi0):
    """(specimen or None, C_Y points, base scene) of a sweep's target."""
    if isinstance(target, Specimen):
        if (cauchy is None) == (speed is None):
            raise InputError("for a specimen give exactly one of `speed` (m/s) and `cauchy`.",
                             argument="speed")
        pts = (np.array([target.cauchy(u) for u in checked_points("speed", speed)]) if speed is not None
               else checked_points("cauchy", cauchy))
        return target, pts, target.scene(cauchy=float(pts[0]), psi0=0.0 if psi0 is None else psi0)
    if isinstance(target, Scene):
        if speed is not None or psi0 is not None:
            raise InputError("`speed` and `psi0` are for a Specimen; for a Scene give `cauchy` "
                             "(and set psi0 on the scene).", argument="speed")
        pts = checked_points("cauchy", cauchy)
        return None, pts, target.replace(cauchy=float(pts[0]))
    raise InputError(f"`target` must be a rodnlp.Scene or rodnlp.Specimen, got {type(target).__name__}.",
                     argument="target")


def _mark(rows: list[dict], change, c_first: float) -> bool:
    """Set ``stable`` of the rows past a located change of stability (in the sweep's direction,
    after the change's bracket); True if a row changed."""
    new = change.kind == SpecialKind.RESTABILISED
    up = rows[-1]["cauchy"] >= c_first
    changed = False
    for r in reversed(rows):
        past = r["cauchy"] > change.hi if up else r["cauchy"] < change.lo
        if not past:
            break
        if r.get("stable") != new:
            r["stable"] = new
            changed = True
    return changed


class _Sweep:
    """The state of one sweep: its follower, rows, writer and what it has located."""

    def __init__(self, spec, pts, base, first, *, disc, method, error_estimate, tol, side, dyn, stability,
                 omega_1, options, out, speeds=None) -> None:
        self.spec, self.pts, self.method = spec, pts, method
        self.speeds = speeds          # the speeds asked for (m/s), kept exactly in the U column
        self.error_estimate, self.tol, self.stability, self.omega_1 = error_estimate, tol, stability, omega_1
        self.options, self.warm = options, Warm()
        every = (1 if omega_1 else options.stability.check_every) if stability else 0
        self.fol = Follower(first.problem, base, method=method, refine=tol is not None, side=side, dynamics=dyn,
                            check_every=every, switch=stability, options=options)
        self.fol.start(float(pts[0]), first.w, check=stability)
        self.fol.branch = first.branch
        self.first = first
        self.rows: list[dict] = []
        self.n_changes = 0
        self.writer = RowWriter(out, table_meta("rodnlp.sweep", scene=base, specimen=spec,
                                                dynamics=dyn if stability else None)) if out is not None else None

    def point(self, i: int, c: float) -> Equilibrium:
        fol, c = self.fol, float(c)
        sc = fol.base.replace(cauchy=c)
        w, stats = ((self.first.w, self.first.stats) if i == 0 else
                    _follow_to(fol, sc, c, self.method, self.options, "the sweep's branch"))
        if self.stability and i == len(self.pts) - 1 and i > 0 and fol.last_check.value != c:
            fol.check(c, w)          # the end of a sweep is always checked
        eq = finish(fol.pb, sc, w, stats, method=self.method, error_estimate=self.error_estimate, tol=self.tol,
                    branch=fol.branch, options=self.options, warm=self.warm)
        fol.rebase(eq.problem, eq.w)
        checked = fol.last_check is not None and fol.last_check.value == c
        if checked:
            eq = eq.replace(stability=fol.last_check.stability)
        row = eq.row()
        if self.stability:
            st = fol.last_check.stability
            row["stable"] = fol.stable
            row["n_unstable"], row["growth"] = (st.n_unstable, st.growth) if checked else (None, math.nan)
            row["stability_checked"] = checked
            row["dynamics"] = fol.dynamics.label
            row["branch"] = fol.branch.label if fol.branch else "connected"
            if self.omega_1:
                row["omega_1"] = fol.last_check.stability.omega_1
        if self.spec is not None:
            row.update(self.spec.dimensional(eq.values, c, U=None if self.speeds is None else float(self.speeds[i])))
            if self.stability and self.omega_1:
                row["f1_hz"] = row["omega_1"] / (2 * math.pi * self.spec.time_unit)
        self.rows.append(row)
        rewrite = False
        for ch in fol.changes[self.n_changes:]:
            rewrite |= _mark(self.rows, ch, float(self.pts[0]))
        self.n_changes = len(fol.changes)
        if self.writer is not None:
            self.writer.write(self.rows, rewrite)
        return eq

    def table(self) -> pd.DataFrame:
        fol = self.fol
        df = pd.DataFrame(self.rows)
        df.attrs["halvings"] = fol.path.halvings
        df.attrs["rejected_steps"] = fol.path.rejected
        df.attrs["special"] = tuple(sp.replace(w=None) for sp in fol.special)
        df.attrs["stability_checks"] = fol.checks
        if self.stability and not df["stable"].all():
            base, runs = fol.base, []
            for bad, grp in itertools.groupby(zip(~df["stable"].astype(bool), df.cauchy), key=lambda r: r[0]):
                c = [r[1] for r in grp]                # a run of consecutive unstable rows
                if bad:
                    runs.append(base.where(c[0]) if len(c) == 1 else f"{base.where(c[0])} to {base.where(c[-1])}")
            lost = [c for c in fol.changes if c.kind != SpecialKind.RESTABILISED]
            where = f" (first lost at {base.where(lost[0].value)}: {lost[0].kind})" if lost else ""
            warn(f"the sweep's equilibria are unstable at {'; '.join(runs)}{where}: see the `stable` "
                 "column; no stable branch continues there.", StabilityWarning)
        return df


@blas_limited
def sweep(target: Scene | Specimen, cauchy: Iterable[float] | None = None, *,
          speed: Iterable[float] | None = None, psi0: float | None = None,
          disc: Discretisation | None = None, method: str = "auto", error_estimate: bool = True,
          tol: float | None = DEFAULT_TOL, progress: bool | None = None, out: str | os.PathLike | None = None,
          callback: Callable[[Equilibrium], None] | None = None, side: int = 1,
          dynamics: Dynamics | None = None, stability: bool = True, omega_1: bool = False,
          options: Options | None = None) -> pd.DataFrame:
    """Continuation sweep in C_Y (or in flow speed U for a specimen), one row per point.

    The sweep follows the stable equilibrium a slowly varied load reaches
    (:class:`rodnlp.analysis.follow.Follower`): it never jumps between branches, and past a
    pitchfork where its branch loses stability it goes on along the ``side`` branch.  Where no
    stable branch continues (flutter, say) it goes on along the unstable one, marks those rows
    ``stable = False`` and warns once (StabilityWarning).

    Parameters
    ----------
    target : Scene or Specimen
        A scene (its ``cauchy`` is replaced by each point), or a specimen (then give ``speed``
        in m/s or ``cauchy``, and ``psi0`` in degrees, default 0).
    cauchy, speed : array_like
        Sweep points, in the order they are visited (give exactly one).
    disc, method, error_estimate, tol, side
        As in :func:`rodnlp.solve`; a mesh refined to meet ``tol`` at one point is kept after it.
    progress : bool, optional
        Show a progress bar (default: on a terminal, for 20 points or more).
    out : path, optional
        CSV written row by row, so an interrupted sweep keeps every point finished.
    callback : callable, optional
        Called with each Equilibrium as it is found.
    dynamics : Dynamics, optional
        Of the stability checks (for a specimen its own by default: solid circular section,
        its mass number).
    stability : bool
        Track stability (the ``stable`` column, checked where ``options.stability`` says and
        located between checks); False gives the branch connected to the first point.
    omega_1 : bool
        Check stability at every point and add the lowest circular frequency ``omega_1``
        (units sqrt((EI)_y / (mu L^4)); ``f1_hz`` for a specimen).
    options : Options, optional

    Returns
    -------
    DataFrame
        Columns ``cauchy, R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s``, the scene
        fields, ``err_*`` estimates, solver statistics, ``stable`` and ``branch`` ("connected"
        or "side +1" / "side -1"), and for a specimen ``U, drag_N, torque_Nm, x_tip_mm, y_tip_mm,
        z_tip_mm``.  ``attrs``: ``special`` (a tuple of :class:`rodnlp.SpecialPoint`: branch
        points crossed and changes of stability), ``halvings``, ``rejected_steps`` and
        ``stability_checks``.

    Examples
    --------
    >>> import numpy as np, rodnlp
    >>> sc = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    >>> df = rodnlp.sweep(sc, cauchy=np.geomspace(0.1, 1000, 5))
    >>> list(df["cauchy"].round(1))
    [0.1, 1.0, 10.0, 100.0, 1000.0]
    """
    opts = check_options(options)
    disc, method = check_disc(disc), check_method(method)
    spec, pts, base = sweep_target(target, cauchy, speed, psi0)
    tol, side, dyn = check_tol(tol), _check_side(side), check_dynamics(dynamics, spec, base)
    error_estimate, stability, omega_1 = (flag("error_estimate", error_estimate), flag("stability", stability),
                                          flag("omega_1", omega_1))
    if progress is not None:
        flag("progress", progress)
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise InputError(f"`out` must be a file path (str or os.PathLike), got {type(out).__name__}.",
                         argument="out")
    if out is not None:
        check_table_target(out, "out", twins=("meta", "diagnostics"))
    if callback is not None and not callable(callback):
        raise InputError(f"`callback` must be callable (called with each Equilibrium), got "
                         f"{type(callback).__name__}.", argument="callback")
    speeds = checked_points("speed", speed) if spec is not None and speed is not None else None
    with OutputLock([out], "out"):
        return _run_sweep(spec, pts, base, disc=disc, method=method, error_estimate=error_estimate, tol=tol, side=side,
                          dyn=dyn, stability=stability, omega_1=omega_1, opts=opts, out=out, progress=progress,
                          callback=callback, speeds=speeds)


def _run_sweep(spec, pts, base, *, disc, method, error_estimate, tol, side, dyn, stability, omega_1, opts, out,
               progress, callback, speeds=None):
    first = solve(base, disc=disc, method=method, error_estimate=False, tol=DEFAULT_TOL if tol is not None else None,
                  side=side, dynamics=dyn, check_stability=False, follow="stable" if stability else "connected",
                  options=opts)
    run = _Sweep(spec, pts, base, first, disc=disc, method=method, error_estimate=error_estimate, tol=tol,
                 side=side, dyn=dyn, stability=stability, omega_1=omega_1, options=opts, out=out, speeds=speeds)
    bar = progress_bar(len(pts), progress, "rodnlp sweep")
    try:
        for i, c in enumerate(pts):
            eq = run.point(i, c)
            if callback is not None:
                callback(eq)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if run.writer is not None:
        run.writer.close()
    return run.table()


