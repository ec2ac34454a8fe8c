"""Benchmark: rodnlp.design's two methods (the simultaneous IPOPT NLP, and the reduced-space
SLSQP that method='auto' picks without stability constraints) against a nested approach
written outside the package on the same problem, in one run: CPU time and the optimum found.
Built functions are cached and not timed (one untimed run of each method first).

Problem: R3-like rod (W = 3.716, psi0 = 45), design (lam, eta) in [0.05, 1] x [0.2, 20],
minimise the mean R over the operating points subject to z_tip >= 0.5 at each.
One point: C_Y = 100.  Five points: C_Y = 20, 40, 60, 80, 100.

Nested: scipy's SLSQP over (lam, ln eta); every objective or constraint evaluation at a
new design runs the forward solves (warm-started from the last design's solutions) and
its gradients come from the exact sensitivities (rodnlp.sensitivities), so the nested
peer gets the best gradients available.  Same start, same discretisation, tolerance 1e-10.

Many design variables: the graded rod's 10-segment problem (20 variables, 3 points) by the
two methods, same start.

    python studies/bench_design.py [--repeats 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import math

import numpy as np
from scipy.optimize import minimize

import rodnlp

from _timing import cpu  # studies/ is the script folder

BASE = rodnlp.Scene(cauchy=100.0, psi0=45.0, lam=0.21, eta=1.2, weight=3.716)
BOX = {"lam": (0.05, 1.0), "eta": (0.2, 20.0)}
ZMIN = 0.5


def packaged(points, method):
    ops = [{"cauchy": c} for c in points]
    return rodnlp.design(BASE, BOX, operating_points=ops, objective="mean R",
                         constraints=[f"z_tip >= {ZMIN}"], starts=1, method=method)


def nested(points):
    cache: dict = {}
    guesses = {}

    def evaluate(x):
        key = tuple(np.round(x, 15))
        if key in cache:
            return cache[key]
        lam, eta = float(x[0]), math.exp(float(x[1]))
        vals = []
        for c in points:
            sc = BASE.replace(cauchy=c, lam=lam, eta=eta)
            eq = rodnlp.solve(sc, guess=guesses.get(c), error_estimate=False, tol=None)
            guesses[c] = eq
            J = rodnlp.sensitivities(eq).jacobian
            # gradients in (lam, ln eta)
            gR = np.array([J.loc["R", "lam"], J.loc["R", "eta"] * eta])
            gz = np.array([J.loc["z_tip", "lam"], J.loc["z_tip", "eta"] * eta])
            vals.append((eq.R, gR, eq.z_tip, gz))
        cache[key] = vals
        return vals

    def f(x):
        return float(np.mean([v[0] for v in evaluate(x)]))

    def df(x):
        return np.mean([v[1] for v in evaluate(x)], axis=0)

    cons = [{"type": "ineq", "fun": (lambda x, i=i: evaluate(x)[i][2] - ZMIN),
             "jac": (lambda x, i=i: evaluate(x)[i][3])} for i in range(len(points))]
    x0 = np.array([BASE.lam, math.log(BASE.eta)])
    bounds = [BOX["lam"], (math.log(BOX["eta"][0]), math.log(BOX["eta"][1]))]
    r = minimize(f, x0, jac=df, bounds=bounds, constraints=cons, method="SLSQP",
                 options={"ftol": 1e-12, "maxiter": 200})
    return r, len(cache)


def run(repeats: int) -> None:
    print("| problem | simultaneous (IPOPT) CPU s | reduced (SLSQP, method='auto') CPU s | nested "
          "(SLSQP over rodnlp.solve) CPU s | auto vs nested | auto vs simultaneous | optimum R: "
          "simultaneous / reduced / nested | design (lam, eta): reduced |")
    print("|---|---|---|---|---|---|---|---|")
    for name, pts in (("1 point", [100.0]), ("5 points", [20.0, 40.0, 60.0, 80.0, 100.0])):
        rodnlp.solve(BASE)  # build the forward solvers once for all
        packaged(pts, "simultaneous")
        packaged(pts, "reduced")            # build each method's functions once (cached)
        ts, rs = cpu(lambda: packaged(pts, "simultaneous"), repeats)
        tr, rr = cpu(lambda: packaged(pts, "auto"), repeats)
        tn, (rn, nev) = cpu(lambda: nested(pts), repeats)
        assert rr.stats.method == "reduced"
        print(f"| {name} | {ts:.2f} | {tr:.2f} | {tn:.2f} | {tn / tr:.1f}x | {ts / tr:.1f}x | "
              f"{rs.objective:.10f} / {rr.objective:.10f} / {rn.fun:.10f} | "
              f"({rr.design['lam']:.7f}, {rr.design['eta']:.5f}) |", flush=True)


def many(repeats: int) -> None:
    """The non-uniform rod's 10-segment problem: 20 design variables (lam, eta per segment),
    3 operating points (R3 at 10, 20, 30 m/s), mean R at R3's fibre (studies/
    design_graded_placement.py), same start, one start each."""
    from design_graded_placement import SPEEDS, one
    r3 = rodnlp.specimen("R3")
    cs = [r3.cauchy(U) for U in SPEEDS]
    one(10, cs, 1, "simultaneous")
    one(10, cs, 1, "reduced")                       # build both once
    ts, rs = cpu(lambda: one(10, cs, 1, "simultaneous"), repeats)
    tr, rr = cpu(lambda: one(10, cs, 1, "reduced"), repeats)
    dx = max(abs(rs.design[k] - rr.design[k]) / abs(rr.design[k]) for k in rr.design
             if k.startswith("lam"))
    print()
    print("| problem | simultaneous (IPOPT) CPU s | reduced (`auto`) CPU s | reduced vs simultaneous "
          "| optimum mean R: simultaneous / reduced | largest relative difference in lam_s |")
    print("|---|---|---|---|---|---|")
    print(f"| 10 segments, 20 variables, 3 points | {ts:.2f} | {tr:.2f} | {ts / tr:.1f}x | "
          f"{rs.objective:.10f} / {rr.objective:.10f} | {dx:.1e} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    run(a.repeats)
    many(a.repeats)
