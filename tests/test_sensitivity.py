"""Implicit-function sensitivities against finite differences of re-solves, and known limits."""

import math

import numpy as np
import pytest

import rodnlp
from rodnlp.analysis.sensitivity import SINGULAR_RCOND, equivalent, loglog_vogel, sensitivity_sweep

from conftest import R3

OUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "alpha_s")
H = 1e-5
"""Relative step of the central differences.  Truncation error ~ H^2 |f'''| ~ 1e-10 and
rounding ~ (solution error 1e-14) / H ~ 1e-9, so the differences are good to ~1e-9
relative: comparing at 1e-6 leaves a factor 1000 of margin."""


def _fd(sc, name, eq, h=H):
    """Central difference, or the second-order one-sided one at a bound (lam = 1, W = 0)."""
    v = getattr(sc, name)
    step = h * max(1.0, abs(v))

    def at(x):
        return rodnlp.solve(sc.replace(**{name: x}), guess=eq, error_estimate=False).values

    if name == "lam" and v + step > 1:
        m1, m2 = at(v - step), at(v - 2 * step)
        return {k: (3 * eq.values[k] - 4 * m1[k] + m2[k]) / (2 * step) for k in OUTS}
    if v - step < 0:
        p1, p2 = at(v + step), at(v + 2 * step)
        return {k: (-3 * eq.values[k] + 4 * p1[k] - p2[k]) / (2 * step) for k in OUTS}
    hi, lo = at(v + step), at(v - step)
    return {k: (hi[k] - lo[k]) / (2 * step) for k in OUTS}


SCENES = [
    dict(cauchy=30.0, psi0=45.0, **R3),                                   # 3-D, weight
    dict(cauchy=300.0, psi0=60.0, lam=0.1, eta=5.0, weight=1.0),          # high load
    dict(cauchy=15.0, psi0=30.0, lam=0.4, eta=2.0, weight=0.5, root_stiffness=1.5),  # spring
    dict(cauchy=50.0, psi0=20.0, lam=0.3, eta=1.0, weight=0.0),           # W = 0 (lifted)
    dict(cauchy=40.0, psi0=30.0, lam=1.0, eta=1.5, weight=2.0),           # planar (lifted)
]


@pytest.mark.parametrize("scene", SCENES)
def test_derivatives_match_central_differences(scene):
    sc = rodnlp.Scene(**scene)
    eq = rodnlp.solve(sc)
    s = rodnlp.sensitivities(eq)
    assert not s.singular
    names = ["cauchy", "lam", "eta", "weight", "psi0"] + ([] if sc.rigid_root else ["root_stiffness"])
    for name in names:
        fd = _fd(sc, name, eq)
        for k in OUTS:
            exact = s.jacobian.loc[k, name]
            assert exact == pytest.approx(fd[k], rel=1e-6, abs=1e-9), (name, k, exact, fd[k])
    if sc.rigid_root:
        assert np.all(s.jacobian["root_stiffness"] == 0.0)


def test_symmetry_at_psi0_zero():
    """psi0 = 0 (solved planar): dR/dpsi0 = dx_tip/dpsi0 = 0 by symmetry, while the odd
    outputs move: dy_tip/dpsi0 = y_tip(h)/h + O(h^2) (y_tip is odd in psi0)."""
    sc = rodnlp.Scene(cauchy=20.0, psi0=0.0, **R3)
    eq = rodnlp.solve(sc)
    assert not eq.variant.spatial
    J = rodnlp.sensitivities(eq).jacobian
    for k in ("R", "x_tip", "z_tip"):
        assert abs(J.loc[k, "psi0"]) < 1e-13
    h = 1e-3
    tilted = rodnlp.solve(sc.replace(psi0=h))
    for k in ("y_tip", "root_torque", "root_twist"):
        assert J.loc[k, "psi0"] == pytest.approx(tilted.values[k] / h, rel=1e-5)
        assert abs(J.loc[k, "psi0"]) > 1e-4
    # and in the plane the twist ratios do not matter
    assert np.all(np.abs(J.loc[["R", "x_tip", "z_tip"], ["lam", "eta"]].to_numpy()) < 1e-13)


