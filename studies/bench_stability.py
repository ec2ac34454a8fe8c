"""Cost of the stability analysis: modes / stability against a warm solve, and a sweep with
the ``stable`` column against one without (CPU time, median of repeats, same run).

    python studies/bench_stability.py [--repeats 7]

OpenBLAS is limited to one thread: on these small matrices its worker threads only spin
(they doubled the CPU time of an eigenvalue solve and left its wall time unchanged).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import warnings  # noqa: E402

import numpy as np  # noqa: E402

import rodnlp  # noqa: E402

from _timing import cpu  # noqa: E402  (studies/ is the script folder)

R3 = dict(lam=0.21, eta=1.2, weight=3.716)


def run(repeats: int) -> None:
    warnings.simplefilter("ignore", rodnlp.StabilityWarning)
    sc = rodnlp.Scene(cauchy=40.0, psi0=45.0, **R3)
    eq = rodnlp.solve(sc)
    nxt = sc.replace(cauchy=41.0)
    rodnlp.modes(eq)
    t_solve, _ = cpu(lambda: rodnlp.solve(nxt, guess=eq, check_stability=False), repeats)
    t_bare, _ = cpu(lambda: rodnlp.solve(nxt, guess=eq, check_stability=False, error_estimate=False,
                                         tol=None), repeats)
    t_modes6, _ = cpu(lambda: rodnlp.modes(eq, 6), repeats)
    t_und, _ = cpu(lambda: rodnlp.modes(eq, 6, dynamics=rodnlp.Dynamics(mass_number=0.0)), repeats)
    t_modes3, _ = cpu(lambda: rodnlp.modes(eq, 3), repeats)
    t_stab, _ = cpu(lambda: rodnlp.stability(eq), repeats)
    r3 = rodnlp.specimen("R3")
    eq_sp = rodnlp.solve(r3.scene(U=25.0, psi0=45.0))
    t_damped, _ = cpu(lambda: rodnlp.modes(eq_sp, 6, specimen=r3), repeats)
    print("R3, psi0 = 45, C_Y = 40 (default mesh: degree 5, 24 intervals)")
    print("| quantity | CPU ms | ratio to a warm solve (default, with error estimate) |")
    print("|---|---|---|")
    for name, t in (("warm solve, default (error estimate)", t_solve),
                    ("warm solve, no estimate", t_bare),
                    ("modes, n = 6 (small-damping limit, quasi-static torsion: the default)", t_modes6),
                    ("modes, n = 6, undamped (+ the small-damping check of a stable verdict)", t_und),
                    ("modes, n = 3", t_modes3),
                    ("stability (n = 6)", t_stab),
                    ("modes, n = 6, specimen R3 (rotary inertia, damped)", t_damped)):
        print(f"| {name} | {1e3 * t:.2f} | {t / t_solve:.2f} |")

    pts = np.geomspace(0.1, 200.0, 80)
    base = rodnlp.Scene(psi0=45.0, **R3)
    rodnlp.sweep(base, cauchy=pts[:4])
    t_off, df_off = cpu(lambda: rodnlp.sweep(base, cauchy=pts, stability=False), max(3, repeats // 2))
    t_on, df_on = cpu(lambda: rodnlp.sweep(base, cauchy=pts), max(3, repeats // 2))
    t_w1, df_w1 = cpu(lambda: rodnlp.sweep(base, cauchy=pts, omega_1=True), max(3, repeats // 2))
    same = np.abs(df_on.R.to_numpy() - df_off.R.to_numpy()).max()
    print()
    print("sweep of R3 at psi0 = 45, 80 points over C_Y 0.1-200 (stable throughout)")
    print("| sweep | CPU ms / point | ratio | eigenvalue solves |")
    print("|---|---|---|---|")
    print(f"| without stability | {1e3 * t_off / 80:.2f} | 1.00 | 0 |")
    print(f"| with the `stable` column (default: every row) | {1e3 * t_on / 80:.2f} | "
          f"{t_on / t_off:.3f} | {df_on.attrs['stability_checks']} |")
    print(f"| with `omega_1` at every point | {1e3 * t_w1 / 80:.2f} | {t_w1 / t_off:.3f} | "
          f"{df_w1.attrs['stability_checks']} |")
    print(f"(outputs identical to {same:.1e}; all rows stable: {bool(df_on.stable.all())})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    run(ap.parse_args().repeats)
