"""Calibration: the specimen's rigidities and drag coefficient that best explain measurements.

Weighted least squares, r_i = (model_i - value_i) / std_i, over the logarithms of the fitted
parameters (they stay positive), by scipy's trust-region reflective least squares with the
exact Jacobian of :class:`.model.SpecimenModel` (implicit-function sensitivities of every
model point).  Without std the fit is unweighted and the residual variance estimates the
noise.  Intervals: Wald intervals from the Gauss-Newton covariance (J^T J)^-1 of the
logarithms (scaled by the residual variance when unweighted, with Student's t quantile), and
optionally profile-likelihood intervals (the other parameters re-fitted along each one).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import warnings
from collections.abc import Mapping

import numpy as np

from ...numerics.blas import blas_limited
from ...checks import flag, real, show
from ...errors import InputError, SolveError, StabilityWarning, Stage
from ...lazy import pandas as pd, scipy_optimize as optimize, scipy_stats as stats
from ...model.scene import Specimen
from ...model.scene import specimen as get_specimen
from ...options import Options, check_options
from ..sensitivity import sensitivity_sweep
from .data import read_measurements
from .model import MIRRORED, SpecimenModel
from .result import CalibrationResult, CalibrationStats

__all__ = ["calibrate", "FITTABLE", "LOSSES"]

FITTABLE = ("EI_x", "EI_y", "GJ", "C_D", "root_stiffness")
"""What can be fitted (and a graded specimen's EI_x[i], GJ[i])."""
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
"""scipy's losses; anything but linear down-weights outliers (robust fit)."""


def _check(specimen, fit, bounds, level, loss, n_data):
    if isinstance(specimen, str):
        specimen = get_specimen(specimen)
    if not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen or a built-in name, got {type(specimen).__name__}.",
                         argument="specimen")
    known = specimen.rigidities()
    if isinstance(fit, str):
        fit = tuple(f.strip() for f in fit.split(",") if f.strip())
    if not isinstance(fit, (tuple, list)) or not all(isinstance(f, str) for f in fit):
        raise InputError(f"`fit` must be parameter names (a sequence of str, or one comma-separated str) among "
                         f"{', '.join(known)}, got {fit!r}.", argument="fit")
    fit = tuple(fit)
    if not fit or len(set(fit)) != len(fit):
        raise InputError(f"`fit` must name distinct parameters among {', '.join(known)}, got {fit!r}.",
                         argument="fit")
    for k in fit:
        if k not in known:
            why = (" (a rigid clamp has no root stiffness to fit: give the specimen a root_stiffness)"
                   if k == "root_stiffness" else "")
            raise InputError(f"`fit`: {k!r} is not a parameter of specimen {specimen.name}; choose among "
                             f"{', '.join(known)}{why}.", argument="fit")
    if n_data <= len(fit):
        raise InputError(f"{n_data} measurement(s) cannot determine {len(fit)} parameters.", argument="data")
    level = real("level", level, lo=0.5, hi=1.0, hi_open=True, what="the confidence level of the intervals")
    if loss not in LOSSES:
        raise InputError(f"`loss` must be one of {', '.join(LOSSES)}, got {loss!r}.", argument="loss")
    if bounds is not None and not isinstance(bounds, Mapping):
        raise InputError(f"`bounds` must be a dict {{name: (lower, upper)}}, got {type(bounds).__name__} "
                         f"{show(bounds)}.", argument="bounds")
    bounds = dict(bounds or {})
    lo, hi = [], []
    for k in fit:
        b = bounds.pop(k, (known[k] / 100.0, known[k] * 100.0))
        try:
            a, c = float(b[0]), float(b[1])
        except (TypeError, ValueError, IndexError):
            raise InputError(f"`bounds[{k!r}]` must be a pair (lower, upper), got {b!r}.", argument="bounds") from None
        if not (0 < a < known[k] < c < math.inf):
            raise InputError(f"`bounds[{k!r}]` must hold the start value {known[k]:g} strictly inside a "
                             f"positive range, got {b!r}.", argument="bounds")
        lo.append(math.log(a))
        hi.append(math.log(c))
    if bounds:
        raise InputError(f"`bounds` names {sorted(bounds)[0]!r}, which is not fitted.", argument="bounds")
    return specimen, fit, np.array(lo), np.array(hi), level


