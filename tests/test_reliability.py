"""Every bad input a clear error naming the argument, before any work is done; documented limits."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import rodnlp
import rodnlp.io.study
from rodnlp.cli import main
from rodnlp.io.design_file import load_design_config
from rodnlp.analysis.design.expressions import compile_expression, parse_constraint
from rodnlp.limits import MAX_GRID, MAX_POINTS, MAX_STARTS

SOLVE = ["solve", "--lam", "0.5", "--cauchy", "1"]
SWEEP = ["sweep", "--lam", "0.5", "--cauchy", "0.1", "1", "--points", "3"]


def _err(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


# ---------------------------------------------------------------------------
# Output targets are checked first
# ---------------------------------------------------------------------------
def test_missing_output_folders_are_created(tmp_path, capsys):
    prof = tmp_path / "new" / "deeper" / "p.csv"
    assert main(SOLVE + ["--profile", str(prof)]) == 0 and prof.exists()
    out = tmp_path / "a" / "b" / "s.csv"
    assert main(SWEEP + ["--table", str(out)]) == 0 and out.exists()


@pytest.mark.parametrize("argv_tail, msg", [
    (["--profile", ""], "`--profile` must be a file path, got an empty string"),
    (["--profile", "{dir}"], "is a folder; give a file name"),
])
def test_solve_output_refused_before_solving(tmp_path, capsys, monkeypatch, argv_tail, msg):
    argv = SOLVE + [a.format(dir=tmp_path) for a in argv_tail]

    def no_solve(*a, **k):
        raise AssertionError("the command solved before checking its output path")
    monkeypatch.setattr("rodnlp.cli.solve", no_solve)
    assert main(argv) == 2
    assert msg in _err(capsys)


@pytest.mark.parametrize("argv_tail, msg", [
    (["--table", "{dir}"], "`--table` {dir!s} is a folder"),
    (["--plot", "{dir}/x.txt"], "`--plot` {dir!s}/x.txt must end with one of .png"),
    (["--table", "{file}/x.csv"], "exists and is not a folder"),
    (["--out", "{file}"], "is a file; give a folder"),
])
def test_sweep_output_refused_before_solving(tmp_path, capsys, argv_tail, msg):
    f = tmp_path / "afile"
    f.write_text("x")
    argv = SWEEP + [a.format(dir=tmp_path, file=f) for a in argv_tail]
    assert main(argv) == 2
    assert msg.format(dir=tmp_path).replace("'", "") in _err(capsys).replace("'", "")
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("cmd", [
    ["sensitivity", "--lam", "0.5", "--cauchy", "1"],
    ["branch", "--lam", "0.5", "--psi0", "90", "--cauchy", "1", "10"],
    ["reproduce"],
    ["modes", "--cauchy", "1"],
    ["critical", "--psi0", "90", "--lam", "0.1", "0.2", "--eta", "1", "2"],
])
def test_folder_outputs_refuse_files(tmp_path, capsys, cmd):
    f = tmp_path / "existing.csv"
    f.write_text("x")
    assert main(cmd + ["--out", str(f)]) == 2
    assert "is a file; give a folder" in _err(capsys)


@pytest.mark.slow
def test_study_outputs(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('[grid]\nlam = [0.5]\n[sweep]\ncauchy = [0.1, 1]\npoints = 2\n')
    f = tmp_path / "existing.csv"
    f.write_text("x")
    assert main(["study", "run", str(study), "--out", str(f), "--no-progress"]) == 2
    assert "is a file; give a folder" in _err(capsys)
    out = tmp_path / "r"
    assert main(["study", "run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    joined = tmp_path / "missing" / "all.csv"
    assert main(["study", "collect", str(out), "--table", str(joined)]) == 0 and joined.exists()


def test_study_scheduler_address_is_checked(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('[grid]\nlam = [0.5]\n[sweep]\ncauchy = [0.1, 1]\npoints = 2\n')
    assert main(["study", "run", str(study), "--out", str(tmp_path / "o"), "--scheduler", "bogus://x"]) == 2
    assert "`scheduler` must be an address like tcp://host:8786" in _err(capsys)
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------
# Limits and degenerate ranges
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("argv, msg", [
    (["sweep", "--cauchy", "1", "1", "--points", "5"], "needs two different values"),
    (["sweep", "--cauchy", "0.1", "10", "--points", "1"], "needs --points >= 2"),
    (["sensitivity", "--cauchy", "0.1", "10", "--points", "1", "--out", "o"], "needs --points >= 2"),
    (["sweep", "--cauchy", "0.1", "10", "--points", str(MAX_POINTS + 1)], f"at most {MAX_POINTS}"),
    (["critical", "--psi0", "90", "--lam", "0.1", "0.2", "--eta", "1", "2", "--points", "200", "200", "--out", "o"],
     f"at most {MAX_GRID} cells"),
])
def test_cli_ranges_and_limits(argv, msg, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2 and msg in capsys.readouterr().err


def _design(**kw):
    args = dict(scene=rodnlp.Scene(), vary={"lam": (0.1, 0.9)})
    args.update(kw)
    return rodnlp.design(args.pop("scene"), args.pop("vary"), **args)


@pytest.mark.parametrize("call, arg, msg", [
    (lambda: rodnlp.sweep(rodnlp.Scene(), cauchy=[1, 2], out=123), "out", "must be a file path"),
    (lambda: rodnlp.sweep(rodnlp.Scene(), cauchy=[1, 2], callback=5), "callback", "must be callable"),
    (lambda: rodnlp.sweep(rodnlp.Scene(), cauchy=np.ones(MAX_POINTS + 1)), "cauchy", "at most"),
    (lambda: _design(weights=["a"]), "weights", "must be a real number, got the string 'a'"),
    (lambda: _design(tol=-1), "tol", "IPOPT's tolerance"),
    (lambda: _design(tol="x"), "tol", "must be a real number, got the string 'x'"),
    (lambda: _design(vary={"lam": (0.1, 0.5, 0.9)}), "vary", "must be a pair"),
    (lambda: _design(starts=True), "starts", "whole number"),
    (lambda: _design(starts=MAX_STARTS + 1), "starts", f"[1, {MAX_STARTS}]"),
    (lambda: _design(constraints="z_tip >= 0.5"), "constraints", "wrap it in a list"),
    (lambda: _design(specimen=3), "specimen", "a rodnlp.Specimen or a built-in name"),
    (lambda: rodnlp.Scene(cauchy="10"), "cauchy", "got the string '10'"),
    (lambda: rodnlp.Scene(root_stiffness=1e-300), "root_stiffness", "must be >= 1e-06"),
    (lambda: rodnlp.solve(rodnlp.Scene(), side=2), "side", r"\+1 or -1"),
    (lambda: rodnlp.solve(rodnlp.Scene(), follow="up"), "follow", "'stable' or 'connected'"),
    (lambda: rodnlp.modes(rodnlp.Scene()), "eq", "must be a rodnlp.Equilibrium"),
    (lambda: rodnlp.Dynamics(j_z=-1.0), "j_z", "must lie in"),
])
def test_api_arguments(call, arg, msg):
    with pytest.raises(rodnlp.InputError, match=msg) as e:
        call()
    assert e.value.argument == arg


def test_numpy_scalars_accepted_alike():
    d = rodnlp.Discretisation(degree=np.int64(4), intervals=np.int32(8), grading=np.float32(2))
    assert (d.degree, d.intervals, d.grading) == (4, 8, 2.0)


def test_design_accepts_a_specimen_name():
    r3 = rodnlp.specimen("R3")
    small = rodnlp.Discretisation(3, 6, 3.0)
    a = rodnlp.design(r3.scene(U=10.0, psi0=45.0), {"lam": (0.2, 1.0)}, specimen="R3", objective="drag",
                      disc=small, starts=1)
    b = rodnlp.design(r3.scene(U=10.0, psi0=45.0), {"lam": (0.2, 1.0)}, specimen=r3, objective="drag",
                      disc=small, starts=1)
    assert a.objective == b.objective


# ---------------------------------------------------------------------------
# Design TOML: errors name the file, the line and the key
# ---------------------------------------------------------------------------
HEAD = "[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 0.9]\n"


@pytest.mark.parametrize("text, msg", [
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.9, 0.1]\n", r"line 4: `vary.lam`: .*lower < upper"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [true, true]\n", r"line 4: `vary.lam`: expected \[lower, upper\]"),
    (HEAD + "[[operating_points]]\ncauchy = 10.0\n[[operating_points]]\ncauchy = -1\n",
     r"line 8: `operating_points\[1\].cauchy`: `cauchy` must lie"),
    (HEAD + "[[operating_points]]\nspeed = 10.0\n", r"line 6: `operating_points\[0\].speed`: .*unknown field"),
    (HEAD + "[design]\nweights = [1, -1]\n", r"line 6: `design.weights`"),
    (HEAD + "[design]\nobjective = \"max drag\"\n", r"line 6: `design.objective`: .*needs a `specimen`"),
    (HEAD + "[design]\ntol = \"x\"\n", r"line 6: `design.tol`"),
    (HEAD + "[design]\ntol = -1.0\n", r"line 6: `design.tol`"),
    (HEAD + "[design]\nweights = [\"a\"]\n", r"line 6: `design.weights`"),
    (HEAD + "[design]\nstarts = 100000000\n", r"line 6: `design.starts`"),
    (HEAD + "[design]\nconstraints = [\"z_tip > 0.5\"]\n", r"line 6: `design.constraints`"),
])
def test_design_file_errors(tmp_path, text, msg):
    p = tmp_path / "d.toml"
    p.write_text(textwrap.dedent(text))
    with pytest.raises(rodnlp.InputError, match=msg):
        load_design_config(str(p))


# ---------------------------------------------------------------------------
# The expression language: limits, and no code ever runs
# ---------------------------------------------------------------------------
NAMES = {"z_tip", "lam", "R"}


@pytest.mark.parametrize("text, msg", [
    ("9**9**9", "an exponent must be"),
    ("10**10**10", "an exponent must be"),
    ("z_tip**400", "exponents are at most 16"),
    ("1" * 400, r"is larger than 1e\+12"),
    ("-" * 10_000 + "1", "characters long"),
    ("+".join(["z_tip"] * 1500), "characters long"),
    ("z_tip" * 200_000, "characters long"),
    ("abs(" * 70 + "z_tip" + ")" * 70, "nested more than"),
    ("z_tip[True]", "an index must be a whole number"),
])
def test_expression_limits(text, msg):
    with pytest.raises(rodnlp.InputError, match=msg) as e:
        compile_expression(text, NAMES)
    assert len(str(e.value)) < 300            # an excerpt, not the whole text


INJECTIONS = [
    "__import__('os').system('touch PWNED')", "open('PWNED', 'w')", "exec('x=1')", "eval('1')",
    "globals()", "locals()", "vars()", "dir()", "getattr(z_tip, '__class__')", "z_tip.__class__",
    "().__class__.__bases__[0].__subclasses__()", "[c for c in ()]", "{'a': 1}", "lambda: 0",
    "z_tip if 1 else 0", "(x := 1)", "z_tip @ z_tip", "z_tip and lam", "not z_tip", "z_tip < lam",
    "f'{z_tip}'", "b'x'", "print(1)", "abs(z_tip, lam)", "abs(x=z_tip)",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_no_code_is_ever_run(tmp_path, monkeypatch, text):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(rodnlp.InputError):
        compile_expression(text, NAMES)
    with pytest.raises(rodnlp.InputError):
        _design(constraints=[f"{text} >= 0"], starts=1)
    assert not (tmp_path / "PWNED").exists()


def test_constraint_messages_are_short():
    with pytest.raises(rodnlp.InputError) as e:
        parse_constraint("z_tip" * 100_000)
    assert len(str(e.value)) < 200


# ---------------------------------------------------------------------------
# Ctrl-C of a study run: one line, resumable
# ---------------------------------------------------------------------------
@pytest.mark.slow
def test_ctrl_c_of_a_study_run(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text('[grid]\nlam = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]\npsi0 = [30]\n'
                     '[sweep]\ncauchy = [0.1, 100]\npoints = 10\n')
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "rodnlp.cli", "study", "run", str(study), "--out", str(out),
                             "--workers", "1", "--no-progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            # a terminal's Ctrl-C: SIGINT not ignored, whatever the test process inherited
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while time.time() - t0 < 120:
        if (out / "done.jsonl").exists() and (out / "done.jsonl").read_text().count("\n") >= 1:
            break
        time.sleep(0.05)
    alive = proc.poll() is None
    os.killpg(proc.pid, signal.SIGINT)             # Ctrl-C reaches the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (alive, err[-300:])
    assert "Traceback" not in err and "KeyboardInterrupt" not in err and "CancelledError" not in err
    assert "rodnlp: interrupted" in err
    assert main(["study", "run", str(study), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    joined = rodnlp.io.study.collect(str(out))
    assert len(joined) == 8 * 10 and joined.attrs["left_out"] == [] and math.isfinite(float(joined.R.sum()))
