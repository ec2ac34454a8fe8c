"""The rodnlp command line.  The round trips through full solves (sweeps, reports, branches, a
fresh interpreter) are the slow tier (pytest -m slow, CI's second step); the argument checks are
quick."""

import subprocess
import sys

import pandas as pd
import pytest

from rodnlp.cli import main


def test_solve_prints_summary(capsys):
    assert main(["solve", "--lam", "0.21", "--eta", "1.2", "--weight", "3.716", "--psi0", "45",
                 "--cauchy", "30"]) == 0
    out = capsys.readouterr().out
    assert "R            =  0.4364333258" in out and "est. error" in out and "newton" in out


def test_solve_specimen_prints_si(capsys):
    assert main(["solve", "--specimen", "R3", "--speed", "20", "--psi0", "45"]) == 0
    out = capsys.readouterr().out
    assert "specimen R3 at U = 20 m/s" in out and " N, root torque" in out


@pytest.mark.slow
def test_sweep_writes_csv_and_plot(tmp_path, capsys):
    csv, png = tmp_path / "r3.csv", tmp_path / "r3.png"
    assert main(["sweep", "--specimen", "R3", "--psi0", "45", "--speed", "5", "65", "--points", "7",
                 "--table", str(csv), "--plot", str(png)]) == 0
    df = pd.read_csv(csv)
    assert len(df) == 7 and {"U", "drag_N", "torque_Nm", "x_tip_mm", "y_tip_mm", "z_tip_mm"} <= set(df)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "7 points in" in capsys.readouterr().out


@pytest.mark.slow
def test_sweep_dimensionless(tmp_path):
    csv = tmp_path / "w.csv"
    assert main(["sweep", "--lam", "0.21", "--eta", "1.2", "--weight", "3.716", "--psi0", "45",
                 "--cauchy", "0.1", "1000", "--points", "9", "--table", str(csv)]) == 0
    df = pd.read_csv(csv)
    assert df["cauchy"].iloc[0] == pytest.approx(0.1) and df["cauchy"].iloc[-1] == pytest.approx(1000)


