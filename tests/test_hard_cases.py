"""Hard cases of issue #7 and imperfect bifurcations: each reaches the end of its path."""

import numpy as np
import pandas as pd
import pytest

import rodnlp

from conftest import R3


@pytest.mark.parametrize("psi0, changes", [(85.0, [135.986]), (89.0, [130.6575, 685.5217, 911.4536]),
                                            (89.9, [129.1588, 600.9469, 775.9392])])
def test_imperfect_bifurcation_sweeps(psi0, changes):
    """R3 near psi0 = 90 goes through the sharp region (scipy's solve_bvp exceeds its node
    limit near C_Y = 32-40 at psi0 = 89, studies/speed_vs_error.py) without failing and
    without jumping branch: y_tip keeps its sign and tends to the psi0 = 90 asymmetric
    branch's 0.0886 (measured 0.1085, 0.0936, 0.0891 at C_Y = 1000).  The branch is stable
    until it flutters (undamped, no rotary inertia; regression values measured with the
    default mesh, located to 1e-6 in ln C_Y); at psi0 = 89 and 89.9 it restabilises and
    flutters again, as the psi0 = 90 side branch does (592.5, 764.0): every row's verdict is
    its own, so those windows are on their rows (before issue 20 they were stepped over)."""
    with pytest.warns(rodnlp.StabilityWarning, match="flutter"):
        df = rodnlp.sweep(rodnlp.Scene(psi0=psi0, **R3), cauchy=np.geomspace(0.1, 1000.0, 80),
                          dynamics=rodnlp.Dynamics(mass_number=0.0))
    assert np.all(df.y_tip > 0)
    assert df.y_tip.iloc[-1] == pytest.approx(0.0886, abs=0.025)
    assert df.filter(like="err_").to_numpy().max() < 1e-8
    sp = pd.DataFrame([s.as_row() for s in df.attrs["special"]])
    kinds = ["flutter", "restabilised", "flutter"][:len(changes)]
    assert list(sp.kind) == kinds and sp.cauchy.tolist() == pytest.approx(changes, rel=1e-5)
    assert (sp.lo <= sp.cauchy).all() and (sp.cauchy <= sp.hi).all() and (sp.hi / sp.lo - 1 < 2e-6).all()
    inside = np.searchsorted(sp.cauchy.to_numpy(), df.cauchy.to_numpy()) % 2 == 0   # before an odd change
    assert (df.stable == inside).all() and df.stability_checked.all()
    assert (df.branch == "connected").all()


# unstable (flutter) at these loads; the test is about reaching the end of the path
@pytest.mark.filterwarnings("ignore::rodnlp.StabilityWarning")
@pytest.mark.parametrize("name, scene, top, R_end", [
    ("C_Y to 1e5 (planar R near 0.019)", dict(), 1e5, (0.0190, 0.0194)),
    ("banana petiole eta = 68, lam = 0.1, psi0 = 60", dict(lam=0.1, eta=68.0, psi0=60.0), 1e3, (0.05, 0.15)),
    ("lam = 0.01", dict(lam=0.01, eta=1.2, psi0=45.0, weight=3.716), 1e3, (0.05, 0.2)),
    ("W = 10", dict(lam=0.21, eta=1.2, psi0=45.0, weight=10.0), 1e3, (0.05, 0.2)),
    ("soft spring root k_s = 0.5", dict(lam=0.21, eta=1.2, psi0=45.0, weight=3.716, root_stiffness=0.5),
     1e3, (0.0, 0.01)),
])
def test_hard_cases_reach_the_end(name, scene, top, R_end):
    # no pitchfork on these paths, so the connected branch is the followed one: the verdicts
    # (every row, tested elsewhere) are left out
    df = rodnlp.sweep(rodnlp.Scene(**scene), cauchy=np.geomspace(0.1, top, 80), stability=False)
    assert df.cauchy.iloc[-1] == pytest.approx(top)
    assert R_end[0] <= df.R.iloc[-1] <= R_end[1], name
    assert np.all(np.diff(df.R) < 1e-12)          # drag reduction keeps growing with the load
    assert df.filter(like="err_").to_numpy().max() < 1e-8


def test_psi0_continued_at_fixed_cauchy():
    """psi0 from 0 to 90 at C_Y = 100 (above R3's pitchfork at 32.56): the path stays on the
    branch that grows out of psi0 < 90, which at psi0 = 90 is the asymmetric branch (R and
    y_tip as found by branch switching, tests/test_bifurcation.py)."""
    df = rodnlp.continue_in(rodnlp.Scene(cauchy=100.0, **R3), "psi0", np.linspace(0.0, 90.0, 31)).table
    assert len(df) == 31 and (df.model == "spatial+weight+clamp").all()
    assert df.y_tip.iloc[0] == 0.0 and np.all(df.y_tip.iloc[1:] > 0)
    assert df.R.iloc[-1] == pytest.approx(0.3614, abs=5e-4)
    assert df.y_tip.iloc[-1] == pytest.approx(0.1118, abs=5e-4)


def test_continue_in_rejects():
    with pytest.raises(rodnlp.InputError, match="`param`"):
        rodnlp.continue_in(rodnlp.Scene(), "speed", [1, 2])
    with pytest.raises(rodnlp.InputError, match="spring root"):
        rodnlp.continue_in(rodnlp.Scene(), "root_stiffness", [1, 2])


def test_a_folding_branch_is_refused_with_its_fold_located():
    """A fuzz scene (issue 20) whose branch from the unloaded rod folds at C_Y = 89.195 (an S:
    back to 64.41, then on, unstable): solve and sweep say where it folds, located by
    pseudo-arclength, instead of "continuation failed ... may turn back".  Finding the
    equilibrium the rod snaps to is not done yet: Newton and IPOPT from the fold state along
    +-the null vector fail, the S's upper part is unstable, psi0 = 90 folds too (77.94)."""
    sc = rodnlp.Scene(cauchy=7742.718744486046, lam=0.03279009819808509, eta=0.3629637879424604,
                      weight=5.2630945453873395, psi0=89.0)
    with pytest.raises(rodnlp.SolveError, match=r"folds at C_Y = 89\.195") as e:
        rodnlp.solve(sc)
    assert e.value.stage == "continuation" and e.value.scene.cauchy == pytest.approx(89.1952, abs=1e-4)
    with pytest.raises(rodnlp.SolveError, match=r"folds at C_Y = 89\.195"):
        rodnlp.sweep(sc, cauchy=[60.0, 100.0], stability=False)
