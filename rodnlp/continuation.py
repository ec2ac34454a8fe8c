"""Sweeps: natural-parameter continuation in the Cauchy number (or flow speed).

Each point is solved by Newton (or IPOPT) from a secant predictor through the two
previous solutions, in log C_Y; if that fails, from the previous solution itself; if
that fails too, the step is halved (geometric midpoint) and the two halves are taken
in turn, down to ``MAX_HALVINGS`` levels.  A corrector that needs many iterations or
moves further than the step itself is treated as a failure: it may have jumped to
another equilibrium (seen with eta = 100, where 2x steps landed on a second branch).  One built solver serves the whole sweep:
the scene only changes the parameter vector.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Iterable

import numpy as np
import pandas as pd

from .collocation import Discretisation, Transcription
from .errors import InputError, SolveError
from .scene import Scene, Specimen
from .collocation import param_vector
from .solvers import (DEFAULT_TOL, RAMP_FROM, Equilibrium, _check_disc, _check_method, _check_tol, finer,
                      finish, resample, solve, solve_w, straight_guess)

__all__ = ["sweep", "continue_in", "ramp", "MAX_HALVINGS"]

MAX_HALVINGS = 12
"""How many times a failed continuation step may be halved before the sweep gives up."""
MAX_STEP_ITERATIONS = 10
"""A continuation step whose corrector needs more Newton iterations is halved instead."""
RAMP_FACTOR = 1.5
"""Ratio of successive C_Y in the ramp of a cold solve."""


def _u(c: float) -> float:
    """Continuation coordinate: log C_Y (C_Y = 0 is mapped far below any real point)."""
    return math.log(c) if c > 0 else -50.0


class _Marcher:
    """Walks a continuation path in C_Y for one scene family, keeping a secant history."""

    def __init__(self, tr: Transcription, base: Scene, method: str, refine: bool = True,
                 param: str = "cauchy") -> None:
        self.tr, self.base, self.method, self.refine = tr, base, method, refine
        self.param = param
        self._u = _u if param in ("cauchy", "eta", "root_stiffness") else float
        self.hist: list[tuple[float, np.ndarray]] = []
        self.halvings = 0
        self.jumps = 0
        self.last_error: SolveError | None = None

    def start(self, c: float, w: np.ndarray) -> None:
        self.hist = [(c, w)]

    def rebase(self, tr: Transcription, c: float, w: np.ndarray) -> None:
        """Continue on another mesh from its solution w at c (history resampled)."""
        if tr is not self.tr:
            self.hist = [(ci, resample(self.tr, wi, tr)) for ci, wi in self.hist[:-1]]
            self.tr = tr
            self.hist.append((c, w))

    def advance(self, c: float) -> tuple[np.ndarray, dict]:
        """step_to, doubling the mesh intervals when a solution fails verification."""
        while True:
            try:
                return self.step_to(c)
            except SolveError as e:
                nxt = finer(self.tr) if e.stage == "verification" and self.refine else None
                if nxt is None:
                    raise
                c_last, w_last = self.hist[-1]
                self.rebase(nxt, c_last, resample(self.tr, w_last, nxt))

    def _predict(self, c: float) -> np.ndarray | None:
        if len(self.hist) < 2:
            return None
        (c0, w0), (c1, w1) = self.hist[-2], self.hist[-1]
        du = self._u(c1) - self._u(c0)
        if du == 0.0:
            return None
        return w1 + (self._u(c) - self._u(c1)) / du * (w1 - w0)

    def _try(self, c: float) -> tuple[np.ndarray, dict] | None:
        """Solve at c from the predictor, then from the last solution; None if neither works.

        A step is accepted only if the corrector stayed close to where it started
        (:meth:`_close`): a Newton iteration that wanders off may converge to another
        equilibrium (branch jumping), so it counts as a failure and the step is halved.
        A converged solution that fails verification is not a step-size problem: that
        error propagates at once instead of being retried with smaller steps.
        """
        sc = self.base.replace(**{self.param: c})
        w_prev = self.hist[-1][1]
        for w0 in (self._predict(c), w_prev):
            if w0 is None:
                continue
            try:
                w, stats = solve_w(self.tr, sc, w0, self.method)
            except SolveError as e:
                if e.stage == "verification":
                    raise
                self.last_error = e
                continue
            if self._close(w, w0, w_prev, stats):
                return w, stats
            self.jumps += 1
        return None

    @staticmethod
    def _close(w: np.ndarray, w0: np.ndarray, w_prev: np.ndarray, stats: dict) -> bool:
        """Corrector check: few iterations, and a correction no larger than the step itself."""
        if stats["iterations"] > MAX_STEP_ITERATIONS:
            return False
        step = np.max(np.abs(w0 - w_prev))
        corr = np.max(np.abs(w - w0))
        return corr <= max(step, 0.05 * (1.0 + np.max(np.abs(w_prev))))

    def step_to(self, c: float, depth: int = 0) -> tuple[np.ndarray, dict]:
        """Advance from the last solution to C_Y = c, halving the step on failure."""
        got = self._try(c)
        if got is not None:
            self.hist = (self.hist + [(c, got[0])])[-2:]
            return got
        c_prev = self.hist[-1][0]
        if depth >= MAX_HALVINGS:
            raise SolveError(
                f"continuation failed between {self.param} = {c_prev:.6g} and {c:.6g} after "
                f"{MAX_HALVINGS} step halvings (lam = {self.base.lam:g}, eta = {self.base.eta:g}, "
                f"W = {self.base.weight:g}, psi0 = {self.base.psi0:g}). The solution branch may "
                "turn back (fold) or bifurcate here (follow it with pseudo-arclength continuation), "
                "or Newton may need a finer Discretisation or method='ipopt'. Last failure: "
                f"{self.last_error}",
                stage="continuation", scene=self.base.replace(**{self.param: c}))
        mid = math.sqrt(c_prev * c) if (c_prev > 0 and c > 0 and self._u is _u) else 0.5 * (c_prev + c)
        self.halvings += 1
        self.step_to(mid, depth + 1)
        return self.step_to(c, depth + 1)


def ramp(tr: Transcription, scene: Scene, method: str,
         refine: bool = True) -> tuple[Transcription, np.ndarray, dict]:
    """Reach a scene by continuation from C_Y = RAMP_FROM (the cold start of :func:`solve`)."""
    c0 = min(RAMP_FROM, scene.cauchy)
    start = scene.replace(cauchy=c0)
    w, stats = solve_w(tr, start, straight_guess(tr, param_vector(start)), method)
    m = _Marcher(tr, scene, method, refine)
    m.start(c0, w)
    n = max(2, int(math.ceil(math.log(scene.cauchy / c0) / math.log(RAMP_FACTOR))))
    iters, cpu = stats["iterations"], stats["cpu_s"]
    for c in np.geomspace(c0, scene.cauchy, n + 1)[1:]:
        w, stats = m.advance(float(c))
        iters, cpu = iters + stats["iterations"], cpu + stats["cpu_s"]
    return m.tr, w, dict(stats, iterations=iters, cpu_s=cpu, ramp_steps=n + m.halvings)


def _points(name: str, values: Iterable[float] | None) -> np.ndarray:
    if values is None:
        raise InputError(f"`{name}` must be given: the points of the sweep.")
    try:
        arr = np.asarray(list(np.atleast_1d(values)), dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a sequence of real numbers.") from None
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"`{name}` must be a non-empty 1-D sequence, got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"`{name}` must hold finite values >= 0, got {arr.tolist()}.")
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
          callback: Callable[[Equilibrium], None] | None = None) -> pd.DataFrame:
    """Continuation sweep in C_Y (or in flow speed U for a specimen), one row per point.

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

    Returns
    -------
    DataFrame
        Columns ``cauchy, R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s``,
        the scene fields, ``err_*`` error estimates, solver statistics, and for a
        specimen also ``U, drag_N, torque_Nm, x_tip_mm, y_tip_mm, z_tip_mm``.

    Examples
    --------
    >>> import numpy as np, rodnlp
    >>> sc = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    >>> df = rodnlp.sweep(sc, cauchy=np.geomspace(0.1, 1000, 5))
    >>> list(df["cauchy"].round(1))
    [0.1, 1.0, 10.0, 100.0, 1000.0]
    """
    disc = _check_disc(disc)
    method = _check_method(method)
    spec = None
    if isinstance(target, Specimen):
        spec = target
        if (cauchy is None) == (speed is None):
            raise InputError("for a specimen give exactly one of `speed` (m/s) and `cauchy`.")
        pts = (np.array([spec.cauchy(u) for u in _points("speed", speed)]) if speed is not None
               else _points("cauchy", cauchy))
        base = spec.scene(cauchy=float(pts[0]), psi0=0.0 if psi0 is None else psi0)
    elif isinstance(target, Scene):
        if speed is not None or psi0 is not None:
            raise InputError("`speed` and `psi0` are for a Specimen; for a Scene give `cauchy` "
                             "(and set psi0 on the scene).")
        pts = _points("cauchy", cauchy)
        base = target.replace(cauchy=float(pts[0]))
    else:
        raise InputError(f"`target` must be a rodnlp.Scene or rodnlp.Specimen, "
                         f"got {type(target).__name__}.")

    tol = _check_tol(tol)
    first = solve(base, disc=disc, method=method, error_estimate=False,
                  tol=DEFAULT_TOL if tol is not None else None)
    marcher = _Marcher(first.transcription, base, method, refine=tol is not None)
    marcher.start(float(pts[0]), first.w)
    bar = _progress(len(pts), progress)
    rows = []
    path = os.fspath(out) if out is not None else None
    try:
        for i, c in enumerate(pts):
            sc = base.replace(cauchy=float(c))
            w, stats = (first.w, first.stats) if i == 0 else marcher.advance(float(c))
            eq = finish(marcher.tr, sc, w, stats, method=method,
                        error_estimate=error_estimate, tol=tol)
            marcher.rebase(eq.transcription, float(c), eq.w)
            row = eq.row()
            if spec is not None:
                row.update(_dimensional(spec, eq))
            rows.append(row)
            if path is not None:
                pd.DataFrame([row]).to_csv(path, mode="w" if i == 0 else "a",
                                           header=(i == 0), index=False)
            if callback is not None:
                callback(eq)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    df = pd.DataFrame(rows)
    df.attrs["halvings"] = marcher.halvings
    df.attrs["rejected_steps"] = marcher.jumps
    return df


def _dimensional(spec: Specimen, eq: Equilibrium) -> dict:
    U = spec.speed(eq.scene.cauchy)
    return {"specimen": spec.name, "U": U, "drag_N": spec.drag(eq.R, U),
            "torque_Nm": spec.torque(eq.root_torque),
            "x_tip_mm": spec.length_mm(eq.x_tip), "y_tip_mm": spec.length_mm(eq.y_tip),
            "z_tip_mm": spec.length_mm(eq.z_tip)}


CONTINUABLE = ("cauchy", "lam", "eta", "weight", "psi0", "root_stiffness")


def continue_in(scene: Scene, param: str, values, *, disc: Discretisation | None = None,
                method: str = "auto", error_estimate: bool = True,
                tol: float | None = DEFAULT_TOL) -> pd.DataFrame:
    """Natural-parameter continuation in any scene parameter, one row per value.

    Like :func:`sweep`, but the varied field is ``param`` (one of cauchy, lam, eta, weight,
    psi0, root_stiffness), e.g. psi0 from 0 to 90 at fixed C_Y.  The 3-D model with weight
    terms is used when the path leaves what the first scene's reduced model can represent.
    """
    from .model import Variant
    from .sensitivity import lift
    if param not in CONTINUABLE:
        raise InputError(f"`param` must be one of {', '.join(CONTINUABLE)}, got {param!r}.")
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.")
    vals = _points(param, values)
    if param == "root_stiffness" and scene.rigid_root:
        raise InputError("continuing in `root_stiffness` needs a spring root to start from.")
    disc = _check_disc(disc)
    method = _check_method(method)
    tol = _check_tol(tol)
    base = scene.replace(**{param: float(vals[0])})
    first = solve(base, disc=disc, method=method, error_estimate=False, tol=tol)
    tr, w = first.transcription, first.w
    leaves_model = param in ("lam", "psi0", "weight") and first.variant != Variant(
        spatial=True, weight=True, spring=first.variant.spring)
    if leaves_model:
        tr, w = lift(first)
    m = _Marcher(tr, base, method, refine=tol is not None, param=param)
    m.start(float(vals[0]), w)
    rows = []
    for i, v in enumerate(vals):
        sc = base.replace(**{param: float(v)})
        if i == 0:
            w, stats = m.hist[-1][1], first.stats
        else:
            w, stats = m.advance(float(v))
        eq = finish(m.tr, sc, w, stats, method=method, error_estimate=error_estimate, tol=tol)
        m.rebase(eq.transcription, float(v), eq.w)
        rows.append(eq.row())
    df = pd.DataFrame(rows)
    df.attrs["halvings"] = m.halvings
    return df
