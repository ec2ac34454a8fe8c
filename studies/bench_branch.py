"""Benchmark: R3's full psi0 = 90 bifurcation diagram (primary branch with its branch
points, both asymmetric branches, C_Y 0.1-1000) and the location error of the pitchfork
against a fine mesh (degree 7, 64 intervals), CPU time median of repeats.

    python studies/bench_branch.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import rodnlp  # noqa: E402
from rodnlp.analysis.bifurcation import bifurcation_diagram  # noqa: E402

from _timing import cpu  # noqa: E402  (studies/ is the script folder)


def run(repeats: int) -> None:
    sc = rodnlp.specimen("R3").scene(cauchy=0.1, psi0=90.0)
    bifurcation_diagram(sc, 0.1, 1000.0, 20)          # build the solvers once
    t0, _ = cpu(lambda: bifurcation_diagram(sc, 0.1, 1000.0, 80, stability=False), repeats)
    print(f"without the stability columns: {t0:.2f} s CPU")
    t, diagram = cpu(lambda: bifurcation_diagram(sc, 0.1, 1000.0, 80), repeats)
    br, sp = diagram.table, diagram.special_table
    fine = rodnlp.Discretisation(7, 64, 3.0)
    sp_fine = bifurcation_diagram(sc, 0.1, 1000.0, 80, disc=fine).special_table
    r3 = rodnlp.specimen("R3")
    print(f"R3 psi0 = 90, C_Y 0.1-1000: {len(br)} points on {br.branch.nunique()} branches, "
          f"{len(sp)} special points, {t:.2f} s CPU with the stability columns (median of {repeats})")
    print("| special point | branch | C_Y (default mesh) | C_Y (degree 7, 64 intervals) | relative difference | U (m/s) |")
    print("|---|---|---|---|---|---|")
    for r, b in zip(sp.itertuples(), sp_fine.cauchy):
        a = r.cauchy
        d = abs(a - b) / b
        ds = f"{d:.1e}" if d > 1e-10 else "< 1e-10 (the bisection resolution)"
        print(f"| {r.kind} | {r.branch} | {a:.10f} | {b:.10f} | {ds} | {r3.speed(a):.3f} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args().repeats)
