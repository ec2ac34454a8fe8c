"""Following the equilibrium a slowly varied load reaches: continuation that keeps to the
stable branch.

:class:`Follower` walks natural continuation in C_Y (:class:`rodnlp.continuation.Path`,
with the sign of det J tracked, so a step that jumps to another branch is rejected) and
watches the stability of the linearised dynamics (:mod:`rodnlp.stability`):

* at a branch point where the branch it is on loses stability (the pitchfork of the
  symmetric psi0 = 90 branch, say), it switches onto the branch that leaves the point on
  the requested ``side`` (+1: the tip goes to y > 0; the mirror, -1, is an equilibrium
  too) and goes on along that one;
* every ``check_every`` points, after every branch point and whenever C_Y has moved by
  more than :data:`CHECK_SPAN` in ln C_Y since the last check, it solves the eigenvalue
  problem; where stability changed between two checks without a branch point (flutter:
  a complex pair crossed the imaginary axis), the change is located by a secant / extrapolation
  search on the margin of the least stable mode, always keeping a bracket
  (:func:`rodnlp.numerics.bracket_change`).

It never leaves the branch it is on except by such a switch.  Where no stable branch
continues (flutter, a subcritical branch point, quasi-static torsional divergence) it
goes on along the unstable one and records where stability was lost (``changes``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..numerics.collocation import Transcription, param_vector
from .continuation import Path, SpecialPoint, null_vector, switch_branch
from ..numerics.point import corrector_method, resample, solve_from
from ..errors import SolveError
from ..numerics.search import bracket_change
from ..model.scene import Dynamics, Scene
from .stability import Stability, stability_at

__all__ = ["CHECK_SPAN", "Checked", "Follower", "STABILITY_RTOL", "side_direction", "stability_along"]

CHECK_SPAN = 1.0
"""Besides every ``check_every`` points, stability is checked at the first point past which
C_Y has changed by more than this in ln C_Y (a factor e) since the last check.  Two checks
are then at most a factor e times one grid step apart, so a window of instability wider than
that cannot be stepped over (R3 at psi0 = 90, side +1: flutter from C_Y = 126.8 to 526.2, a
factor 4.1); ``check_every=1`` checks every point."""
STABILITY_RTOL = 1e-6
"""Changes of stability between two checks (flutter) are located to this width in ln C_Y
(about 20 eigenvalue solves, each warm-started from the nearer end of the bracket)."""


@dataclass(frozen=True)
class Checked:
    """A point whose stability was computed."""

    value: float
    w: np.ndarray = field(repr=False)
    stability: Stability


def side_direction(tr: Transcription, scene: Scene, c_star: float, w_star: np.ndarray, side: int) -> int:
    """The sign to give the null vector phi at a branch point so that the branch leaving along
    it has its tip on ``side`` (+1: y_tip > 0), from the change of y_tip along phi (of the
    root twist if y_tip does not move)."""
    p = param_vector(scene.replace(cauchy=c_star))
    phi = null_vector(tr, w_star, p)
    y0 = tr.values(w_star, p)
    y1 = tr.values(w_star + 1e-6 * phi, p)
    dy = y1["y_tip"] - y0["y_tip"]
    if abs(dy) < 1e-12:
        dy = y1["root_twist"] - y0["root_twist"]
    return side if dy >= 0 else -side


class Follower:
    """Natural continuation in C_Y that follows the stable equilibrium (module docstring).

    Parameters
    ----------
    tr, base, method, refine
        As for :class:`rodnlp.continuation.Path` (``base`` is the scene family).
    side : {+1, -1}
        The branch to take past a pitchfork.
    dynamics : Dynamics
        Inertia and damping of the stability checks.
    check_every : int
        Also solve the eigenvalue problem every this many points (0: only at the start and
        after branch points).
    switch : bool
        Switch branches where stability is lost at a branch point; False keeps to the branch
        connected to the start (branch points are still located, and stability checked).

    Attributes
    ----------
    branch : dict
        {} on the branch connected to the start; after a switch: side, branch_point, mirror.
    special : list of SpecialPoint
        Branch points crossed, and located changes of stability ("flutter", "divergence",
        "quasi-static torsion" where it was lost, "restabilised" where it came back).
    stable : bool or None
        The stability of the last point reached, as far as the checks tell.
    checks : int
        Eigenvalue solves made.
    """

    def __init__(self, tr: Transcription, base: Scene, *, method: str = "auto", refine: bool = True,
                 side: int = 1, dynamics: Dynamics | None = None, check_every: int = 16,
                 switch: bool = True) -> None:
        self.path = Path(tr, base, method=method, refine=refine, track_sign=tr.variant.spatial)
        self.base, self.side, self.dynamics = base, side, dynamics or Dynamics()
        self.check_every = check_every
        self.switch = switch
        self.branch: dict = {}
        self.special: list[SpecialPoint] = []
        self.last_check: Checked | None = None
        self.stable: bool | None = None
        self.checks = 0
        self._since_check = 0
        self._seen = 0

    @property
    def tr(self) -> Transcription:
        return self.path.tr

    def rebase(self, tr: Transcription, w_last: np.ndarray | None = None) -> None:
        """Go on with a finer mesh (after :func:`rodnlp.core.finish` refined it)."""
        if tr is not self.path.tr and self.last_check is not None:
            lc = self.last_check
            self.last_check = Checked(lc.value, resample(self.path.tr, lc.w, tr), lc.stability)
        self.path.rebase(tr, w_last)

    # -- stability -----------------------------------------------------------
    def check(self, value: float, w: np.ndarray, *, locate: bool = True) -> Stability:
        """The stability at a point of the path (remembered; a change since the previous check
        with no branch point between is located)."""
        st = stability_at(self.tr, self.base.replace(cauchy=value), w, self.dynamics)
        self.checks += 1
        self._since_check = 0
        prev, self.last_check = self.last_check, Checked(value, np.array(w), st)
        if locate and prev is not None and prev.stability.stable != st.stable:
            self._locate_change(prev, self.last_check)
        self.stable = st.stable
        return st

    def _locate_change(self, a: Checked, b: Checked) -> None:
        """Bisection in ln C_Y between two checked points, each midpoint solved from the
        interpolated states of the bracket (the branch is smooth between them)."""
        ends = [a, b]
        method = corrector_method(self.tr, self.path.method)

        def left(x: float) -> bool:
            lo, hi = ends
            c = math.exp(x)
            t = (x - math.log(lo.value)) / (math.log(hi.value) - math.log(lo.value))
            sc = self.base.replace(cauchy=c)
            w, _ = solve_from(self.tr, sc, lo.w + t * (hi.w - lo.w), method)
            st = stability_at(self.tr, sc, w, self.dynamics)
            self.checks += 1
            on_left = st.stable == a.stability.stable
            ends[0 if on_left else 1] = Checked(c, w, st)
            return on_left, st.margin

        try:
            bracket_change(left, math.log(a.value), math.log(b.value), a.stability.margin,
                           b.stability.margin, tol=STABILITY_RTOL)
        except SolveError:
            pass
        lo, hi = sorted((ends[0].value, ends[1].value))
        kind = b.stability.kind if not b.stability.stable else "restabilised"
        self.special.append(SpecialPoint(kind, "cauchy", math.sqrt(lo * hi), lo, hi,
                                         branch=1 if self.branch else 0))

    @property
    def changes(self) -> list[SpecialPoint]:
        """The located changes of stability, in order."""
        return [s for s in self.special if s.kind != "branch point"]

    # -- walking ---------------------------------------------------------------
    def start(self, value: float, w: np.ndarray, *, check: bool = True) -> None:
        self.path.start(value, w)
        self._seen = 0
        if check:
            self.check(value, w)

    def to(self, value: float) -> tuple[np.ndarray, dict]:
        """Advance to C_Y = value on the stable branch; returns (w, stats) there."""
        was_stable = self.stable
        w, stats = self.path.natural_to(value)
        new = self.path.special[self._seen:]
        self._seen = len(self.path.special)
        self._since_check += 1
        for bp in new:
            self.special.append(SpecialPoint(bp.kind, bp.param, bp.value, bp.lo, bp.hi, bp.w,
                                             1 if self.branch else 0))
            st = self.check(value, w, locate=False)
            if self.switch and was_stable and not st.stable:
                got = self._switch(bp, value)
                if got is not None:
                    w, stats = got
                else:
                    self.special.append(SpecialPoint(st.kind, "cauchy", bp.value, bp.lo, bp.hi,
                                                     branch=1 if self.branch else 0))
        far = (self.last_check is not None
               and abs(math.log(value / self.last_check.value)) > CHECK_SPAN)
        if not new and self.check_every and (self._since_check >= self.check_every or far):
            self.check(value, w)
        return w, stats

    def _switch(self, bp: SpecialPoint, value: float):
        """Switch onto the ``side`` branch leaving bp and follow it to value; None if that fails
        or the new branch is unstable too (subcritical, say)."""
        tr = self.tr
        try:
            direction = side_direction(tr, self.base, bp.value, bp.w, self.side)
            starts = switch_branch(tr, self.base, bp.value, bp.w, direction, until=value)
            p = Path(tr, self.base, method=self.path.method, refine=self.path.refine,
                     track_sign=self.path.track_sign)
            p.start(starts[-2][0], starts[-2][1])
            p.extend(starts[-1][0], starts[-1][1])
            w, stats = p.natural_to(value)
        except (SolveError, np.linalg.LinAlgError):
            return None
        st = stability_at(tr, self.base.replace(cauchy=value), w, self.dynamics)
        self.checks += 1
        if not st.stable:
            return None
        self.path = p
        self._seen = len(p.special)
        self.branch = {"side": self.side, "branch_point": bp.value, "mirror": True}
        self.last_check = Checked(value, np.array(w), st)
        self.stable = True
        return w, stats


def stability_along(tr: Transcription, base: Scene, param: str, values, states, *,
                    dynamics: Dynamics | None = None, known: tuple = ()) -> tuple[list[Stability], list[SpecialPoint]]:
    """The stability of every point of a branch (values of ``param``, states on ``tr``), and the
    changes of stability between neighbours that no known special point explains (flutter,
    say), located in the continuation coordinate to :data:`STABILITY_RTOL`
    (:func:`rodnlp.numerics.bracket_change`)."""
    from ..numerics.point import coordinate, parameter
    dyn = dynamics or Dynamics()
    method = corrector_method(tr, "auto")
    sts = [stability_at(tr, base.with_value(param, float(v)), np.asarray(w), dyn)
           for v, w in zip(values, states)]
    found = []
    for i in range(1, len(sts)):
        a, b = sts[i - 1], sts[i]
        if a.stable == b.stable:
            continue
        lo_v, hi_v = sorted((values[i - 1], values[i]))
        if any(lo_v <= s.value <= hi_v for s in known):
            continue
        ends = [(coordinate(param, values[i - 1]), np.asarray(states[i - 1])),
                (coordinate(param, values[i]), np.asarray(states[i]))]

        def left(x: float) -> bool:
            (xa, wa), (xb, wb) = ends
            t = (x - xa) / (xb - xa)
            sc = base.with_value(param, parameter(param, x))
            w, _ = solve_from(tr, sc, wa + t * (wb - wa), method)
            st = stability_at(tr, sc, w, dyn)
            on_left = st.stable == a.stable
            ends[0 if on_left else 1] = (x, w)
            return on_left, st.margin

        try:
            bracket_change(left, ends[0][0], ends[1][0], a.margin, b.margin,
                           tol=STABILITY_RTOL * max(1.0, abs(ends[0][0])))
        except SolveError:
            pass
        lo, hi = sorted(parameter(param, x) for x, _ in ends)
        kind = b.kind if not b.stable else "restabilised"
        found.append(SpecialPoint(kind, param, 0.5 * (lo + hi), lo, hi))
    return sts, found
