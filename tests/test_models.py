"""Reduced models against the full model; Newton against IPOPT; solve_bvp cross-check."""

import math

import numpy as np
import pytest

import rodnlp
from rodnlp.model.equations import Variant
from rodnlp.testing.reference import sweep_bvp

from conftest import R3

OUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "alpha_s")


def _max_diff(a, b):
    return max(abs(a.values[k] - b.values[k]) for k in OUTS)


# unstable (flutter) at these loads; the test is about the reduced models
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")
@pytest.mark.parametrize("scene, expect", [
    (dict(cauchy=30.0, psi0=0.0, **R3), Variant(spatial=False, weight=True)),
    (dict(cauchy=300.0, lam=1.0, eta=2.0, weight=0.0, psi0=40.0), Variant(spatial=False, weight=False)),
    (dict(cauchy=30.0, lam=0.21, eta=1.2, weight=0.0, psi0=45.0), Variant(spatial=True, weight=False)),
    (dict(cauchy=30.0, psi0=45.0, root_stiffness=1.5, **R3), Variant(spatial=True, weight=True, spring=True)),
    (dict(cauchy=20.0, psi0=0.0, root_stiffness=0.8, weight=0.0), Variant(spatial=False, weight=False, spring=True)),
    (dict(cauchy=10.0, lam=0.21, eta=1.2, weight=0.0, psi0=90.0), Variant(spatial=True, weight=False)),
])
def test_reduced_model_matches_full(scene, expect):
    """The smallest exact model gives the full model's numbers (full: 3-D, weight terms, positions
    as states) to 1e-10.  psi0 = 90 with lam < 1 is never reduced to the planar model."""
    sc = rodnlp.Scene(**scene)
    small = rodnlp.solve(sc)
    full = rodnlp.solve(sc, full_model=True, disc=small.disc)
    assert small.variant == expect
    assert full.variant == Variant(spatial=True, weight=True, spring=not sc.rigid_root, positions=True)
    assert _max_diff(small, full) < 1e-10


def test_positions_by_quadrature_equal_position_states():
    sc = rodnlp.Scene(cauchy=100.0, psi0=45.0, **R3)
    a = rodnlp.solve(sc)
    b = rodnlp.solve(sc, positions=True)
    assert _max_diff(a, b) < 1e-13
    pa, pb = a.profile(np.linspace(0, 1, 37)), b.profile(np.linspace(0, 1, 37))
    assert np.abs(pa[["x", "y", "z"]].to_numpy() - pb[["x", "y", "z"]].to_numpy()).max() < 1e-13


@pytest.mark.parametrize("scene", [
    dict(cauchy=50.0, psi0=45.0, **R3),
    dict(cauchy=200.0, psi0=0.0, **R3),
    dict(cauchy=20.0, lam=0.5, eta=3.0, psi0=30.0, root_stiffness=2.0),
])
def test_newton_rootfinder_and_ipopt_identical(scene):
    """The condensed Newton, CasADi's rootfinder and IPOPT solve the same equations: from the
    same cold start they reach the same solution to rounding (1e-11 on outputs of size 1-10).
    The same discrete equations on 8 intervals rather than the default 24 (2.4 s of CPU for the
    three scenes against 6.4 s; measured, the methods agree to 2e-14 on either mesh)."""
    sc = rodnlp.Scene(**scene)
    small = rodnlp.Discretisation(5, 8, 3.0)
    a = rodnlp.solve(sc, method="newton", error_estimate=False, disc=small)
    b = rodnlp.solve(sc, method="ipopt", guess=a, error_estimate=False, disc=small)
    c = rodnlp.solve(sc, method="ipopt", error_estimate=False, disc=small)
    d = rodnlp.solve(sc, method="rootfinder", error_estimate=False, disc=small)
    assert a.stats.method == "newton" and b.stats.method == c.stats.method == "ipopt"
    assert d.stats.method == "rootfinder"
    assert _max_diff(a, b) < 1e-11
    assert _max_diff(a, c) < 1e-11
    assert _max_diff(a, d) < 1e-11
    assert np.abs(a.w - d.w).max() < 1e-9 * (1 + np.abs(a.w).max())


