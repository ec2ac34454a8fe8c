"""Studies on Dask: same rows as serial sweeps, resume after a kill, failures, bad files."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.study import collect, load_study, run_study

SMALL = """
[study]
name = "small"
[grid]
specimens = ["R1", "R3"]
psi0 = [0, 30, 60, 85]
[sweep]
cauchy = [0.1, 100]
points = 20
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return str(p)


@pytest.fixture(scope="module")
def cluster_client():
    from dask.distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=40)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_study_equals_serial_sweeps(tmp_path, cluster_client):
    """2 specimens x 4 psi0 x 20 points on a LocalCluster: exactly the rows of serial sweeps."""
    study = load_study(_write(tmp_path, SMALL))
    assert len(study.tasks) == 8
    res = run_study(study, str(tmp_path / "out"), client=cluster_client, progress=False)
    assert res["done"] == 8 and res["failed"] == 0
    import json
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert man["done"] == [tid for tid, _ in study.tasks] and man["failed"] == {}
    df = collect(str(tmp_path / "out"))
    assert len(df) == 160 and not df.duplicated(["task", "point"]).any()
    pts = np.geomspace(0.1, 100, 20)
    for tid, t in study.tasks:
        serial = rodnlp.sweep(rodnlp.specimen(t["specimen"]), cauchy=pts, psi0=t["psi0"])
        part = df[df.task == tid].reset_index(drop=True)
        for col in ("cauchy", "R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "drag_N"):
            assert np.array_equal(part[col].to_numpy(), serial[col].to_numpy()) or \
                np.allclose(part[col], serial[col], rtol=0, atol=1e-15), (tid, col)


def test_resume_after_kill(tmp_path, cluster_client):
    """Kill the study process after some parts exist; running again finishes the rest, and
    the joined table equals serial sweeps of every task (no duplicate or missing rows)."""
    text = SMALL.replace('psi0 = [0, 30, 60, 85]', 'psi0 = [0, 15, 30, 45, 60, 75]').replace(
        "points = 20", "points = 8")
    path = _write(tmp_path, text)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "rodnlp.cli", "study", "run", path, "--out", str(out),
                             "--workers", "1", "--no-progress"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    parts = out / "parts"
    t0 = time.time()
    while time.time() - t0 < 120:
        if parts.is_dir() and len([f for f in os.listdir(parts) if f.endswith(".csv")]) >= 3:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len([f for f in os.listdir(parts) if f.endswith(".csv")])
    assert 3 <= n_before < 12
    assert not [f for f in os.listdir(parts) if ".tmp" in f and f.endswith(".csv")]
    study = load_study(path)
    res = run_study(study, str(out), client=cluster_client, progress=False)
    assert res["skipped"] == n_before and res["done"] == 12 - n_before
    a = collect(str(out))
    assert len(a) == 12 * 8 and not a.duplicated(["task", "point"]).any()
    pts = np.geomspace(0.1, 100, 8)
    for tid, t in study.tasks:
        serial = rodnlp.sweep(rodnlp.specimen(t["specimen"]), cauchy=pts, psi0=t["psi0"])
        part = a[a.task == tid].reset_index(drop=True)
        for col in ("cauchy", "R", "x_tip", "y_tip", "z_tip"):
            assert np.allclose(part[col], serial[col], rtol=0, atol=1e-15), (tid, col)


def test_failing_task_is_reported_and_others_go_on(tmp_path, cluster_client):
    """lam = 0.01, eta = 0.1 at psi0 = 85 has a fold near C_Y = 121: its natural-continuation
    sweep fails; the psi0 = 45 task of the same grid finishes."""
    path = _write(tmp_path, """
        [grid]
        lam = [0.01]
        eta = [0.1]
        psi0 = [45, 85]
        [sweep]
        cauchy = [100, 130]
        points = 4
        """)
    res = run_study(load_study(path), str(tmp_path / "o"), client=cluster_client, progress=False)
    assert res["done"] == 1 and res["failed"] == 1
    tid, msg = res["failures"][0]
    assert tid == "0001" and "continuation failed" in msg
    assert (tmp_path / "o" / "failed" / "task_0001.json").exists()
    assert collect(str(tmp_path / "o"))["task"].unique().tolist() == ["0000"]


@pytest.mark.parametrize("text, msg", [
    ("[sweep]\ncauchy = [0.1, 10]\n", r"`grid`: a \[grid\] table is required"),
    ("[grid]\npsi0 = [0]\n", r"`sweep`: a \[sweep\] table is required"),
    ("[grid]\nspecimens = [\"R7\"]\n[sweep]\ncauchy = [0.1, 10]\n", r"unknown specimen 'R7'"),
    ("[grid]\nlam = []\n[sweep]\ncauchy = [0.1, 10]\n", r"`grid.lam`: expected a non-empty list"),
    ("[grid]\nlam = [\"a\"]\n[sweep]\ncauchy = [0.1, 10]\n", r"`grid.lam`: expected numbers"),
    ("[grid]\nlam = [2.0]\n[sweep]\ncauchy = [0.1, 10]\n", r"`grid.lam`: `lam` must lie"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [10, 1]\n", r"`sweep.cauchy`: expected \[lo, hi\]"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\npoints = 1\n", r"`sweep.points`"),
    ("[grid]\npsi0 = [0]\n[sweep]\nspeed = [5, 10]\n", r"a speed sweep needs grid.specimens"),
    ("[grid]\npsi0 = [0]\ncolour = [1]\n[sweep]\ncauchy = [0.1, 10]\n", r"`grid.colour`: unknown key"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\n[solver]\nx = 1\n", r"`solver`: unknown table"),
])
def test_malformed_study_files(tmp_path, text, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        load_study(_write(tmp_path, text))


def test_cli_study_run_and_collect(tmp_path, capsys):
    from rodnlp.cli import main
    path = _write(tmp_path, """
        [grid]
        specimens = ["R3"]
        psi0 = [0, 45]
        [sweep]
        speed = [5, 30]
        points = 6
        [output]
        columns = ["R", "drag_N", "x_tip_mm"]
        """)
    out = tmp_path / "r"
    assert main(["study", "run", path, "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    assert main(["study", "collect", str(out)]) == 0
    df = pd.read_csv(out / "study.csv")
    assert len(df) == 12 and {"U", "R", "drag_N", "x_tip_mm"} <= set(df) and "y_tip" not in df
    assert "2 run, 0 already finished" in capsys.readouterr().out
