"""Following the equilibrium a slowly varied load reaches: continuation that keeps to the
stable branch.

:class:`Follower` walks natural continuation in C_Y (:class:`rodnlp.analysis.continuation.Path`,
with the sign of det J tracked, so a step that jumps to another branch is rejected) and
watches the stability of the linearised dynamics (:mod:`rodnlp.analysis.stability`):

* at a branch point where the branch it is on loses stability (the pitchfork of the
  symmetric psi0 = 90 branch, say), it switches onto the branch that leaves the point on
  the requested ``side`` (+1: the tip goes to y > 0; the mirror, -1, is an equilibrium
  too) and goes on along that one;
* every ``check_every`` points, after every branch point and whenever C_Y has moved by
  more than ``check_span`` in ln C_Y since the last check (:class:`rodnlp.StabilityOptions`),
  it solves the eigenvalue problem; where stability changed between two checks without a
  branch point (flutter: a complex pair crossed the imaginary axis), the change is located
  by a secant / extrapolation search on the margin of the least stable mode, always keeping
  a bracket (:func:`rodnlp.numerics.search.bracket_change`).

It never leaves the branch it is on except by such a switch.  Where no stable branch
continues (flutter, a subcritical branch point, quasi-static torsional divergence) it
goes on along the unstable one and records where stability was lost (``changes``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolveError
from ..model.scene import Dynamics, Scene
from ..numerics.point import coordinate, corrector_method, log_coordinate, parameter, resample, solve_from
from ..numerics.problem import Problem
from ..numerics.search import bracket_change
from ..options import DEFAULT, Options
from ..results import Branch, BranchInfo, PointStatus, SpecialKind, SpecialPoint, Stability
from .continuation import Path
from .stability import check_dynamics, stability_at
from .switching import null_vector, switch_branch

__all__ = ["Checked", "Follower", "side_direction", "stability_along", "with_stability"]


@dataclass(frozen=True)
class Checked:
    """A point whose stability was computed."""

    value: float
    w: np.ndarray = field(repr=False)
    stability: Stability


def side_direction(pb: Problem, scene: Scene, c_star: float, w_star: np.ndarray, side: int) -> int:
    """The sign to give the null vector phi at a branch point so that the branch leaving along
    it has its tip on ``side`` (+1: y_tip > 0), from the change of y_tip along phi (of the
    root twist if y_tip does not move)."""
    p = pb.params(scene.replace(cauchy=c_star))
    phi = null_vector(pb, w_star, p)
    y0 = pb.tr.values(w_star, p)
    y1 = pb.tr.values(w_star + 1e-6 * phi, p)
    dy = y1["y_tip"] - y0["y_tip"]
    if abs(dy) < 1e-12:
        dy = y1["root_twist"] - y0["root_twist"]
    return side if dy >= 0 else -side


def _change_kind(a: Stability, b: Stability) -> SpecialKind:
    """The kind of a change of stability from a to b: how it is lost, or restabilised."""
    return SpecialKind(b.kind) if not b.stable else SpecialKind.RESTABILISED


def _locate(probe, xa: float, xb: float, a: Stability, b: Stability, tol: float, ends: list):
    """bracket_change between two checked points; (status, note) of the result: ``located``, or
    ``bracketed`` with the error where a probe's solve failed (``ends`` then holds the bracket
    reached)."""
    try:
        bracket_change(probe, xa, xb, a.margin, b.margin, tol=tol)
    except SolveError as e:
        return PointStatus.BRACKETED, str(e)
    return PointStatus.LOCATED, ""


class Follower:
    """Natural continuation in C_Y that follows the stable equilibrium (module docstring).

    Parameters
    ----------
    pb, base, method, refine
        As for :class:`rodnlp.analysis.continuation.Path` (``base`` is the scene family).
    side : {+1, -1}
        The branch to take past a pitchfork.
    dynamics : Dynamics
        Inertia and damping of the stability checks.
    check_every : int or None
        Also solve the eigenvalue problem every this many points (0: only at the start and
        after branch points; None: ``options.stability.check_every``).
    switch : bool
        Switch branches where stability is lost at a branch point; False keeps to the branch
        connected to the start (branch points are still located, and stability checked).
    options : Options

    Attributes
    ----------
    branch : BranchInfo or None
        None on the branch connected to the start; after a switch: side, branch_point, mirror.
    special : list of SpecialPoint
        Branch points crossed, and located changes of stability (flutter, divergence,
        quasi-static torsion where it was lost, restabilised where it came back).
    stable : bool or None
        The stability of the last point reached, as far as the checks tell.
    checks : int
        Eigenvalue solves made.
    """

    def __init__(self, pb: Problem, base: Scene, *, method: str = "auto", refine: bool = True,
                 side: int = 1, dynamics: Dynamics | None = None, check_every: int | None = None,
                 switch: bool = True, options: Options = DEFAULT) -> None:
        self.options = options
        self.path = Path(pb, base, method=method, refine=refine, track_sign=pb.variant.spatial,
                         options=options)
        self.base, self.side, self.dynamics = base, side, check_dynamics(dynamics, scene=base)
        self.check_every = options.stability.check_every if check_every is None else check_every
        self.switch = switch
        self.branch: BranchInfo | None = None
        self.special: list[SpecialPoint] = []
        self.last_check: Checked | None = None
        self.stable: bool | None = None
        self.checks = 0
        self._since_check = 0
        self._seen = 0
        self._why = ""

    @property
    def pb(self) -> Problem:
        return self.path.pb

    def rebase(self, pb: Problem, w_last: np.ndarray | None = None) -> None:
        """Go on with a finer mesh (after the error estimate refined it)."""
        if pb is not self.path.pb and self.last_check is not None:
            lc = self.last_check
            self.last_check = Checked(lc.value, resample(self.path.pb, lc.w, pb), lc.stability)
        self.path.rebase(pb, w_last)

    # -- stability -----------------------------------------------------------
    def _stability(self, value: float, w: np.ndarray) -> Stability:
        self.checks += 1
        return stability_at(self.pb, self.base.replace(cauchy=value), w, self.dynamics,
                            self.options.stability)

    def check(self, value: float, w: np.ndarray, *, locate: bool = True) -> Stability:
        """The stability at a point of the path (remembered; a change since the previous check
        with no branch point between is located)."""
        st = self._stability(value, w)
        self._since_check = 0
        prev, self.last_check = self.last_check, Checked(value, np.array(w), st)
        if locate and prev is not None and prev.stability.stable != st.stable:
            self._locate_change(prev, self.last_check)
        self.stable = st.stable
        return st

    def _locate_change(self, a: Checked, b: Checked) -> None:
        """Locate a change of stability between two checked points in ln C_Y, each probe solved
        from the interpolated states of the bracket (the branch is smooth between them)."""
        ends = [a, b]
        method = corrector_method(self.pb, self.path.method)
        # in ln C_Y; linearly when the bracket starts at zero load (a sweep from C_Y = 0)
        fwd, inv = (math.log, math.exp) if min(a.value, b.value) > 0 else (float, float)

        def probe(x: float):
            lo, hi = ends
            c = inv(x)
            t = (x - fwd(lo.value)) / (fwd(hi.value) - fwd(lo.value))
            sc = self.base.replace(cauchy=c)
            w, _ = solve_from(self.pb, sc, lo.w + t * (hi.w - lo.w), method, options=self.options)
            st = self._stability(c, w)
            on_left = st.stable == a.stability.stable
            ends[0 if on_left else 1] = Checked(c, w, st)
            return on_left, st.margin

        status, note = _locate(probe, fwd(a.value), fwd(b.value), a.stability, b.stability,
                               self.options.stability.locate_rtol, ends)
        lo, hi = sorted((ends[0].value, ends[1].value))
        at, prec = (math.sqrt(lo * hi), math.log(hi / lo)) if lo > 0 else (0.5 * hi, math.inf)
        self.special.append(SpecialPoint(_change_kind(a.stability, b.stability), "cauchy", at,
                                         lo, hi, branch=1 if self.branch else 0, status=status,
                                         precision=prec, note=note))

    @property
    def changes(self) -> list[SpecialPoint]:
        """The located changes of stability, in order."""
        return [s for s in self.special if s.kind not in (SpecialKind.BRANCH_POINT, SpecialKind.FOLD, SpecialKind.SNAP)]

    # -- walking ---------------------------------------------------------------
    def start(self, value: float, w: np.ndarray, *, check: bool = True) -> None:
        self.path.start(value, w)
        self._seen = 0
        if check:
            self.check(value, w)

    def to(self, value: float):
        """Advance to C_Y = value on the stable branch; returns (w, stats) there."""
        was_stable = self.stable
        w, stats = self.path.natural_to(value)
        new = self.path.special[self._seen:]
        self._seen = len(self.path.special)
        self._since_check += 1
        for bp in new:
            self.special.append(bp.replace(branch=1 if self.branch else 0))
            st = self.check(value, w, locate=False)
            if self.switch and was_stable and not st.stable:
                got = self._switch(bp, value)
                if got is not None:
                    w, stats = got
                else:
                    self.special.append(SpecialPoint(st.kind, "cauchy", bp.value, bp.lo, bp.hi,
                                                     branch=1 if self.branch else 0, status=bp.status,
                                                     precision=bp.precision, note=self._why))
        last = None if self.last_check is None else self.last_check.value
        far = last is not None and (abs(math.log(value / last)) > self.options.stability.check_span
                                    if min(value, last) > 0 else value != last)   # from zero load: check once
        if not new and self.check_every and (self._since_check >= self.check_every or far):
            self.check(value, w)
        return w, stats

    def _switch(self, bp: SpecialPoint, value: float):
        """Switch onto the ``side`` branch leaving bp and follow it to value; None if that fails
        or the new branch is unstable too (subcritical, say)."""
        pb = self.pb
        try:
            direction = side_direction(pb, self.base, bp.value, bp.w, self.side)
            starts = switch_branch(pb, self.base, bp.value, bp.w, direction, until=value, options=self.options)
            p = Path(pb, self.base, method=self.path.method, refine=self.path.refine,
                     track_sign=self.path.track_sign, options=self.options)
            p.start(starts[-2][0], starts[-2][1])
            p.extend(starts[-1][0], starts[-1][1])
            w, stats = p.natural_to(value)
        except (SolveError, np.linalg.LinAlgError) as e:
            self._why = f"switching onto the side {self.side:+d} branch failed: {e}"
            return None             # the caller records where stability was lost, and why
        st = self._stability(value, w)
        if not st.stable:
            self._why = f"the side {self.side:+d} branch is unstable too ({st.kind})"
            return None
        self.path = p
        self._seen = len(p.special)
        self.branch = BranchInfo(self.side, bp.value, True)
        self.last_check = Checked(value, np.array(w), st)
        self.stable = True
        return w, stats


def stability_along(pb: Problem, base: Scene, param: str, values, states, *,
                    dynamics: Dynamics | None = None, known: tuple = (),
                    options: Options = DEFAULT) -> tuple[list[Stability], list[SpecialPoint]]:
    """The stability of every point of a branch (values of ``param``, states on ``pb``), and the
    changes of stability between neighbours that no known special point explains (flutter,
    say), located in the continuation coordinate to ``options.stability.locate_rtol``."""
    dyn = check_dynamics(dynamics, scene=base)
    method = corrector_method(pb, "auto")
    sts = [stability_at(pb, base.with_value(param, float(v)), np.asarray(w), dyn, options.stability)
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

        def probe(x: float):
            (xa, wa), (xb, wb) = ends
            t = (x - xa) / (xb - xa)
            sc = base.with_value(param, parameter(param, x))
            w, _ = solve_from(pb, sc, wa + t * (wb - wa), method, options=options)
            st = stability_at(pb, sc, w, dyn, options.stability)
            on_left = st.stable == a.stable
            ends[0 if on_left else 1] = (x, w)
            return on_left, st.margin

        # to locate_rtol in the coordinate: absolute in ln C_Y (ln eta, ...), relative otherwise
        scale = 1.0 if log_coordinate(param) else max(1.0, abs(ends[0][0]))
        status, note = _locate(probe, ends[0][0], ends[1][0], a, b, options.stability.locate_rtol * scale, ends)
        lo, hi = sorted(parameter(param, x) for x, _ in ends)
        found.append(SpecialPoint(_change_kind(a, b), param, 0.5 * (lo + hi), lo, hi, status=status,
                                  precision=abs(ends[1][0] - ends[0][0]), note=note))
    return sts, found


def with_stability(branch: Branch, scene: Scene, dynamics: Dynamics | None = None,
                   branch_id: int = 0, options: Options = DEFAULT, values=None) -> Branch:
    """The branch with columns ``stable``, ``n_unstable``, ``growth`` (an eigenvalue solve of the
    linearised dynamics at every row) and, among its special points, the changes of stability
    no branch point explains (flutter), located by a bracketed secant /
    extrapolation search on the margin of the least stable mode (numerics.bracket_change).
    ``values``: the parameter's value at every row (default: the table's ``param`` column; a
    segment's value ``lam[1]`` has none)."""
    values = branch.table[branch.param].to_numpy() if values is None else np.asarray(values, float)
    sts, found = stability_along(branch.problem, scene, branch.param, values, branch.states,
                                 dynamics=dynamics, known=branch.special, options=options)
    t = branch.table.copy()
    t["stable"] = [st.stable for st in sts]
    t["n_unstable"] = [st.n_unstable for st in sts]
    t["growth"] = [st.growth for st in sts]
    special = branch.special + tuple(f.replace(branch=branch_id) for f in found)
    return Branch(branch.param, t, special, branch.states, branch.problem)
