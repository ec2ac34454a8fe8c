"""Cost of the motion in time: a simulated period of R3's flutter mode against a warm static
solve (CPU time, median of repeats, same run), per step and for 100 periods.

    python studies/bench_simulate.py [--repeats 3]

R3 at psi0 = 0 with its own dynamics at C_Y = 490 (past the flutter onset), started 1e-4 L
along the flutter pair, rtol 1e-4 (the command's default).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rodnlp  # noqa: E402

from _timing import cpu, r3_fluttering  # noqa: E402  (studies/ is the script folder)


def run(repeats: int) -> None:
    r3, eq, t_solve, k, sigma = r3_fluttering(repeats)
    period = 2 * np.pi / sigma.imag
    t_per, sim = cpu(lambda: rodnlp.simulate(eq, period, perturbation=1e-4, mode=k, rtol=1e-4), repeats)
    steps = len(sim.table) - 1
    print(f"R3, psi0 = 0, C_Y = 490, flutter pair omega = {2 * np.pi / period:.4g} (period {period:.4g} T), "
          f"rtol 1e-4, {repeats} repeats, CPU medians")
    print(f"  warm static solve (no error estimate):  {1e3 * t_solve:8.2f} ms")
    print(f"  one period: {steps} steps,              {1e3 * t_per:8.1f} ms = {t_per / t_solve:.0f} static solves")
    print(f"  per step:                               {1e3 * t_per / steps:8.2f} ms = {t_per / steps / t_solve:.2f} "
          "static solves")
    print(f"  100 periods (extrapolated):             {100 * t_per:8.1f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args().repeats)