class _Objective:
    """Normalised residuals and their Jacobian, with a progress line."""

    def __init__(self, model: SpecimenModel, data: pd.DataFrame, weighted: bool, progress: bool) -> None:
        self.model, self.value = model, data.value.to_numpy(float)
        self.w = 1.0 / data["std"].to_numpy(float) if weighted else np.ones(len(data))
        self.progress, self.njev, self.fixed = progress, 0, None

    def full(self, x):
        return x if self.fixed is None else np.insert(x, self.fixed[0], self.fixed[1])

    def residuals(self, x):
        r = (self.model.values(self.full(x)) - self.value) * self.w
        if self.progress:
            print(f"\r  calibrate: evaluation {self.model.evaluations}, chi^2 = {float(r @ r):.6g}   ",
                  end="", file=sys.stderr, flush=True)
        return r

    def jacobian(self, x):
        self.njev += 1
        J = self.model.jacobian(self.full(x)) * self.w[:, None]
        return J if self.fixed is None else np.delete(J, self.fixed[0], axis=1)


def _least_squares(obj: _Objective, x0, lo, hi, loss):
    try:
        return optimize.least_squares(obj.residuals, x0, jac=obj.jacobian, bounds=(lo, hi), method="trf",
                                      loss=loss, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    except SolveError as e:
        raise SolveError(f"the calibration could not solve the model on the way ({e}); narrow `bounds` or "
                         "start nearer.", stage=Stage.CONTINUATION, iterate=e.iterate) from None


def _identifiability(Jw: np.ndarray, fit: tuple, data: pd.DataFrame, sigma: float) -> tuple:
    """The singular values of the scaled Jacobian and plain statements of what is not determined:
    a direction whose 1-sigma uncertainty in ln units exceeds 1 (a factor e), or that is
    numerically null."""
    U_, s, Vt = np.linalg.svd(Jw, full_matrices=False)
    notes, undetermined = [], set()
    for k in range(len(s)):
        spread = sigma / s[k] if s[k] > 1e-12 * max(s[0], 1e-300) else math.inf
        if spread <= 1.0:
            continue
        v = Vt[k]
        big = [(fit[j], v[j]) for j in np.argsort(-np.abs(v)) if abs(v[j]) >= 0.3]
        how = "at all" if math.isinf(spread) else f"(1-sigma uncertainty of a factor {math.exp(min(spread, 700)):.3g})"
        if len(big) == 1:
            notes.append(f"the data do not determine {big[0][0]} {how}.")
            undetermined.add(big[0][0])
        else:
            combo = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.2f} ln {n}" for n, c in big).lstrip("+ ")
            notes.append(f"the data do not determine the combination {combo} {how}; fix one of "
                         f"{', '.join(n for n, _ in big)} or add measurements that separate them.")
            if math.isinf(spread):
                undetermined.update(n for n, _ in big)
    planar = set(data.psi0) == {0.0}
    twist = [k for k in fit if k.split("[")[0] in ("EI_x", "GJ")]
    if planar and twist:
        notes.append(f"every measurement is at psi0 = 0, where the rod bends in its plane without twisting: "
                     f"drag and tips there do not depend on {' or '.join(twist)}; measure at psi0 > 0 or fix them.")
    return s, tuple(notes), undetermined


