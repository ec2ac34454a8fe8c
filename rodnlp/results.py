"""The types every analysis returns.

* :class:`Equilibrium` -- one verified equilibrium: outputs, error estimate, how it was solved
  (:class:`~rodnlp.numerics.point.SolveStats`), how it was reached (:class:`BranchInfo`),
  whether it is stable (:class:`Stability`), and its states along s (``profile``);
* :class:`Stability` -- the verdict of the linearised dynamics at one equilibrium;
* :class:`SpecialPoint` -- a branch point, fold or change of stability on a path, with its
  kind (:class:`SpecialKind`), its bracket and whether it was located or only bracketed
  (:class:`PointStatus`);
* :class:`Branch` -- one continuation path as a table with its special points (the result of
  ``continue_in``, ``branch_points``, ``arclength``), and :class:`BifurcationDiagram`, a few
  branches together.  Every result exposes its rows as ``.table`` (a DataFrame).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType

import numpy as np

from .checks import arclengths
from .errors import StrEnum
from .lazy import pandas as pd
from .model import equations as M
from .model.scene import Dynamics, Scene, Segments
from .numerics.collocation import OUTPUTS, Discretisation
from .numerics.point import SolveStats, relative_error
from .numerics.problem import Problem, get_problem

__all__ = ["Equilibrium", "BranchInfo", "Stability", "SpecialKind", "PointStatus", "SpecialPoint", "Branch",
           "BifurcationDiagram", "SolveStats"]


class SpecialKind(StrEnum):
    """What happens at a special point of a path (compares equal to its value)."""

    BRANCH_POINT = "branch point"
    """det J changes sign and the branch goes on (a pitchfork, say)."""
    FOLD = "fold"
    """The continuation parameter turns back."""
    FLUTTER = "flutter"
    """Stability lost by a complex pair of the linearised dynamics crossing the imaginary axis."""
    DIVERGENCE = "divergence"
    """Stability lost by a real eigenvalue crossing zero."""
    QUASI_STATIC_TORSION = "quasi-static torsion"
    """Stability lost by the twist of the section with no polar inertia (infinite growth)."""
    RESTABILISED = "restabilised"
    """Stability regained."""
    SNAP = "snap"
    """A fold of the followed branch past which the rod snapped to another stable equilibrium
    (the point's ``note`` says from where to where)."""


class PointStatus(StrEnum):
    """How well a special point is known."""

    LOCATED = "located"
    """Its bracket was shrunk to the requested precision."""
    BRACKETED = "bracketed"
    """It lies in its bracket, but the location stopped early (a solve failed on the way):
    ``precision`` is the width reached and ``note`` says why."""


@dataclass(frozen=True)
class SpecialPoint:
    """A special point of a path.

    Attributes
    ----------
    kind : SpecialKind
    param : str
        The continuation parameter.
    value : float
        Its value at the point (the middle of the final bracket).
    lo, hi : float
        The final bracket (equal for a fold located by golden section).
    w : ndarray or None
        The state at the point (on the path's problem), for switching.
    branch : int
        The id of the branch it lies on (0 unless a diagram has several).
    status : PointStatus
    precision : float
        Width of the final bracket in the continuation coordinate (ln C_Y for C_Y).
    note : str
        Why the location stopped early (status ``bracketed``), else empty.
    """

    kind: SpecialKind
    param: str
    value: float
    lo: float
    hi: float
    w: np.ndarray | None = field(default=None, repr=False, compare=False)
    branch: int = 0
    status: PointStatus = PointStatus.LOCATED
    precision: float = math.nan
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", SpecialKind(self.kind))
        object.__setattr__(self, "status", PointStatus(self.status))

    def replace(self, **changes) -> "SpecialPoint":
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return SpecialPoint(**kw)

    def as_row(self) -> dict:
        """The point as a table row: kind, <param>, lo, hi, branch, status, precision."""
        return {"kind": str(self.kind), self.param: self.value, "lo": self.lo, "hi": self.hi,
                "branch": self.branch, "status": str(self.status), "precision": self.precision}


def special_table(points, param: str = "cauchy") -> pd.DataFrame:
    """Special points as a table (one row each; columns kind, <param>, lo, hi, branch, status,
    precision)."""
    return pd.DataFrame([s.as_row() for s in points],
                        columns=["kind", param, "lo", "hi", "branch", "status", "precision"])


@dataclass(frozen=True)
class Stability:
    """Whether an equilibrium would be kept: the verdict of the linearised dynamics.

    Attributes
    ----------
    stable : bool
        No eigenvalue with positive growth among the computed ones, and no hidden one (parity
        of det J).
    n_unstable : int
        Unstable modes found (a real eigenvalue, a complex pair, or a quasi-static torsional
        mode each count one).
    kind : str
        ``"stable"``, or how it is lost (:class:`SpecialKind`): ``"divergence"`` (a real
        eigenvalue > 0), ``"flutter"`` (a complex pair with positive real part),
        ``"quasi-static torsion"`` (infinite growth with j_z = 0); the worst one if several.
    growth : float
        Largest growth rate Re(sigma) (inf for quasi-static torsion), time unit T.
    least_stable : dict
        The row of the modes table with the largest growth.
    omega_1 : float
        Lowest circular frequency |Im sigma| of an oscillating mode (units 1/T).
    dynamics : Dynamics or None
        The dynamics that gave the verdict.
    growth_tol : float
        The threshold the verdict used (:class:`rodnlp.StabilityOptions`; a hundredth of it in
        the small-damping limit).
    marginal : bool
        Undamped dynamics only: stable undamped, but unstable under any small damping (the
        destabilisation paradox; ``kind`` is then ``"marginal"``).
    """

    stable: bool
    n_unstable: int
    kind: str
    growth: float
    least_stable: dict
    omega_1: float
    dynamics: Dynamics | None = None
    growth_tol: float = 1e-7
    marginal: bool = False

    @property
    def verdict(self) -> str:
        """The verdict in words, with the dynamics that gave it."""
        by = f" ({self.dynamics.label})" if self.dynamics is not None else ""
        if self.marginal:
            return ("marginal: stable undamped, but any small damping makes it flutter (the "
                    "destabilisation paradox)" + by)
        if self.stable:
            return "stable" + by
        return f"UNSTABLE: {self.kind}, {self.n_unstable} mode(s), largest growth {self.growth:.4g}" + by

    @property
    def margin(self) -> float:
        """How far the least stable mode is past the instability threshold: Re(sigma) minus
        growth_tol max(1, |sigma|) (positive exactly where that mode counts as unstable; inf
        for quasi-static torsion, nan where the missing mode is unknown).  Continuous along a
        branch, so it guides the location of a change of stability."""
        r = self.least_stable
        g = float(r.get("growth", self.growth)) if r else self.growth
        if not math.isfinite(g):
            return g
        return g - self.growth_tol * max(1.0, abs(complex(g, float(r.get("omega", 0.0)) if r else 0.0)))


@dataclass(frozen=True)
class BranchInfo:
    """How an equilibrium off the branch connected to the unloaded rod was reached."""

    side: int
    """+1 or -1: the branch taken past a pitchfork (+1: the tip goes to y > 0)."""
    branch_point: float
    """C_Y of the pitchfork where the path switched."""
    mirror: bool = True
    """The mirror image (side -side) is an equilibrium too."""
    snapped: bool = False
    """Reached by a snap past a fold at C_Y = ``branch_point`` (``side`` is then 0)."""
    note: str = ""
    """For a snap: where the rod was released and came to rest, from which tip to which."""

    @property
    def label(self) -> str:
        return f"snapped at C_Y = {self.branch_point:.6g}" if self.snapped else f"side {self.side:+d}"


def _frozen(d: Mapping | None) -> Mapping:
    return MappingProxyType(dict(d or {}))


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A verified equilibrium of the rod (read-only).

    Attributes
    ----------
    scene : Scene
        The loading case.
    problem : rodnlp.numerics.problem.Problem
        The discrete problem it was solved on (model variant and discretisation).
    w : ndarray, shape (n_w,)
        The NLP unknowns, interval by interval (see :mod:`rodnlp.numerics.collocation`); read-only.
    values : mapping
        Outputs R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s (dimensionless).
    stats : SolveStats
        How it was solved and verified.
    error : mapping
        Estimated absolute error of each output: the difference from a solve of degree
        d + 1 on the same mesh (empty if the estimate was switched off).
    branch : BranchInfo or None
        None on the branch connected to the unloaded rod; after switching at a pitchfork, the
        side taken and where.
    stability : Stability or None
        The verdict of the linearised dynamics (None where it was not asked for).
    """

    scene: Scene
    problem: Problem = field(repr=False)
    w: np.ndarray = field(repr=False)
    values: Mapping = field(default_factory=dict)
    stats: SolveStats | None = None
    error: Mapping = field(default_factory=dict)
    branch: BranchInfo | None = None
    stability: Stability | None = None

    def __post_init__(self) -> None:
        w = np.array(self.w, dtype=float)
        w.flags.writeable = False
        object.__setattr__(self, "w", w)
        for name in ("values", "error"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def __getstate__(self) -> dict:
        """Pickled without its built problem (CasADi functions); rebuilt when unpickled."""
        state = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "problem"}
        state["values"], state["error"] = dict(self.values), dict(self.error)
        state["key"] = (self.problem.variant, self.problem.disc)
        return state

    def __setstate__(self, state: dict) -> None:
        variant, disc = state.pop("key")
        for k, v in state.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "problem", get_problem(variant, disc))
        self.__post_init__()

    def replace(self, **changes) -> "Equilibrium":
        """A copy with some fields changed (e.g. ``branch`` or ``stability``)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return Equilibrium(**kw)

    # the problem ----------------------------------------------------------------
    @property
    def variant(self) -> M.Variant:
        """The model that was solved (the smallest exact one for the scene by default)."""
        return self.problem.variant

    @property
    def disc(self) -> Discretisation:
        """The collocation settings it ended on (after any refinement)."""
        return self.problem.disc

    @property
    def transcription(self):
        """The collocation system of :attr:`problem`."""
        return self.problem.tr

    # named outputs ---------------------------------------------------------
    @property
    def R(self) -> float:
        """Reconfiguration number, integral of sin(theta)^3 over s."""
        return self.values["R"]

    @property
    def x_tip(self) -> float:
        """Tip X coordinate / L (downstream)."""
        return self.values["x_tip"]

    @property
    def y_tip(self) -> float:
        """Tip Y coordinate / L (out of plane)."""
        return self.values["y_tip"]

    @property
    def z_tip(self) -> float:
        """Tip Z coordinate / L (along the undeformed rod)."""
        return self.values["z_tip"]

    @property
    def root_torque(self) -> float:
        """Root torque M(0) . e_Z in units (EI)_y / L."""
        return self.values["root_torque"]

    @property
    def root_twist(self) -> float:
        """Twist at the root tau(0) L."""
        return self.values["root_twist"]

    @property
    def alpha_s(self) -> float:
        """Root rotation of the spring (rad); 0 for a rigid clamp."""
        return self.values["alpha_s"]

    @property
    def max_error(self) -> float:
        """Largest estimated relative error over R and the tip coordinates (nan if none);
        see :func:`rodnlp.numerics.point.relative_error`."""
        return relative_error(self.values, self.error)

    @property
    def stable(self) -> bool | None:
        """The stability verdict (None where it was not computed)."""
        return None if self.stability is None else self.stability.stable

    # dense output ----------------------------------------------------------
    def profile(self, s: np.ndarray | int | None = None) -> pd.DataFrame:
        """Physical quantities along the rod as a DataFrame, one row per arclength.

        Parameters
        ----------
        s : array_like, float or int, optional
            Arclengths in [0, 1]; a float is one arclength (``profile(0.5)``: the middle), an
            int a number of equally spaced points (at least 2).  Default: every collocation
            point and mesh node.

        Returns
        -------
        DataFrame with columns s, x, y, z, N_x, N_y, T, kappa_x, kappa_y, tau,
        c11 ... c33 (rows of the frame e_x, e_y, e_z), sin_theta and M_Z (the internal moment
        about the fixed Z axis, units (EI)_y / L, from each point's own segment for a graded
        rod).  States are the collocation polynomials; x, y, z are their exact integrals of e_z.
        """
        tr = self.transcription
        s = arclengths("s", s, default=tr.points() if s is None else None)
        X = tr.dense(self.w, s)
        q = M.physical(self.variant, X.T)
        cols = {"s": s}
        cols.update(tr.positions(self.w, s))
        for name in ("N_x", "N_y", "T", "kappa_x", "kappa_y", "tau",
                     "c11", "c12", "c13", "c21", "c22", "c23", "c31", "c32", "c33"):
            v = np.asarray(q[name], dtype=float)
            cols[name] = np.broadcast_to(v, s.shape).copy()
        cols["sin_theta"] = np.sqrt(cols["c32"] ** 2 + cols["c33"] ** 2)
        local = tr.point_params(self.problem.params(self.scene), s)        # (len(s), 6)
        lam, eta = local[:, 1], local[:, 2]
        cols["M_Z"] = (cols["kappa_x"] / lam * cols["c13"] + cols["kappa_y"] * cols["c23"]
                       + cols["tau"] / eta * cols["c33"])
        return pd.DataFrame(cols)

    @property
    def table(self) -> pd.DataFrame:
        """The equilibrium as a one-row table (the columns of a sweep row, :meth:`row`), as
        every result has a ``.table``; along s it is :meth:`profile`."""
        return pd.DataFrame([self.row()])

    def row(self) -> dict:
        """Scene, outputs, error estimates and statistics as one flat dict (a sweep row).  A graded
        rod's lam and eta are numeric columns per segment, ``lam[0]``, ``lam[1]``, ...,
        root first, with its breaks ``break[0]``, ...  (:attr:`Scene.breaks`)."""
        r = {}
        for k, v in self.scene.as_dict().items():
            if isinstance(v, Segments):
                r.update({f"{k}[{i}]": x for i, x in enumerate(self.scene.segment_values(k))})
            else:
                r[k] = v
        r.update({f"break[{i}]": b for i, b in enumerate(self.scene.breaks)})
        r.update(self.values)
        for k, v in self.error.items():
            r[f"err_{k}"] = v
        st = self.stats
        r.update(model=self.variant.name, degree=self.disc.degree, intervals=self.disc.intervals,
                 method=str(st.method), iterations=st.iterations, residual=st.residual,
                 orthonormality=st.orthonormality, cpu_s=st.cpu_s)
        return r

    def summary(self) -> str:
        """A readable multi-line summary."""
        sc = self.scene
        lines = [f"rodnlp equilibrium  (model {self.variant.name}, degree {self.disc.degree}, "
                 f"{self.disc.intervals} intervals)",
                 f"  C_Y = {sc.cauchy:g}  lambda = {sc.lam:g}  eta = {sc.eta:g}  W = {sc.weight:g}  "
                 f"psi0 = {sc.psi0:g} deg  k_s L/(EI)_y = {sc.root_stiffness:g}"]
        for k in OUTPUTS:
            if k == "alpha_s" and sc.rigid_root:
                continue
            err = f"   (est. error {self.error[k]:.1e})" if k in self.error else ""
            lines.append(f"  {k:<12s} = {self.values[k] + 0.0: .12g}{err}")      # + 0.0: no "-0"
        st = self.stats
        lines.append(f"  solved by {st.method} in {st.iterations} iterations, "
                     f"residual {st.residual:.1e}, frame orthonormal to "
                     f"{st.orthonormality:.1e}, {1e3 * st.cpu_s:.1f} ms CPU")
        if self.branch and self.branch.snapped:
            lines.append(f"  snapped: {self.branch.note}")
        elif self.branch:
            lines.append(f"  on the side {self.branch.side:+d} branch past the branch point at C_Y = "
                         f"{self.branch.branch_point:.6g}; its mirror image (side {-self.branch.side:+d}) "
                         "is an equilibrium too")
        if sc.specimen is not None:
            lines.append(dimensional_line(self, sc.specimen))
        if self.stability is not None:
            lines.append(f"  {self.stability.verdict}")
        return "\n".join(lines)

    def plot(self, ax=None, sections: int = 10, **kw):
        """The centreline in 3-D with marks of the section's e_x direction (the twist);
        :func:`rodnlp.plot.shape`.  Returns the Axes."""
        from . import plot
        return plot.shape(self, ax=ax, sections=sections, **kw)

    def __repr__(self) -> str:
        v = self.values
        return (f"Equilibrium(R={v['R']:.6g}, x_tip={v['x_tip']:.6g}, y_tip={v['y_tip']:.6g}, "
                f"z_tip={v['z_tip']:.6g}, model={self.variant.name!r})")

    def _repr_html_(self) -> str:
        """The key numbers and the verdict, for Jupyter."""
        from .htmlrepr import card
        sc, v = self.scene, self.values
        rows = [("C_Y", sc.cauchy), ("lambda", sc.lam), ("eta", sc.eta), ("W", sc.weight), ("psi0 (deg)", sc.psi0)]
        rows += [(k, v[k]) for k in ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist") if k in v]
        if sc.specimen is not None:
            rows += list(sc.specimen.dimensional(v, sc.cauchy).items())[1:]
        if self.error:
            rows.append(("largest est. error", max(self.error.values())))
        rows.append(("model", f"{self.variant.name}, degree {self.disc.degree}, {self.disc.intervals} intervals"))
        note = self.stability.verdict if self.stability is not None else ""
        return card("rodnlp Equilibrium" + (f" of {sc.specimen.name}" if sc.specimen else ""), rows, note)


def dimensional_line(eq: "Equilibrium", specimen) -> str:
    """``specimen R3 at U = 20 m/s: drag 0.525 N, root torque -0.0152 N m, tip (...) mm``."""
    U = specimen.speed(eq.scene.cauchy)
    return (f"  specimen {specimen.name} at U = {U:.4g} m/s: drag {specimen.drag(eq.R, U):.6g} N, "
            f"root torque {specimen.torque(eq.root_torque):.6g} N m, tip "
            f"({specimen.length_mm(eq.x_tip):.3f}, {specimen.length_mm(eq.y_tip):.3f}, "
            f"{specimen.length_mm(eq.z_tip):.3f}) mm")


@dataclass(frozen=True)
class Branch:
    """One continuation path: one table row per point, and its special points.

    Attributes
    ----------
    param : str
        The continuation parameter.
    table : DataFrame
        One row per point: the parameter, the outputs (R, tips, root torque and twist,
        alpha_s), ``iterations``, ``step`` (the step that reached the point, in the
        continuation coordinate or in arclength), ``test_function`` (sign of det J),
        ``branch`` (an id) and, where stability was computed, ``stable``, ``n_unstable``,
        ``growth``.
    special : tuple of SpecialPoint
    states : tuple of ndarray
        The state w of each row (same order), on ``problem``.
    problem : Problem
    """

    param: str
    table: pd.DataFrame
    special: tuple = ()
    states: tuple = field(default=(), repr=False)
    problem: Problem | None = field(default=None, repr=False)

    @property
    def special_table(self) -> pd.DataFrame:
        """The special points as a table: kind, <param>, lo, hi, branch, status, precision."""
        return special_table(self.special, self.param)

    def _repr_html_(self) -> str:
        from .htmlrepr import card
        rows = [("parameter", self.param), ("rows", len(self.table))]
        rows += [(f"{sp.kind}", sp.value) for sp in self.special]
        return card("rodnlp Branch", rows, "", self.table)

    def plot(self, y: str = "y_tip", axes=None, **kw):
        """``y`` and R along the branch, stable solid, unstable dashed, special points marked
        (:func:`rodnlp.plot.branch`).  Returns the two Axes."""
        from . import plot
        return plot.branch(self, y=y, axes=axes, **kw)

    def to_frame(self) -> pd.DataFrame:
        """The rows as a DataFrame (:attr:`table`)."""
        return self.table

    def __len__(self) -> int:
        return len(self.table)


@dataclass(frozen=True)
class BifurcationDiagram:
    """The primary branch (id 0) and the branches switched onto at its first branch point."""

    branches: tuple

    @property
    def table(self) -> pd.DataFrame:
        """All branches' rows in one table (column ``branch``)."""
        return pd.concat([b.table for b in self.branches], ignore_index=True)

    @property
    def special_table(self) -> pd.DataFrame:
        """The special points of every branch (column ``branch``)."""
        return pd.concat([b.special_table for b in self.branches], ignore_index=True)

    @property
    def special(self) -> tuple:
        return tuple(s for b in self.branches for s in b.special)

    @property
    def primary(self) -> Branch:
        return self.branches[0]

    def plot(self, y: str = "y_tip", axes=None, **kw):
        """Every branch's ``y`` and R against C_Y (:func:`rodnlp.plot.branch`)."""
        from . import plot
        return plot.branch(self, y=y, axes=axes, **kw)

    def to_frame(self) -> pd.DataFrame:
        return self.table
