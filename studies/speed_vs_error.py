"""Work-precision study: error against CPU time for rodnlp and scipy's solve_bvp.

Three cases, each a continuation path that both solvers walk the same way (every point
warm-started from the previous one, both starting from the straight rod at C_Y = 0.1):

* easy: planar rod (lam = 1, W = 0), path to C_Y = 10, error at C_Y = 10;
* high load: R3 at psi0 = 45, path to C_Y = 1e4, error at C_Y = 1e4;
* near bifurcation: R3 at psi0 = 89, path to C_Y = 20 then 25 points over 20-80, error
  the largest over 20-80.

Error = largest relative error of R and the tip coordinates against rodnlp at degree 8 on
96 intervals.  Both solve the static problem only (rodnlp with ``stability=False``: solve_bvp
gives no stability verdicts; a verdict on every row costs rodnlp about 2x, docs/benchmarks.md).  CPU time of the whole path, median of repeats.  rodnlp runs over a grid of
degree x intervals (fixed mesh, no error estimate) with each solver path; solve_bvp over a
range of ``tol``.  Writes ``work_precision.csv``, ``work_precision_<case>.png`` and prints
the table for the README.

    python studies/speed_vs_error.py [--out studies/results/work_precision] [--repeats 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse

import numpy as np
import pandas as pd

import rodnlp
from rodnlp.testing.reference import sweep_bvp

from _timing import cpu  # studies/ is the script folder

KEYS = ("R", "x_tip", "y_tip", "z_tip")
R3 = dict(lam=0.21, eta=1.2, weight=3.716)
CASES = {
    "easy": (rodnlp.Scene(), np.geomspace(0.1, 10.0, 12), slice(-1, None)),
    "high_load": (rodnlp.Scene(psi0=45.0, **R3), np.geomspace(0.1, 1e4, 30), slice(-1, None)),
    "near_bifurcation": (rodnlp.Scene(psi0=89.0, **R3),
                         np.concatenate([np.geomspace(0.1, 20.0, 10)[:-1], np.linspace(20, 80, 25)]),
                         slice(9, None)),
}
GRID = [(d, N) for d in (3, 4, 5, 6) for N in (6, 12, 24, 48)]
TOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
LEVELS = (1e-4, 1e-6, 1e-8, 1e-10)


def err(vals: list[dict], ref: pd.DataFrame, sel) -> float:
    r = ref.iloc[sel]
    v = vals[sel]
    return float(max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-3)
                     for a, (_, b) in zip(v, r.iterrows()) for k in KEYS))


def run(outdir: str, repeats: int) -> pd.DataFrame:
    os.makedirs(outdir, exist_ok=True)
    rows = []
    for case, (sc, pts, sel) in CASES.items():
        ref = rodnlp.sweep(sc, cauchy=pts, disc=rodnlp.Discretisation(8, 96, 3.0),
                           error_estimate=False, tol=None, stability=False)
        for d, N in GRID:
            disc = rodnlp.Discretisation(d, N, 3.0)
            for method in ("newton", "rootfinder", "ipopt"):
                if method == "ipopt" and (d, N) not in ((5, 12), (5, 24), (4, 24), (6, 48)):
                    continue   # IPOPT is 10x slower; a few points show where it sits
                try:
                    rodnlp.sweep(sc, cauchy=pts[:2], disc=disc, method=method, stability=False,
                                 error_estimate=False, tol=None)   # build outside the timing
                    t, df = cpu(lambda: rodnlp.sweep(sc, cauchy=pts, disc=disc, method=method, stability=False,
                                                     error_estimate=False, tol=None), repeats)
                    e = err(df.to_dict("records"), ref, sel)
                    note = ""
                except rodnlp.RodnlpError as ex:
                    t, e, note = np.nan, np.nan, f"failed: {str(ex)[:80]}"
                rows.append(dict(case=case, solver=f"rodnlp {method}", setting=f"d={d} N={N}",
                                 cpu_s=t, error=e, note=note))
                print(f"{case:17s} rodnlp {method:10s} d={d} N={N:<3d} {t:8.4f} s  err {e:.1e} {note}",
                      flush=True)
        for tol in TOLS:
            try:
                t, res = cpu(lambda: sweep_bvp(sc, pts, tol=tol), max(1, repeats - 1))
                e = err([r.values for r in res], ref, sel)
                note = f"max {max(r.nodes for r in res)} nodes"
            except rodnlp.SolveError as ex:
                t, e, note = np.nan, np.nan, f"failed: {ex}"
            rows.append(dict(case=case, solver="scipy solve_bvp", setting=f"tol={tol:g}",
                             cpu_s=t, error=e, note=note))
            print(f"{case:17s} solve_bvp tol={tol:g} {t:8.4f} s  err {e:.1e}  {note}", flush=True)
        pd.DataFrame(rows).to_csv(os.path.join(outdir, "work_precision.csv"), index=False)
    df = pd.DataFrame(rows)
    for case in CASES:
        _plot(df[df.case == case], case, os.path.join(outdir, f"work_precision_{case}.png"))
    print()
    print(table(df))
    return df


def table(df: pd.DataFrame) -> str:
    lines = ["| case | error level | fastest rodnlp (CPU s, setting) | fastest solve_bvp (CPU s, tol) | "
             "solve_bvp / rodnlp |", "|---|---|---|---|---|"]
    for case in CASES:
        g = df[(df.case == case) & df.error.notna()]
        for lev in LEVELS:
            a = g[g.solver.str.startswith("rodnlp") & (g.error <= lev)]
            b = g[(g.solver == "scipy solve_bvp") & (g.error <= lev)]
            ra = a.loc[a.cpu_s.idxmin()] if len(a) else None
            rb = b.loc[b.cpu_s.idxmin()] if len(b) else None
            sa = f"{ra.cpu_s:.3f} ({ra.solver[7:]}, {ra.setting})" if ra is not None else "not reached"
            sb = f"{rb.cpu_s:.3f} ({rb.setting})" if rb is not None else "not reached"
            ratio = f"{rb.cpu_s / ra.cpu_s:.1f}x" if ra is not None and rb is not None else "-"
            lines.append(f"| {case} | {lev:g} | {sa} | {sb} | {ratio} |")
    return "\n".join(lines)


def _plot(g: pd.DataFrame, case: str, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, a = plt.subplots(figsize=(6.5, 4.5))
    for solver, h in g.groupby("solver"):
        h = h.dropna(subset=["error"])
        if solver == "rodnlp newton":
            for d, hd in h.groupby(h.setting.str.slice(0, 3)):
                a.loglog(hd.cpu_s, hd.error, "o-", ms=4, label=f"rodnlp newton {d}")
        else:
            if "bvp" in solver:
                a.loglog(h.cpu_s, h.error, "s--", ms=4, label=solver)
            else:  # several degrees: markers only
                a.loglog(h.cpu_s, h.error, "^" if "ipopt" in solver else "x", ms=5, label=solver)
    a.set_xlabel("CPU time of the path (s)")
    a.set_ylabel("max relative error (R, tips)")
    a.set_title(f"work-precision: {case}")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/results/work_precision")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    run(a.out, a.repeats)