def _profile_bounds(obj: _Objective, x_hat, j, lo, hi, loss, threshold, chi_min, step):
    """Profile-likelihood interval of parameter j (ln units): where the re-fitted chi^2 exceeds
    its minimum by ``threshold``."""
    free = np.delete(np.arange(len(x_hat)), j)
    out = []
    for side in (-1.0, 1.0):
        start = [np.delete(x_hat, j)]

        def excess(t):
            xj = x_hat[j] + side * t
            obj.fixed = (j, xj)
            r = optimize.least_squares(obj.residuals, start[0], jac=obj.jacobian, bounds=(lo[free], hi[free]),
                                       method="trf", loss=loss, xtol=1e-8, ftol=1e-8, max_nfev=60) \
                if len(free) else None
            res = r.fun if r is not None else obj.residuals(np.zeros(0))
            if r is not None:
                start[0] = r.x
            return float(res @ res) - chi_min - threshold

        limit = (x_hat[j] - lo[j]) if side < 0 else (hi[j] - x_hat[j])
        # start at the Wald half-width, where a nearly linear model crosses, and bracket from there
        t1 = min(step, limit)
        e1 = excess(t1)
        if e1 < 0:
            t0 = t1
            while e1 < 0 and t1 < limit:
                t0, t1 = t1, min(1.5 * t1, limit)
                e1 = excess(t1)
            t = side * (math.inf if e1 < 0 else optimize.brentq(excess, t0, t1, xtol=1e-3 * step))
        else:
            t0 = t1
            while e1 >= 0 and t0 > 1e-3 * step:
                t1, t0 = t0, 0.67 * t0
                e1 = excess(t0)
            t = side * (optimize.brentq(excess, t0, t1, xtol=1e-3 * step) if e1 < 0 else t0)
        out.append(t)
        obj.fixed = None
    return x_hat[j] + out[0], x_hat[j] + out[1]


def _curves(model: SpecimenModel, sp: Specimen, data: pd.DataFrame, fit: tuple, cov: np.ndarray, q: float):
    """The calibrated model on a fine speed grid per measured angle and quantity, with the band
    q sqrt(g C g^T), g = d(model) / d(ln parameters)."""
    rows = []
    for a in model.angles:
        sel = data[data.psi0 == a]
        grid = np.linspace(sel.U.min(), sel.U.max(), 25) if sel.U.max() > sel.U.min() else np.array([sel.U.min()])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            df = sensitivity_sweep(sp, speed=grid, psi0=a, disc=model.disc, error_estimate=False, tol=None,
                                   options=model.options)
        values = sp.rigidities()
        for quantity in sorted(set(sel.quantity)):
            sign = 1.0
            if quantity in MIRRORED:                       # the side most of this angle's data are on
                v = sel.value[sel.quantity == quantity]
                sign = -1.0 if (v < 0).sum() > (v > 0).sum() else 1.0
            g = np.stack([df[f"d_{quantity}_d_{k}"].to_numpy(float) * values[k] for k in fit], axis=1)
            g = np.nan_to_num(g)
            half = q * np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", g, np.nan_to_num(cov, posinf=0.0), g), 0.0))
            flip = np.where(df.branch.to_numpy() != "connected", sign, 1.0)
            m = df[quantity].to_numpy(float) * flip
            rows += [dict(psi0=a, U=u, quantity=quantity, model=mi, band_low=mi - hi, band_high=mi + hi)
                     for u, mi, hi in zip(df.U, m, half)]
    return pd.DataFrame(rows)


def _covariance(Jw: np.ndarray, fit: tuple, data: pd.DataFrame, sigma: float):
    """(singular values, notes, covariance of the ln-parameters, their variances with inf where
    the data do not determine them)."""
    s, notes, undetermined = _identifiability(Jw, fit, data, sigma)
    _, sv, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = sv > 1e-12 * max(sv[0], 1e-300)
    cov = (Vt[keep].T / sv[keep] ** 2) @ Vt[keep] * sigma ** 2
    var = np.diag(cov).copy()
    for j, k in enumerate(fit):
        if k in undetermined or (not keep.all() and abs(Vt[~keep][:, j]).max(initial=0.0) > 1e-6):
            var[j] = math.inf
    return s, notes, cov, var


