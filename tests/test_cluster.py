"""A study on a real Dask cluster: a `dask scheduler` and `dask worker` processes started here on
loopback (and stopped here, exactly those).  A worker with four threads gives every part whole,
with the numbers and stability verdicts of one process; killing a worker mid-run loses no
finished part and rewrites none."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import rodnlp
from rodnlp.io.study import collect, run_study
from rodnlp.io.study_file import load_study

DASK = os.path.join(os.path.dirname(sys.executable), "dask")
STUDY = """
[study]
name = "threaded"
[grid]
specimens = ["R1", "R3"]
psi0 = [0, 30, 60, 85]
[sweep]
cauchy = [0.3, 60]
points = 4
"""
COLS = ("cauchy", "R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "drag_N")

pytestmark = pytest.mark.slow      # real Dask clusters: CI's second step (pytest -m slow)


def _start(args, log):
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED="False")
    return subprocess.Popen([DASK, *args], stdout=log, stderr=subprocess.STDOUT, env=env)


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=5)           # a worker whose peer was killed can take long to close
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@pytest.fixture()
def cluster(tmp_path):
    """A scheduler on 127.0.0.1; yields (address, start_worker) and stops exactly the processes
    it started."""
    if not os.path.exists(DASK):
        pytest.fail(f"the dask command is missing next to {sys.executable}")
    sfile = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(sfile)], log)]
    t0 = time.monotonic()
    while not (sfile.exists() and sfile.stat().st_size):
        assert procs[0].poll() is None and time.monotonic() - t0 < 60, "the scheduler did not start"
        time.sleep(0.1)
    address = json.loads(sfile.read_text())["address"]

    def start_worker(nthreads, name):
        p = _start(["worker", "--scheduler-file", str(sfile), "--nthreads", str(nthreads), "--no-nanny",
                    "--no-dashboard", "--name", name, "--host", "127.0.0.1"], log)
        procs.append(p)
        return p

    try:
        yield address, start_worker
    finally:
        _stop(procs[::-1])
        log.close()


def _wait_workers(address, n):
    from dask.distributed import Client
    with Client(address, timeout=30) as c:
        c.wait_for_workers(n, timeout=60)


def _serial(study):
    """Each task's sweep in this process, one at a time."""
    out = {}
    for tid, t in study.tasks:
        out[tid] = rodnlp.sweep(rodnlp.specimen(t["specimen"]), cauchy=list(study.points), psi0=t["psi0"])
    return out


def test_a_four_thread_worker_gives_the_one_process_answers(tmp_path, cluster):
    address, start_worker = cluster
    start_worker(4, "four")
    _wait_workers(address, 1)
    study = load_study(str(_write(tmp_path, STUDY)))
    res = run_study(study, str(tmp_path / "out"), scheduler=address, progress=False)
    assert res["done"] == 8 and res["failed"] == 0
    done = [json.loads(line)["task"] for line in (tmp_path / "out" / "done.jsonl").read_text().splitlines()]
    assert sorted(done) == [tid for tid, _ in study.tasks]
    df = collect(str(tmp_path / "out"))
    assert df.attrs["left_out"] == [] and len(df) == 32
    for tid, ref in _serial(study).items():
        part = df[df.task == tid].reset_index(drop=True)
        for col in COLS:
            assert np.allclose(part[col], ref[col], rtol=0, atol=1e-15), (tid, col)   # CSV round trip
        assert part["stable"].tolist() == ref["stable"].tolist(), tid        # verdicts too


def test_killing_a_worker_mid_run_loses_and_rewrites_nothing(tmp_path, cluster):
    """Two one-thread workers; one is killed once four parts are recorded (some finished on it,
    some in flight).  Before the fix Dask recomputed its finished tasks and rewrote their parts."""
    address, start_worker = cluster
    start_worker(1, "stays")
    doomed = start_worker(1, "doomed")
    _wait_workers(address, 2)
    text = STUDY.replace("psi0 = [0, 30, 60, 85]", "psi0 = [0, 20, 40, 60, 85]")
    study = load_study(str(_write(tmp_path, text)))
    out = tmp_path / "out"
    result = {}
    run = threading.Thread(target=lambda: result.update(
        run_study(study, str(out), scheduler=address, progress=False)))
    run.start()
    log = out / "done.jsonl"
    t0 = time.monotonic()
    while not (log.exists() and len(log.read_text().splitlines()) >= 4):
        assert run.is_alive() and time.monotonic() - t0 < 120
        time.sleep(0.02)
    os.kill(doomed.pid, signal.SIGKILL)                      # finished parts on it, others in flight
    run.join(timeout=300)
    assert not run.is_alive() and result["failed"] == 0 and result["done"] == 10
    recs = [json.loads(line)["task"] for line in log.read_text().splitlines()]
    assert sorted(recs) == [tid for tid, _ in study.tasks]                # each recorded once
    df = collect(str(out))
    assert df.attrs["left_out"] == [] and len(df) == 10 * 4                # none rewritten after


def _write(tmp_path, text):
    p = tmp_path / "study.toml"
    p.write_text(textwrap.dedent(text))
    return p
