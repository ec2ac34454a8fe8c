"""Synthetic measurements for the calibration tests, from the independent solver.

A specimen whose true values differ from R3's Table 2 values (EI_x 0.018 N m^2 instead of
0.0157, GJ 0.0025 instead of 0.00275, C_D 1.05 instead of 0.95) is solved by scipy's
solve_bvp on the quaternion model of rodnlp.testing.reference (tol 1e-8), at psi0 = 0, 45, 75
and four speeds each; drag, tips and torque are converted to SI.  The std column is the noise
a test adds (drag 2 mN, tips 1 mm, torque 2e-5 N m); the values are exact.

    python studies/calibration_data.py [--out tests/data/calibration_truth.csv]
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

import rodnlp
from rodnlp.testing.reference import sweep_bvp

TRUTH = {"EI_x": 0.018, "GJ": 0.0025, "C_D": 1.05}
ANGLES = (0.0, 45.0, 75.0)
SPEEDS = (12.0, 24.0, 36.0, 48.0)
STD = {"drag_N": 0.002, "x_tip_mm": 1.0, "y_tip_mm": 1.0, "z_tip_mm": 1.0, "torque_Nm": 2e-5}


def measurements(angles=ANGLES, speeds=SPEEDS, tol: float = 1e-8) -> pd.DataFrame:
    truth = rodnlp.specimen("R3").with_values(**TRUTH)
    rows = []
    for psi in angles:
        cs = [truth.cauchy(u) for u in speeds]
        lead = list(np.geomspace(0.1, cs[0], 6)[:-1])          # solve_bvp continues from a small load
        res = sweep_bvp(truth.scene(cauchy=0.1, psi0=psi), lead + cs, tol=tol)[len(lead):]
        for u, c, b in zip(speeds, cs, res):
            vals = truth.dimensional(b.values, c)
            for q, s in STD.items():
                if psi == 0 and q in ("y_tip_mm", "torque_Nm"):
                    continue                                    # zero in the plane
                rows.append(dict(psi0=psi, U=u, quantity=q, value=vals[q], std=s))
    return pd.DataFrame(rows)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="tests/data/calibration_truth.csv")
    df = measurements()
    df.to_csv(ap.parse_args().out, index=False, float_format="%.17g")
    print(f"{len(df)} measurements written")