UNITS = {"EI_x": "N m^2", "EI_y": "N m^2", "GJ": "N m^2", "C_D": "1", "root_stiffness": "N m/rad"}
"""The unit of each fittable parameter (of its value, std_error and interval)."""
AT_BOUND = 1e-6
"""A fitted ln(parameter) within this of a bound is at the bound: the data pull it further."""


def _estimates(specimen: Specimen, fit: tuple, x: np.ndarray, var: np.ndarray, q: float, lo, hi) -> tuple:
    """(the estimates table, notes): Wald intervals exp(ln value +- q sd) (asymmetric in the
    value), clipped to the bounds (0 to inf where the data do not determine the value).  A value at a bound is not determined (the optimum lies
    beyond it): ``at_bound`` names the bound, and a note says so."""
    est, notes = [], []
    for j, k in enumerate(fit):
        v, sd = math.exp(x[j]), math.sqrt(var[j])
        side = "lower" if x[j] - lo[j] <= AT_BOUND else "upper" if hi[j] - x[j] <= AT_BOUND else ""
        fin = math.isfinite(sd) and not side
        b_lo, b_hi = math.exp(lo[j]), math.exp(hi[j])
        est.append(dict(parameter=k, unit=UNITS.get(k.split("[")[0], ""), value=v, std_error=v * sd,
                        ci_low=max(v * math.exp(-q * sd), b_lo) if math.isfinite(sd) else 0.0,
                        ci_high=min(v * math.exp(q * sd), b_hi) if math.isfinite(sd) else math.inf,
                        initial=specimen.rigidities()[k], determined=fin, at_bound=side))
        if side:
            notes.append(f"{k} = {v:.6g} is at its {side} bound ({b_lo if side == 'lower' else b_hi:.6g}): the data "
                         f"pull it beyond, so it is not determined; check the data's units and sign, or widen "
                         f"`bounds[{k!r}]`.")
    return pd.DataFrame(est), notes


