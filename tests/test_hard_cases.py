"""Hard cases of issue #7 and imperfect bifurcations: each reaches the end of its path."""

import re

import numpy as np
import pandas as pd
import pytest

import rodnlp

from conftest import FOLDING, R3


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


SMALL = rodnlp.Discretisation(5, 8, 3.0)
"""8 intervals instead of the default 24 (the same degree: the default mesh's compiled kernels),
for the snap's machinery, whose checks compare the rod at rest with solve's answer on the
same mesh (about 1-2 s of CPU less per test)."""


def test_a_folding_branch_is_refused_with_its_fold_located(folding_refusal):
    """A fuzz scene (issue 20) whose branch from the unloaded rod folds at C_Y = 89.195 (an S:
    back to 64.41, then on, unstable): solve and sweep say where it folds, located by
    pseudo-arclength.  With snap_time 0 they refuse there; with a (short) simulation the rod,
    released at rest 1 % past the fold, does not come to rest: it moves off at once (measured
    over 30 T with Dynamics(): the simulation fails at t = 2.3 as the rod swings over; with
    damping 10 it swings from y_tip -0.37 to 0.38 and back for 120 T), and that is said."""
    sc = rodnlp.Scene(**FOLDING)
    never = rodnlp.Options(continuation=rodnlp.ContinuationOptions(snap_time=0.0))
    e = folding_refusal             # solve(sc, options=never)'s SolveError, once per session (conftest.py)
    assert re.search(r"folds at C_Y = 89\.195.*snap_time", str(e)), str(e)
    assert e.stage == "continuation" and e.scene.cauchy == pytest.approx(89.1952, abs=1e-4)
    with pytest.raises(rodnlp.SolveError, match=r"folds at C_Y = 89\.195.*snap_time"):
        rodnlp.sweep(sc, cauchy=[60.0, 100.0], stability=False, options=never)
    short = rodnlp.Options(continuation=rodnlp.ContinuationOptions(snap_time=0.15))
    with pytest.raises(rodnlp.SolveError, match=r"folds at C_Y = 89\.195.*released at rest under C_Y = 90\.08.*"
                                                r"does not come to rest.*y_tip") as e:
        rodnlp.solve(sc, options=short)
    assert e.value.stage == "continuation"


def test_a_release_comes_to_rest_on_the_new_equilibrium():
    """The snap's machinery on a case where the answer is known: R3 at psi0 = 45 in its
    equilibrium at C_Y = 20, released at rest under 25 (its own dynamics), comes to rest on
    the equilibrium that solve finds at 25 (Newton from the moving rod's state, verified
    stable, at the first check after t = 1 T).  On SMALL, the motion and solve alike (measured:
    at rest at t = 1.005 and 1.001 T, within 6e-15 of solve's tip, as on the default mesh)."""
    from rodnlp.analysis.snap import SNAP_PAST, after_fold
    r3 = rodnlp.specimen("R3")
    eq = rodnlp.solve(r3.scene(cauchy=20.0, psi0=45.0), disc=SMALL)
    pb, w, snap = after_fold(eq, 25.0 / (1 + SNAP_PAST), r3.dynamics(), rodnlp.Options(), progress=False)
    ref = rodnlp.solve(r3.scene(cauchy=25.0, psi0=45.0), disc=SMALL)
    assert snap.cauchy == pytest.approx(25.0, rel=1e-12) and 1.0 <= snap.t < 3.0
    tip = np.array(snap.tip_to)
    assert np.max(np.abs(tip - [ref.values[k] for k in ("x_tip", "y_tip", "z_tip")])) < 1e-8
    assert snap.tip_from == tuple(eq.values[k] for k in ("x_tip", "y_tip", "z_tip"))
    # a branch followed downwards (from 26): released 1 % below its "fold", at 25 again
    eq26 = rodnlp.solve(r3.scene(cauchy=26.0, psi0=45.0), disc=SMALL)
    _, _, down = after_fold(eq26, 25.0 / (1 - SNAP_PAST), r3.dynamics(), rodnlp.Options(), progress=False)
    assert down.cauchy == pytest.approx(25.0, rel=1e-12)
    assert np.max(np.abs(np.array(down.tip_to) - tip)) < 1e-8


def test_a_snap_is_reported_where_the_rod_goes_on(monkeypatch):
    """The reporting of a snap, with one forced: the ramp of R3 (psi0 = 45) to C_Y = 40 is made
    to stall once at 30 and to find a 'fold' at 24.75 there, so the rod is released at 25
    (the equilibrium it comes to rest on is the one of the branch, as above).  The result is
    the plain solve's, on a branch labelled as snapped, with the snap in the summary, a
    warning, the sweep's rows after it and its special points.  (On SMALL throughout.)"""
    from rodnlp.analysis import forward
    from rodnlp.analysis.follow import Follower
    from rodnlp.results import SpecialPoint
    r3 = rodnlp.specimen("R3")
    ref = rodnlp.solve(r3.scene(cauchy=40.0, psi0=45.0), disc=SMALL)
    real_to, stalled = Follower.to, []

    def to(self, value):
        if value >= 30.0 and not stalled:
            stalled.append(value)
            raise rodnlp.SolveError("continuation failed (forced)", stage="continuation")
        return real_to(self, value)
    monkeypatch.setattr(Follower, "to", to)
    monkeypatch.setattr(forward, "_locate_fold", lambda path, target: SpecialPoint(
        "fold", "cauchy", 24.75, 24.75, 24.75))
    with pytest.warns(rodnlp.StabilityWarning, match=r"folds at C_Y = 24\.75 .*snaps.*came to rest"):
        eq = rodnlp.solve(r3.scene(cauchy=40.0, psi0=45.0), disc=SMALL)
    assert eq.branch.snapped and eq.branch.label == "snapped at C_Y = 24.75"
    assert "snapped: the branch folds at C_Y = 24.75" in eq.summary()
    assert eq.values["y_tip"] == pytest.approx(ref.values["y_tip"], abs=1e-9)
    stalled.clear()
    with pytest.warns(rodnlp.StabilityWarning, match="snaps"):
        df = rodnlp.sweep(r3.scene(cauchy=1.0, psi0=45.0), cauchy=[10.0, 20.0, 30.0, 40.0], disc=SMALL)
    assert list(df.branch) == ["connected", "connected", "snapped at C_Y = 24.75", "snapped at C_Y = 24.75"]
    assert [s.kind for s in df.attrs["special"]] == ["snap"]
    assert df.y_tip.iloc[-1] == pytest.approx(ref.values["y_tip"], abs=1e-8)