def test_small_load_limit():
    """d x_tip / d C_Y = 1/8 at small load (W = 0, rigid clamp), dR/dC_Y = -(3/56) C_Y."""
    c = 1e-3
    J = rodnlp.sensitivities(rodnlp.solve(rodnlp.Scene(cauchy=c))).jacobian
    assert J.loc["x_tip", "cauchy"] == pytest.approx(1 / 8, rel=1e-5)
    assert J.loc["R", "cauchy"] == pytest.approx(-3 / 56 * c, rel=1e-5)


def test_vogel_exponent_tends_to_minus_two_thirds():
    """Planar, W = 0: the exact local exponent 2 d ln R / d ln C_Y -> -2/3 (docs/model.md)."""
    th = [rodnlp.sensitivities(rodnlp.solve(rodnlp.Scene(cauchy=c))).vogel
          for c in (1e3, 1e4, 1e5)]
    assert th[0] == pytest.approx(-0.6635, abs=1e-3)
    assert th[2] == pytest.approx(-2 / 3, abs=1e-5)
    assert abs(th[2] + 2 / 3) < abs(th[1] + 2 / 3) < abs(th[0] + 2 / 3)


# unstable (flutter) at these loads; the test is about Vogel exponents
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")
@pytest.mark.parametrize("psi0, paper", [(0.0, (-0.76, -0.72, -0.70)), (45.0, (-0.76, -0.72, -0.72))])
def test_table3_vogel_exponents(psi0, paper):
    """R3's weight: the exact local exponent averaged over each Table 3 range equals the
    log-log fit of the same sweep (to 0.003), and the fits are the paper's model row to
    0.035 (measured -0.747/-0.700/-0.685 at psi0 = 0 against its -0.76/-0.72/-0.70: the
    paper rounds to 0.02 and fits a sparser set of points)."""
    df = sensitivity_sweep(rodnlp.Scene(psi0=psi0, **R3), np.geomspace(100.0, 1000.0, 31))
    for (lo, hi), ref in zip([(100, 300), (300, 500), (500, 1000)], paper):
        v = loglog_vogel(df, lo, hi)
        assert v["mean_local"] == pytest.approx(v["fit"], abs=3e-3)
        assert v["fit"] == pytest.approx(ref, abs=0.035)


def test_equivalent_cauchy_number():
    """C_Y* = C_Y at psi0 = 0; otherwise (EI)_eq of Eq. 36 with beta = 1/2."""
    sc0 = rodnlp.Scene(cauchy=50.0, psi0=0.0, **R3)
    assert equivalent(sc0)["cauchy_eq"] == 50.0
    sc = rodnlp.Scene(cauchy=50.0, psi0=45.0, **R3)
    zeta = 1.2 * (1 - 0.21) / 0.21
    ratio = 1 + (1 / 0.21 - 1) * 0.5 / (1 + math.sqrt(zeta))
    eqv = equivalent(sc)
    assert eqv["zeta"] == pytest.approx(zeta, rel=1e-15)
    assert eqv["cauchy_eq"] == pytest.approx(50.0 / ratio, rel=1e-15)
    df = sensitivity_sweep(sc, [10.0, 50.0])
    assert df["cauchy_eq"].iloc[1] == pytest.approx(50.0 / ratio, rel=1e-15)
    # torsion length l = psi0 / (eta |M_z|), Eq. 42 in units of (EI)_y/L
    assert df["torsion_length"].iloc[1] == pytest.approx(math.pi / 4 / (1.2 * abs(df["root_torque"].iloc[1])))


