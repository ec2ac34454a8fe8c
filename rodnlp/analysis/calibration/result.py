"""What a calibration returns: the calibrated specimen, the estimates with their intervals, the
residuals, what the data cannot tell, and the curves with the model's band."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ...lazy import pandas as pd
from ...model.scene import Specimen

__all__ = ["CalibrationResult", "CalibrationStats"]


@dataclass(frozen=True)
class CalibrationStats:
    """How the fit went."""

    status: int
    """scipy.optimize.least_squares' status (> 0: converged)."""
    message: str
    evaluations: int
    """Model evaluations (warm solves at every measured speed)."""
    jacobians: int
    """Exact Jacobians evaluated."""
    cpu_s: float
    restarts: int = 0
    """Fits restarted from fresh sweeps because the warm path had left the stable branch."""


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """A specimen calibrated against measurements (:func:`rodnlp.calibrate`).

    Attributes
    ----------
    specimen : Specimen
        The calibrated specimen (the fitted values put in, the rest as given).
    initial : Specimen
        The specimen the fit started from.
    estimates : DataFrame
        One row per fitted parameter: parameter, value, std_error, ci_low, ci_high (Wald
        intervals at ``level``, clipped to the bounds; with ``profile=True`` also profile_low,
        profile_high), initial, determined (False where the data do not determine it, or where
        the value is at a bound) and at_bound ("lower", "upper" or "": the data pull the value
        beyond that bound, and ``identifiability`` says so).
    correlation : DataFrame
        Correlations of the estimates (of their logarithms).
    covariance : DataFrame
        Covariance of the logarithms of the estimates.
    chi2, dof : float, int
        Sum of squared normalised residuals and its degrees of freedom (measurements minus
        fitted parameters).
    residuals : DataFrame
        One row per measurement: psi0, U, quantity, value (measured), std, model, residual
        (model - value), normalised (residual / std, or / the residual standard deviation when
        unweighted), branch and stable (of the model point, with the specimen's dynamics).
    singular_values : ndarray
        Of the scaled Jacobian d(normalised residual) / d ln(parameter), largest first.
    identifiability : tuple of str
        Plain statements of what the data do not determine (empty when they determine every
        parameter well).
    method : str
        The estimator and the kind of interval.
    level : float
    weighted : bool
        True when every measurement had a std.
    curves : DataFrame
        The model at the calibrated values on a fine speed grid per measured angle and
        quantity, with its band at ``level`` (psi0, U, quantity, model, band_low, band_high);
        computed when first asked for (a sweep with sensitivities per angle).
    stats : CalibrationStats
    """

    specimen: Specimen
    initial: Specimen
    estimates: pd.DataFrame
    correlation: pd.DataFrame
    covariance: pd.DataFrame = field(repr=False)
    chi2: float = 0.0
    dof: int = 0
    residuals: pd.DataFrame = field(default=None, repr=False)
    singular_values: np.ndarray = field(default=None, repr=False)
    identifiability: tuple = ()
    method: str = ""
    level: float = 0.95
    weighted: bool = True
    stats: CalibrationStats | None = None
    make_curves: object = field(default=None, repr=False, compare=False)
    """() -> the curves table (kept so that they are computed only when asked for)."""

    @cached_property
    def curves(self) -> pd.DataFrame:
        return self.make_curves()

    @property
    def table(self) -> pd.DataFrame:
        """The estimates (:attr:`estimates`)."""
        return self.estimates

    @property
    def reduced_chi2(self) -> float:
        """chi2 / dof: about 1 when the model explains the data to their stated errors."""
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    def plot(self, axes=None):
        """Model against data with the model's band (:func:`rodnlp.plot.calibration`)."""
        from ... import plot
        return plot.calibration(self, axes=axes)

    def _repr_html_(self) -> str:
        from ...htmlrepr import card
        rows = [("measurements", len(self.residuals)), ("chi^2 / dof", self.reduced_chi2)]
        return card(f"rodnlp calibration of {self.initial.name}", rows, "; ".join(self.identifiability),
                    self.estimates)

    def summary(self) -> str:
        """A readable report of the fit."""
        lines = [f"calibration of {self.initial.name} against {len(self.residuals)} measurements "
                 f"({self.method})",
                 f"  chi^2 = {self.chi2:.6g} on {self.dof} degrees of freedom (chi^2/dof = {self.reduced_chi2:.4g}); "
                 f"{self.stats.evaluations} model evaluations, {self.stats.jacobians} exact Jacobians, "
                 f"{self.stats.cpu_s:.2f} s CPU"]
        pct = f"{100 * self.level:g} %"
        for r in self.estimates.itertuples():
            at = getattr(r, "at_bound", "")
            ci = (f"[{r.ci_low:.6g}, {r.ci_high:.6g}]" if r.determined else
                  f"at its {at} bound, not determined" if at else "not determined")
            prof = (f", profile [{r.profile_low:.6g}, {r.profile_high:.6g}]"
                    if "profile_low" in self.estimates and r.determined else "")
            lines.append(f"  {r.parameter:<16s} = {r.value:.6g} +- {r.std_error:.3g}  ({pct}: {ci}{prof}; "
                         f"started at {r.initial:.6g})")
        for s in self.identifiability:
            lines.append(f"  note: {s}")
        bad = self.residuals[~self.residuals.stable.astype(bool)]
        if len(bad):
            lines.append(f"  {len(bad)} measurement(s) where the model is unstable (column `stable` of the "
                         "residuals): a real rod would not stay in that equilibrium")
        return "\n".join(lines)