@pytest.mark.parametrize("argv, msg", [
    (["solve", "--lam", "2", "--cauchy", "1"], "`lam` must lie in (0, 1]"),
    (["solve", "--specimen", "R9", "--speed", "3"], "unknown specimen 'R9'"),
    (["solve", "--cauchy", "-1"], "`cauchy` must lie in"),
    (["solve", "--psi0", "120", "--cauchy", "1"], "`psi0` must lie in [0, 90]"),
])
def test_bad_values_exit_2_with_message(argv, msg, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err


@pytest.mark.parametrize("argv, msg", [
    (["solve", "--lam", "x", "--cauchy", "1"], "argument --lam: expected a number, got 'x'"),
    (["solve", "--lam", "0.5"], "--cauchy is required"),
    (["solve", "--speed", "20", "--lam", "0.5"], "--speed needs --specimen"),
    (["solve", "--specimen", "R3", "--lam", "0.3", "--speed", "3"], "a specimen sets lam"),
    (["sweep", "--cauchy", "1"], "expected 2 arguments"),
    (["sweep", "--cauchy", "0", "10"], "log spacing needs a range above 0"),
    (["sweep", "--cauchy", "1", "10", "--points", "0"], "expected a whole number >= 1"),
    (["solve", "--cauchy", "nan"], "NaN is not allowed"),
    (["solve", "--cauchy", "1", "--method", "bvp4c"], "invalid choice: 'bvp4c'"),
    (["sweep", "--cauchy", "1", "10", "--snap-time", "-3"], "or lie in [0.01, 10000] (time units T)"),
])
def test_malformed_arguments(argv, msg, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert msg in capsys.readouterr().err


@pytest.mark.slow
def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "rodnlp.cli", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("rodnlp ")


@pytest.mark.slow
def test_sensitivity_point_report(tmp_path, capsys):
    out = tmp_path / "sens"
    assert main(["sensitivity", "--specimen", "R3", "--speed", "20", "--psi0", "45", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "inputs ranked by elasticity d ln(output)/d ln(input)" in text and "local Vogel exponent" in text
    assert "d, rho, C_D act only through C_Y" in text
    tab = pd.read_csv(out / "sensitivity.csv")
    assert {"output", "input", "value", "derivative", "elasticity", "derivative_unit"} <= set(tab)
    assert tab.set_index(["output", "input"]).at[("drag_N", "U"), "derivative_unit"] == "N/(m/s)"
    ranks = pd.read_csv(out / "ranked.csv")
    assert list(ranks[ranks.output == "drag_N"]["label"])[:2] == ["U", "d, rho, C_D"]
    assert (out / "tornado.png").stat().st_size > 20_000
    assert {"U", "L", "d", "EI_y", "EI_x", "GJ", "mass", "rho", "C_D"} <= set(tab["input"])
    assert "drag_N" in set(tab["output"])
    assert (out / "report.md").read_text().startswith("# Sensitivity report")


@pytest.mark.slow
def test_sensitivity_sweep_report(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sensitivity", "--lam", "0.21", "--eta", "1.2", "--weight", "3.716", "--psi0", "45",
                 "--cauchy", "50", "1000", "--points", "12", "--out", str(out)]) == 0
    df = pd.read_csv(out / "sensitivity_sweep.csv")
    assert len(df) == 12 and {"vogel", "zeta", "cauchy_eq", "torsion_length", "e_R_cauchy"} <= set(df)
    assert (out / "sensitivity.png").stat().st_size > 10_000
    assert "Vogel exponent over the Table 3 ranges" in capsys.readouterr().out


def test_sensitivity_needs_out(capsys):
    with pytest.raises(SystemExit):
        main(["sensitivity", "--cauchy", "10"])
    assert "--out" in capsys.readouterr().err


@pytest.mark.slow
def test_branch_command(tmp_path, capsys):
    out = tmp_path / "w0"
    assert main(["branch", "--lam", "0.21", "--eta", "1.2", "--weight", "0", "--psi0", "90",
                 "--cauchy", "0.1", "200", "--points", "40", "--out", str(out)]) == 0
    sp = pd.read_csv(out / "special_points.csv")
    br = pd.read_csv(out / "branches.csv")
    assert {"kind", "cauchy", "branch"} <= set(sp) and len(sp) >= 1
    assert set(br.branch) == {0, 1, 2}
    assert (out / "bifurcation.png").stat().st_size > 10_000
    assert "branch point" in capsys.readouterr().out


@pytest.mark.slow
def test_critical_command(tmp_path, capsys):
    out = tmp_path / "map"
    assert main(["critical", "--psi0", "90", "--lam", "0.05", "0.2", "--eta", "1", "4",
                 "--points", "2", "2", "--cauchy-max", "200", "--out", str(out)]) == 0
    m = pd.read_csv(out / "critical.csv")
    assert len(m) == 4 and m.cauchy_crit.notna().all()
    assert (out / "critical.png").stat().st_size > 10_000
    with pytest.raises(SystemExit):
        main(["critical", "--psi0", "90", "--lam", "0.5", "0.1", "--eta", "1", "2", "--out", str(out)])
    assert "--lam needs 0 < LO < HI" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("env, expect", [({}, "1"), ({"RODNLP_BLAS_THREADS": "2"}, "2"),
                                         ({"OPENBLAS_NUM_THREADS": "3"}, "3"),
                                         ({"RODNLP_BLAS_THREADS": "two"}, "1")])
def test_command_runs_with_one_blas_thread_unless_told(env, expect):
    """The `rodnlp` command sets OPENBLAS_NUM_THREADS before numpy loads (a second thread only
    spins here); RODNLP_BLAS_THREADS or the user's own setting win; a library import does not
    touch it."""
    import os
    import subprocess
    import sys
    base = {k: v for k, v in os.environ.items()
            if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "RODNLP_BLAS_THREADS")}
    code = ("import sys; sys.argv[0] = {!r}; import rodnlp, os; "
            "print(os.environ.get('OPENBLAS_NUM_THREADS'))")
    out = subprocess.run([sys.executable, "-c", code.format("/venv/bin/rodnlp")], env={**base, **env},
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == expect
    if not env:
        lib = subprocess.run([sys.executable, "-c", code.format("notebook")], env=base,
                             capture_output=True, text=True, check=True).stdout.strip()
        assert lib == "None"


@pytest.mark.slow
def test_a_one_point_solve_imports_no_pandas():
    """Start-up: a one-point solve (the stability check included) never needs pandas, whose
    import is 40 % of importing rodnlp; sweeps and tables load it on first use
    (rodnlp.lazy)."""
    import subprocess
    import sys
    code = ("import sys, rodnlp; eq = rodnlp.solve(rodnlp.specimen('R3').scene(U=20.0, psi0=45.0)); "
            "print('pandas' in sys.modules, eq.stable); rodnlp.sweep(rodnlp.Scene(), "
            "cauchy=[1.0, 2.0]); print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True", "True"]


@pytest.mark.slow
def test_a_fold_is_said_on_the_command_line(capsys):
    """issue 20's folding scene: `--snap-time 0` refuses at the fold (exit 1), saying where."""
    assert main(["solve", "--cauchy", "7742.718744486046", "--lam", "0.03279009819808509", "--eta",
                 "0.3629637879424604", "--weight", "5.2630945453873395", "--psi0", "89", "--snap-time", "0"]) == 1
    err = capsys.readouterr().err
    assert "folds at C_Y = 89.1952" in err and "--snap-time" in err and "Traceback" not in err
