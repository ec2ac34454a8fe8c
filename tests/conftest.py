"""Shared fixtures and reference problems for the tests."""

from __future__ import annotations

import os

# OpenBLAS's worker threads only spin on rodnlp's small matrices (they doubled the CPU time of
# the eigenvalue solves, not their wall time); one thread keeps the suite's CPU honest.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib

matplotlib.use("Agg")           # figures are checked as files; no display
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
    """R3 at psi0 = 45 over C_Y 0.1-1000 (the benchmark sweep), 30 points.  It flutters past
    C_Y = 245.6 (undamped): the sweep says so with a StabilityWarning, checked here."""
    sc = rodnlp.Scene(psi0=45.0, **R3)
    with pytest.warns(rodnlp.StabilityWarning, match="flutter"):
        return rodnlp.sweep(sc, cauchy=np.geomspace(0.1, 1000.0, 30))
