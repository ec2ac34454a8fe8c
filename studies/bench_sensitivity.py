"""Benchmark: cost of all parameter sensitivities at one point, as a fraction of the solve,
and against central finite differences of re-solves (time and accuracy), in one run.

Scene: R3 at psi0 = 45 deg, C_Y = 30 (3-D, weight).  Timings are CPU time, median of
repeats.  "solve" is a warm solve from a nearby point (C_Y = 29, as in a sweep) on the
default discretisation, with its default stability check (also shown without it); "sensitivities" is rodnlp.sensitivities() (6 parameters x 7
outputs); "finite differences" are 12 warm re-solves (central, relative step 1e-5).
Accuracy: the largest relative difference from central differences with a 1e-3 step,
Richardson-extrapolated with the 5e-4 step (error O(h^4), about 1e-12).

    python studies/bench_sensitivity.py [--repeats 7]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse


import rodnlp

from _timing import cpu  # studies/ is the script folder

PARAMS = ("cauchy", "lam", "eta", "weight", "psi0")
OUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist")




def fd(sc, eq, h):
    J = {}
    for name in PARAMS:
        v = getattr(sc, name)
        st = h * max(1.0, abs(v))
        a = rodnlp.solve(sc.replace(**{name: v + st}), guess=eq, error_estimate=False).values
        b = rodnlp.solve(sc.replace(**{name: v - st}), guess=eq, error_estimate=False).values
        J[name] = {k: (a[k] - b[k]) / (2 * st) for k in OUTS}
    return J


def run(repeats: int = 7) -> None:
    sc = rodnlp.Scene(cauchy=30.0, psi0=45.0, lam=0.21, eta=1.2, weight=3.716)
    near = rodnlp.solve(sc.replace(cauchy=29.0), error_estimate=False)
    eq = rodnlp.solve(sc, guess=near, error_estimate=False)
    rodnlp.sensitivities(eq)                       # build the Jacobian functions once
    t_solve, _ = cpu(lambda: rodnlp.solve(sc, guess=near, error_estimate=False), repeats)
    t_solve_est, _ = cpu(lambda: rodnlp.solve(sc, guess=near), repeats)
    t_solve_ns, _ = cpu(lambda: rodnlp.solve(sc, guess=near, error_estimate=False,
                                             check_stability=False), repeats)
    t_sens, s = cpu(lambda: rodnlp.sensitivities(eq), repeats)
    r3 = rodnlp.specimen("R3")
    sc3 = r3.scene(U=20.0, psi0=45.0)
    eq3 = rodnlp.solve(sc3, guess=rodnlp.solve(r3.scene(U=19.5, psi0=45.0)), error_estimate=False)
    rodnlp.sensitivities(eq3, specimen=r3)
    t_sens3, _ = cpu(lambda: rodnlp.sensitivities(eq3, specimen=r3), repeats)
    t_tab3, _ = cpu(lambda: rodnlp.sensitivities(eq3, specimen=r3).table, repeats)
    t_fd, J = cpu(lambda: fd(sc, eq, 1e-5), max(1, repeats // 2))
    # accurate reference: Richardson extrapolation of central differences (h, h/2)
    J1, J2 = fd(sc, eq, 1e-3), fd(sc, eq, 5e-4)
    ref = {p: {k: (4 * J2[p][k] - J1[p][k]) / 3 for k in OUTS} for p in PARAMS}

    def err(get):
        return max(abs(get(p, k) - ref[p][k]) / max(abs(ref[p][k]), 1e-8) for p in PARAMS for k in OUTS)

    e_ift = err(lambda p, k: s.jacobian.loc[k, p])
    e_fd = err(lambda p, k: J[p][k])
    print(f"R3 psi0 = 45, C_Y = 30, CPU medians of {repeats}")
    print("| quantity | CPU ms | ratio to the solve | max rel. error vs extrapolated FD |")
    print("|---|---|---|---|")
    print(f"| warm solve (no estimate) | {1e3 * t_solve:.2f} | 1 | |")
    print(f"| warm solve with error estimate | {1e3 * t_solve_est:.2f} | {t_solve_est / t_solve:.2f} | |")
    print(f"| warm solve without the stability check | {1e3 * t_solve_ns:.2f} | {t_solve_ns / t_solve:.2f} | |")
    print(f"| all sensitivities (implicit function) | {1e3 * t_sens:.2f} | {t_sens / t_solve:.2f} | {e_ift:.1e} |")
    print(f"| central differences, 10 re-solves | {1e3 * t_fd:.2f} | {t_fd / t_solve:.2f} | {e_fd:.1e} |")
    print(f"| R3 at U = 20 m/s: sensitivities with the specimen (dimensional) | {1e3 * t_sens3:.2f} | "
          f"{t_sens3 / t_solve:.2f} ({t_sens3 / t_solve_ns:.2f} of the solve without its check) | |")
    print(f"| the same as a table (the default return) | {1e3 * t_tab3:.2f} | {t_tab3 / t_solve:.2f} | |")
    print(f"implicit-function sensitivities are {t_fd / t_sens:.1f}x faster than finite differences")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    run(ap.parse_args().repeats)
