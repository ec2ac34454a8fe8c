"""Benchmark: the compiled collocation kernels against CasADi's virtual machine, in one run.

The same calls twice in one process, first with the compiled kernels (``RODNLP_COMPILE=now``:
loaded from the disk cache, compiled first if absent), then with ``RODNLP_COMPILE=0`` (the solvers rebuilt on the
virtual machine): the residual G, the interval Jacobians, one condensed factorisation, a warm
solve, and the default sweep (R3 at psi0 = 45, 80 points over C_Y 0.1-200) with and without
its stability checks.  CPU time, median of repeats; the rows of the two sweeps are compared.
One BLAS thread (as the command line); ``--threads-unset`` leaves OpenBLAS at its default,
the way ``import rodnlp`` runs for a library user.

    python studies/bench_kernels.py [--repeats 7] [--threads-unset]
"""

from __future__ import annotations

import argparse
import os
import sys

if "--threads-unset" not in sys.argv:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import warnings  # noqa: E402

import numpy as np  # noqa: E402

import rodnlp  # noqa: E402

from _timing import cpu  # noqa: E402  (studies/ is the script folder)

R3 = dict(lam=0.21, eta=1.2, weight=3.716)


def measure(repeats: int) -> dict:
    sc = rodnlp.Scene(cauchy=40.0, psi0=45.0, **R3)
    eq = rodnlp.solve(sc)
    pb = eq.problem
    cn, tr = pb.newton, pb.tr
    w, p = np.asarray(eq.w), pb.params(sc)
    Xn, Z, _ = cn.split(w)
    P = tr.interval_params(p)
    nxt = sc.replace(cauchy=41.0)
    out = {"compiled": cn.kernels.compiled}
    out["G"] = cpu(lambda: [cn.G(w, p) for _ in range(50)], repeats)[0] / 50
    out["jacobians"] = cpu(lambda: [cn.kernels.jacobians(Xn[:-1], Z.reshape(cn.N, -1), P) for _ in range(50)],
                           repeats)[0] / 50
    out["factorise"] = cpu(lambda: [cn.factorise(w, p) for _ in range(10)], repeats)[0] / 10
    out["warm solve"] = cpu(lambda: rodnlp.solve(nxt, guess=eq, check_stability=False), repeats)[0]
    base = rodnlp.Scene(psi0=45.0, **R3)
    pts = np.geomspace(0.1, 200.0, 80)
    rodnlp.sweep(base, cauchy=pts[:4])
    k = max(3, repeats // 2)
    out["sweep point, no stability"], out["rows"] = cpu(lambda: rodnlp.sweep(base, cauchy=pts, stability=False), k)
    out["sweep point, no stability"] /= 80
    out["sweep point, default"] = cpu(lambda: rodnlp.sweep(base, cauchy=pts), k)[0] / 80
    return out


def run(repeats: int) -> None:
    warnings.simplefilter("ignore", rodnlp.StabilityWarning)
    os.environ["RODNLP_COMPILE"] = "now"          # the compiled kernels from the first call
    fast = measure(repeats)
    status = rodnlp.kernel_status()
    os.environ["RODNLP_COMPILE"] = "0"
    rodnlp.clear_caches()
    slow = measure(repeats)
    same = max(np.max(np.abs(fast["rows"][c].to_numpy() - slow["rows"][c].to_numpy()))
               for c in ("R", "x_tip", "y_tip", "z_tip", "root_torque"))
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    print(f"compiled kernels: {fast['compiled']} (compiler {status['compiler']}, cache {status['cache']}); "
          f"OPENBLAS_NUM_THREADS={blas}")
    print("R3, psi0 = 45, default mesh (degree 5, 24 intervals); CPU, median of repeats, one run")
    print("| call | compiled | virtual machine | ratio |")
    print("|---|---|---|---|")
    for key in ("G", "jacobians", "factorise", "warm solve", "sweep point, no stability", "sweep point, default"):
        a, b = fast[key], slow[key]
        unit, f = ("us", 1e6) if b < 1e-3 else ("ms", 1e3)
        print(f"| {key} | {f * a:.1f} {unit} | {f * b:.1f} {unit} | {b / a:.2f}x |")
    print(f"(the two sweeps' R and tips agree to {same:.1e})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--threads-unset", action="store_true")
    run(ap.parse_args().repeats)
