"""The solution type: an immutable, verified equilibrium with dense output along s."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from .lazy import pandas as pd

from .model import equations as M
from .numerics.collocation import OUTPUTS, Discretisation, Transcription, param_vector, transcription
from .errors import InputError
from .numerics.point import relative_error
from .model.scene import Scene

__all__ = ["Equilibrium"]

def _frozen(d: Mapping | None) -> Mapping:
    return MappingProxyType(dict(d or {}))


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A verified equilibrium of the rod (read-only).

    Attributes
    ----------
    scene : Scene
        The loading case.
    variant : rodnlp.model.Variant
        The model that was solved (the smallest exact one for the scene by default).
    disc : Discretisation
        The collocation settings.
    w : ndarray, shape (n_w,)
        The NLP unknowns, interval by interval (see :mod:`rodnlp.collocation`); read-only.
    values : mapping
        Outputs R, x_tip, y_tip, z_tip, root_torque, root_twist, alpha_s (NOTES.md units).
    stats : mapping
        method, iterations, solver status, residual, orthonormality, cpu time, and
        ``det_sign`` (sign of det J, the branch-point test function) where known.
    error : mapping
        Estimated absolute error of each output: the difference from a solve of degree
        d + 1 on the same mesh (empty if the estimate was switched off).
    branch : mapping
        How the equilibrium was reached, when it is not simply the branch connected to the
        unloaded rod: ``side`` (+1 / -1) and ``branch_point`` (C_Y) after switching at a
        pitchfork, ``mirror`` (True when the mirror image is an equilibrium too).
    """

    scene: Scene
    variant: M.Variant
    disc: Discretisation
    w: np.ndarray
    values: Mapping
    stats: Mapping
    error: Mapping = field(default_factory=dict)
    branch: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = np.array(self.w, dtype=float)
        w.flags.writeable = False
        object.__setattr__(self, "w", w)
        for name in ("values", "stats", "error", "branch"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def replace(self, **changes) -> "Equilibrium":
        """A copy with some fields changed (e.g. ``branch`` or ``stats``)."""
        kw = {f: getattr(self, f) for f in ("scene", "variant", "disc", "w", "values", "stats",
                                            "error", "branch")}
        kw.update(changes)
        return Equilibrium(**kw)

    # named outputs ---------------------------------------------------------
    @property
    def R(self) -> float:
        """Reconfiguration number, integral of sin(theta)^3 over s (Eq. 20)."""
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
        see :func:`relative_error`."""
        return relative_error(self.values, self.error)

    @property
    def transcription(self) -> Transcription:
        """The built transcription this equilibrium was solved on."""
        return transcription(self.variant, self.disc)

    # dense output ----------------------------------------------------------
    def profile(self, s: np.ndarray | int | None = None) -> pd.DataFrame:
        """Physical quantities along the rod as a DataFrame, one row per arclength.

        Parameters
        ----------
        s : array_like or int, optional
            Arclengths in [0, 1], or a number of equally spaced points.  Default:
            every collocation point and mesh node.

        Returns
        -------
        DataFrame with columns s, x, y, z, N_x, N_y, T, kappa_x, kappa_y, tau,
        c11 ... c33 (rows of the frame e_x, e_y, e_z), sin_theta and M_Z.
        States are the collocation polynomials; x, y, z are their exact integrals of e_z.
        """
        tr = self.transcription
        if s is None:
            s = tr.points()
        elif np.isscalar(s):
            s = np.linspace(0.0, 1.0, int(s))
        s = np.asarray(s, dtype=float)
        if s.ndim != 1 or np.any(~np.isfinite(s)) or np.any(s < 0) or np.any(s > 1):
            raise InputError("`s` must be a 1-D array of arclengths in [0, 1].", argument="s")
        X = tr.dense(self.w, s)
        q = M.physical(self.variant, X.T)
        cols = {"s": s}
        cols.update(tr.positions(self.w, s))
        for name in ("N_x", "N_y", "T", "kappa_x", "kappa_y", "tau",
                     "c11", "c12", "c13", "c21", "c22", "c23", "c31", "c32", "c33"):
            v = np.asarray(q[name], dtype=float)
            cols[name] = np.broadcast_to(v, s.shape).copy()
        cols["sin_theta"] = np.sqrt(cols["c32"] ** 2 + cols["c33"] ** 2)
        p = param_vector(self.scene)
        cols["M_Z"] = (cols["kappa_x"] / p[1] * cols["c13"] + cols["kappa_y"] * cols["c23"]
                       + cols["tau"] / p[2] * cols["c33"])
        return pd.DataFrame(cols)

    def row(self) -> dict:
        """Scene, outputs, error estimates and statistics as one flat dict (a sweep row)."""
        r = dict(self.scene.as_dict())
        r.update(self.values)
        for k, v in self.error.items():
            r[f"err_{k}"] = v
        r.update(model=self.variant.name, degree=self.disc.degree, intervals=self.disc.intervals,
                 method=str(self.stats["method"]),
                 iterations=self.stats["iterations"], residual=self.stats["residual"],
                 orthonormality=self.stats["orthonormality"], cpu_s=self.stats["cpu_s"])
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
            lines.append(f"  {k:<12s} = {self.values[k]: .12g}{err}")
        st = self.stats
        lines.append(f"  solved by {st['method']} in {st['iterations']} iterations, "
                     f"residual {st['residual']:.1e}, frame orthonormal to "
                     f"{st['orthonormality']:.1e}, {1e3 * st['cpu_s']:.1f} ms CPU")
        return "\n".join(lines)

    def __repr__(self) -> str:
        v = self.values
        return (f"Equilibrium(R={v['R']:.6g}, x_tip={v['x_tip']:.6g}, y_tip={v['y_tip']:.6g}, "
                f"z_tip={v['z_tip']:.6g}, model={self.variant.name!r})")
