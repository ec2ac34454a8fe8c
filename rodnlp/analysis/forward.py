"""The forward solves: one equilibrium (:func:`solve`) and sweeps (:func:`sweep`,
:func:`continue_in`).

A returned :class:`~rodnlp.equilibrium.Equilibrium` has always been verified (finite,
collocation residual small, material frame orthonormal); any failure raises
:class:`rodnlp.SolveError` saying what failed and what to try.  Sweeps are natural
continuation (:class:`rodnlp.continuation.Path`) on one built solver.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from collections.abc import Callable, Iterable

import numpy as np
from ..lazy import pandas as pd

from ..model import equations as M
from ..numerics.collocation import Discretisation, Transcription, param_vector, transcription
from .continuation import Path
from ..numerics.point import (CONTINUABLE, DEFAULT_TOL, METHODS, check_disc, check_method, check_tol, refine,
                   full_variant, lift, solve_from, solve_verified, straight_guess, to_variant)
from ..results import Equilibrium
from ..errors import InputError, SolveError, StabilityWarning
from .follow import Follower
from ..limits import MAX_POINTS
from ..model.scene import Dynamics, Scene, Specimen
from .stability import check_dynamics, stability_at

__all__ = ["solve", "sweep", "continue_in", "ramp", "finish", "METHODS", "RAMP_FROM", "RAMP_FACTOR"]

RAMP_FROM = 1.0
"""A cold solve above this C_Y ramps the load up from it (see :func:`solve`)."""
RAMP_FACTOR = 1.5
"""Ratio of successive C_Y in the ramp of a cold solve."""


def finish(tr: Transcription, scene: Scene, w: np.ndarray, stats: dict, *, method: str,
           error_estimate: bool, tol: float | None, branch: dict | None = None) -> Equilibrium:
    """The verified w as an :class:`Equilibrium`, with its error estimate and the mesh refined
    to meet ``tol`` (:func:`rodnlp.numerics.point.refine`)."""
    tr, w, stats, values, err = refine(tr, scene, w, stats, method=method,
                                       error_estimate=error_estimate, tol=tol)
    return Equilibrium(scene, tr.variant, tr.disc, w, values, stats, err, branch or {})


def ramp(tr: Transcription, scene: Scene, method: str, refine: bool = True, *, side: int = 1,
         dynamics: Dynamics | None = None, follow: str = "stable") -> tuple[Transcription, np.ndarray, dict, Follower]:
    """Reach a scene by continuation from C_Y = RAMP_FROM (the cold start of :func:`solve`),
    following the stable branch (:class:`rodnlp.follow.Follower`): the rod near C_Y = 1 is
    taken as stable (it hangs in tension, nearly straight), stability is checked after every
    branch point crossed, and past a pitchfork the ``side`` branch is taken."""
    c0 = min(RAMP_FROM, scene.cauchy)
    start = scene.replace(cauchy=c0)
    w, stats = solve_from(tr, start, straight_guess(tr, param_vector(start)), method)
    fol = Follower(tr, scene, method=method, refine=refine, side=side, dynamics=dynamics, check_every=0,
                   switch=follow == "stable")
    fol.start(c0, w, check=False)
    fol.stable = True
    n = max(2, int(math.ceil(math.log(scene.cauchy / c0) / math.log(RAMP_FACTOR))))
    iters, cpu = stats["iterations"], stats["cpu_s"]
    targets = np.geomspace(c0, scene.cauchy, n + 1)[1:]
    targets[-1] = scene.cauchy
    for c in targets:
        w, stats = fol.to(float(c))
        iters, cpu = iters + stats["iterations"], cpu + stats["cpu_s"]
    return fol.tr, w, dict(stats, iterations=iters, cpu_s=cpu, ramp_steps=n + fol.path.halvings), fol


def _check_side(side) -> int:
    if side not in (1, -1) or isinstance(side, bool):
        raise InputError(f"`side` must be +1 or -1 (the branch taken past a pitchfork), got {side!r}.",
                         argument="side")
    return int(side)


def _with_stability(eq: Equilibrium, dynamics: Dynamics, context: str = "") -> Equilibrium:
    """eq with stats stable / stability / growth, and a StabilityWarning if it is unstable."""
    try:
        st = stability_at(eq.transcription, eq.scene, np.asarray(eq.w), dynamics)
    except (SolveError, np.linalg.LinAlgError) as e:
        # the equilibrium itself is verified; only its stability is unknown
        warnings.warn(f"the stability of the equilibrium at C_Y = {eq.scene.cauchy:g} could not be "
                      f"determined ({e}); stats['stable'] is None.", StabilityWarning, stacklevel=3)
        return eq.replace(stats=dict(eq.stats, stable=None, stability="unknown", growth=math.nan,
                                     omega_1=math.nan))
    eq = eq.replace(stats=dict(eq.stats, stable=st.stable, stability=st.kind, growth=st.growth,
                               omega_1=st.omega_1))
    if not st.stable:
        hint = {"flutter": "no stable equilibrium is near: the rod would oscillate (flutter)",
                "quasi-static torsion": "the twist of the section is unstable (with j_z = 0 its "
                                        "growth rate is infinite; give Dynamics(j_z=...) to resolve it)"}
        warnings.warn(f"the equilibrium at C_Y = {eq.scene.cauchy:g} is unstable ({st.kind}, "
                      f"{st.n_unstable} unstable mode(s), growth {st.growth:.3g}); "
                      + (context or hint.get(st.kind, "a real rod would leave it")) + ".",
                      StabilityWarning, stacklevel=3)
    return eq


def solve(scene: Scene, *, disc: Discretisation | None = None, method: str = "auto",
          guess: Equilibrium | None = None, error_estimate: bool = True,
          tol: float | None = DEFAULT_TOL, full_model: bool = False,
          positions: bool = False, side: int = 1, dynamics: Dynamics | None = None,
          check_stability: bool = True, follow: str = "stable") -> Equilibrium:
    """Static equilibrium of the rod for one scene.

    Parameters
    ----------
    scene : Scene
        The loading case.
    disc : Discretisation, optional
        Collocation settings (default ``Discretisation()``: degree 5, 24 intervals graded toward the root).
    method : {"auto", "newton", "rootfinder", "ipopt"}
        ``newton``: Newton's method on the square collocation system with the stage
        unknowns condensed out; ``rootfinder``: CasADi's Newton rootfinder on it;
        ``ipopt``: IPOPT with a zero objective on the same equations; ``auto``
        (default): ``newton`` for the 3-D model and ``rootfinder`` for the planar one,
        then IPOPT from the same start if that fails.
    guess : Equilibrium, optional
        Warm start: resampled if its discretisation differs, mapped onto this scene's
        model if its variant differs.  Without one, the straight rod is the start for
        C_Y <= 1; above that the load is ramped up from C_Y = 1 in steps of 1.5x (halved on
        failure; a step across which det J changes sign is checked for a jump to another
        branch), so that the answer is the stable equilibrium a slowly increasing load
        reaches: the branch that grows from the unloaded rod while that is stable, and past
        a pitchfork where it loses stability the branch that leaves it on ``side``.
    error_estimate : bool
        Also solve with degree d + 1 on the same mesh and report the differences as
        ``eq.error`` (the error of the degree-d answer, which is returned).
    tol : float or None
        Target of the estimated relative error of R and the tips (relative to
        max(|value|, 1e-3)); the mesh intervals are doubled until it is met (default
        1e-8), and also when a solution fails the orthonormality check.  ``None`` keeps
        ``disc`` as given (a failed check then raises).
    full_model : bool
        Solve the full 3-D model with weight and position states whatever the scene
        (for checks; the default picks the smallest exact model).
    positions : bool
        Carry the centreline as states rather than computing it by quadrature.
    side : {+1, -1}
        The branch taken past a pitchfork: +1 the one whose tip goes to y > 0.  The mirror
        image is an equilibrium too (``eq.branch["mirror"]``).
    dynamics : Dynamics, optional
        Inertia and damping of the stability check (default ``Dynamics()``: no rotary
        inertia, quasi-static torsion, undamped).
    check_stability : bool
        Solve the eigenvalue problem of the linearised dynamics at the answer (about the cost
        of one warm solve): ``eq.stats`` gets ``stable``, ``stability`` (the kind of loss),
        ``growth`` and ``omega_1``, and an unstable answer gives a StabilityWarning.
    follow : {"stable", "connected"}
        ``"connected"`` keeps the ramp of a cold solve on the branch connected to the
        unloaded rod even where it is unstable (the symmetric branch at psi0 = 90 past its
        pitchfork, for a bifurcation diagram); the default ``"stable"`` switches.

    Returns
    -------
    Equilibrium

    Raises
    ------
    InputError
        Bad arguments.
    SolveError
        No converged, verified solution; the message says what to try.

    Examples
    --------
    >>> import rodnlp
    >>> eq = rodnlp.solve(rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0))
    >>> round(eq.R, 6) > 0
    True
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.",
                         argument="scene")
    disc = check_disc(disc).with_breaks(scene.breaks)     # a graded rod: nodes on its breaks
    method = check_method(method)
    tol = check_tol(tol)
    variant = M.variant_for(scene, full=full_model, positions=positions)
    tr = transcription(variant, disc)
    if guess is not None and not isinstance(guess, Equilibrium):
        raise InputError(f"`guess` must be an Equilibrium, got {type(guess).__name__}.",
                         argument="guess")
    side = _check_side(side)
    dyn = check_dynamics(dynamics)
    if follow not in ("stable", "connected"):
        raise InputError(f"`follow` must be 'stable' or 'connected', got {follow!r}.", argument="follow")
    branch, context = {}, ""
    if guess is not None:
        w0 = guess.w if (guess.variant == variant and guess.disc == disc) else \
            to_variant(guess.transcription, guess.w, tr, scene.psi0)
        tr, w, stats = solve_verified(tr, scene, w0, method, refine=tol is not None)
        context = ("it was reached from the given guess; a cold solve (no guess) follows the "
                   "stable branch from the unloaded rod")
    elif scene.cauchy <= RAMP_FROM:
        tr, w, stats = solve_verified(tr, scene, straight_guess(tr, param_vector(scene)), method,
                                      refine=tol is not None)
    else:
        # Above small loads the equations have other, unphysical solutions (a soft spring
        # root wound round, say) that Newton from the straight rod can land on; ramping the
        # load from C_Y = RAMP_FROM keeps to the branch that grows from the unloaded rod.
        tr, w, stats, fol = ramp(tr, scene, method, refine=tol is not None, side=side, dynamics=dyn,
                                 follow=follow)
        branch = fol.branch
        lost = [c for c in fol.changes if c.kind != "restabilised"]
        if lost:
            context = (f"the branch from the unloaded rod lost stability at C_Y = {lost[-1].value:.6g} "
                       f"({lost[-1].kind}) and no stable branch leaves that point")
    eq = finish(tr, scene, w, stats, method=method, error_estimate=error_estimate, tol=tol, branch=branch)
    return _with_stability(eq, dyn, context) if check_stability else eq


