"""Benchmark: a 3-parameter calibration (EI_x, GJ, C_D of R3) to 72 measurements at 3 angles by
rodnlp.calibrate (trust-region least squares with the exact Jacobian from the implicit-function
sensitivities, every evaluation warm-started from the last) against scipy's least_squares with
finite-difference Jacobians over rodnlp sweeps (the residuals of one rodnlp.sweep in U per
angle, without stability checks or error estimates: the cheapest a user can write), and over
the same warm-started evaluations calibrate makes (only the Jacobian differs), in one run: CPU
time and the optimum found.

Data: rodnlp's own model at EI_x = 0.018, GJ = 0.0025, C_D = 1.05 with seeded noise (drag
2 mN, tips 1 mm, torque 2e-5 N m): psi0 = 0 at 4 speeds (drag, x and z tips), 45 and 75 deg at
6 speeds (drag, the three tips, torque).  Both fits start from R3's values.

    python studies/bench_calibration.py [--repeats 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import math
import warnings

import numpy as np
import pandas as pd
from scipy import optimize

import rodnlp
from rodnlp.analysis.calibration import read_measurements
from rodnlp.analysis.calibration.model import SpecimenModel

from _timing import cpu  # studies/ is the script folder

TRUTH = {"EI_x": 0.018, "GJ": 0.0025, "C_D": 1.05}
STD = {"drag_N": 0.002, "x_tip_mm": 1.0, "y_tip_mm": 1.0, "z_tip_mm": 1.0, "torque_Nm": 2e-5}


def measurements(seed: int = 5) -> pd.DataFrame:
    truth = rodnlp.specimen("R3").with_values(**TRUTH)
    rng = np.random.default_rng(seed)
    rows = []
    for psi, speeds in ((0.0, np.linspace(12, 48, 4)), (45.0, np.linspace(10, 50, 6)), (75.0, np.linspace(10, 50, 6))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rodnlp.StabilityWarning)
            df = rodnlp.sweep(truth, speed=speeds, psi0=psi, error_estimate=False, tol=None)
        for r in df.itertuples():
            for q, s in STD.items():
                if psi == 0 and q in ("y_tip_mm", "torque_Nm"):
                    continue
                rows.append(dict(psi0=psi, U=r.U, quantity=q, value=getattr(r, q) + rng.normal(0, s), std=s))
    return pd.DataFrame(rows)


def _start():
    x0 = np.array([math.log(rodnlp.specimen("R3").rigidities()[k]) for k in TRUTH])
    return x0, x0 - math.log(100.0), x0 + math.log(100.0)


def sweeps_fd(data: pd.DataFrame):
    """scipy's least_squares, finite-difference Jacobian, each residual from rodnlp sweeps."""
    w = 1.0 / data["std"].to_numpy()
    calls = [0]

    def residuals(x):
        calls[0] += 1
        sp = rodnlp.specimen("R3").with_values(**{k: float(math.exp(v)) for k, v in zip(TRUTH, x)})
        out = np.empty(len(data))
        for a in sorted(set(data.psi0)):
            sel = data.psi0 == a
            Us = np.array(sorted(set(data.U[sel])))
            df = rodnlp.sweep(sp, speed=Us, psi0=a, error_estimate=False, tol=None, stability=False)
            for i in np.flatnonzero(sel.to_numpy()):
                out[i] = df[data.quantity.iloc[i]].iloc[int(np.searchsorted(Us, data.U.iloc[i]))]
        return (out - data.value.to_numpy()) * w

    x0, lo, hi = _start()
    r = optimize.least_squares(residuals, x0, jac="2-point", bounds=(lo, hi), method="trf", xtol=1e-12,
                               ftol=1e-12, gtol=1e-12, max_nfev=200)
    return r, calls[0]


def finite_differences(data: pd.DataFrame):
    """scipy's least_squares over the same model evaluations, Jacobian by forward differences."""
    fit = tuple(TRUTH)
    model = SpecimenModel(rodnlp.specimen("R3"), read_measurements(data), fit, rodnlp.Options())
    w = 1.0 / data["std"].to_numpy()
    value = data.value.to_numpy()
    x0, lo, hi = _start()
    return optimize.least_squares(lambda x: (model.values(x) - value) * w, x0, jac="2-point", bounds=(lo, hi),
                                  method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200), model


def run(repeats: int) -> None:
    data = measurements()
    rodnlp.calibrate("R3", data, fit=tuple(TRUTH), progress=False)          # build the solvers once
    t_ex, res = cpu(lambda: rodnlp.calibrate("R3", data, fit=tuple(TRUTH), progress=False), repeats)
    t_sw, (sw, n_sw) = cpu(lambda: sweeps_fd(data), repeats)
    t_fd, (fd, model) = cpu(lambda: finite_differences(data), repeats)
    x_ex = np.log([res.specimen.rigidities()[k] for k in TRUTH])
    diff = float(np.max(np.abs(np.exp(fd.x - x_ex) - 1.0)))
    diff_sw = float(np.max(np.abs(np.exp(sw.x - x_ex) - 1.0)))
    print(f"{len(data)} measurements at psi0 = 0, 45, 75; fit EI_x, GJ, C_D from R3's values; CPU s, median of {repeats}")
    print("| method | CPU s | model evaluations | Jacobians | chi^2 | ratio |")
    print("|---|---|---|---|---|---|")
    print(f"| rodnlp.calibrate (exact Jacobian; with the final stability sweep and tables) | {t_ex:.2f} | "
          f"{res.stats.evaluations} | {res.stats.jacobians} | {res.chi2:.6f} | 1.00 |")
    print(f"| scipy least_squares, finite-difference Jacobian, residuals from rodnlp.sweep | {t_sw:.2f} | "
          f"{n_sw} sweeps of each angle | {sw.njev} | {float(sw.fun @ sw.fun):.6f} | {t_sw / t_ex:.2f} |")
    print(f"| scipy least_squares, finite-difference Jacobian, calibrate's warm evaluations | {t_fd:.2f} | "
          f"{model.evaluations} | {fd.njev} | {float(fd.fun @ fd.fun):.6f} | {t_fd / t_ex:.2f} |")
    print(f"largest relative difference of the optima: {diff_sw:.1e} (sweeps), {diff:.1e} (warm evaluations)")
    for r in res.estimates.itertuples():
        print(f"  {r.parameter}: {r.value:.8g} (truth {TRUTH[r.parameter]:g}, 95 % [{r.ci_low:.6g}, {r.ci_high:.6g}])")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args().repeats)
