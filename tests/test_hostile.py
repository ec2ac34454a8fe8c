"""The classes of a hostile campaign, each fixed at its root and checked here on the campaign's own
examples and on other members of the same class: nothing of the user's is lost (an output that is
an input, a twin file the user never named, a file's mode, owner and hard links), nothing is
created before the input is validated, one writer per output at a time, inputs that never come
are not waited on forever, fitted values at a bound are not called determined, and every flag and
environment variable is checked like the arguments."""

import json
import os
import stat
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.cli import main
from rodnlp.output import INPUTS, write_text
from rodnlp.targets import check_table_target

SWEEP = ["sweep", "--cauchy", "1", "5", "--points", "3", "--psi0", "30"]
MEASURED = pd.DataFrame({"psi0": [45.0] * 4, "U": [10.0, 20.0, 30.0, 40.0], "quantity": ["drag_N"] * 4,
                         "value": [0.0339, 0.0881, 0.1356, 0.1800], "std": [0.002] * 4})
"""R3's drag at psi0 = 45 (the calibration docstring's example: C_D near 1)."""


def _no_work(monkeypatch):
    for name in ("sweep", "solve"):
        monkeypatch.setattr(f"rodnlp.cli.{name}", lambda *a, **k: pytest.fail("worked before refusing"))


def _refused(argv, capsys) -> str:
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    assert code == 2
    return capsys.readouterr().err


# -- nothing of the user's is lost ----------------------------------------------------------------
def test_an_output_that_is_an_input_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    cal = tmp_path / "cal"
    cal.mkdir()
    data = cal / "estimates.csv"                  # the campaign's case: the measurements named as calibrate writes
    MEASURED.to_csv(data, index=False)
    before = data.read_bytes()
    monkeypatch.setattr("rodnlp.analysis.calibration.calibrate", lambda *a, **k: pytest.fail("fitted"))
    err = _refused(["calibrate", "--specimen", "R3", "--data", str(data), "--fit", "C_D", "--out", str(cal)], capsys)
    assert "`--out` would write" in err and "`--data` input" in err
    assert data.read_bytes() == before
    # the same through a link, and a specimen file that the design ... the input of any command
    (tmp_path / "link.csv").symlink_to(data)
    err = _refused(["calibrate", "--specimen", "R3", "--data", str(tmp_path / "link.csv"), "--fit", "C_D",
                    "--out", str(cal)], capsys)
    assert "`--data` input" in err and data.read_bytes() == before