def _points(name: str, values: Iterable[float] | None) -> np.ndarray:
    if values is None:
        raise InputError(f"`{name}` must be given: the points of the sweep.", argument=name)
    try:
        arr = np.asarray(list(np.atleast_1d(values)), dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a sequence of real numbers.", argument=name) from None
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"`{name}` must be a non-empty 1-D sequence, got shape {arr.shape}.",
                         argument=name)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"`{name}` must hold finite values >= 0, got {arr.tolist()[:10]}.", argument=name)
    if arr.size > MAX_POINTS:
        raise InputError(f"`{name}` has {arr.size} points; a sweep has at most {MAX_POINTS}.", argument=name)
    return arr


def _progress(total: int, show: bool | None):
    if show is None:
        show = total >= 20 and sys.stderr.isatty()
    if not show:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is a dependency; stay usable without it
        return None
    return tqdm(total=total, unit="pt", desc="rodnlp sweep", leave=False)


def sweep(target: Scene | Specimen, cauchy: Iterable[float] | None = None, *,
          speed: Iterable[float] | None = None, psi0: float | None = None,
          disc: Discretisation | None = None, method: str = "auto",
          error_estimate: bool = True, tol: float | None = DEFAULT_TOL,
          progress: bool | None = None,
          out: str | os.PathLike | None = None,
          callback: Callable[[Equilibrium], None] | None = None,
          side: int = 1, dynamics: Dynamics | None = None, stability: bool = True,
          check_every: int = 16, omega_1: bool = False) -> pd.DataFrame:
    """Continuation sweep in C_Y (or in flow speed U for a specimen), one row per point.

    The sweep follows the stable equilibrium a slowly varied load reaches
    (:class:`rodnlp.follow.Follower`): it never jumps between branches (a step across which
    det J changes sign is halved until it is a located branch point or no longer changes),
    and past a pitchfork where its branch loses stability it goes on along the ``side``
    branch.  Where no stable branch continues (flutter, say) it goes on along the unstable
    one, marks those rows ``stable = False`` and warns once (StabilityWarning).

    Parameters
    ----------
    target : Scene or Specimen
        A scene (its ``cauchy`` is replaced by each sweep point), or a specimen (then
        give ``speed`` in m/s or ``cauchy``, and ``psi0``).
    cauchy, speed : array_like
        Sweep points, in the order they are visited (give exactly one).
    psi0 : float, optional
        Angle of incidence in degrees, for a specimen (default 0).
    disc, method, error_estimate, tol
        As in :func:`rodnlp.solve`.  A mesh refined to meet ``tol`` at one point is
        kept for the points after it.
    progress : bool, optional
        Show a progress bar (default: on a terminal, for 20 points or more).
    out : path, optional
        CSV file written row by row as points are solved, so an interrupted sweep
        keeps every point finished before the interruption.
    callback : callable, optional
        Called with each Equilibrium as it is found.
    side, dynamics
        As in :func:`rodnlp.solve` (for a specimen the default dynamics are its own:
        solid circular section, its mass number).
    stability : bool
        Track stability (the ``stable`` column); False gives the branch connected to the
        first point without eigenvalue solves.
    check_every : int
        Solve the eigenvalue problem every this many points besides the first one, those
        after a branch point and wherever C_Y moved by more than a factor e since the last
        check (:data:`rodnlp.follow.CHECK_SPAN`); a change found between two checks is
        located and the rows between are corrected.  0: only the first point, the last and
        those after a branch point.
    omega_1 : bool
        Solve the eigenvalue problem at every point and add the lowest circular frequency
        ``omega_1`` (units sqrt((EI)_y / (mu L^4)); ``f1_hz`` for a specimen).

    Returns
    -------
    DataFrame
        Columns ``cauchy, R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s``,
        the scene fields, ``err_*`` error estimates, solver statistics, ``stable`` and
        ``branch`` ("connected" or "side +1" / "side -1" after a pitchfork), and for a
        specimen also ``U, drag_N, torque_Nm, x_tip_mm, y_tip_mm, z_tip_mm``.
        ``attrs``: ``halvings`` and ``rejected_steps`` of the continuation, ``special``
        (branch points crossed and located changes of stability, as rows: kind, cauchy,
        lo, hi, branch; ``pandas.DataFrame(df.attrs["special"])`` tabulates them),
        ``stability_checks`` (eigenvalue solves made).

    Examples
    --------
    >>> import numpy as np, rodnlp
    >>> sc = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    >>> df = rodnlp.sweep(sc, cauchy=np.geomspace(0.1, 1000, 5))
    >>> list(df["cauchy"].round(1))
    [0.1, 1.0, 10.0, 100.0, 1000.0]
    """
    disc = check_disc(disc)
    method = check_method(method)
    spec = None
    if isinstance(target, Specimen):
        spec = target
        if (cauchy is None) == (speed is None):
            raise InputError("for a specimen give exactly one of `speed` (m/s) and `cauchy`.",
                             argument="speed")
        pts = (np.array([spec.cauchy(u) for u in _points("speed", speed)]) if speed is not None
               else _points("cauchy", cauchy))
        base = spec.scene(cauchy=float(pts[0]), psi0=0.0 if psi0 is None else psi0)
    elif isinstance(target, Scene):
        if speed is not None or psi0 is not None:
            raise InputError("`speed` and `psi0` are for a Specimen; for a Scene give `cauchy` "
                             "(and set psi0 on the scene).", argument="speed")
        pts = _points("cauchy", cauchy)
        base = target.replace(cauchy=float(pts[0]))
    else:
        raise InputError(f"`target` must be a rodnlp.Scene or rodnlp.Specimen, "
                         f"got {type(target).__name__}.", argument="target")

    tol = check_tol(tol)
    side = _check_side(side)
    dyn = check_dynamics(dynamics, spec)
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise InputError(f"`out` must be a file path (str or os.PathLike), got {type(out).__name__}.",
                         argument="out")
    if callback is not None and not callable(callback):
        raise InputError(f"`callback` must be callable (called with each Equilibrium), got "
                         f"{type(callback).__name__}.", argument="callback")
    if isinstance(check_every, bool) or not isinstance(check_every, int) or check_every < 0:
        raise InputError(f"`check_every` must be a whole number >= 0, got {check_every!r}.",
                         argument="check_every")
    first = solve(base, disc=disc, method=method, error_estimate=False,
                  tol=DEFAULT_TOL if tol is not None else None, side=side, dynamics=dyn,
                  check_stability=False, follow="stable" if stability else "connected")
    fol = Follower(first.transcription, base, method=method, refine=tol is not None, side=side,
                   dynamics=dyn, check_every=(1 if omega_1 else check_every) if stability else 0,
                   switch=stability)
    fol.start(float(pts[0]), first.w, check=stability)
    fol.branch = dict(first.branch)
    bar = _progress(len(pts), progress)
    rows: list[dict] = []
    fname = os.fspath(out) if out is not None else None
    n_changes = 0
    try:
        for i, c in enumerate(pts):
            sc = base.replace(cauchy=float(c))
            w, stats = (first.w, first.stats) if i == 0 else fol.to(float(c))
            if stability and i == len(pts) - 1 and i > 0 and fol.last_check.value != float(c):
                fol.check(float(c), w)          # the end of a sweep is always checked
            eq = finish(fol.tr, sc, w, stats, method=method, error_estimate=error_estimate, tol=tol,
                        branch=fol.branch)
            fol.rebase(eq.transcription, eq.w)
            row = eq.row()
            if stability:
                row["stable"] = fol.stable
                row["branch"] = f"side {fol.branch['side']:+d}" if fol.branch else "connected"
                if omega_1:
                    row["omega_1"] = fol.last_check.stability.omega_1
            if spec is not None:
                row.update(_dimensional(spec, eq))
                if stability and omega_1:
                    row["f1_hz"] = row["omega_1"] / (2 * math.pi * spec.time_unit)
            rows.append(row)
            rewrite = False
            for ch in fol.changes[n_changes:]:
                rewrite |= _mark(rows, ch, float(pts[0]))
            n_changes = len(fol.changes)
            if fname is not None:
                _write_rows(fname, rows, rewrite)
            if callback is not None:
                callback(eq)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    df = pd.DataFrame(rows)
    df.attrs["halvings"] = fol.path.halvings
    df.attrs["rejected_steps"] = fol.path.rejected
    df.attrs["special"] = [sp.as_row() for sp in fol.special]
    df.attrs["stability_checks"] = fol.checks
    if stability and not df["stable"].all():
        first_bad = df.loc[~df["stable"].astype(bool), "cauchy"].iloc[0]
        lost = [c for c in fol.changes if c.kind != "restabilised"]
        where = f" (lost at C_Y = {lost[0].value:.6g}: {lost[0].kind})" if lost else ""
        warnings.warn(f"the sweep's equilibria are unstable from C_Y = {first_bad:g}{where}: see the "
                      "`stable` column; no stable branch continues there.", StabilityWarning, stacklevel=2)
    return df


