"""Sweeps, specimens and dimensional outputs."""

import math

import numpy as np
import pandas as pd
import pytest

import rodnlp

from conftest import R3


def test_sweep_columns_and_continuity(r3_sweep):
    df = r3_sweep
    for col in ("cauchy", "R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "alpha_s",
                "err_R", "iterations", "model", "intervals"):
        assert col in df
    assert len(df) == 30 and df.attrs["halvings"] == 0
    assert np.all(np.diff(df["R"]) < 0)          # drag reduction grows with the load
    assert np.all(np.diff(df["x_tip"]) > 0)
    # warm starts with a predictor: one factorisation and a few chord steps (each cutting the
    # correction by 100x or more) per point
    assert df["iterations"][1:].max() <= 8
    assert df.filter(like="err_").to_numpy().max() < 1e-8

# unstable (flutter) at these loads; the test is about continuation
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")

def test_sweep_matches_independent_solves(r3_sweep):
    sc = rodnlp.Scene(psi0=45.0, **R3)
    for i in (4, 17, 29):
        eq = rodnlp.solve(sc.replace(cauchy=r3_sweep["cauchy"][i]))
        for k in ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist"):
            assert r3_sweep[k][i] == pytest.approx(eq.values[k], abs=1e-11)

# unstable (flutter) at these loads; the test is about continuation
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")

def test_step_halving_recovers_large_steps():
    """Two points four decades apart: the first step fails (or is rejected) and is halved."""
    sc = rodnlp.Scene(psi0=45.0, **R3)
    df = rodnlp.sweep(sc, cauchy=[0.1, 2000.0])
    ref = rodnlp.solve(sc.replace(cauchy=2000.0))
    assert df.attrs["halvings"] > 0
    assert df["R"][1] == pytest.approx(ref.R, abs=1e-11)


def test_sweep_writes_rows_as_it_goes(tmp_path):
    """The CSV holds every finished row even when the sweep is interrupted."""
    out = tmp_path / "partial.csv"
    seen = []

    def stop_after_three(eq):
        seen.append(eq.R)
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rodnlp.sweep(rodnlp.Scene(psi0=30.0, **R3), cauchy=np.geomspace(1, 100, 10), out=out,
                     callback=stop_after_three)
    part = pd.read_csv(out)
    assert len(part) == 3 and np.allclose(part["R"], seen, rtol=0, atol=1e-15)


def test_specimens_table2():
    r3 = rodnlp.specimen("R3")
    assert r3.weight == pytest.approx(3.716, abs=5e-4)    # W = m g L^2/(EI)_y
    assert r3.EI_x == pytest.approx(0.0033 / 0.21) and r3.GJ == pytest.approx(0.0033 / 1.2)
    for name in ("R1", "R2", "R3"):
        sp = rodnlp.specimen(name)
        for U in (5.0, 27.0, 65.0):
            assert sp.speed(sp.cauchy(U)) == pytest.approx(U, rel=1e-14)
    # Eq. 19 by hand for R3 at 27 m/s
    cy = 0.95 * 1.2 * 27 ** 2 * 0.25 ** 3 * 0.0158 / (2 * 0.0033)
    assert r3.cauchy(27.0) == pytest.approx(cy, rel=1e-14)
    assert rodnlp.specimen("r3") == r3


def test_dimensional_sweep():
    r3 = rodnlp.specimen("R3")
    U = np.linspace(5, 65, 7)
    df = rodnlp.sweep(r3, speed=U, psi0=45.0)
    assert np.allclose(df["U"], U, rtol=1e-13)
    assert np.allclose(df["drag_N"], df["R"] * 0.5 * 1.2 * 0.95 * 0.0158 * 0.25 * U ** 2, rtol=1e-13)
    assert np.allclose(df["torque_Nm"], df["root_torque"] * 0.0033 / 0.25, rtol=1e-13)
    assert np.allclose(df["x_tip_mm"], df["x_tip"] * 250.0, rtol=1e-13)
    assert df["weight"][0] == pytest.approx(r3.weight) and df["lam"][0] == 0.21
    assert (df["specimen"] == "R3").all()
    # the rod deflects downstream, its drag grows slower than U^2 (reconfiguration)
    assert df["x_tip_mm"].iloc[-1] > 150 and df["R"].iloc[-1] < 0.25


def test_specimen_with_spring_root():
    sp = rodnlp.specimen("R3", root_stiffness=0.05)  # N m / rad
    sc = sp.scene(U=10.0)
    assert sc.root_stiffness == pytest.approx(0.05 * 0.25 / 0.0033)
    eq = rodnlp.solve(sc)
    assert eq.alpha_s > 0 and eq.variant.spring


def test_profile_twist_and_frame(r3_sweep):
    eq = rodnlp.solve(rodnlp.Scene(cauchy=100.0, psi0=45.0, **R3))
    prof = eq.profile(np.linspace(0, 1, 11))
    assert list(prof.columns[:10]) == ["s", "x", "y", "z", "N_x", "N_y", "T", "kappa_x", "kappa_y", "tau"]
    frame = prof[["c11", "c12", "c13", "c21", "c22", "c23", "c31", "c32", "c33"]].to_numpy().reshape(-1, 3, 3)
    gram = np.einsum("mij,mkj->mik", frame, frame)
    assert np.abs(gram - np.eye(3)).max() < 1e-7   # between nodes the frame is order d+1
    assert abs(prof["tau"].iloc[0]) > abs(prof["tau"].iloc[5])   # twist is largest near the root
    assert math.isclose(prof["tau"].iloc[-1], 0.0, abs_tol=1e-10)
