"""Closed forms and published limits from docs/model.md."""

import math

import numpy as np
import pytest

import rodnlp


@pytest.mark.parametrize("lam, eta, psi0", [(1.0, 1.0, 0.0), (0.21, 1.2, 0.0), (0.21, 1.2, 45.0),
                                            (0.5, 3.0, 30.0), (0.1, 0.5, 70.0)])
def test_small_load_linear_cantilever(lam, eta, psi0):
    """x_tip = C_Y/8 at psi0 = 0; at other angles the load splits over both rigidities.

    Linear theory: the load along X has components cos(psi0) on e_x (rigidity (EI)_y) and
    sin(psi0) on e_y ((EI)_x), so x_tip = C_Y/8 (cos^2 + lam sin^2) and
    1 - R = (3/112) C_Y^2 (cos^2 + lam sin^2)^2 (docs/model.md for psi0 = 0).  Corrections are
    O(C_Y^2) relative: 1e-6 at C_Y = 1e-3, so the tolerances are 1e-5.
    """
    c = 1e-3
    eq = rodnlp.solve(rodnlp.Scene(cauchy=c, lam=lam, eta=eta, psi0=psi0))
    ps = math.radians(psi0)
    f = math.cos(ps) ** 2 + lam * math.sin(ps) ** 2
    assert eq.x_tip == pytest.approx(c / 8 * f, rel=1e-5)
    assert 1 - eq.R == pytest.approx(3 / 112 * c ** 2 * f ** 2, rel=1e-5)
    assert eq.y_tip == pytest.approx(c / 8 * (1 - lam) * math.sin(ps) * math.cos(ps), rel=1e-5, abs=1e-15)


@pytest.mark.parametrize("lam, eta, psi0", [(0.21, 1.2, 45.0), (0.5, 3.0, 30.0), (0.1, 0.5, 70.0),
                                            (0.05, 20.0, 15.0)])
def test_second_order_root_twist(lam, eta, psi0):
    """tau(0) L = -eta (1 - lam) sin(2 psi0) C_Y^2 / 40 (W = 0); the relative correction is
    O(C_Y^2) (measured: 2e-2 C_Y^2 eta-dependent), so at C_Y = 1e-3 it matches to 1e-6."""
    c = 1e-3
    eq = rodnlp.solve(rodnlp.Scene(cauchy=c, lam=lam, eta=eta, psi0=psi0))
    ref = -eta * (1 - lam) * math.sin(2 * math.radians(psi0)) * c ** 2 / 40
    assert eq.root_twist == pytest.approx(ref, rel=1e-6)


@pytest.mark.parametrize("ks", [0.5, 2.0, 10.0])
def test_spring_root_tip(ks):
    """x_tip = C_Y/8 + C_Y/(2 k_s L/(EI)_y) and alpha_s = C_Y/(2 k_s) at small load."""
    c = 1e-3
    eq = rodnlp.solve(rodnlp.Scene(cauchy=c, root_stiffness=ks))
    assert eq.x_tip == pytest.approx(c / 8 + c / (2 * ks), rel=1e-5)
    assert eq.alpha_s == pytest.approx(c / (2 * ks), rel=1e-5)


@pytest.mark.parametrize("scene", [
    dict(cauchy=50.0, lam=0.21, eta=1.2, weight=3.716, psi0=0.0),
    dict(cauchy=50.0, lam=1.0, eta=1.2, weight=3.716, psi0=35.0),
    dict(cauchy=500.0, lam=1.0, eta=5.0, weight=0.0, psi0=80.0, root_stiffness=3.0),
])
def test_planar_cases_stay_in_plane(scene):
    """psi0 = 0 or lam = 1: y = 0 and no twist, checked on the full 3-D model."""
    eq = rodnlp.solve(rodnlp.Scene(**scene), full_model=True)
    prof = eq.profile()
    assert np.abs(prof["y"]).max() < 1e-13
    assert np.abs(prof["tau"]).max() < 1e-11
    assert abs(eq.root_torque) < 1e-11


def test_large_cauchy_scaling():
    """Planar, W = 0: R C_Y^(1/3) tends to about 0.89 (docs/model.md), local Vogel exponent to -2/3."""
    cs = np.array([1e3, 1e4, 1e5])
    R = np.array([rodnlp.solve(rodnlp.Scene(cauchy=c)).R for c in cs])
    a = R * cs ** (1 / 3)
    assert np.all(np.abs(a - 0.89) < 0.005)
    assert abs(a[2] - a[1]) < 1e-3       # settled: 0.89064 and 0.89063
    vogel = 2 * np.diff(np.log(R)) / np.diff(np.log(cs))
    assert vogel[-1] == pytest.approx(-2 / 3, abs=1e-3)