def test_a_table_named_like_another_format_is_refused(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text("[study]\n")
    err = _refused(["study", "collect", str(tmp_path / "so"), "--table", str(study)], capsys)
    assert "not .toml" in err and study.read_text() == "[study]\n"
    assert not (tmp_path / "so").exists()


def test_the_write_guard_never_writes_over_an_input(tmp_path):
    f = tmp_path / "in.csv"
    f.write_text("mine")
    token = INPUTS.set(set())
    try:
        rodnlp.checks.input_text(f, "measurements", argument="data")
        with pytest.raises(rodnlp.InputError, match="it is an input of this command"):
            write_text(f, "theirs")
    finally:
        INPUTS.reset(token)
    assert f.read_text() == "mine"


@pytest.mark.parametrize("twin", ["r.diagnostics.csv", "r.csv.meta.json", "r.diagnostics.csv.meta.json"])
def test_a_twin_file_the_user_owns_is_never_replaced(tmp_path, capsys, monkeypatch, twin):
    _no_work(monkeypatch)
    (tmp_path / twin).write_text("my own\n")
    err = _refused(SWEEP + ["--table", str(tmp_path / "r.csv")], capsys)
    assert repr(str(tmp_path / twin)) in err and "rodnlp did not write" in err
    assert (tmp_path / twin).read_text() == "my own\n" and not (tmp_path / "r.csv").exists()


def test_a_twin_that_is_a_fifo_is_refused_not_waited_on(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    os.mkfifo(tmp_path / "r.csv.meta.json")
    t0 = time.monotonic()
    err = _refused(SWEEP + ["--table", str(tmp_path / "r.csv")], capsys)
    assert "FIFO" in err and time.monotonic() - t0 < 10


def test_twins_of_an_earlier_run_are_rewritten(tmp_path):
    """The twins rodnlp wrote itself are its own: a second run replaces them."""
    r = tmp_path / "r.csv"
    for _ in range(2):
        assert main(SWEEP + ["--table", str(r)]) == 0
    assert json.loads((tmp_path / "r.csv.meta.json").read_text())["rodnlp_version"] == rodnlp.__version__
    assert (tmp_path / "r.diagnostics.csv").exists()


def test_a_replaced_file_keeps_its_mode_owner_and_hard_links(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("old")
    os.chmod(f, 0o600)
    if os.geteuid() == 0:
        os.chown(f, 65534, 65534)
    write_text(f, "new")
    st = os.stat(f)
    assert f.read_text() == "new" and stat.S_IMODE(st.st_mode) == 0o600
    if os.geteuid() == 0:
        assert (st.st_uid, st.st_gid) == (65534, 65534)
    link = tmp_path / "link.csv"                     # through a symbolic link: the file's mode kept
    link.symlink_to(f)
    write_text(link, "newer")
    assert link.is_symlink() and stat.S_IMODE(os.stat(f).st_mode) == 0o600
    hard = tmp_path / "hard.csv"                     # a hard link sees the new content
    os.link(f, hard)
    write_text(f, "newest")
    assert hard.read_text() == "newest" and os.stat(f).st_ino == os.stat(hard).st_ino
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.csv", "link.csv", "t.csv"]


# -- nothing created before validation -------------------------------------------------------------
@pytest.mark.parametrize("argv, left", [
    (["calibrate", "--specimen", "R3", "--data", "{tmp}/empty.csv", "--fit", "C_D", "--out", "{tmp}/cal"], "cal"),
    (["study", "collect", "{tmp}/nosuch"], "nosuch"),
    (SWEEP + ["--psi0", "120", "--out", "{tmp}/d/e"], "d"),
    (SWEEP + ["--table", "{tmp}/t.csv/"], "t.csv"),
    (SWEEP + ["--table", "{tmp}/new/t.xlsx"], "new"),
    (["solve", "--cauchy", "-1", "--profile", "{tmp}/p/p.csv"], "p"),
])
def test_a_refused_command_leaves_no_trace(tmp_path, capsys, argv, left):
    (tmp_path / "empty.csv").write_text("")
    before = sorted(p.name for p in tmp_path.iterdir())
    _refused([a.format(tmp=tmp_path) for a in argv], capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == before and not (tmp_path / left).exists()


# -- one writer per output ------------------------------------------------------------------------
def test_a_second_run_on_the_same_table_is_refused_naming_the_first(tmp_path, capsys):
    table = tmp_path / "r.csv"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom rodnlp.output_lock import OutputLock\n"
                               f"with OutputLock([{str(table)!r}], '--table'):\n    print('held', flush=True)\n"
                               "    sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        err = _refused(SWEEP + ["--table", str(table)], capsys)
        assert f"another rodnlp run (process {holder.pid})" in err
        with pytest.raises(rodnlp.InputError, match="another rodnlp run"):           # the API takes it too
            rodnlp.sweep(rodnlp.Scene(psi0=30.0), cauchy=[1.0, 2.0], out=table)
    finally:
        holder.communicate("")
    assert not table.exists()
    assert main(SWEEP + ["--table", str(table)]) == 0                               # released: it runs
    assert len(pd.read_csv(table)) == 3


# -- inputs that never come -----------------------------------------------------------------------
def test_an_input_fifo_nobody_writes_is_refused_in_seconds(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("rodnlp.checks.INPUT_WAIT", 0.5)
    fifo = tmp_path / "design.toml"
    os.mkfifo(fifo)
    t0 = time.monotonic()
    for argv in (["design", "--config", str(fifo), "--out", str(tmp_path / "o")],
                 ["study", "run", str(fifo), "--out", str(tmp_path / "o")]):
        err = _refused(argv, capsys)
        assert "sent nothing for 0.5 s" in err
    assert time.monotonic() - t0 < 10 and not (tmp_path / "o").exists()


def test_an_input_from_a_pipe_with_a_writer_is_read(tmp_path):
    fifo = tmp_path / "data.csv"
    os.mkfifo(fifo)
    writer = subprocess.Popen(["sh", "-c", f"sleep 0.3; printf 'psi0,U\\n45,10\\n' > {fifo}"])
    try:
        assert rodnlp.checks.input_text(fifo, "measurements", argument="data") == "psi0,U\n45,10\n"
    finally:
        writer.wait(10)


# -- silent garbage -------------------------------------------------------------------------------
def test_a_fit_at_its_bound_is_flagged_not_determined():
    """Drag given in mN where N is meant: C_D runs to its upper bound (100 times the start)."""
    data = MEASURED.assign(value=MEASURED.value * 1000, std=MEASURED["std"] * 1000)
    res = rodnlp.calibrate("R3", data, fit="C_D", level=np.float32(0.9), profile=False, progress=False)
    est = res.estimates.iloc[0]
    hi = rodnlp.specimen("R3").C_D * 100
    assert est.at_bound == "upper" and not est.determined
    assert est.value == pytest.approx(hi, rel=1e-5) and est.ci_high <= hi * (1 + 1e-12)
    assert any("upper bound" in n for n in res.identifiability) and "at its upper bound" in res.summary()
    ok = rodnlp.calibrate("R3", MEASURED, fit="C_D", progress=False).estimates.iloc[0]   # the right units
    assert ok.at_bound == "" and ok.determined


@pytest.mark.parametrize("kw, arg", [(dict(profile="yes"), "profile"), (dict(progress=2), "progress"),
                                     (dict(fit=None), "fit"), (dict(bounds=[("C_D", 0.5, 2)]), "bounds"),
                                     (dict(level=1.0), "level")])
def test_calibrate_checks_every_argument(kw, arg):
    with pytest.raises(rodnlp.InputError) as e:
        rodnlp.calibrate("R3", MEASURED, **{"fit": "C_D", **kw})
    assert e.value.argument == arg


def test_a_measurement_claiming_impossible_precision_is_refused():
    with pytest.raises(rodnlp.InputError, match="row 3, column `std`.*no measurement is that precise"):
        rodnlp.calibrate("R3", MEASURED.assign(std=[0.002, 1e-300, 0.002, 0.002]), fit="C_D")


def test_simulate_refuses_another_rods_units():
    eq = rodnlp.solve(rodnlp.specimen("R3").scene(U=20.0, psi0=0.0), check_stability=False)
    with pytest.raises(rodnlp.InputError, match="R1 is not the rod that was solved"):
        rodnlp.simulate(eq, 1.0, specimen=rodnlp.specimen("R1"))


@pytest.mark.parametrize("value", [np.timedelta64(30), np.datetime64("2026-01-01")])
def test_a_time_is_not_a_number(value):
    with pytest.raises(rodnlp.InputError, match="cauchy.*a time"):
        rodnlp.Scene(cauchy=value)


@pytest.mark.parametrize("name, value", [("RODNLP_COMPILE", "maybe"), ("RODNLP_BLAS_THREADS", "abc"),
                                         ("RODNLP_BLAS_THREADS", "-1"), ("RODNLP_BLAS_THREADS", "0")])
def test_environment_variables_are_checked_like_arguments(name, value, monkeypatch):
    monkeypatch.setenv(name, value)
    rodnlp.clear_caches()
    try:
        with pytest.raises(rodnlp.InputError, match=f"{name}='{value}'"):
            rodnlp.solve(rodnlp.Scene(cauchy=2.0, psi0=10.0), disc=rodnlp.Discretisation(3, 5))
    finally:
        monkeypatch.delenv(name)
        rodnlp.clear_caches()


# -- tracebacks -----------------------------------------------------------------------------------
def test_a_tiny_snap_time_is_refused_cleanly(capsys):
    err = _refused(["solve", "--cauchy", "5", "--snap-time", "1e-300"], capsys)
    assert "--snap-time must be 0" in err and "Traceback" not in err
    with pytest.raises(rodnlp.InputError, match="snap_time"):
        rodnlp.ContinuationOptions(snap_time=1e-300)


def test_a_broken_netcdf_install_is_found_before_the_sweep(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "netCDF4", None)            # import netCDF4 -> ImportError
    with pytest.raises(rodnlp.InputError, match="netCDF4"):
        check_table_target(tmp_path / "x.nc", "--table")
    assert not list(tmp_path.iterdir())


# -- legal input accepted -------------------------------------------------------------------------
def test_a_very_soft_spring_root_solves_where_a_sweep_goes():
    """Newton from the straight rod fails (the root swings at once); solve ramps up from a tenth
    of the load, as a sweep does, and lands on the sweep's equilibrium."""
    sc = rodnlp.Scene(cauchy=1, lam=0.21, eta=1.2, psi0=45, root_stiffness=1e-6)
    eq = rodnlp.solve(sc)
    row = rodnlp.sweep(sc, cauchy=np.geomspace(0.01, 1, 10)).iloc[-1]
    for k in ("R", "x_tip", "y_tip", "z_tip"):
        assert abs(eq.values[k] - row[k]) <= 1e-8 * max(1.0, abs(row[k])), k
    assert eq.stable and eq.x_tip > 0.99                          # aligned with the flow, as a flag