def _mark(rows: list[dict], change, c_first: float) -> bool:
    """Set ``stable`` of the rows past a located change of stability (in the sweep's direction,
    after the change's bracket); True if a row changed."""
    new = change.kind == "restabilised"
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


def _write_rows(fname: str, rows: list[dict], rewrite: bool) -> None:
    """Append the last row to the CSV (the whole table, atomically, if earlier rows changed)."""
    if rewrite or len(rows) == 1:
        tmp = fname + ".tmp"
        pd.DataFrame(rows).to_csv(tmp, index=False)
        os.replace(tmp, fname)
    else:
        pd.DataFrame([rows[-1]]).to_csv(fname, mode="a", header=False, index=False)


def _dimensional(spec: Specimen, eq: Equilibrium) -> dict:
    U = spec.speed(eq.scene.cauchy)
    return {"specimen": spec.name, "U": U, "drag_N": spec.drag(eq.R, U),
            "torque_Nm": spec.torque(eq.root_torque),
            "x_tip_mm": spec.length_mm(eq.x_tip), "y_tip_mm": spec.length_mm(eq.y_tip),
            "z_tip_mm": spec.length_mm(eq.z_tip)}


def continue_in(scene: Scene, param: str, values, *, disc: Discretisation | None = None,
                method: str = "auto", error_estimate: bool = True,
                tol: float | None = DEFAULT_TOL) -> pd.DataFrame:
    """Natural-parameter continuation in any scene parameter, one row per value.

    Like :func:`sweep`, but the varied field is ``param`` (one of cauchy, lam, eta, weight,
    psi0, root_stiffness), e.g. psi0 from 0 to 90 at fixed C_Y.  The 3-D model with weight
    terms is used when the path leaves what the first scene's reduced model can represent.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.",
                         argument="scene")
    segment = isinstance(param, str) and "[" in param and scene.breaks
    if param not in CONTINUABLE and not segment:
        raise InputError(f"`param` must be one of {', '.join(CONTINUABLE)} (or lam[i] / eta[i] of "
                         f"a graded rod), got {param!r}.", argument="param")
    if scene.breaks and param in ("lam", "eta"):
        raise InputError(f"a graded rod has one `{param}` per segment: continue in {param}[i] "
                         "(segment i of its breaks).", argument="param")
    if segment:
        scene.with_value(param, 0.5)          # checks the name and the segment index
    vals = _points(param.split("[")[0], values)
    if param == "root_stiffness" and scene.rigid_root:
        raise InputError("continuing in `root_stiffness` needs a spring root to start from.",
                         argument="param")
    disc = check_disc(disc)
    method = check_method(method)
    tol = check_tol(tol)
    base = scene.with_value(param, float(vals[0]))
    first = solve(base, disc=disc, method=method, error_estimate=False, tol=tol)
    tr, w = first.transcription, first.w
    if param.split("[")[0] in ("lam", "psi0", "weight") and first.variant != full_variant(first.variant):
        tr, w = lift(first)
    path = Path(tr, base, param, method=method, refine=tol is not None)
    path.start(float(vals[0]), w)
    rows = []
    for i, v in enumerate(vals):
        sc = base.with_value(param, float(v))
        if i == 0:
            w, stats = path.last.w, first.stats
        else:
            w, stats = path.natural_to(float(v))
        eq = finish(path.tr, sc, w, stats, method=method, error_estimate=error_estimate, tol=tol)
        path.rebase(eq.transcription, eq.w)
        rows.append(eq.row())
    df = pd.DataFrame(rows)
    df.attrs["halvings"] = path.halvings
    return df
