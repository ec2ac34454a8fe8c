"""The model at the measurements, and its exact Jacobian in the fitted parameters.

For each angle of incidence the measured speeds are visited in increasing order.  The first
evaluation is a sweep in U that follows the stable branch (past a pitchfork the side +1
branch); later ones start each point from the equilibrium of the previous evaluation (the
parameters moved a little), so an evaluation costs a warm Newton solve per speed.  The
Jacobian d(model)/d(ln parameter) comes from the implicit-function sensitivities of each
equilibrium with the specimen's chain rule (:func:`rodnlp.sensitivities`).

Past a pitchfork (psi0 = 90) the mirror branch is an equilibrium too: each speed uses the
side its data are on (the sign of the measured y_tip, else of the torque), i.e. y_tip and the
torque change sign with their derivatives.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...errors import SolveError, StabilityWarning
from ...lazy import pandas as pd
from ...model.scene import Specimen
from ...options import Options
from ..forward import solve, sweep
from ..sensitivity import sensitivities

__all__ = ["SpecimenModel", "MIRRORED"]

MIRRORED = ("y_tip_mm", "torque_Nm")
"""The quantities that change sign on the mirror branch past a pitchfork."""


class SpecimenModel:
    """The model values at a set of measurements as a function of ln(parameters)."""

    def __init__(self, specimen: Specimen, data: pd.DataFrame, fit: tuple, options: Options,
                 disc=None) -> None:
        self.base, self.data, self.fit, self.options, self.disc = specimen, data, fit, options, disc
        self.angles = sorted(set(data.psi0))
        self.speeds = {a: np.array(sorted(set(data.U[data.psi0 == a]))) for a in self.angles}
        self.eqs: dict = {}                              # angle -> equilibria at the last evaluation
        self.x_eqs = None                                # the ln-parameters they are of
        self.evaluations = 0
        # where each measurement sits: (angle, speed index), and the sign of its side
        self.where = [(a, int(np.searchsorted(self.speeds[a], u))) for a, u in zip(data.psi0, data.U)]
        self.sides = self._sides()
        self.points: dict = {}                           # (angle, speed index) -> measurement rows
        for i, key in enumerate(self.where):
            self.points.setdefault(key, []).append(i)

    def _sides(self) -> dict:
        """(angle, speed index) -> -1 where the data at that point lie on the mirror side."""
        out = {}
        for key in set(self.where):
            rows = [i for i, w in enumerate(self.where) if w == key]
            sign = 0.0
            for q in MIRRORED:
                v = [self.data.value.iloc[i] for i in rows if self.data.quantity.iloc[i] == q]
                if v and v[0] != 0:
                    sign = math.copysign(1.0, v[0])
                    break
            out[key] = -1.0 if sign < 0 else 1.0
        return out

    def specimen(self, x: np.ndarray) -> Specimen:
        """The specimen with the fitted parameters exp(x)."""
        return self.base.with_values(**{k: float(math.exp(v)) for k, v in zip(self.fit, x)})

    def _sweep(self, sp: Specimen, a: float, stability: bool = False):
        """A sweep in U at angle a; stability is followed where branches can exchange it (psi0 = 90,
        the pitchfork) or when asked (the final verdicts)."""
        eqs = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            df = sweep(sp, speed=self.speeds[a], psi0=a, disc=self.disc, error_estimate=False, tol=None,
                       stability=stability or a == 90.0, callback=eqs.append, options=self.options)
        return eqs, df

    def _warm(self, sp: Specimen, a: float) -> list:
        out = []
        for u, eq in zip(self.speeds[a], self.eqs[a]):
            new = solve(sp.scene(U=float(u), psi0=a), guess=eq, disc=self.disc, error_estimate=False,
                        tol=None, check_stability=False, options=self.options)
            out.append(new.replace(branch=eq.branch))          # the same branch, a little moved
        return out

    def solve(self, x: np.ndarray) -> None:
        """The equilibria at ln-parameters x (warm from the last ones, else a sweep)."""
        if self.x_eqs is not None and np.array_equal(x, self.x_eqs):
            return
        sp = self.specimen(x)
        for a in self.angles:
            if a in self.eqs:
                try:
                    self.eqs[a] = self._warm(sp, a)
                    continue
                except SolveError:
                    pass                                  # too far from the last state: sweep again
            self.eqs[a] = self._sweep(sp, a)[0]
        self.x_eqs = np.array(x)
        self.evaluations += 1

    def values(self, x: np.ndarray) -> np.ndarray:
        """The model value of every measurement (data order, SI units)."""
        self.solve(x)
        sp = self.specimen(x)
        out = np.empty(len(self.data))
        for i, ((a, k), q) in enumerate(zip(self.where, self.data.quantity)):
            eq = self.eqs[a][k]
            v = sp.dimensional(eq.values, eq.scene.cauchy)[q]
            out[i] = -v if (q in MIRRORED and self.sides[(a, k)] < 0 and eq.branch is not None) else v
        return out

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(model value) / d(ln parameter), shape (measurements, parameters), exact."""
        self.solve(x)
        sp = self.specimen(x)
        J = np.empty((len(self.data), len(self.fit)))
        for key, rows in self.points.items():
            a, k = key
            eq = self.eqs[a][k]
            ld = sensitivities(eq, sp, options=self.options).log_derivatives
            block = ld.loc[[self.data.quantity.iloc[i] for i in rows], list(self.fit)].to_numpy(float)
            for i, row in zip(rows, block):
                q = self.data.quantity.iloc[i]
                J[i] = -row if (q in MIRRORED and self.sides[key] < 0 and eq.branch is not None) else row
        return J

    def final(self, x: np.ndarray):
        """Fresh stable-branch sweeps at x, and the stability of every measured point with the
        specimen's own dynamics (its own verdict, not a copied one): (values, branch labels,
        stable flags, the fresh equilibria)."""
        from ..stability import stability_at
        sp = self.specimen(x)
        dyn = sp.dynamics()
        vals, branch, stable = np.empty(len(self.data)), [None] * len(self.data), [None] * len(self.data)
        fresh = {a: self._sweep(sp, a)[0] for a in self.angles}
        verdict = {}
        for i, ((a, k), q) in enumerate(zip(self.where, self.data.quantity)):
            eq = fresh[a][k]
            v = sp.dimensional(eq.values, eq.scene.cauchy)[q]
            mirror = q in MIRRORED and self.sides[(a, k)] < 0 and eq.branch is not None
            vals[i] = -v if mirror else v
            label = eq.branch.label if eq.branch is not None else "connected"
            branch[i] = label.replace("+1", "-1") if self.sides[(a, k)] < 0 and eq.branch is not None else label
            if (a, k) not in verdict:
                verdict[(a, k)] = stability_at(eq.problem, eq.scene, np.asarray(eq.w), dyn,
                                               self.options.stability).stable
            stable[i] = verdict[(a, k)]
        return vals, branch, stable, fresh
