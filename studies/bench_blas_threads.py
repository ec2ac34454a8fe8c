"""Benchmark: a library user's sweep against the command's, by OpenBLAS threads.

`rodnlp.sweep(Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45), cauchy=np.geomspace(0.1, 200, 80))`
with and without its stability checks, each in a fresh process, in three environments:

* the user's default (no thread variable set): rodnlp limits BLAS to one thread inside its calls
  (rodnlp/numerics/blas.py);
* ``OPENBLAS_NUM_THREADS=1`` (what the ``rodnlp`` command sets);
* ``OPENBLAS_NUM_THREADS=<cores>``: the user asked for every core, which rodnlp respects -- and
  what every library user ran with before the limit.

CPU and wall ms per point, median of ``--repeats`` sweeps after a warm-up, ratios against the
command's environment measured in the same run.

    python studies/bench_blas_threads.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import json, sys, time
import numpy as np
import rodnlp
sc = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45)
pts = np.geomspace(0.1, 200, 80)
rodnlp.sweep(sc, cauchy=pts[:5])
out = {}
for stab in (True, False):
    ts = []
    for _ in range(int(sys.argv[1])):
        t, w = time.process_time(), time.perf_counter()
        rodnlp.sweep(sc, cauchy=pts, stability=stab)
        ts.append(((time.process_time() - t) / len(pts) * 1e3, (time.perf_counter() - w) / len(pts) * 1e3))
    ts.sort()
    out["with stability" if stab else "no stability"] = ts[len(ts) // 2]
print(json.dumps(out))
"""


def run(env_extra: dict, repeats: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                              "RODNLP_BLAS_THREADS")}
    env.update(env_extra)
    p = subprocess.run([sys.executable, "-c", CHILD, str(repeats)], capture_output=True, text=True, env=env,
                       check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    cores = os.cpu_count() or 1
    envs = [("user's default (rodnlp limits BLAS inside its calls)", {}),
            ("OPENBLAS_NUM_THREADS=1 (the rodnlp command)", {"OPENBLAS_NUM_THREADS": "1"}),
            (f"OPENBLAS_NUM_THREADS={cores} (all cores; before the limit, every library user)",
             {"OPENBLAS_NUM_THREADS": str(cores)})]
    res = [(name, run(e, a.repeats)) for name, e in envs]
    ref = res[1][1]
    print("| environment | sweep with stability: CPU ms/pt, wall ms/pt, CPU ratio | without: CPU, wall, ratio |")
    print("|---|---|---|")
    for name, r in res:
        cells = []
        for k in ("with stability", "no stability"):
            cpu, wall = r[k]
            cells.append(f"{cpu:.2f}, {wall:.2f}, {cpu / ref[k][0]:.2f}")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
