"""Benchmark: the R3 psi0 = 45 sweep (80 log-spaced points, C_Y 0.1-1000), rodnlp against
scipy's solve_bvp (tol 1e-8, each point warm-started from the previous solution; with its
finite-difference Jacobian and with the exact one), in one run.  The default sweep includes
what it does by default: the d + 1 error estimate and a stability verdict on every row (with
the location of the flutter point it crosses at C_Y = 245.6); the rows without them give the
forward solve's own cost.

Reports CPU seconds per point (median over repeats; solver build time apart) and the max
relative error of R and the tip coordinates against a refined reference (rodnlp with degree
7 on 64 intervals, itself checked against solve_bvp at tol 1e-10 on a few points).

    python studies/bench_forward.py [--repeats 3] [--points 80] [--out studies/out]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import time
import warnings

import numpy as np
import pandas as pd

import rodnlp

from _timing import cpu  # studies/ is the script folder
from rodnlp.model.equations import variant_for
from rodnlp.numerics.problem import get_problem
from rodnlp.testing.reference import sweep_bvp

KEYS = ("R", "x_tip", "y_tip", "z_tip")


def max_rel_err(values: pd.DataFrame | list, ref: pd.DataFrame) -> float:
    errs = []
    for k in KEYS:
        v = np.array([getattr(r, k) for r in values]) if isinstance(values, list) else values[k].to_numpy()
        r = ref[k].to_numpy()
        errs.append(np.max(np.abs(v - r) / np.maximum(np.abs(r), 1e-3)))
    return float(max(errs))




def run(repeats: int = 3, points: int = 80, outdir: str = "studies/out") -> pd.DataFrame:
    warnings.simplefilter("ignore", rodnlp.StabilityWarning)    # the path crosses its flutter onset
    sc = rodnlp.Scene(psi0=45.0, lam=0.21, eta=1.2, weight=3.716)
    cs = np.geomspace(0.1, 1000.0, points)
    ref_disc = rodnlp.Discretisation(7, 64, 3.0)
    ref = rodnlp.sweep(sc, cauchy=cs, disc=ref_disc, error_estimate=False, tol=None)

    # build time of the default solvers (not part of the per-point time)
    rodnlp.clear_caches()
    t0 = time.process_time()
    for disc in (rodnlp.Discretisation(), rodnlp.Discretisation().refined()):
        get_problem(variant_for(sc), disc).newton
    build = time.process_time() - t0

    rows = []
    configs = [
        ("rodnlp newton, error estimate + tol 1e-8 + a verdict on every row (default)", dict()),
        ("rodnlp newton, error estimate + tol 1e-8, no stability", dict(stability=False)),
        ("rodnlp newton, no estimate, no stability", dict(error_estimate=False, tol=None, stability=False)),
        ("rodnlp newton, no estimate", dict(error_estimate=False, tol=None)),
        ("rodnlp casadi rootfinder, no estimate", dict(error_estimate=False, tol=None, method="rootfinder")),
        ("rodnlp ipopt, no estimate", dict(error_estimate=False, tol=None, method="ipopt")),
    ]
    for name, kw in configs:
        t, df = cpu(lambda: rodnlp.sweep(sc, cauchy=cs, **kw), repeats)
        rows.append(dict(solver=name, cpu_ms_per_point=1e3 * t / points,
                         max_rel_error=max_rel_err(df, ref), nodes_or_unknowns=int(df["intervals"].max())))
        print(f"{name:55s} {1e3 * t / points:8.2f} ms/pt  err {rows[-1]['max_rel_error']:.1e}", flush=True)
    for name, exact in (("scipy solve_bvp tol 1e-8, finite-difference Jacobian", False),
                        ("scipy solve_bvp tol 1e-8, exact Jacobian", True)):
        t, res = cpu(lambda: sweep_bvp(sc, cs, tol=1e-8, exact_jacobian=exact), repeats)
        rows.append(dict(solver=name, cpu_ms_per_point=1e3 * t / points,
                         max_rel_error=max_rel_err(res, ref), nodes_or_unknowns=max(r.nodes for r in res)))
        print(f"{name:55s} {1e3 * t / points:8.2f} ms/pt  err {rows[-1]['max_rel_error']:.1e}")
    table = pd.DataFrame(rows)
    bvp_t = table["cpu_ms_per_point"].iloc[-1]        # the peer: solve_bvp with exact Jacobian
    table["speedup_vs_solve_bvp"] = bvp_t / table["cpu_ms_per_point"]
    os.makedirs(outdir, exist_ok=True)
    table.to_csv(os.path.join(outdir, "bench_forward.csv"), index=False)
    # the reference checked against the independent solver where it can go (tol 1e-10
    # exceeds solve_bvp's node limit near C_Y = 30)
    sub = np.geomspace(0.1, 10.0, 8)
    try:
        check = sweep_bvp(sc, sub, tol=1e-10)
        ref_sub = rodnlp.sweep(sc, cauchy=sub, disc=ref_disc, error_estimate=False, tol=None)
        ref_err = f"{max_rel_err(check, ref_sub):.1e}"
    except rodnlp.SolveError as e:
        ref_err = f"not available ({e})"
    print()
    print(f"R3 psi0 = 45, {points} points C_Y 0.1-1000, median of {repeats} repeats (CPU time); "
          f"build of the default solvers {build:.2f} s CPU (once per process)")
    print(f"reference (degree 7, 64 intervals) vs solve_bvp tol 1e-10 on C_Y 0.1-10: {ref_err}")
    print()
    print("| solver | CPU ms / point | max rel. error (R, tips) | speed-up vs solve_bvp (exact Jacobian) |")
    print("|---|---|---|---|")
    for r in table.itertuples():
        print(f"| {r.solver} | {r.cpu_ms_per_point:.1f} | {r.max_rel_error:.1e} | {r.speedup_vs_solve_bvp:.1f}x |")
    return table


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--points", type=int, default=80)
    ap.add_argument("--out", default="studies/out")
    a = ap.parse_args()
    run(a.repeats, a.points, a.out)
