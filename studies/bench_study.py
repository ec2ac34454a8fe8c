"""Benchmark: a 16-sweep study (2 specimens x 8 psi0 x 40 points) run with 2 Dask workers
against one process running the same tasks in a plain loop, and the per-task overhead of
the Dask path, in one run.  Wall time (parallel speed-up is a wall-clock quantity), median
of repeats; cluster start-up is reported apart.

    python studies/bench_study.py [--repeats 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import shutil
import statistics
import tempfile
import time

import rodnlp  # noqa: F401  (imported so the workers' import cost is comparable)
from rodnlp.io.study import local_cluster, run_study, run_task
from rodnlp.io.study_file import load_study

STUDY = """
[study]
name = "bench"
[grid]
specimens = ["R1", "R3"]
psi0 = [0, 15, 30, 45, 60, 75, 80, 85]
[sweep]
cauchy = [0.1, 1000]
points = 40
"""


def run(repeats: int) -> None:
    from dask.distributed import Client
    tmp = tempfile.mkdtemp()
    path = os.path.join(tmp, "s.toml")
    with open(path, "w") as fh:
        fh.write(STUDY)
    study = load_study(path)
    t0 = time.perf_counter()
    cluster = local_cluster(2)       # the workers run_study starts (WORKER_CONFIG)
    client = Client(cluster)
    startup = time.perf_counter() - t0
    serial, dask2 = [], []
    for r in range(repeats):
        out = os.path.join(tmp, f"serial{r}")
        os.makedirs(os.path.join(out, "parts"))
        os.makedirs(os.path.join(out, "failed"))
        t0 = time.perf_counter()
        for tid, t in study.tasks:
            run_task(tid, t, study.kind, study.points, study.columns, study.disc, out)
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_study(study, os.path.join(tmp, f"dask{r}"), client=client, progress=False)
        dask2.append(time.perf_counter() - t0)
    # overhead: 16 trivial tasks (2 points each) through Dask vs a loop
    tiny = STUDY.replace("points = 40", "points = 2").replace("cauchy = [0.1, 1000]", "cauchy = [0.1, 0.2]")
    with open(path, "w") as fh:
        fh.write(tiny)
    st2 = load_study(path)
    client.close()
    cluster.close()
    cluster = local_cluster(1)
    client = Client(cluster)       # one worker: the difference to the loop is pure overhead
    run_study(st2, os.path.join(tmp, "tiny_warm"), client=client, progress=False)   # builds
    t0 = time.perf_counter()
    run_study(st2, os.path.join(tmp, "tiny_dask"), client=client, progress=False)
    t_tiny_dask = time.perf_counter() - t0
    out = os.path.join(tmp, "tiny_loop")
    os.makedirs(os.path.join(out, "parts"))
    os.makedirs(os.path.join(out, "failed"))
    t0 = time.perf_counter()
    for tid, t in st2.tasks:
        run_task(tid, t, st2.kind, st2.points, st2.columns, st2.disc, out)
    t_tiny_loop = time.perf_counter() - t0
    client.close()
    cluster.close()
    shutil.rmtree(tmp)
    s, d = statistics.median(serial), statistics.median(dask2)
    print(f"16 sweeps x 40 points: one process {s:.2f} s, 2 Dask workers {d:.2f} s wall "
          f"(median of {repeats}): speed-up {s / d:.2f}x; cluster start-up {startup:.2f} s apart")
    print(f"per-task overhead of the Dask path (1 worker vs a loop): "
          f"{(t_tiny_dask - t_tiny_loop) / 16 * 1e3:.1f} ms ({t_tiny_dask:.2f} s vs {t_tiny_loop:.2f} s "
          "for 16 two-point tasks)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args().repeats)