def test_condensed_newton_step_equals_full_newton_step():
    """One condensed step is the full-system Newton step: J dw = -G(w), J from CasADi."""
    import casadi as ca
    for scene in (dict(cauchy=60.0, psi0=40.0, **R3), dict(cauchy=20.0, psi0=30.0, lam=0.4, root_stiffness=1.5)):
        sc = rodnlp.Scene(**scene)
        eq = rodnlp.solve(sc, error_estimate=False)
        tr, p = eq.transcription, eq.problem.params(sc)
        w = eq.w * (1 + 1e-3 * np.sin(np.arange(eq.w.size)))
        J = ca.Function("J", [tr.w_sym, tr.p_sym], [ca.jacobian(tr.g_sym, tr.w_sym)])(w, p).full()
        full = np.linalg.solve(J, -tr.G(w, p).full().ravel())
        cond = eq.problem.newton.step(w, p)
        assert np.abs(cond - full).max() < 1e-10 * np.abs(full).max()


def test_chord_steps_reach_the_newton_solution_with_one_factorisation():
    """From a guess 1e-3 off, Newton with chord steps (the factors of the first Jacobian
    reused while they contract) lands on the same discrete solution as plain Newton steps
    (each refactorised) to rounding, with one factorisation; from a poor guess (1e-1 off)
    it refactorises and still gets there.  With ``reuse`` it starts from the factors of its
    previous call (the error estimate's d + 1 solve along a sweep)."""
    sc = rodnlp.Scene(cauchy=60.0, psi0=40.0, **R3)
    eq = rodnlp.solve(sc, error_estimate=False)
    p = eq.problem.params(sc)
    cn = eq.problem.newton
    w = eq.w.copy()
    for _ in range(4):                                  # plain Newton to rounding
        w = w + cn.step(w, p)
    for off, most in ((1e-3, 1), (1e-1, 4)):
        r = cn(eq.w * (1 + off * np.sin(np.arange(eq.w.size))), p)
        assert r.success and r.factorisations <= most and r.iterations > r.factorisations
        assert np.abs(r.w - w).max() < 1e-12 * (1 + np.abs(w).max())
    # start: the factors kept from a solve (NewtonResult.factors) serve a close guess at a
    # nearby load without a factorisation; from a far one (C_Y 60 -> 600) the first chord step
    # fails its test and Newton refactorises
    p2 = eq.problem.params(sc.replace(cauchy=61.0))
    exact = cn(eq.w, p2)
    near = eq.w * (1 + 1e-4 * np.sin(np.arange(eq.w.size)))
    kept = cn(near, p).factors                           # factors at C_Y = 60
    r = cn(exact.w * (1 + 1e-6 * np.sin(np.arange(eq.w.size))), p2, start=kept)
    assert r.success and r.factorisations == 0
    assert np.abs(r.w - exact.w).max() < 1e-12 * (1 + np.abs(exact.w).max())
    far = rodnlp.solve(sc.replace(cauchy=600.0), guess=eq, error_estimate=False, check_stability=False)
    r = cn(far.w, eq.problem.params(far.scene), start=cn(near, p).factors)
    assert r.success and r.factorisations >= 1


@pytest.mark.parametrize("scene", [
    rodnlp.Scene(psi0=45.0, **R3),
    rodnlp.Scene(lam=0.5, eta=3.0, psi0=30.0, root_stiffness=2.0),
    rodnlp.Scene(lam=0.1, eta=10.0, weight=1.0, psi0=70.0),
])
def test_against_scipy_solve_bvp(scene):
    """An independent solver (scipy's solve_bvp, tol 1e-6, own model code and the printed
    sqrt(1 - c31^2)) agrees on every output.  solve_bvp's tol bounds its residual, not its
    error; measured agreement is 1e-9 or better, so 1e-7 leaves room."""
    pts = np.geomspace(0.1, 40.0, 8)
    ref = sweep_bvp(scene, pts, tol=1e-6)
    ours = rodnlp.sweep(scene, cauchy=pts)
    for i in (3, 5, 7):
        for k in OUTS:
            assert ours[k][i] == pytest.approx(getattr(ref[i], k), abs=1e-7, rel=1e-7), (pts[i], k)
    assert np.abs(ours["y_tip"]).max() > 1e-2  # a genuinely 3-D case


