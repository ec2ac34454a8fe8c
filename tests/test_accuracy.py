"""Convergence order, the default's accuracy over the documented range, the error estimate."""

import numpy as np
import pytest

import rodnlp

from conftest import KEYS, R3, REFERENCE, rel_err


@pytest.mark.parametrize("degree, Ns", [(2, [8, 16, 32, 64]), (3, [4, 8, 16, 32])])
def test_convergence_order(degree, Ns):
    """Gauss collocation of degree d: the outputs (nodal and quadrature values) converge at
    order 2d.  The fitted slope of log(error) against log(h) on uniform meshes is within 0.3
    of 2d (measured: 3.99 and 5.93; successive error ratios 15.7-16.0 and 55-63)."""
    sc = rodnlp.Scene(cauchy=5.0, psi0=45.0, **R3)
    ref = rodnlp.solve(sc, disc=REFERENCE, error_estimate=False)
    errs = []
    for N in Ns:
        eq = rodnlp.solve(sc, disc=rodnlp.Discretisation(degree, N, 1.0), guess=ref,
                          error_estimate=False, tol=None)
        assert eq.disc.intervals == N
        errs.append(max(abs(eq.values[k] - ref.values[k]) for k in KEYS))
    slope = np.polyfit(np.log(1.0 / np.array(Ns)), np.log(errs), 1)[0]
    assert slope == pytest.approx(2 * degree, abs=0.3), errs


def test_orthonormality_defect_is_verified():
    """A mesh so coarse that the frame drifts from orthonormal by more than ORTHO_TOL is
    rejected with tol=None, and refined (with a clear record of it) by default."""
    sc = rodnlp.Scene(cauchy=20.0, psi0=45.0, **R3)
    coarse = rodnlp.Discretisation(2, 2, 1.0)
    with pytest.raises(rodnlp.SolveError, match="orthonormal only to") as info:
        rodnlp.solve(sc, disc=coarse, tol=None, error_estimate=False)
    assert info.value.stage == "verification"
    eq = rodnlp.solve(sc, disc=coarse)
    assert eq.disc.intervals > 2 and eq.stats.orthonormality <= 1e-8 and eq.max_error <= 1e-8


# Corners and hard interior points of the documented range (C_Y 0.01-1e4, lam 0.01-1,
# eta 0.1-100, W 0-10, psi0 0-90 away from the psi0 = 90 bifurcation).
CASES = [
    dict(cauchy=0.01, lam=0.01, eta=100.0, weight=10.0, psi0=45.0),
    dict(cauchy=1e4, lam=1.0, eta=1.0, weight=0.0, psi0=0.0),
    dict(cauchy=1e4, lam=0.21, eta=1.2, weight=3.716, psi0=45.0),
    dict(cauchy=1e4, lam=0.2, eta=100.0, weight=10.0, psi0=45.0),   # twist boundary layer
    dict(cauchy=1e4, lam=0.01, eta=0.1, weight=10.0, psi0=60.0),
    dict(cauchy=100.0, lam=0.2, eta=100.0, weight=10.0, psi0=70.0),  # needs 48 intervals
    dict(cauchy=300.0, lam=0.05, eta=10.0, weight=1.0, psi0=30.0, root_stiffness=2.0),
]


# unstable (flutter) at these loads; the test is about accuracy
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")
@pytest.mark.parametrize("scene", CASES)
def test_default_accuracy_and_estimate(scene):
    """Default settings: relative error <= 1e-8 on R and the tips against a much finer
    reference, and the reported estimate is within a factor 3 of the true error (or both
    are below 1e-11, where rounding dominates)."""
    sc = rodnlp.Scene(**scene)
    eq = rodnlp.solve(sc)
    ref = rodnlp.solve(sc, disc=REFERENCE, guess=eq, error_estimate=False)
    true = rel_err(eq.values, ref.values)
    assert true <= 1e-8
    est = eq.max_error
    assert est <= 1e-8
    if max(true, est) > 1e-11:
        assert true / 3 <= est <= 3 * true

# unstable (flutter) at these loads; the test is about accuracy
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")

def test_mesh_refined_only_when_needed():
    """The mesh is doubled only while the estimate exceeds tol (measured: 5.8e-9 at 24
    intervals for this eta = 100 case, so tol = 1e-9 needs 48)."""
    easy = rodnlp.solve(rodnlp.Scene(cauchy=30.0, psi0=45.0, **R3))
    hard = rodnlp.Scene(cauchy=1e4, lam=0.01, eta=100.0, weight=10.0, psi0=85.0)
    default = rodnlp.solve(hard)
    tight = rodnlp.solve(hard, tol=1e-9)
    fixed = rodnlp.solve(hard, tol=None)
    assert easy.disc == default.disc == fixed.disc == rodnlp.Discretisation()
    assert 1e-9 < default.max_error <= 1e-8
    assert tight.disc.intervals == 2 * rodnlp.Discretisation().intervals
    assert tight.max_error <= 1e-9
    assert abs(tight.x_tip - default.x_tip) <= 1e-8

# unstable (flutter) at these loads; the test is about accuracy
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")

def test_accuracy_warning_when_tolerance_unreachable():
    with pytest.warns(rodnlp.AccuracyWarning, match="exceeds tol"):
        eq = rodnlp.solve(rodnlp.Scene(cauchy=1e3, psi0=45.0, **R3), tol=1e-13,
                          disc=rodnlp.Discretisation(2, 100))
    assert eq.disc.intervals == 200
