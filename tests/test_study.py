"""Studies on Dask: resume after a kill, failures, damaged and foreign parts, bad files (the
values against serial sweeps, on a real cluster: tests/test_cluster.py)."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest

import rodnlp
from rodnlp.io.study import collect, run_study
from rodnlp.io.study_file import load_study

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


# the tests that run a study on a real Dask cluster (this one, or the CLI's own LocalCluster) are
# end to end: the slow tier (pytest -m slow, CI's second step)
@pytest.fixture(scope="module")
def cluster_client():
    from dask.distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=40)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.mark.slow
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
    assert not [f for f in os.listdir(parts) if "rodnlp-tmp" in f and not f.startswith(".")]
    study = load_study(path)
    # a part written just before the kill may have no record yet: it is re-run, not trusted
    recorded = len((out / "done.jsonl").read_text().splitlines())
    assert n_before - 2 <= recorded <= n_before
    res = run_study(study, str(out), client=cluster_client, progress=False)
    assert res["skipped"] == recorded and res["done"] == 12 - recorded
    a = collect(str(out))
    assert len(a) == 12 * 8 and not a.duplicated(["task", "point"]).any() and a.attrs["left_out"] == []
    # the values equal serial sweeps: tests/test_cluster.py


@pytest.mark.slow
def test_failing_task_is_reported_and_others_go_on(tmp_path, cluster_client):
    """lam = 0.01, eta = 0.1 at psi0 = 85 has a fold near C_Y = 121 past which the rod does not
    come to rest: its sweep fails (here at the fold, snap_time = 0: simulating the snap costs
    20 s); the psi0 = 45 task of the same grid finishes."""
    path = _write(tmp_path, """
        [grid]
        lam = [0.01]
        eta = [0.1]
        psi0 = [45, 85]
        [sweep]
        cauchy = [100, 130]
        points = 4
        snap_time = 0
        """)
    res = run_study(load_study(path), str(tmp_path / "o"), client=cluster_client, progress=False)
    assert res["done"] == 1 and res["failed"] == 1
    tid, msg = res["failures"][0]
    assert tid == "0001" and "folds at C_Y = 120.88" in msg     # the task's sweep meets a fold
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
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\nsnap_time = -1\n", r"`sweep.snap_time`: expected a number"),
    ("[grid]\npsi0 = [0]\n[sweep]\nspeed = [5, 10]\n", r"a speed sweep needs grid.specimens"),
    ("[grid]\npsi0 = [0]\ncolour = [1]\n[sweep]\ncauchy = [0.1, 10]\n", r"`grid.colour`: unknown key"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\n[solver]\nx = 1\n", r"`solver`: unknown table"),
])
def test_malformed_study_files(tmp_path, text, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        load_study(_write(tmp_path, text))


@pytest.mark.slow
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


# ---------------------------------------------------------------------------
# Nothing lost, nothing silently damaged (issue: reliability)
# ---------------------------------------------------------------------------
TINY = """
[study]
name = "tiny"
[grid]
lam = [0.3, 0.6]
psi0 = [30]
[sweep]
cauchy = [0.1, 1]
points = 3
"""


def _part(out, tid):
    return out / "parts" / f"task_{tid}.csv"


@pytest.mark.slow
def test_damaged_parts_are_found_left_out_and_repaired(tmp_path, cluster_client):
    """A truncated part, one with swapped column names, one holding another task's rows, an empty
    one and random bytes: collect leaves each out with its reason (no traceback), and the next
    run re-runs exactly those and says so; the joined table is then whole again."""
    text = TINY.replace("lam = [0.3, 0.6]", "lam = [0.2, 0.3, 0.4, 0.5, 0.6]")
    study = load_study(_write(tmp_path, text))
    out = tmp_path / "o"
    assert run_study(study, str(out), client=cluster_client, progress=False)["done"] == 5
    whole = collect(str(out))
    assert len(whole) == 15 and whole.attrs["left_out"] == []
    ids = [tid for tid, _ in study.tasks]
    p0 = _part(out, ids[0]).read_bytes()
    _part(out, ids[0]).write_bytes(p0[: len(p0) // 2])                       # truncated
    lines = _part(out, ids[1]).read_text().splitlines()
    head = lines[0].split(",")
    head[3], head[4] = head[4], head[3]
    _part(out, ids[1]).write_text("\n".join([",".join(head)] + lines[1:]) + "\n")   # swapped names
    _part(out, ids[2]).write_bytes(_part(out, ids[3]).read_bytes())          # another task's rows
    _part(out, ids[3]).write_bytes(b"")                                      # empty
    _part(out, ids[4]).write_bytes(os.urandom(300))                          # random bytes
    left = collect(str(out))
    assert len(left) == 0 and {t for t, _ in left.attrs["left_out"]} == set(ids)
    assert all("checksum" in why for _, why in left.attrs["left_out"])
    res = run_study(study, str(out), client=cluster_client, progress=False)
    assert res["skipped"] == 0 and res["done"] == 5 and len(res["repaired"]) == 5
    again = collect(str(out))
    keys = ["task", "point", "cauchy", "R", "x_tip"]
    pd.testing.assert_frame_equal(again[keys], whole[keys])


@pytest.mark.slow
def test_manifest_damage_lock_and_stale_temporaries(tmp_path, cluster_client):
    study = load_study(_write(tmp_path, TINY))
    out = tmp_path / "o"
    run_study(study, str(out), client=cluster_client, progress=False)
    (out / "manifest.json").write_text("{not json")
    (out / "parts" / ".task_0000.csv.rodnlp-tmp-999-1").write_bytes(b"")   # a full disk's leftovers
    (out / ".manifest.json.rodnlp-tmp-999-1").write_bytes(b"")
    (out / "notes.tmp.txt").write_text("mine")                            # the user's: kept
    (out / "parts" / "draft.tmpl").write_text("mine")
    with pytest.raises(rodnlp.RodnlpError, match="manifest of .* is missing or damaged"):
        collect(str(out))
    res = run_study(study, str(out), client=cluster_client, progress=False)
    assert res["skipped"] == 2 and res["done"] == 0
    assert any("manifest was damaged" in n for n in res["notes"])
    assert any("2 stale temporary" in n for n in res["notes"])
    assert not [f for f in os.listdir(out / "parts") if "rodnlp-tmp" in f]
    assert (out / "notes.tmp.txt").read_text() == "mine" and (out / "parts" / "draft.tmpl").read_text() == "mine"
    assert len(collect(str(out))) == 6
    # one run per folder at a time
    from rodnlp.io.study import _Folder
    holder = _Folder(str(out))
    holder.lock()
    try:
        with pytest.raises(rodnlp.RodnlpError, match="in use by another `rodnlp study run`"):
            run_study(study, str(out), client=cluster_client, progress=False)
    finally:
        holder.unlock()


def test_five_digit_task_ids(tmp_path):
    """10,001 tasks: ids have five digits, and a part of task 10000 is checked and collected
    (the old pattern task_NNNN.csv missed it)."""
    from rodnlp.io.study import _Folder, run_task
    lams = ", ".join(f"{0.01 + 0.9 * i / 10000:.6f}" for i in range(10001))
    study = load_study(_write(tmp_path, TINY.replace("lam = [0.3, 0.6]", f"lam = [{lams}]")))
    assert len(study.tasks) == 10001 and study.tasks[-1][0] == "10000" and study.tasks[0][0] == "00000"
    out = tmp_path / "big"
    folder = _Folder(str(out))
    folder.prepare(study)
    tid, fields = study.tasks[-1]
    rec = run_task(tid, fields, study.kind, study.points, None, {}, str(out))
    assert rec["ok"]
    folder.record(dict(rec, spec=folder.specs[tid]))
    assert folder.check(tid, folder.records()[tid], len(study.points), folder.specs[tid]) is None
    df = collect(str(out))
    assert set(df.task) == {"10000"} and len(df) == 3
    assert len(df.attrs["left_out"]) == 10000 and df.attrs["left_out"][0] == ("00000", "the part is missing")


def test_write_failure_is_a_failed_task_not_a_traceback(tmp_path, monkeypatch):
    """A full disk while writing a part: the task is reported failed with the reason, and no
    temporary file is left behind."""
    import errno

    import rodnlp.io.study as S
    study = load_study(_write(tmp_path, TINY))
    out = tmp_path / "o"
    S._Folder(str(out)).prepare(study)
    real_fdopen = os.fdopen

    def full_fdopen(fd, mode="r", *a, **k):                  # the writer's temporary file: a full disk
        path = os.readlink(f"/proc/self/fd/{fd}")
        if "rodnlp-tmp" in path and ".csv" in path and "w" in mode:
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_fdopen(fd, mode, *a, **k)

    monkeypatch.setattr("os.fdopen", full_fdopen)
    tid, fields = study.tasks[0]
    rec = S.run_task(tid, fields, study.kind, study.points, None, {}, str(out))
    assert not rec["ok"] and "No space left on device" in rec["message"]
    assert (out / "failed" / f"task_{tid}.json").exists()
    assert not [f for f in os.listdir(out / "parts") if "rodnlp-tmp" in f]      # nothing left behind


def test_scheduler_address_checked_before_anything_is_written(tmp_path):
    study = load_study(_write(tmp_path, TINY))
    with pytest.raises(rodnlp.InputError, match="`scheduler` must be an address like tcp://host:8786"):
        run_study(study, str(tmp_path / "a"), scheduler="bogus://x")
    with pytest.raises(rodnlp.RodnlpError, match="cannot reach the Dask scheduler.*Nothing was written"):
        run_study(study, str(tmp_path / "b"), scheduler="tcp://127.0.0.1:1", connect_timeout=1.0)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize("text, msg", [
    ("[grid]\nlam = [0.3, 0.3]\n[sweep]\ncauchy = [0.1, 10]\n", r"line 2: `grid.lam`: repeated value"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\n[output]\ncolumns = [\"bogus\", \"R\"]\n",
     r"line 6: `output.columns`: unknown column\(s\) \['bogus'\]"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [1, 1e300]\n", r"line 4: `sweep.cauchy`: `cauchy` must lie"),
    ("study = \"x\"\n[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\n", r"line 1: `study`: must be a table"),
    ("output = 5\n[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\n", r"line 1: `output`: must be a table"),
    ("[grid]\npsi0 = [0]\n[sweep]\ncauchy = [0.1, 10]\npoints = 1000000000\n", r"line 5: `sweep.points`"),
    ("[grid]\nspecimens = [\"R1\", \"r1\"]\n[sweep]\ncauchy = [0.1, 10]\n", r"repeated specimen"),
])
def test_more_malformed_study_files(tmp_path, text, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        load_study(_write(tmp_path, text))


def test_too_many_tasks_is_refused_at_once(tmp_path):
    lam = ", ".join(f"{0.01 + 0.98 * i / 999:.6f}" for i in range(1000))
    eta = ", ".join(f"{0.1 + i:.1f}" for i in range(101))
    with pytest.raises(rodnlp.InputError, match=r"`grid`: 101000 tasks; a study has at most 100000"):
        load_study(_write(tmp_path, f"[grid]\nlam = [{lam}]\neta = [{eta}]\n[sweep]\ncauchy = [0.1, 10]\n"))


def _finish_in_process(study, out):
    """Run every task of ``study`` in this process and record it, as a run would (no cluster)."""
    from rodnlp.io.study import _Folder, run_task
    folder = _Folder(str(out))
    folder.prepare(study)
    for tid, t in study.tasks:
        rec = run_task(tid, t, study.kind, study.points, study.columns, study.disc, str(out))
        folder.record(dict(rec, spec=folder.specs[tid]))


def test_a_folder_knows_which_study_made_each_part(tmp_path):
    """Each part's record names the task that made it: with the manifest deleted, an edited
    study (lam 0.3 -> 0.35) is refused instead of skipping the old parts; the same study resumes
    with nothing to do; a comment added to the study file is the same study; a part copied in
    from another study folder, record and all, is left out by collect with the reason."""
    study = load_study(_write(tmp_path, TINY))
    out = tmp_path / "o"
    _finish_in_process(study, out)
    whole = collect(str(out))
    assert len(whole) == 6 and whole.attrs["left_out"] == []
    (out / "manifest.json").unlink()
    edited = load_study(_write(tmp_path, TINY.replace("0.3", "0.35"), "edited.toml"))
    with pytest.raises(rodnlp.InputError, match="holds parts of a different study .*task 0000"):
        run_study(edited, str(out), progress=False)
    res = run_study(study, str(out), progress=False)          # the same study: nothing to run
    assert res["skipped"] == 2 and res["done"] == 0
    commented = load_study(_write(tmp_path, "# my note\n" + TINY, "commented.toml"))
    assert run_study(commented, str(out), progress=False)["skipped"] == 2
    with pytest.raises(rodnlp.InputError, match="holds results of a different study .*task 0000"):
        run_study(edited, str(out), progress=False)           # with the manifest back: also refused
    other = tmp_path / "other"
    _finish_in_process(edited, other)
    (out / "parts" / "task_0000.csv").write_bytes((other / "parts" / "task_0000.csv").read_bytes())
    with open(out / "done.jsonl", "a") as fh:                 # its record too
        fh.write((other / "done.jsonl").read_text().splitlines()[0] + "\n")
    (out / "parts" / "task_0001.csv").unlink()                # and a deleted part
    (out / "parts" / "task_0007.csv").write_bytes(b"x")       # and a stray one
    got = collect(str(out))
    assert len(got) == 0 and dict(got.attrs["left_out"]) == {
        "0000": "it was made by a different task (its record names another scene or sweep)",
        "0001": "the part is missing", "0007": "the part is no task of this study"}
    assert (out / "parts" / "task_0007.csv").read_bytes() == b"x"   # collect never deletes


def test_a_study_folder_is_never_mixed_with_other_files(tmp_path, capsys):
    """collect refuses while a run holds the folder and refuses to write over the folder's own
    files; a user's manifest.json is never replaced; wrong kinds of entries and a nested-JSON
    log are clear errors."""
    from rodnlp.cli import main
    from rodnlp.io.study import _Folder
    study = load_study(_write(tmp_path, TINY))
    out = tmp_path / "o"
    _finish_in_process(study, out)
    log = (out / "done.jsonl").read_bytes()
    for own, why in (("done.jsonl", "not .jsonl"),
                     ("parts/task_0000.csv", "one of the study folder's own files"),
                     ("manifest.json", "not .json")):
        assert main(["study", "collect", str(out), "--table", str(out / own)]) == 2
        assert why in capsys.readouterr().err
    assert (out / "done.jsonl").read_bytes() == log
    holder = _Folder(str(out))
    holder.lock()
    try:
        with pytest.raises(rodnlp.RodnlpError, match="being written by a `rodnlp study run`"):
            collect(str(out))
    finally:
        holder.unlock()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "manifest.json").write_text('{"my": "own file"}')
    with pytest.raises(rodnlp.InputError, match="not a rodnlp study manifest .* left alone"):
        run_study(study, str(mine), progress=False)
    assert (mine / "manifest.json").read_text() == '{"my": "own file"}'
    with pytest.raises(rodnlp.InputError, match="is below .*, a file"):      # --out under a file
        run_study(study, str(mine / "manifest.json" / "sub"), progress=False)
    for name, make in (("parts", "file"), ("done.jsonl", "folder"), (".lock", "folder")):
        bad = tmp_path / f"bad_{name.strip('.')}"
        bad.mkdir()
        (bad / name).mkdir() if make == "folder" else (bad / name).write_text("x")
        with pytest.raises(rodnlp.InputError, match=f"{name}' should be a "):
            run_study(study, str(bad), progress=False)
    (out / "done.jsonl").write_bytes(b"[" * 100000 + b"\n" + log)          # nested JSON: skipped
    assert len(collect(str(out))) == 6