def test_root_frame_is_orthonormal_with_spring():
    """The root frame R_Y(alpha) R_Z(psi0) of docs/model.md (not the printed c12, c13)."""
    eq = rodnlp.solve(rodnlp.Scene(cauchy=40.0, lam=0.3, eta=1.0, psi0=50.0, root_stiffness=0.7))
    p = eq.profile([0.0]).iloc[0]
    a, psi = eq.alpha_s, math.radians(50.0)
    assert abs(a) > 0.3
    assert np.allclose([p.c11, p.c12, p.c13], [math.cos(a) * math.cos(psi), math.sin(psi),
                                               -math.sin(a) * math.cos(psi)], atol=1e-14)
    assert np.allclose([p.c31, p.c32, p.c33], [math.sin(a), 0, math.cos(a)], atol=1e-14)
    frame = np.array([[p.c11, p.c12, p.c13], [p.c21, p.c22, p.c23], [p.c31, p.c32, p.c33]])
    assert np.abs(frame @ frame.T - np.eye(3)).max() < 1e-14
    # spring law: alpha = M_Y(0) / k_s with M_Y = (kx/lam) c12 + ky c22 + (tau/eta) c32
    my = p.kappa_x / 0.3 * p.c12 + p.kappa_y * p.c22 + p.tau / 1.0 * p.c32
    assert a == pytest.approx(my / 0.7, rel=1e-12)


def test_profile_is_consistent_with_outputs():
    eq = rodnlp.solve(rodnlp.Scene(cauchy=80.0, psi0=30.0, **R3))
    prof = eq.profile(401)
    tip, root = prof.iloc[-1], prof.iloc[0]
    assert (tip.x, tip.y, tip.z) == pytest.approx((eq.x_tip, eq.y_tip, eq.z_tip), abs=1e-13)
    assert root.tau == pytest.approx(eq.root_twist, abs=1e-12)
    assert root.M_Z == pytest.approx(eq.root_torque, abs=1e-12)
    # free end
    assert np.abs(tip[["N_x", "N_y", "T", "kappa_x", "kappa_y", "tau"]].to_numpy(float)).max() < 1e-10
    # R is the integral of sin^3 (Simpson on 401 points: error ~ 1e-9 here)
    s, st = prof.s.to_numpy(), prof.sin_theta.to_numpy()
    h = s[1] - s[0]
    simpson = h / 3 * (st[0] ** 3 + st[-1] ** 3 + 4 * np.sum(st[1:-1:2] ** 3) + 2 * np.sum(st[2:-1:2] ** 3))
    assert simpson == pytest.approx(eq.R, abs=1e-7)


def test_reference_exact_jacobian():
    """The benchmark peer's exact Jacobian (CasADi AD of the reference equations) matches
    central differences of the reference right-hand side (step 1e-6: error ~1e-10 of its
    size), and solve_bvp with it finds the same solution as with its own differences."""
    from rodnlp.testing import reference as ref
    sc = rodnlp.Scene(cauchy=10.0, psi0=45.0, root_stiffness=2.0, **R3)
    a = ref.solve_bvp_scene(sc, tol=1e-8)
    b = ref.solve_bvp_scene(sc, tol=1e-8, exact_jacobian=True)
    s, y = a.sol.x[:9], a.sol.y[:, :9]
    J = ref._fun_jac(s, y, sc)
    fd = np.zeros_like(J)
    for i in range(14):
        e = np.zeros((14, 1))
        e[i] = 1e-6
        fd[:, i, :] = (ref._rhs(s, y + e, sc) - ref._rhs(s, y - e, sc)) / 2e-6
    assert np.abs(J - fd).max() < 1e-8 * np.abs(J).max()
    for k, v in a.values.items():
        assert b.values[k] == pytest.approx(v, rel=1e-7, abs=1e-9), k
