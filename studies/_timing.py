"""Timing helper shared by the benchmark scripts: CPU time, median of repeats."""

from __future__ import annotations

import statistics
import time


def cpu(fn, repeats: int):
    """Median CPU seconds of ``fn()`` over ``repeats`` calls, and the last result."""
    times, out = [], None
    for _ in range(max(1, repeats)):
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
    return statistics.median(times), out


def r3_fluttering(repeats: int):
    """R3 at psi0 = 0 with its own dynamics at C_Y = 490 (past its flutter onset): (specimen,
    equilibrium, median CPU of a warm static solve (no error estimate), the flutter mode's
    number, its eigenvalue), with the simulation's stage terms built (a first short run)."""
    import numpy as np

    import rodnlp
    r3 = rodnlp.specimen("R3")
    sc = r3.scene(cauchy=490.0, psi0=0.0)
    eq = rodnlp.solve(sc, check_stability=False)
    nxt = sc.replace(cauchy=491.0)
    t_solve, _ = cpu(lambda: rodnlp.solve(nxt, guess=eq, check_stability=False, error_estimate=False, tol=None),
                     repeats)
    m = rodnlp.modes(eq)
    row = m.table.iloc[int(np.argmin(np.abs(m.table.omega - 24.5)))]
    k = int(row["mode"])
    rodnlp.simulate(eq, 0.05, perturbation=1e-4, mode=k, rtol=1e-4)          # builds the stage terms
    return r3, eq, t_solve, k, complex(row["growth"], row["omega"])
