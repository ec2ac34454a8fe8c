"""Benchmark: what a stability verdict on every sweep row costs.

The issue's sweep, ``rodnlp.sweep(Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45),
cauchy=np.geomspace(0.1, 200, 80))``, in one process, alternating:

* ``stability=False`` (the peer: no verdict);
* the default: every row checked at its own point, small-damping limit (``Dynamics()``);
* every row, undamped (``Dynamics(mass_number=0)``: a stable row also gets the small-damping
  check that labels it marginal or not);
* every row, a specimen-like damped rod (mass number 0.028, no rotary inertia);
* checks every 16 rows (``StabilityOptions(check_every=16)``, the rows between copy the verdict:
  the old default).

CPU ms per point, median of ``--repeats`` rounds, and the ratio to ``stability=False`` of the
same round.  One BLAS thread (rodnlp's limit inside its calls).

    python studies/bench_verdicts.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

import rodnlp

CASES = {
    "stability=False": dict(stability=False),
    "every row, small-damping limit (default)": {},
    "every row, undamped (+ marginal check)": dict(dynamics=rodnlp.Dynamics(mass_number=0.0)),
    "every row, damped M_a = 0.028": dict(dynamics=rodnlp.Dynamics(mass_number=0.028)),
    "every 16th row (old default, copies)": dict(
        options=rodnlp.Options(stability=rodnlp.StabilityOptions(check_every=16))),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    sc = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    pts = np.geomspace(0.1, 200, 80)
    warnings.simplefilter("ignore", rodnlp.StabilityWarning)
    rodnlp.sweep(sc, cauchy=pts[:5])
    ms = {k: [] for k in CASES}
    ratio = {k: [] for k in CASES}
    for _ in range(a.repeats):
        this = {}
        for name, kw in CASES.items():
            t = time.process_time()
            rodnlp.sweep(sc, cauchy=pts, **kw)
            this[name] = (time.process_time() - t) / len(pts) * 1e3
            ms[name].append(this[name])
        for name in CASES:
            ratio[name].append(this[name] / this["stability=False"])
    print(f"{'case':44s} {'ms CPU/pt':>10s} {'ratio':>7s}")
    for name in CASES:
        print(f"{name:44s} {statistics.median(ms[name]):10.2f} {statistics.median(ratio[name]):7.2f}")


if __name__ == "__main__":
    main()
