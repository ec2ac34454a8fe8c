"""What a slowly loaded rod does past a fold of its equilibrium branch.

Past a fold the branch followed from the unloaded rod has no equilibrium near: a rod loaded
slowly through it leaves it dynamically.  :func:`after_fold` releases the rod at rest, in the
last equilibrium before the fold, under a load just past it (``C_fold (1 + SNAP_PAST)``) and
integrates its nonlinear motion (:func:`rodnlp.simulate`, the scene's dynamics) while, every
``CHECK_EVERY`` time units, a static Newton solve from the current configuration looks for
an equilibrium there; one found and verified stable (the same eigenvalue check as every
verdict) is where the rod snapped to.  If none is reached within ``SNAP_TIME`` (or the motion
is faster than the simulation can follow), :func:`after_fold` raises a :class:`SolveError`
that says so, with the motion's extent: on the folding scenes met so far the rod does not
come to rest (docs/guide/forward.md, "Past a fold").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SolveError, Stage
from ..model.scene import Dynamics
from ..numerics.point import solve_from
from ..options import Options
from ..results import Equilibrium
from .dynamics import simulate
from .stability import stability_at

__all__ = ["Snap", "after_fold", "SNAP_PAST", "SNAP_TIME", "CHECK_EVERY", "MAX_SNAPS"]

SNAP_PAST = 1e-2
"""The release load past the fold, relative: C_fold (1 + SNAP_PAST)."""
SNAP_TIME = 10.0
"""Time simulated at most, in units T (``specimen.time_unit`` seconds)."""
CHECK_EVERY = 1.0
"""Time between the static solves that look for the equilibrium the rod comes to."""
MAX_SNAPS = 3
"""Snaps of one solve or sweep."""


@dataclass(frozen=True)
class Snap:
    """A snap past a fold: the rod left the branch at ``fold`` and came to rest on another
    equilibrium, released at rest under C_Y = ``cauchy``, after time ``t`` (units T)."""

    fold: float
    cauchy: float
    t: float
    tip_from: tuple
    tip_to: tuple
    dynamics: str

    def describe(self, scene) -> str:
        f = ", ".join(f"{v:.4g}" for v in self.tip_from)
        g = ", ".join(f"{v:.4g}" for v in self.tip_to)
        return (f"the branch folds at {scene.where(self.fold)} and the rod snaps there: released at rest under "
                f"{scene.where(self.cauchy)} it came to rest after t = {self.t:.3g} T ({self.dynamics}), the tip "
                f"from ({f}) to ({g})")


def _tip(pb, w) -> tuple:
    tip = pb.tr.states(np.asarray(w))[-1]
    L = pb.layout.state
    return tuple(float(v) for v in tip[L.positions])


def after_fold(eq: Equilibrium, fold: float, dynamics: Dynamics, options: Options, *,
               progress: bool | None = None, t_max: float = SNAP_TIME) -> tuple:
    """Where the rod goes past the fold at C_Y = ``fold``, from ``eq`` (the branch's last
    equilibrium before it): ``(problem, w, Snap)`` with w the stable equilibrium it came to
    rest on at ``fold (1 + SNAP_PAST)`` (on the simulation's model, with position states) --
    or ``fold (1 - SNAP_PAST)`` for a branch followed towards smaller C_Y (``eq`` above the
    fold).

    Raises SolveError (stage ``continuation``) if the rod does not come to rest within
    ``t_max``, or its motion leaves what the simulation can follow.
    """
    down = eq.scene.cauchy > fold
    c = fold * (1.0 - SNAP_PAST if down else 1.0 + SNAP_PAST)
    scene = eq.scene.replace(cauchy=c)
    found: dict = {}
    nxt = [CHECK_EVERY]

    def monitor(t, w, pb) -> bool:
        if t < nxt[0]:
            return False
        nxt[0] = t + CHECK_EVERY
        try:
            w_s, _ = solve_from(pb, scene, w, "newton", options=options)
            st = stability_at(pb, scene, w_s, dynamics, options.stability)
        except (SolveError, np.linalg.LinAlgError):
            return False
        if not st.stable:
            return False
        found.update(w=w_s, t=t, pb=pb)
        return True

    released = (f"released at rest under {scene.where()}, 1 % {'below' if down else 'past'} the fold at "
                f"{eq.scene.where(fold)} "
                f"({dynamics.label}),")
    try:
        sim = simulate(eq, t_max, cauchy=c, dynamics=dynamics, rtol=1e-4, progress=progress, monitor=monitor,
                       max_steps=100_000)
    except SolveError as e:
        hint = ("; without rotary inertia the section's twist has no inertia and may flip at once: "
                "Dynamics(j_x=..., j_y=..., j_z=...) gives it some" if not dynamics.rotary else "")
        raise SolveError(f"{released} the rod moves faster than its simulation can follow ({e}){hint}; "
                         "no stable equilibrium was reached.  Try rodnlp.simulate(eq, t_end, cauchy=...) with "
                         "a smaller rtol to follow it.", stage=Stage.CONTINUATION, scene=scene) from None
    if not sim.stopped:
        last = sim.table[sim.table.t >= 0.5 * t_max]
        span = ", ".join(f"{k} {last[k].min():.3g} to {last[k].max():.3g}" for k in ("x_tip", "y_tip", "z_tip"))
        raise SolveError(
            f"{released} the rod does not come to rest: it keeps moving for the {t_max:g} T simulated ({span} over "
            "the second half), and no stable equilibrium was reached.  Try rodnlp.simulate(eq, t_end, cauchy=...) "
            "to follow its motion.", stage=Stage.CONTINUATION, scene=scene)
    pb = found["pb"]
    tip_from = tuple(float(eq.values[k]) for k in ("x_tip", "y_tip", "z_tip"))
    snap = Snap(fold, c, found["t"], tip_from, _tip(pb, found["w"]), dynamics.label)
    return pb, found["w"], snap