@blas_limited
def calibrate(specimen, data, fit=("EI_x", "GJ", "C_D"), *, bounds: dict | None = None, level: float = 0.95,
              loss: str = "linear", profile: bool = False, disc=None, options: Options | None = None,
              progress: bool | None = None) -> CalibrationResult:
    """Fit a specimen's rigidities and drag coefficient to wind-tunnel measurements.

    Parameters
    ----------
    specimen : Specimen or str
        The rod (its other fields are held); a built-in one by name ("R3").
    data : path or DataFrame
        One measurement per row: psi0 (deg), U (m/s), quantity (drag_N, x_tip_mm, y_tip_mm,
        z_tip_mm, torque_Nm), value, and optionally std (without it: unweighted, the residual
        variance estimating the noise); :func:`rodnlp.analysis.calibration.read_measurements`.
    fit : sequence of str or comma-separated str
        Among EI_x, EI_y, GJ (N m^2), C_D, root_stiffness (N m/rad, a spring root), and a graded
        specimen's EI_x[i], GJ[i].  Fitted by their logarithms (they stay positive).
    bounds : dict, optional
        {name: (lower, upper)}; default a factor 100 either side of the start.
    level : float
        Of the intervals (default 95 %).
    loss : str
        ``linear`` (least squares) or a robust loss (soft_l1, huber, cauchy, arctan) for outliers.
    profile : bool
        Also profile-likelihood intervals (the other parameters re-fitted along each one).
    disc, options
        The discretisation and solver options of the model.
    progress : bool, optional
        A progress line on stderr (default: on a terminal).

    Returns
    -------
    CalibrationResult

    Examples
    --------
    >>> import pandas as pd, rodnlp
    >>> r3 = rodnlp.specimen("R3")
    >>> data = pd.DataFrame({"psi0": [45.0] * 4, "U": [10.0, 20.0, 30.0, 40.0], "quantity": ["drag_N"] * 4,
    ...                      "value": [0.0339, 0.0881, 0.1356, 0.1800], "std": [0.002] * 4})
    >>> res = rodnlp.calibrate(r3, data, fit=("C_D",))
    >>> 0.9 < res.specimen.C_D < 1.1
    True
    """
    t0 = time.process_time()
    opts = check_options(options)
    data = read_measurements(data)
    profile = flag("profile", profile)
    if progress is not None:
        progress = flag("progress", progress)
    specimen, fit, lo, hi, level = _check(specimen, fit, bounds, level, loss, len(data))
    weighted = bool(data["std"].notna().all())
    show = sys.stderr.isatty() if progress is None else bool(progress)
    model = SpecimenModel(specimen, data, fit, opts, disc)
    obj = _Objective(model, data, weighted, show)
    x0 = np.array([math.log(specimen.rigidities()[k]) for k in fit])
    sol, restarts = _least_squares(obj, x0, lo, hi, loss), 0
    vals, branch, stable, fresh = model.final(sol.x)
    if np.max(np.abs(vals - model.values(sol.x)) / np.maximum(np.abs(vals), 1e-12)) > 1e-6:
        # the warm path left the stable branch: fit again from the fresh sweeps
        model.eqs, model.x_eqs, restarts = fresh, np.array(sol.x), 1
        sol = _least_squares(obj, sol.x, lo, hi, loss)
        vals, branch, stable, fresh = model.final(sol.x)
    if show:
        print(file=sys.stderr)
    n, p = len(data), len(fit)
    dof = n - p
    r = (vals - data.value.to_numpy(float)) * obj.w
    chi2 = float(r @ r)
    sigma = 1.0 if weighted else math.sqrt(chi2 / dof)
    s, notes, cov, var = _covariance(obj.jacobian(sol.x), fit, data, sigma)
    q = float(stats.norm.ppf(0.5 + level / 2) if weighted else stats.t.ppf(0.5 + level / 2, dof))
    cal = dataclasses.replace(model.specimen(sol.x), name=f"{specimen.name} calibrated")
    estimates, bound_notes = _estimates(specimen, fit, sol.x, var, q, lo, hi)
    notes = tuple(bound_notes) + tuple(notes)
    if profile:
        thr = q * q * sigma ** 2 if weighted else q * q * chi2 / dof
        prof = [_profile_bounds(obj, sol.x, j, lo, hi, loss, thr, chi2, q * math.sqrt(var[j])
                                if math.isfinite(var[j]) else 0.5) for j in range(p)]
        estimates["profile_low"] = [math.exp(a) for a, _ in prof]
        estimates["profile_high"] = [math.exp(b) for _, b in prof]
    sd = np.sqrt(np.where(np.isfinite(var), var, np.nan))
    corr = cov / np.outer(np.where(sd > 0, sd, np.nan), np.where(sd > 0, sd, np.nan))
    residuals = data.assign(model=vals, residual=vals - data.value, normalised=r / sigma, branch=branch, stable=stable)
    method = (("weighted" if weighted else "unweighted") + " least squares over ln(parameters), "
              f"{'robust loss ' + loss if loss != 'linear' else 'quadratic loss'}, trust-region reflective with "
              f"the exact Jacobian; Wald intervals at {100 * level:g} % "
              f"({'normal' if weighted else f'Student t, {dof} dof, residual variance'} quantile)"
              + ("; profile-likelihood intervals" if profile else ""))
    band_cov = np.where(np.isfinite(np.diag(cov))[:, None], cov, 0.0)
    st = CalibrationStats(int(sol.status), str(sol.message), model.evaluations, obj.njev,
                          time.process_time() - t0, restarts)
    return CalibrationResult(cal, specimen, estimates, pd.DataFrame(corr, index=list(fit), columns=list(fit)),
                             pd.DataFrame(cov, index=list(fit), columns=list(fit)), chi2, dof, residuals, s, notes,
                             method, level, weighted, st, lambda: _curves(model, cal, data, fit, band_cov, q))