def test_specimen_chain_rule_against_finite_differences():
    """Physical inputs: d(drag)/dU, d(x_tip_mm)/dL, d(torque)/dGJ, ... against re-solves of the
    specimen with the input perturbed by a relative 1e-5 (central differences)."""
    r3 = rodnlp.specimen("R3")
    U, psi0 = 20.0, 45.0
    eq = rodnlp.solve(r3.scene(U=U, psi0=psi0))
    tab = rodnlp.sensitivities(eq, r3).table

    def outs(sp, u):
        e = rodnlp.solve(sp.scene(U=u, psi0=psi0), guess=eq, error_estimate=False)
        return {"drag_N": sp.drag(e.R, u), "torque_Nm": sp.torque(e.root_torque),
                "x_tip_mm": sp.length_mm(e.x_tip), "y_tip_mm": sp.length_mm(e.y_tip), "R": e.R}

    import dataclasses
    for name in ("U", "L", "d", "EI_y", "EI_x", "GJ", "mass", "rho", "C_D"):
        if name == "U":
            x = U
            step = H * x
            hi, lo = outs(r3, U + step), outs(r3, U - step)
        else:
            if name in ("EI_x", "GJ"):   # derived fields: perturb through lam, eta at fixed EI_y
                x = getattr(r3, name)
                step = H * x
                mk = (lambda v: dataclasses.replace(r3, lam=r3.EI_y / v)) if name == "EI_x" else \
                    (lambda v: dataclasses.replace(r3, eta=r3.EI_y / v))
            else:
                x = getattr(r3, name)
                step = H * x
                mk = (lambda v, n=name: dataclasses.replace(r3, **{n: v}))
            if name == "EI_y":   # keep EI_x and GJ fixed: lam and eta move with EI_y
                mk = (lambda v: dataclasses.replace(r3, EI_y=v, lam=v / r3.EI_x, eta=v / r3.GJ))
            hi, lo = outs(mk(x + step), U), outs(mk(x - step), U)
        for out in ("drag_N", "torque_Nm", "x_tip_mm", "y_tip_mm", "R"):
            fd = (hi[out] - lo[out]) / (2 * step)
            row = tab[(tab.output == out) & (tab.input == name)].iloc[0]
            assert row.derivative == pytest.approx(fd, rel=1e-6, abs=1e-12), (name, out)
    # elasticity of drag in U is 2 + theta (Eq. 1): the Vogel exponent in physical form
    e_dU = tab[(tab.output == "drag_N") & (tab.input == "U")].elasticity.iloc[0]
    assert e_dU == pytest.approx(2 + tab.attrs["vogel"], rel=1e-12)


def test_singular_point_is_reported():
    """R3 at psi0 = 90: the symmetric branch's pitchfork (C_Y near 32.55) makes the
    condensed Jacobian singular; there the table says so instead of giving numbers."""
    sc = rodnlp.Scene(psi0=90.0, **R3)
    eq = rodnlp.solve(sc.replace(cauchy=32.0))
    far = rodnlp.sensitivities(eq)
    assert far.unstable is False
    assert not far.singular and far.rcond > 1e-6
    cs = np.linspace(32.50, 32.60, 21)
    best = None
    for c in cs:   # along the symmetric branch (warm starts), unstable past C* = 32.557
        eq = rodnlp.solve(sc.replace(cauchy=float(c)), guess=eq, error_estimate=False, check_stability=False)
        s = rodnlp.sensitivities(eq)
        if best is None or s.rcond < best.rcond:
            best = s
    assert best.singular and best.rcond < SINGULAR_RCOND
    assert best.jacobian.isna().all().all() and math.isnan(best.vogel)
    tab = best.table
    assert tab.attrs["singular"] and tab["derivative"].isna().all()


def test_sensitivity_input_errors():
    with pytest.raises(rodnlp.InputError, match="`eq`"):
        rodnlp.sensitivities(rodnlp.Scene())
    eq = rodnlp.solve(rodnlp.Scene(cauchy=1.0))
    with pytest.raises(rodnlp.InputError, match="`specimen`"):
        rodnlp.sensitivities(eq, "R3")
