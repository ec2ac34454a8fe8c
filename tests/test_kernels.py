"""The compiled kernels (rodnlp.numerics.kernels): the same numbers as CasADi's virtual machine
and as the transcription's own residual, on every model variant; the disk cache loads without
compiling in a new process; without a compiler the package falls back and says so once."""

import json
import os
import subprocess
import sys
import warnings

import casadi as ca
import numpy as np
import pytest

import rodnlp
from rodnlp.model.equations import Variant
from rodnlp.numerics import kernels
from rodnlp.numerics.collocation import Discretisation
from rodnlp.numerics.newton import CondensedNewton
from rodnlp.numerics.problem import get_problem

HAVE_CC = rodnlp.kernel_status()["compiler"] is not None     # $CC, else cc, gcc or clang on the PATH

CASES = [
    (Variant(), rodnlp.Scene(cauchy=40.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0), Discretisation()),
    (Variant(spatial=False), rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=0.0),
     Discretisation(degree=3, intervals=7)),
    (Variant(spring=True), rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0,
                                        root_stiffness=1.5), Discretisation(degree=4, intervals=9)),
    (Variant(positions=True, weight=False), rodnlp.Scene(cauchy=30.0, lam=0.3, eta=2.0, weight=0.0, psi0=60.0),
     Discretisation(degree=5, intervals=6)),
    (Variant(), rodnlp.Scene(cauchy=20.0, lam=rodnlp.Segments([0.4], [0.2, 0.6]), eta=rodnlp.Segments([0.4], [1.2, 3.0]),
                             weight=2.0, psi0=30.0), Discretisation(degree=5, intervals=10, breaks=(0.4,))),
]


@pytest.mark.parametrize("variant, scene, disc", CASES, ids=["spatial", "planar", "spring", "positions", "graded"])
def test_kernels_agree_with_the_virtual_machine_and_the_transcription(variant, scene, disc):
    """G and the interval Jacobians: compiled = virtual machine to rounding (the same arithmetic
    in another order: 1e-14 of the largest entry), and G = the transcription's SX residual;
    the Jacobian blocks = CasADi's Jacobian of that residual."""
    pb = get_problem(variant, disc)
    tr = pb.tr
    p = pb.params(scene)
    rng = np.random.default_rng(3)
    w = rng.standard_normal(tr.n_w)                  # any state: the kernels are pure arithmetic
    cc, vm = CondensedNewton(tr, compile_after=0), CondensedNewton(tr, compile_after=None)
    assert cc.kernels.compiled == HAVE_CC and not vm.kernels.compiled
    g_ref = tr.G(w, p).full().ravel()
    scale = np.max(np.abs(g_ref))
    for cn in (cc, vm):
        assert cn.G(w, p)[0].shape == (1, tr.n_w)
        assert np.max(np.abs(cn.G(w, p)[0].ravel() - g_ref)) <= 1e-14 * scale
    Xn, Z, _ = cc.split(w)
    P = tr.interval_params(p)
    a = [x.copy() for x in cc.kernels.jacobians(Xn[:-1], Z.reshape(cc.N, -1), P)]
    b = vm.kernels.jacobians(Xn[:-1], Z.reshape(cc.N, -1), P)
    for x, y in zip(a, b):
        assert np.max(np.abs(x - y)) <= 1e-14 * max(1.0, np.max(np.abs(y)))
    # the blocks of the whole Jacobian dG/dw: rows of interval k's collocation equations,
    # columns of its node and stage states
    J = ca.Function("J", [tr.w_sym, tr.p_sym], [ca.jacobian(tr.g_sym, tr.w_sym)])(w, p).full()
    d, n = cc.d, cc.n
    for k in (0, cc.N - 1):
        rows = cc.rows_colloc[k]
        c0 = k * (d + 1) * n
        assert np.allclose(J[np.ix_(rows, range(c0, c0 + n))], a[1][k], rtol=0, atol=1e-13 * np.abs(a[1]).max())
        assert np.allclose(J[np.ix_(rows, range(c0 + n, c0 + (d + 1) * n))], a[2][k], rtol=0,
                           atol=1e-13 * np.abs(a[2]).max())


def test_a_sweep_is_bitwise_the_same_on_both_paths_and_compiles_when_hot(monkeypatch):
    """A whole sweep: the compiled kernels (compiled after the 5th factorisation of a problem,
    then swapped in mid-sweep) give the virtual machine's rows bit for bit: the generated C does
    the same operations in the same order, without fused multiply-adds."""
    base = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    c = np.geomspace(1.0, 100.0, 6)
    monkeypatch.setattr(kernels, "HOT", 5)
    rodnlp.clear_caches()
    a = rodnlp.sweep(base, cauchy=c, stability=False)
    pb = get_problem(Variant(), Discretisation())
    assert pb.newton.kernels.compiled == HAVE_CC
    monkeypatch.setenv("RODNLP_COMPILE", "0")
    rodnlp.clear_caches()
    b = rodnlp.sweep(base, cauchy=c, stability=False)
    assert not get_problem(Variant(), Discretisation()).newton.kernels.compiled
    rodnlp.clear_caches()
    for col in ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist"):
        assert np.array_equal(a[col].to_numpy(), b[col].to_numpy()), col


def test_no_compiler_falls_back_and_says_so_once(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setitem(kernels._STATE, "said", False)
    monkeypatch.setitem(kernels._STATE, "fallback", None)
    tr = get_problem(Variant(spatial=False), Discretisation(degree=3, intervals=5)).tr
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        first = CondensedNewton(tr)
        CondensedNewton(tr)
    said = [w for w in got if issubclass(w.category, rodnlp.PerformanceWarning)]
    assert len(said) == 1 and "no C compiler" in str(said[0].message)
    assert not first.kernels.compiled
    assert rodnlp.kernel_status()["fallback"] == "no C compiler found"


@pytest.mark.skipif(not HAVE_CC, reason="needs a C compiler")
@pytest.mark.slow
def test_the_disk_cache_is_loaded_by_the_next_process(tmp_path):
    """A new kernel directory: the first process compiles the kernels of a solve (at once:
    ``RODNLP_COMPILE=now``), the second loads them all and compiles none, with the same answer."""
    code = ("import json, rodnlp; eq = rodnlp.solve(rodnlp.Scene(cauchy=5.0, psi0=30.0), "
            "method=\"newton\", check_stability=False, error_estimate=False, "
            "tol=None, disc=rodnlp.Discretisation(degree=2, intervals=4)); "
            "print(json.dumps([rodnlp.kernel_status(), float(eq.R)]))")
    env = dict(os.environ, RODNLP_KERNEL_DIR=str(tmp_path), RODNLP_COMPILE="now")
    runs = [json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                      check=True).stdout.strip().splitlines()[-1]) for _ in range(2)]
    (s1, r1), (s2, r2) = runs
    assert s1["compiled"] >= 2 and s1["loaded"] == s1["compiled"] and s1["fallback"] is None
    assert s2["compiled"] == 0 and s2["loaded"] == s1["loaded"]
    assert r1 == r2
    assert len(list(tmp_path.glob("*.so"))) == s1["compiled"]
