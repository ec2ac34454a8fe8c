"""Shared fixtures and reference problems for the tests."""

from __future__ import annotations

import os

# OpenBLAS's worker threads only spin on rodnlp's small matrices (they doubled the CPU time of
# the eigenvalue solves, not their wall time); one thread keeps the suite's CPU honest.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import atexit
import shutil
import tempfile

# The tests never use the machine's kernel cache (~/.cache/rodnlp/kernels: what is on disk there
# would decide what is compiled and what is loaded): a fresh private folder per session, set
# before rodnlp is imported and inherited through os.environ by every process a test starts
# (CLI runs, Dask workers), removed at the end.  A caller's own RODNLP_KERNEL_DIR is kept.
if not os.environ.get("RODNLP_KERNEL_DIR"):
    _KERNELS = tempfile.mkdtemp(prefix="rodnlp-test-kernels-")       # mode 0700
    os.environ["RODNLP_KERNEL_DIR"] = _KERNELS
    _OWNER = os.getpid()
    # only the process that made it removes it (not a forked child exiting)
    atexit.register(lambda: os.getpid() == _OWNER and shutil.rmtree(_KERNELS, ignore_errors=True))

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


# ---------------------------------------------------------------------------
# Computations several test files made identically: once per session
# ---------------------------------------------------------------------------
@pytest.fixture(scope="session")
def r3_90_diagram():
    """R3 at psi0 = 90, undamped (mass number 0): the symmetric branch over C_Y 0.1-1000 (40
    points; 80 cost 1 s of CPU more for the same special points to 2e-10), its branch points
    (the pitchfork at C_Y = 32.557, the next at 179.14) and the two mirror branches switched
    onto at the pitchfork (78 points each, either way).  tests/test_bifurcation.py checks it;
    tests/test_stability.py takes the branch points' locations from it and tests/test_plots.py
    draws it (each computed its own before)."""
    from rodnlp.analysis.bifurcation import bifurcation_diagram
    return bifurcation_diagram(rodnlp.Scene(psi0=90.0, **R3), 0.1, 1000.0, 40,
                               dynamics=rodnlp.Dynamics(mass_number=0.0))


FOLDING = dict(cauchy=7742.718744486046, lam=0.03279009819808509, eta=0.3629637879424604,
               weight=5.2630945453873395, psi0=89.0)
"""A fuzz scene (issue 20) whose branch from the unloaded rod folds at C_Y = 89.195."""


@pytest.fixture(scope="session")
def folding_refusal():
    """The SolveError of solve(FOLDING) with snap_time 0 (refused at the fold, which is located
    by pseudo-arclength): tests/test_hard_cases.py and tests/test_fuzz.py check it (each solved
    it)."""
    never = rodnlp.Options(continuation=rodnlp.ContinuationOptions(snap_time=0.0))
    with pytest.raises(rodnlp.SolveError) as e:
        rodnlp.solve(rodnlp.Scene(**FOLDING), options=never)
    return e.value


@pytest.fixture(scope="session")
def ltb_branch_points():
    """lam = 0.001, W = 0, psi0 = 90: the branch points over C_Y 1-30 (25 points) for a given
    eta, swept once per eta (tests/test_bifurcation.py checks the buckling limit, and
    tests/test_stability.py the change of stability, at the same point)."""
    from rodnlp.analysis.bifurcation import branch_points
    memo = {}

    def at(eta: float):
        if eta not in memo:
            sc = rodnlp.Scene(lam=0.001, eta=eta, weight=0.0, psi0=90.0)
            memo[eta] = branch_points(sc, np.geomspace(1.0, 30.0, 25)).special
        return memo[eta]
    return at
