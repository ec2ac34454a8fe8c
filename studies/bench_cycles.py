"""Cost of a limit cycle: one cycle's Newton solve (Fourier collocation in time, 5 harmonics)
and its Floquet exponents against a warm static solve, and against simulating the motion
until it settles (CPU time, median of repeats, same run).

    python studies/bench_cycles.py [--repeats 3]

R3 at psi0 = 0 with its own dynamics: the cycle at C_Y = 490 solved from a guess interpolated
between the family's cycles around it (as `rodnlp.flutter` does at each requested point) and
from the nearest one, and one period of the
simulated motion at rtol 1e-4 (the settling takes about 60 periods).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rodnlp  # noqa: E402
from rodnlp.analysis import cycles as C  # noqa: E402
from rodnlp.analysis.spacetime import floquet  # noqa: E402

from _timing import cpu, r3_fluttering  # noqa: E402  (studies/ is the script folder)


def run(repeats: int) -> None:
    r3, eq, t_solve, k, _ = r3_fluttering(repeats)
    fam = C._Family(eq, r3.dynamics(), C.HARMONICS)
    fam.adaptive = False
    pts = C._continue(fam, 470.316, 490.0, 490.0, C.Progress(1, False, ""))
    near = min(pts[1:], key=lambda q: abs(q[3] - 490.0) if q[3] != 490.0 else np.inf)
    t_near, (W, om, _, rep) = cpu(lambda: fam.solve(near[1], near[2], 490.0), repeats)
    t_cycle, _ = cpu(lambda: C._at(fam, pts, 490.0), repeats)       # rodnlp.flutter's path
    fs = fam.floquet_system()
    p, par = fs.params(fam.p0, 490.0)
    t_floq, _ = cpu(lambda: floquet(fs, fs.linearise(C.resample(W, fs.M), om, p, par), n=6), repeats)
    period = 2 * np.pi / om
    t_per, _ = cpu(lambda: rodnlp.simulate(eq, period, perturbation=1e-4, mode=k, rtol=1e-4), repeats)
    print(f"R3, psi0 = 0, C_Y = 490, {C.HARMONICS} harmonics (Floquet on {C.FLOQUET_HARMONICS}), "
          f"{repeats} repeats, CPU medians")
    print(f"  warm static solve (no error estimate):    {1e3 * t_solve:8.2f} ms")
    print(f"  one cycle, guess interpolated on the family: {1e3 * t_cycle:8.1f} ms = {t_cycle / t_solve:.0f} static "
          "solves")
    print(f"  one cycle from its nearest neighbour:       {1e3 * t_near:8.1f} ms = {t_near / t_solve:.0f} static "
          f"solves ({rep.iterations} Newton, {rep.gmres} GMRES iterations)")
    print(f"  its Floquet exponents (two shifts):         {1e3 * t_floq:8.1f} ms = {t_floq / t_solve:.0f} static solves")
    print(f"  one simulated period (rtol 1e-4):          {1e3 * t_per:8.1f} ms = {t_per / t_cycle:.1f} cycles")
    print(f"  settling by simulation (~60 periods):      {60 * t_per:8.1f} s = {60 * t_per / t_cycle:.0f} cycles")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args().repeats)
