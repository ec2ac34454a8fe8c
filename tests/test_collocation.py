"""Collocation coefficients and the discretisation settings."""

import casadi as ca
import numpy as np
import pytest

import rodnlp
from rodnlp.numerics.collocation import gauss_coefficients


@pytest.mark.parametrize("d", range(1, 10))
def test_coefficients_reproduce_polynomials(d):
    tau, C, D, B = gauss_coefficients(d)
    nodes = np.concatenate(([0.0], tau))
    # derivative and end value exact for every polynomial of degree <= d
    for m in range(d + 1):
        vals = nodes ** m
        deriv = m * tau ** (m - 1) if m else np.zeros(d)
        assert np.allclose(vals @ C, deriv, atol=1e-12 * max(1, m * d))
        assert abs(vals @ D - 1.0) < 1e-13
    # Gauss quadrature is exact to degree 2d - 1
    for m in range(2 * d):
        assert abs(B @ tau ** m - 1.0 / (m + 1)) < 1e-15 * 10
    assert abs(B.sum() - 1.0) < 4e-16
    assert np.all(np.abs(C.sum(axis=0)) < 1e-13)


@pytest.mark.parametrize("d", [2, 3, 4, 5])
def test_points_are_casadis_and_coefficients_agree(d):
    tau, C, D, B = gauss_coefficients(d)
    assert np.array_equal(tau, np.array(ca.collocation_points(d, "legendre")))
    Cc, Dc, Bc = (np.array(a) for a in ca.collocation_coeff(list(tau)))
    # casadi's own coefficients lose digits with d (see gauss_coefficients); within 1e-11
    assert np.abs(C - Cc).max() < 1e-11
    assert np.abs(D - Dc.ravel()).max() < 1e-11
    assert np.abs(B - Bc.ravel()).max() < 1e-12


def test_mesh_is_graded_toward_the_root():
    m = rodnlp.Discretisation(degree=3, intervals=10, grading=2.0).mesh()
    assert m[0] == 0.0 and m[-1] == 1.0
    h = np.diff(m)
    assert np.all(np.diff(h) > 0)  # intervals grow away from the root
    assert np.allclose(m, (np.arange(11) / 10) ** 2)


@pytest.mark.parametrize("kw, name", [
    ({"degree": 0}, "degree"), ({"degree": 2.5}, "degree"), ({"intervals": 0}, "intervals"),
    ({"intervals": "8"}, "intervals"), ({"grading": 0.5}, "grading"), ({"grading": float("nan")}, "grading"),
])
def test_bad_discretisation(kw, name):
    with pytest.raises(rodnlp.InputError, match=f"`{name}`"):
        rodnlp.Discretisation(**kw)


def test_solver_reuse_across_parameters():
    """One problem (its transcription and built solvers) serves every scene of the same variant."""
    from rodnlp.numerics.problem import get_problem
    from rodnlp.model.equations import Variant
    a = rodnlp.solve(rodnlp.Scene(cauchy=1.0, lam=0.3, eta=2.0, weight=1.0, psi0=30.0))
    b = rodnlp.solve(rodnlp.Scene(cauchy=5.0, lam=0.6, eta=0.5, weight=2.0, psi0=60.0))
    assert a.variant == b.variant == Variant(spatial=True, weight=True)
    assert a.problem is b.problem is get_problem(a.variant, a.disc)
    assert a.transcription is a.problem.tr
