"""Continuation: one stepping loop, two predictor-corrector strategies.

A :class:`Path` follows the equilibria of one scene family in one parameter on one built
problem.  Two strategies share its stepping loop and its step control:

* :class:`Natural` -- the parameter is prescribed; predictor: the secant through the two
  previous solutions (then the previous solution itself); corrector: Newton at fixed
  parameter.  The loop must land on given values (a sweep's points), halving a failed
  step down to ``max_halvings`` levels (:class:`rodnlp.ContinuationOptions`).
* :class:`Arclength` -- pseudo-arclength: predictor along the secant tangent of (w, x),
  corrector: bordered Newton on G = 0 and the arclength condition; the step adapts
  between ds/64 and ds_max; folds are passed.

Every step is checked (:meth:`Path.crossing`, :meth:`Path.close`): a corrector that needs
many iterations or moves further than the step itself is rejected (it may have jumped to
another equilibrium), and, when the path tracks the test function (``track_sign``), so is a
step across which the sign of det J changes unless the step is short (``bp_step``):
halving a step that jumped to another branch removes the change, halving one across a
genuine crossing keeps it, down to a short step that is accepted and the crossing
located.  Special points -- branch points (a crossing without a turn of the parameter),
folds (the parameter turns back) -- are located apart from the stepping
(:mod:`rodnlp.analysis.switching`) and recorded with their bracket and status.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, SolveError, Stage
from ..model.scene import Scene
from ..numerics.point import coordinate, corrector_method, finer, g_and_dparam, parameter, resample, solve_from
from ..numerics.problem import Problem
from ..options import DEFAULT, Options
from ..results import SpecialPoint
from .switching import locate_branch_point, locate_fold

__all__ = ["Path", "PathPoint", "Natural", "Arclength"]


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
    """Follows the equilibria of ``base`` in ``param`` on the problem ``pb``.

    Parameters
    ----------
    pb : Problem
    base : Scene
        The scene family; ``param`` is replaced along the path.
    param : str
        One of cauchy, lam, eta, weight, psi0, root_stiffness, or lam[i] / eta[i] of a
        graded rod (the coordinate is ln for cauchy, eta and root_stiffness).
    method : str
        Solver of the natural corrector (see :data:`rodnlp.numerics.point.METHODS`).
    refine : bool
        Double the mesh when a solution fails verification (natural continuation only).
    track_sign : bool
        Watch the sign of det J: reject steps that jump, locate branch points.
    options : Options
        Newton, continuation (halvings, jump checks, branch-point precision) and IPOPT settings.

    Attributes
    ----------
    special : list of SpecialPoint
        Special points located so far.
    halvings, rejected : int
        Failed steps halved, and corrector results rejected (jumps).
    spent : list
        [Newton iterations, CPU seconds] of every corrector solve of natural steps so far, the
        rejected and failed ones included (what a sweep row reports as its cost).
    """

    def __init__(self, pb: Problem, base: Scene, param: str = "cauchy", *, method: str = "auto",
                 refine: bool = True, track_sign: bool = False, options: Options = DEFAULT) -> None:
        self.pb, self.base, self.param = pb, base, param
        self.method, self.refine, self.track_sign = method, refine, track_sign
        self.options = options
        self.hist: list[PathPoint] = []
        self.special: list[SpecialPoint] = []
        self._exact: dict[float, float] = {}
        self.halvings = 0
        self.rejected = 0
        self.spent = [0, 0.0]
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

    def params_at(self, x: float) -> np.ndarray:
        return self.pb.params(self.scene_at(x))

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
            sign = self.pb.det_sign(w, self.params_at(x))
        self.push(PathPoint(x, np.asarray(w, float), sign))

    def push(self, pt: PathPoint) -> None:
        self.hist = (self.hist + [pt])[-2:]

    def rebase(self, pb: Problem, w_last: np.ndarray | None = None) -> None:
        """Go on with another mesh of the same model (history resampled; the last state
        replaced by ``w_last`` if given, e.g. the refined solution of an error estimate)."""
        if pb is not self.pb:
            for pt in self.hist:
                pt.w = resample(self.pb, pt.w, pb)
            self.pb = pb
        if w_last is not None:
            self.hist[-1].w = np.asarray(w_last, float)

    def sign_at(self, w: np.ndarray, x: float, det_sign: float | None = None) -> float | None:
        """Sign of det J at a solved point (from the solver's last factorisation if it has one)."""
        if not self.track_sign:
            return None
        return det_sign if det_sign is not None else self.pb.det_sign(w, self.params_at(x))

    def make_exact(self, pt: PathPoint) -> bool:
        """Refactorise at pt if its sign came from an earlier Newton iterate (the chord
        steps of :class:`rodnlp.numerics.newton.CondensedNewton` reuse the predictor's
        factors); True if the sign changed."""
        if pt.exact or pt.sign is None:
            return False
        s = self.pb.det_sign(pt.w, self.params_at(pt.x))
        changed, pt.sign, pt.exact = s != pt.sign, s, True
        return changed

    # -- checks ----------------------------------------------------------------
    def close(self, w: np.ndarray, w0: np.ndarray, w_prev: np.ndarray, iterations: int) -> bool:
        """Corrector check: few iterations, and a correction no larger than the step itself."""
        if iterations > self.options.continuation.max_step_iterations:
            return False
        step = np.max(np.abs(w0 - w_prev))
        corr = np.max(np.abs(w - w0))
        return corr <= max(step, 0.05 * (1.0 + np.max(np.abs(w_prev))))

    def crossing(self, new: PathPoint) -> bool | None:
        """Judge a sign change of det J between the last point and ``new``.

        None if the sign did not change.  A step longer than ``bp_step`` (relative) across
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
        # the change lies between it and the point before (located there, once; kept as
        # bracketed if a solve of the location fails).
        if self.make_exact(a) and len(self.hist) >= 2 and self.hist[-2].sign is not None:
            self.make_exact(self.hist[-2])
            if self.hist[-2].sign != a.sign:
                self.special.append(locate_branch_point(self, self.hist[-2], a, bracket_on_failure=True))
        self.make_exact(new)
        if new.sign == a.sign:
            return None
        if abs(new.x - a.x) > self.options.continuation.bp_step * max(1.0, abs(a.x)):
            return False
        try:
            self.special.append(locate_branch_point(self, a, new))
        except SolveError:
            return False            # the two ends are not on one branch: the step jumped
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
                nxt = finer(self.pb, self.options) if e.stage == Stage.VERIFICATION and self.refine else None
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

    def natural_to(self, value: float):
        """Advance by natural continuation to ``param`` = value; returns (w, stats) there.

        Failed or rejected steps are halved (at most ``max_halvings`` levels below the
        distance to ``value``); a solution that fails verification doubles the mesh (if
        ``refine``) and the path goes on on the finer one.
        """
        control = _TargetControl(self, value)
        before = list(self.spent)
        self._run(Natural(), control)
        # the point's cost: every corrector solve that reaching it took, halved and rejected ones included
        return self.last.w, control.stats.replace(iterations=self.spent[0] - before[0],
                                                  cpu_s=self.spent[1] - before[1])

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
        w1, _ = solve_from(self.pb, self.scene_at(x1), self.last.w, "auto", options=self.options)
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
            f"{self.options.continuation.max_halvings} step halvings (lam = {b.lam:g}, eta = {b.eta:g}, "
            f"W = {b.weight:g}, psi0 = {b.psi0:g}). The solution branch may "
            "turn back (fold) or bifurcate here (follow it with pseudo-arclength continuation), "
            "or Newton may need a finer Discretisation or method='ipopt'. Last failure: "
            f"{self.last_error}", stage=Stage.CONTINUATION, scene=b.with_value(self.param, v),
            iterate=self.last.w)


class _TargetControl:
    """Step control of natural continuation: land exactly on the target; on failure split the
    step at its midpoint (in the coordinate), take the halves in turn, and give up past
    ``max_halvings`` levels of splitting."""

    def __init__(self, path: Path, value: float) -> None:
        self.value = value
        self.stack = [(path.x_of(value), 0)]      # (coordinate to reach, splitting level)
        self.stats = None

    def done(self, path: Path) -> bool:
        return not self.stack

    def step(self, path: Path) -> float:
        return self.stack[-1][0]

    def failed(self, path: Path) -> None:
        x, level = self.stack.pop()
        if level >= path.options.continuation.max_halvings:
            raise path.stalled(path.value_of(path.last.x), path.value_of(x))
        self.stack += [(x, level + 1), (0.5 * (path.last.x + x), level + 1)]

    def accepted(self, path: Path, pt: PathPoint, stats) -> None:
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
                             stage=Stage.CONTINUATION, scene=path.base, iterate=path.last.w)

    def accepted(self, path: Path, pt: PathPoint, stats) -> None:
        self.steps += 1
        self.passed = (pt.x - self.x_stop) * self.direction >= 0
        it = pt.iterations
        self.h = min(self.ds_max, self.h * 1.5) if it <= 3 else (self.h * 0.7 if it > 6 else self.h)
        ratio = stats.get("correction", 0.0) if isinstance(stats, dict) else 0.0
        if ratio > 0.1:         # aim at corrections of a tenth of the step: the secant stays on the branch
            self.h = min(self.h, max(self.ds / 64, pt.step * max(0.5, 0.1 / ratio)))


class Natural:
    """Natural-parameter strategy: secant predictor (then the last point), Newton corrector,
    and the crossing test of det J."""

    def step(self, path: Path, x: float):
        """One step to the coordinate x; the accepted point and solver stats, or None."""
        prev = path.last
        sc = path.scene_at(x)
        method = corrector_method(path.pb, path.method)
        for w0 in self.predict(path, x):
            t0 = time.process_time()
            try:
                w, stats = solve_from(path.pb, sc, w0, method, options=path.options)
            except SolveError as e:
                path.spent[0] += int(e.details.get("iterations", 0) or 0)
                path.spent[1] += time.process_time() - t0
                if e.stage == Stage.VERIFICATION:
                    raise
                path.last_error = e
                continue
            path.spent[0] += stats.iterations
            path.spent[1] += time.process_time() - t0
            if not path.close(w, w0, prev.w, stats.iterations):
                path.rejected += 1
                continue
            pt = PathPoint(x, w, path.sign_at(w, x, stats.det_sign), stats.iterations, x - prev.x,
                           exact=stats.det_sign is None)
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
        norm = math.sqrt(np.dot(sec_w, sec_w) / path.pb.n_w + sec_x ** 2)
        return sec_w / norm, sec_x / norm

    def exact_tangent(self, path: Path, t) -> tuple[np.ndarray, float] | None:
        """The tangent of the branch at the last point, (dw/dx, 1) from J dw = -G_x dx, scaled
        and oriented as the secant ``t``; None where J is singular (a fold)."""
        b = path.hist[-1]
        try:
            g, dg, p = g_and_dparam(path.pb, path.base, path.param, b.x, b.w)
            dw = path.pb.newton.factorise(b.w, p, -dg[:, None]).first_solution(-dg[:, None])[:, 0]
        except (np.linalg.LinAlgError, InputError):
            return None
        tw = dw / self.w_scale
        norm = math.sqrt(np.dot(tw, tw) / path.pb.n_w + 1.0)
        sgn = 1.0 if np.dot(tw, t[0]) / path.pb.n_w + t[1] >= 0 else -1.0
        return sgn * tw / norm, sgn / norm

    def step(self, path: Path, h: float):
        a, b = path.hist[-2], path.hist[-1]
        t = self.tangent(path)
        got, ratio = None, math.inf
        for k in range(2):          # the secant, then (if the corrector left the branch) the exact tangent
            if k == 1:
                t = self.exact_tangent(path, t)
                if t is None:
                    break
            u_pred = (b.w + h * t[0] * self.w_scale, b.x + h * t[1])
            got = self.correct(path, u_pred, t)
            if got is not None:
                ratio = self.correction(path, b, u_pred, got[0], got[1], h)
                if ratio <= self.MAX_CORRECTION:
                    break
        if got is None or ratio > self.MAX_CORRECTION:
            return None
        w, x, it = got
        pt = PathPoint(x, w, path.sign_at(w, x), it, h)
        turned = np.sign(x - b.x) != np.sign(b.x - a.x)
        if turned:
            self.pending = None
            back = b.step if math.isfinite(b.step) else 0.0
            path.special.append(locate_fold(path, self, b, t, h, back))
        elif self.pending is not None:
            path.special.append(self.pending)
            self.pending = None
        if path.track_sign and pt.sign != b.sign and not turned:
            self.pending = locate_branch_point(path, b, pt, bracket_on_failure=True)
        return pt, {"iterations": it, "correction": ratio}

    MAX_CORRECTION = 0.5
    """A corrected point further from the prediction than this fraction of the step (scaled
    RMS over the state), or further in any one unknown than the predicted change of the
    largest, is refused and the step halved: on a smooth branch the correction is O(h^2)
    (measured at most 0.2 h and 0.5 of the largest change); a corrector that converged much
    further has left the branch (a fuzz scene at psi0 = 88 jumped from root twist -0.5 to
    +4.4 in one step of 0.3, the correction 4x the step, and ended on the wrong branch)."""

    def correction(self, path: Path, b, u_pred, w, x, h: float) -> float:
        """The size of the correction relative to the step: the larger of its scaled RMS over
        h and half its largest entry over the largest predicted change (refused above
        MAX_CORRECTION; the step control aims at a fifth of it)."""
        n = path.pb.n_w
        d = (w - u_pred[0]) / self.w_scale
        step = (u_pred[0] - b.w) / self.w_scale
        rms = math.sqrt(np.dot(d, d) / n + (x - u_pred[1]) ** 2)
        return max(rms / h, 0.5 * np.max(np.abs(d)) / max(np.max(np.abs(step)), 1e-3))

    def correct(self, path: Path, u_pred, t, max_iter: int = 12):
        """Newton on G = 0 and <t, u - u_pred> = 0 (bordered); u = (w, x).  Returns
        (w, x, iterations) or None."""
        pb, n = path.pb, path.pb.n_w
        w, x = u_pred[0].copy(), u_pred[1]
        tw, tx = t
        cn = pb.newton
        for it in range(1, max_iter + 1):
            try:
                g, dg, p = g_and_dparam(pb, path.base, path.param, x, w)
            except InputError:          # the corrector left the parameter's range: a failed step
                return None
            rhs = np.stack([-g, -dg], axis=1)
            ab = cn.factorise(w, p, rhs).first_solution(rhs)
            a, bb = ab[:, 0], ab[:, 1]
            N = np.dot(tw, (w - u_pred[0]) / self.w_scale) / n + tx * (x - u_pred[1])
            dx = -(N + np.dot(tw, a / self.w_scale) / n) / (np.dot(tw, bb / self.w_scale) / n + tx)
            dw = a + bb * dx
            w, x = w + dw, x + dx
            if np.max(np.abs(dw)) < 1e-10 * (1 + np.max(np.abs(w))) and abs(dx) < 1e-12 * (1 + abs(x)):
                if pb.tr.residual(w, path.params_at(x)) < path.options.newton.residual_tol:
                    return w, x, it
        return None
