"""Continuation: one stepping loop, two predictor-corrector strategies, special points.

A :class:`Path` follows the equilibria of one scene family in one parameter on one built
transcription.  Two strategies share its stepping loop and its step control:

* :class:`Natural` -- the parameter is prescribed; predictor: the secant through the two
  previous solutions (then the previous solution itself); corrector: Newton at fixed
  parameter.  The loop must land on given values (a sweep's points), halving a failed
  step down to ``MAX_HALVINGS`` levels.
* :class:`Arclength` -- pseudo-arclength: predictor along the secant tangent of (w, x),
  corrector: bordered Newton on G = 0 and the arclength condition; the step adapts
  between ds/64 and ds_max; folds are passed.

Every step is checked (:meth:`Path.accept`): a corrector that needs many iterations or
moves further than the step itself is rejected (it may have jumped to another
equilibrium), and, when the path tracks the test function (``track_sign``), so is a
step across which the sign of det J changes unless the step is short (``BP_STEP``):
halving a step that jumped to another branch removes the change, halving one across a
genuine crossing keeps it, down to a short step that is accepted and the crossing
located.  Special points -- branch points (a crossing without a
turn of the parameter), folds (the parameter turns back) -- are located apart from the
stepping (:func:`locate_branch_point`, :func:`locate_fold`) and recorded with their
bracket.  Branch switching at a pitchfork (:func:`switch_branch`) starts the new branch
from the null vector of J.

The result of a continuation is a :class:`Branch`: a table with one row per point and
the special points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ..lazy import pandas as pd

from ..numerics.collocation import OUTPUTS, Transcription, param_vector
from ..numerics.point import (coordinate, corrector_method, det_sign, finer, g_and_dparam, parameter, resample,
                   solve_from)
from ..errors import SolveError, Stage
from ..numerics.newton import condensed_newton
from ..numerics.search import bisect, golden_section
from ..model.scene import Scene

__all__ = ["Path", "PathPoint", "Natural", "Arclength", "Branch", "SpecialPoint", "MAX_HALVINGS",
           "MAX_STEP_ITERATIONS", "locate_branch_point", "locate_fold", "switch_branch",
           "null_vector", "point_row", "BP_RTOL", "BP_STEP"]

MAX_HALVINGS = 12
"""How many times a failed continuation step may be halved before the path gives up."""
MAX_STEP_ITERATIONS = 10
"""A continuation step whose corrector needs more Newton iterations is halved instead."""
BP_RTOL = 1e-10
"""Branch points are located to this width in the continuation coordinate (relative to
max(1, |x|))."""
BP_STEP = 1e-3
"""A step across which det J changes sign is accepted only if it is at most this long in the
continuation coordinate (relative to max(1, |x|)); longer ones are halved (see
:meth:`Path.crossing`)."""


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SpecialPoint:
    """A located special point of a branch.

    Attributes
    ----------
    kind : str
        ``"branch point"`` (det J changes sign, the branch goes on), ``"fold"`` (the
        parameter turns back) or ``"flutter"`` (a complex pair of the linearised dynamics
        crosses the imaginary axis, :mod:`rodnlp.stability`).
    param : str
        The continuation parameter.
    value : float
        Its value at the point.
    lo, hi : float
        The final bracket (equal for a fold located by golden section).
    w : ndarray or None
        The state at the point (on the branch's transcription), for switching.
    """

    kind: str
    param: str
    value: float
    lo: float
    hi: float
    w: np.ndarray | None = field(default=None, repr=False, compare=False)
    branch: int = 0

    def as_row(self) -> dict:
        """The point as a table row: kind, <param>, lo, hi, branch."""
        return {"kind": self.kind, self.param: self.value, "lo": self.lo, "hi": self.hi,
                "branch": self.branch}


@dataclass(frozen=True)
class Branch:
    """One continuation branch: one table row per point, and its special points.

    Attributes
    ----------
    param : str
        The continuation parameter.
    table : DataFrame
        One row per point: the parameter, the outputs (R, tips, root torque and twist,
        alpha_s), ``iterations``, ``step`` (the step that reached the point, in the
        continuation coordinate or in arclength), ``test_function`` (sign of det J) and
        ``branch`` (an id).
    special : tuple of SpecialPoint
    states : tuple of ndarray
        The state w of each row (same order), on ``transcription``.
    transcription : Transcription
    """

    param: str
    table: pd.DataFrame
    special: tuple = ()
    states: tuple = field(default=(), repr=False)
    transcription: Transcription | None = field(default=None, repr=False)

    def special_table(self) -> pd.DataFrame:
        """The special points as a table: kind, <param>, lo, hi, branch."""
        return pd.DataFrame([s.as_row() for s in self.special],
                            columns=["kind", self.param, "lo", "hi", "branch"])

    def __len__(self) -> int:
        return len(self.table)


# ---------------------------------------------------------------------------
# The path: state of one continuation, its checks and its stepping loop
# ---------------------------------------------------------------------------
@dataclass
class PathPoint:
    """An accepted point of a path: coordinate x, state w, sign of det J (if tracked),
    corrector iterations and the step that reached it."""

    x: float
    w: np.ndarray
    sign: float | None
    iterations: int = 0
    step: float = math.nan
    exact: bool = True
    """Whether ``sign`` was factorised at w itself (False: at an earlier Newton iterate)."""


class Path:
    """Follows the equilibria of ``base`` in ``param`` on transcription ``tr``.

    Parameters
    ----------
    tr : Transcription
    base : Scene
        The scene family; ``param`` is replaced along the path.
    param : str
        One of cauchy, lam, eta, weight, psi0, root_stiffness (the coordinate is ln for
        cauchy, eta and root_stiffness).
    method : str
        Solver of the natural corrector (see :data:`rodnlp.core.METHODS`).
    refine : bool
        Double the mesh when a solution fails verification (natural continuation only).
    track_sign : bool
        Watch the sign of det J: reject steps that jump, locate branch points.

    Attributes
    ----------
    special : list of SpecialPoint
        Special points located so far.
    halvings, rejected : int
        Failed steps halved, and corrector results rejected (jumps).
    """

    def __init__(self, tr: Transcription, base: Scene, param: str = "cauchy", *, method: str = "auto",
                 refine: bool = True, track_sign: bool = False) -> None:
        self.tr, self.base, self.param = tr, base, param
        self.method, self.refine, self.track_sign = method, refine, track_sign
        self.hist: list[PathPoint] = []
        self.special: list[SpecialPoint] = []
        self._exact: dict[float, float] = {}
        self.halvings = 0
        self.rejected = 0
        self.last_error: SolveError | None = None

    # -- coordinates and scenes ----------------------------------------------
    def x_of(self, value: float) -> float:
        """The coordinate of a parameter value (remembered, so that the scene at it has
        exactly that value and not exp(ln(value)))."""
        x = coordinate(self.param, value)
        self._exact[x] = float(value)
        return x

    def value_of(self, x: float) -> float:
        v = self._exact.get(x)
        return parameter(self.param, x) if v is None else v

    def scene_at(self, x: float) -> Scene:
        return self.base.with_value(self.param, self.value_of(x))

    @property
    def last(self) -> PathPoint:
        return self.hist[-1]

    def start(self, value: float, w: np.ndarray, sign: float | None = None) -> None:
        """Start the path at ``param`` = value from a solved state w."""
        self.hist = []
        self.extend(value, w, sign)

    def extend(self, value: float, w: np.ndarray, sign: float | None = None) -> None:
        """Append a solved point (e.g. the second point of a switched branch)."""
        x = self.x_of(value)
        if self.track_sign and sign is None:
            sign = det_sign(self.tr, w, param_vector(self.scene_at(x)))
        self.push(PathPoint(x, np.asarray(w, float), sign))

    def push(self, pt: PathPoint) -> None:
        self.hist = (self.hist + [pt])[-2:]

    def rebase(self, tr: Transcription, w_last: np.ndarray | None = None) -> None:
        """Go on with another mesh of the same model (history resampled; the last state
        replaced by ``w_last`` if given, e.g. the refined solution of :func:`rodnlp.core.finish`)."""
        if tr is not self.tr:
            for pt in self.hist:
                pt.w = resample(self.tr, pt.w, tr)
            self.tr = tr
        if w_last is not None:
            self.hist[-1].w = np.asarray(w_last, float)

    def sign_at(self, w: np.ndarray, x: float, stats: dict | None = None) -> float | None:
        """Sign of det J at a solved point (from the solver's last factorisation if it has one)."""
        if not self.track_sign:
            return None
        s = None if stats is None else stats.get("det_sign")
        return s if s is not None else det_sign(self.tr, w, param_vector(self.scene_at(x)))

    def make_exact(self, pt: PathPoint) -> bool:
        """Refactorise at pt if its sign came from an earlier Newton iterate (the chord
        steps of :class:`rodnlp.newton.CondensedNewton` reuse the predictor's factors);
        True if the sign changed."""
        if pt.exact or pt.sign is None:
            return False
        s = det_sign(self.tr, pt.w, param_vector(self.scene_at(pt.x)))
        changed, pt.sign, pt.exact = s != pt.sign, s, True
        return changed

    # -- checks ----------------------------------------------------------------
    @staticmethod
    def close(w: np.ndarray, w0: np.ndarray, w_prev: np.ndarray, iterations: int) -> bool:
        """Corrector check: few iterations, and a correction no larger than the step itself."""
        if iterations > MAX_STEP_ITERATIONS:
            return False
        step = np.max(np.abs(w0 - w_prev))
        corr = np.max(np.abs(w - w0))
        return corr <= max(step, 0.05 * (1.0 + np.max(np.abs(w_prev))))

    def crossing(self, new: PathPoint) -> bool | None:
        """Judge a sign change of det J between the last point and ``new``.

        None if the sign did not change.  A step longer than ``BP_STEP`` (relative) across
        which the sign changes is rejected (False): it may have jumped to another branch, and
        halving it either removes the change (it was a jump) or keeps it on ever shorter steps
        (a genuine crossing).  On a short step the crossing is located (True); if the location
        fails (the two ends are not on one branch) the step is rejected too.
        """
        a = self.last
        if not self.track_sign or a.sign is None or new.sign is None or new.sign == a.sign:
            return None
        # A change seen on signs from earlier iterates is confirmed at the points
        # themselves.  If the last point's own sign differs from the one it was given,
        # the change lies between it and the point before (located there, once).
        if self.make_exact(a) and len(self.hist) >= 2 and self.hist[-2].sign is not None:
            self.make_exact(self.hist[-2])
            if self.hist[-2].sign != a.sign:
                try:
                    self.special.append(locate_branch_point(self, self.hist[-2], a))
                except SolveError:
                    pass
        self.make_exact(new)
        if new.sign == a.sign:
            return None
        if abs(new.x - a.x) > BP_STEP * max(1.0, abs(a.x)):
            return False
        try:
            self.special.append(locate_branch_point(self, a, new))
        except SolveError:
            return False
        return True

    # -- the stepping loop -----------------------------------------------------
    def _run(self, strategy, control) -> list[PathPoint]:
        """The one stepping loop: ask the control for a step, let the strategy predict and
        correct, hand failures back to the control (which halves or gives up)."""
        out = []
        while not control.done(self):
            arg = control.step(self)
            try:
                got = strategy.step(self, arg)
            except SolveError as e:
                nxt = finer(self.tr) if e.stage == Stage.VERIFICATION and self.refine else None
                if nxt is None:
                    raise
                self.rebase(nxt)
                continue
            if got is None:
                self.halvings += 1
                control.failed(self)
                continue
            pt, stats = got
            self.push(pt)
            out.append(pt)
            control.accepted(self, pt, stats)
        return out

    def natural_to(self, value: float) -> tuple[np.ndarray, dict]:
        """Advance by natural continuation to ``param`` = value; returns (w, stats) there.

        Failed or rejected steps are halved (at most ``MAX_HALVINGS`` levels below the
        distance to ``value``); a solution that fails verification doubles the mesh (if
        ``refine``) and the path goes on on the finer one.
        """
        control = _TargetControl(self, value)
        self._run(Natural(), control)
        return self.last.w, control.stats

    def arclength_to(self, stop: float, *, ds: float = 0.05, ds_max: float = 0.5,
                     max_steps: int = 2000, first_step: float | None = None) -> list[PathPoint]:
        """Pseudo-arclength continuation from the last point until ``param`` passes ``stop``.

        The first step is a natural-parameter step of ``first_step`` (default ds) in the
        coordinate, to get a secant.  Folds and branch points are located as they are
        passed (``special``).  Returns the points after the start.
        """
        strategy = Arclength(np.maximum(1.0, np.abs(self.last.w)))
        x_stop = self.x_of(stop)
        direction = 1.0 if x_stop > self.last.x else -1.0
        x1 = self.last.x + direction * (first_step or ds)
        w1, _ = solve_from(self.tr, self.scene_at(x1), self.last.w, "auto")
        first = PathPoint(x1, w1, self.sign_at(w1, x1), 0, ds)
        self.push(first)
        control = _AdaptiveControl(ds, ds_max, max_steps, x_stop, direction)
        pts = [first] + self._run(strategy, control)
        if strategy.pending is not None:
            self.special.append(strategy.pending)
        return pts

    def stalled(self, v_prev: float, v: float) -> SolveError:
        """The error of a natural continuation that ran out of step halvings."""
        b = self.base
        return SolveError(
            f"continuation failed between {self.param} = {v_prev:.6g} and {v:.6g} after "
            f"{MAX_HALVINGS} step halvings (lam = {b.lam:g}, eta = {b.eta:g}, "
            f"W = {b.weight:g}, psi0 = {b.psi0:g}). The solution branch may "
            "turn back (fold) or bifurcate here (follow it with pseudo-arclength continuation), "
            "or Newton may need a finer Discretisation or method='ipopt'. Last failure: "
            f"{self.last_error}", stage=Stage.CONTINUATION, scene=b.with_value(self.param, v))


class _TargetControl:
    """Step control of natural continuation: land exactly on the target; on failure split the
    step at its midpoint (in the coordinate), take the halves in turn, and give up past
    ``MAX_HALVINGS`` levels of splitting."""

    def __init__(self, path: Path, value: float) -> None:
        self.value = value
        self.stack = [(path.x_of(value), 0)]      # (coordinate to reach, splitting level)
        self.stats: dict = {}

    def done(self, path: Path) -> bool:
        return not self.stack

    def step(self, path: Path) -> float:
        return self.stack[-1][0]

    def failed(self, path: Path) -> None:
        x, level = self.stack.pop()
        if level >= MAX_HALVINGS:
            raise path.stalled(path.value_of(path.last.x), path.value_of(x))
        self.stack += [(x, level + 1), (0.5 * (path.last.x + x), level + 1)]

    def accepted(self, path: Path, pt: PathPoint, stats: dict) -> None:
        self.stats = stats
        self.stack.pop()


class _AdaptiveControl:
    """Step control of pseudo-arclength: grow after easy corrections, shrink after hard
    ones, halve on failure down to ds/64; stop once the parameter passes the end."""

    def __init__(self, ds: float, ds_max: float, max_steps: int, x_stop: float, direction: float) -> None:
        self.ds, self.ds_max, self.h = ds, ds_max, ds
        self.steps, self.max_steps = 0, max_steps
        self.x_stop, self.direction = x_stop, direction
        self.passed = False

    def done(self, path: Path) -> bool:
        return self.passed or self.steps >= self.max_steps

    def step(self, path: Path) -> float:
        return self.h

    def failed(self, path: Path) -> None:
        self.h *= 0.5
        if self.h < self.ds / 64:
            raise SolveError(f"pseudo-arclength continuation in {path.param} stalled at "
                             f"{path.param} = {path.value_of(path.last.x):.6g}; try a smaller ds.",
                             stage=Stage.CONTINUATION, scene=path.base)

    def accepted(self, path: Path, pt: PathPoint, stats: dict) -> None:
        self.steps += 1
        self.passed = (pt.x - self.x_stop) * self.direction >= 0
        it = pt.iterations
        self.h = min(self.ds_max, self.h * 1.5) if it <= 3 else (self.h * 0.7 if it > 6 else self.h)


class Natural:
    """Natural-parameter strategy: secant predictor (then the last point), Newton corrector,
    and the crossing test of det J."""

    def step(self, path: Path, x: float) -> tuple[PathPoint, dict] | None:
        """One step to the coordinate x; the accepted point and solver stats, or None."""
        prev = path.last
        sc = path.scene_at(x)
        method = corrector_method(path.tr, path.method)
        for w0 in self.predict(path, x):
            try:
                w, stats = solve_from(path.tr, sc, w0, method)
            except SolveError as e:
                if e.stage == Stage.VERIFICATION:
                    raise
                path.last_error = e
                continue
            if not path.close(w, w0, prev.w, stats["iterations"]):
                path.rejected += 1
                continue
            pt = PathPoint(x, w, path.sign_at(w, x, stats), stats["iterations"], x - prev.x,
                           exact=stats.get("det_sign") is None)
            if path.crossing(pt) is False:
                path.rejected += 1
                continue
            return pt, stats
        return None

    @staticmethod
    def predict(path: Path, x: float) -> list[np.ndarray]:
        """Starting guesses at x: the secant through the last two points, then the last one."""
        out = []
        if len(path.hist) >= 2:
            a, b = path.hist[-2], path.hist[-1]
            if b.x != a.x:
                out.append(b.w + (x - b.x) / (b.x - a.x) * (b.w - a.w))
        out.append(path.last.w)
        return out


class Arclength:
    """Pseudo-arclength strategy: secant-tangent predictor, bordered Newton corrector, and
    the detection of folds (the parameter turns back) and branch points (det J changes sign
    without a turn: det J also flips at a fold, one step before the turn, so a flip counts
    as a branch point only if no turn follows it).

    Arclength: ds^2 = |dw|^2 / n_w (w scaled by its size at the start) + dx^2.
    """

    def __init__(self, w_scale: np.ndarray) -> None:
        self.w_scale = w_scale
        self.pending: SpecialPoint | None = None

    def tangent(self, path: Path) -> tuple[np.ndarray, float]:
        a, b = path.hist[-2], path.hist[-1]
        sec_w, sec_x = (b.w - a.w) / self.w_scale, b.x - a.x
        norm = math.sqrt(np.dot(sec_w, sec_w) / path.tr.n_w + sec_x ** 2)
        return sec_w / norm, sec_x / norm

    def step(self, path: Path, h: float) -> tuple[PathPoint, dict] | None:
        a, b = path.hist[-2], path.hist[-1]
        t = self.tangent(path)
        u_pred = (b.w + h * t[0] * self.w_scale, b.x + h * t[1])
        got = self.correct(path, u_pred, t)
        if got is None:
            return None
        w, x, it = got
        pt = PathPoint(x, w, path.sign_at(w, x), it, h)
        turned = np.sign(x - b.x) != np.sign(b.x - a.x)
        if turned:
            self.pending = None
            path.special.append(locate_fold(path, self, b, t, h))
        elif self.pending is not None:
            path.special.append(self.pending)
            self.pending = None
        if path.track_sign and pt.sign != b.sign and not turned:
            self.pending = locate_branch_point(path, b, pt)
        return pt, {"iterations": it}

    def correct(self, path: Path, u_pred, t, max_iter: int = 12):
        """Newton on G = 0 and <t, u - u_pred> = 0 (bordered); u = (w, x).  Returns
        (w, x, iterations) or None."""
        tr, n = path.tr, path.tr.n_w
        w, x = u_pred[0].copy(), u_pred[1]
        tw, tx = t
        cn = condensed_newton(tr)
        for it in range(1, max_iter + 1):
            g, dg, p = g_and_dparam(tr, path.base, path.param, x, w)
            rhs = np.stack([-g, -dg], axis=1)
            ab = cn.factorise(w, p, rhs).first_solution(rhs)
            a, bb = ab[:, 0], ab[:, 1]
            N = np.dot(tw, (w - u_pred[0]) / self.w_scale) / n + tx * (x - u_pred[1])
            dx = -(N + np.dot(tw, a / self.w_scale) / n) / (np.dot(tw, bb / self.w_scale) / n + tx)
            dw = a + bb * dx
            w, x = w + dw, x + dx
            if np.max(np.abs(dw)) < 1e-10 * (1 + np.max(np.abs(w))) and abs(dx) < 1e-12 * (1 + abs(x)):
                if tr.residual(w, param_vector(path.scene_at(x))) < 1e-9:
                    return w, x, it
        return None


# ---------------------------------------------------------------------------
# Special points
# ---------------------------------------------------------------------------
def locate_branch_point(path: Path, a: PathPoint, b: PathPoint, rtol: float = BP_RTOL) -> SpecialPoint:
    """Bisection on the sign of det J between two points of ``path`` (any order), each
    midpoint solved from the interpolated states, to a bracket of width rtol max(1, |x|)
    in the continuation coordinate.  The state at the point is the mean of the bracket's."""
    if a.x > b.x:
        a, b = b, a
    ends = {"a": a, "b": b}

    def left(x: float) -> bool:
        lo, hi = ends["a"], ends["b"]
        sc = path.scene_at(x)
        w, _ = solve_from(path.tr, sc, 0.5 * (lo.w + hi.w), path.method)
        s = det_sign(path.tr, w, param_vector(sc))
        pt = PathPoint(x, w, s)
        if s == a.sign:
            ends["a"] = pt
            return True
        ends["b"] = pt
        return False

    tol = rtol * max(1.0, min(abs(a.x), abs(b.x)))
    lo, hi = bisect(left, a.x, b.x, tol=tol)
    x = 0.5 * (lo + hi)
    w = 0.5 * (ends["a"].w + ends["b"].w)
    v = path.value_of
    return SpecialPoint("branch point", path.param, v(x), v(min(lo, hi)), v(max(lo, hi)), w)


def locate_fold(path: Path, strategy: Arclength, base: PathPoint, t, h: float) -> SpecialPoint:
    """Fold between ``base`` and one arclength step h further along the tangent t: the
    parameter's extremum, by golden section on the corrector's parameter along the step."""
    tw, tx = t

    def at(s: float) -> float:
        got = strategy.correct(path, (base.w + s * tw * strategy.w_scale, base.x + s * tx), t)
        return got[1] if got is not None else math.nan

    s_star = golden_section(at, 0.0, h, tol=1e-9 * h, maximise=tx > 0)
    xf = at(s_star)
    v = path.value_of(xf)
    return SpecialPoint("fold", path.param, v, v, v)


# ---------------------------------------------------------------------------
# Switching at a pitchfork
# ---------------------------------------------------------------------------
def null_vector(tr: Transcription, w: np.ndarray, p: np.ndarray, iterations: int = 6) -> np.ndarray:
    """Null vector of J at a (located) singular point by inverse iteration, max-norm 1."""
    fac = condensed_newton(tr).factorise(w, p)
    x = np.random.default_rng(1).standard_normal(tr.n_w)
    for _ in range(iterations):
        x = fac.solve(x)
        x /= np.max(np.abs(x))
    return x


def _amplitude_point(tr, scene, w_star, phin, amp, w, c):
    """Bordered Newton on G(w, C_Y) = 0, phin . (w - w*) = amp."""
    cn = condensed_newton(tr)
    for _ in range(30):
        g, gc, p = g_and_dparam(tr, scene, "cauchy", math.log(c), w)
        gc = gc / c                                       # d/dC_Y, not d/d ln C_Y
        res = np.dot(phin, w - w_star) - amp
        rhs = np.stack([-g, -gc], axis=1)
        ab = cn.factorise(w, p, rhs).first_solution(rhs)
        a, b = ab[:, 0], ab[:, 1]
        dc = -(res + np.dot(phin, a)) / np.dot(phin, b)
        w, c = w + a + b * dc, c + dc
        if np.max(np.abs(a + b * dc)) < 1e-11 * (1 + np.max(np.abs(w))) and abs(dc) < 1e-12 * c:
            break
    if tr.residual(w, param_vector(scene.replace(cauchy=c))) > 1e-9:
        raise SolveError(f"the amplitude-controlled corrector did not converge near C_Y = {c:g}; "
                         "try a smaller eps.", stage=Stage.SWITCHING, scene=scene)
    return w, c


def switch_branch(tr: Transcription, scene: Scene, c_star: float, w_star: np.ndarray, direction: int,
                  *, eps: float = 1e-3, until: float | None = None) -> list[tuple[float, np.ndarray]]:
    """The first points (C_Y, w) of the branch leaving the branch point (c*, w*) along
    +-phi (``direction`` +1 / -1), phi the null vector of J there.

    Amplitude continuation: phi . (w - w*) = a, C_Y free, with a growing x1.6 until the new
    branch is well separated from the old one (C_Y >= 1.1 C*, or ``until`` if smaller);
    natural continuation in C_Y takes over from there (near C* the two branches are too
    close for a natural-parameter corrector to tell apart).  Raises SolveError if the
    branch does not rise in C_Y (subcritical).
    """
    p_star = param_vector(scene.replace(cauchy=c_star))
    phi = direction * null_vector(tr, w_star, p_star)
    phin = phi / np.dot(phi, phi)
    stop = 1.1 * c_star if until is None else min(1.1 * c_star, until)
    starts, amps, amp, w, c = [], [], eps, w_star + eps * phi, c_star
    while True:
        w, c = _amplitude_point(tr, scene, w_star, phin, amp, w, c)
        starts.append((c, w))
        if c >= stop and len(starts) >= 2:
            break
        if len(starts) > 40:
            raise SolveError(f"the branch leaving C_Y = {c_star:g} does not rise in C_Y (it may be "
                             "subcritical); follow it with pseudo-arclength continuation.",
                             stage=Stage.SWITCHING, scene=scene)
        amps.append(amp)
        amp *= 1.6
        if len(starts) >= 2:   # secant predictor in the amplitude
            (ca1, wa1), (ca2, wa2) = starts[-2], starts[-1]
            f = (amp - amps[-1]) / (amps[-1] - amps[-2])
            w, c = wa2 + f * (wa2 - wa1), ca2 + f * (ca2 - ca1)
    if starts[1][0] <= starts[0][0]:
        raise SolveError(f"the branch leaving C_Y = {c_star:g} turns back (subcritical); "
                         "follow it with pseudo-arclength continuation (rodnlp.bifurcation.arclength).",
                         stage=Stage.SWITCHING, scene=scene)
    return starts


def point_row(tr: Transcription, scene: Scene, param: str, w: np.ndarray, sign, iterations: int,
              step: float, branch: int = 0) -> dict:
    """A branch-table row: the parameter, the outputs, iterations, step, test function."""
    y = tr.values(w, param_vector(scene))
    r = {param: getattr(scene, param)}
    if param != "cauchy":
        r["cauchy"] = scene.cauchy
    r.update({k: y[k] for k in OUTPUTS})
    r.update(test_function=sign, iterations=iterations, step=step, branch=branch)
    return r
