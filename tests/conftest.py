"""Shared fixtures and reference problems for the tests."""

from __future__ import annotations

import numpy as np
import pytest

import rodnlp

R3 = dict(lam=0.21, eta=1.2, weight=3.716)
"""Stiffness ratios and weight of the paper's specimen R3 (Table 2)."""

REFERENCE = rodnlp.Discretisation(degree=7, intervals=64, grading=3.0)
"""A much finer discretisation than the default, used as the reference answer."""

KEYS = ("R", "x_tip", "y_tip", "z_tip")


def rel_err(a: dict, b: dict, keys=KEYS) -> float:
    """Largest error of a against b, relative to max(|b|, 1e-3) (as rodnlp reports it)."""
    return max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-3) for k in keys)


@pytest.fixture(scope="session")
def r3_sweep():
    """R3 at psi0 = 45 over C_Y 0.1-1000 (the benchmark sweep), 30 points."""
    sc = rodnlp.Scene(psi0=45.0, **R3)
    return rodnlp.sweep(sc, cauchy=np.geomspace(0.1, 1000.0, 30))
