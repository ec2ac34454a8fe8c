"""Branch points (sign of det J), their location, and switching onto the asymmetric branches."""

import math

import numpy as np
import pytest

import rodnlp
from rodnlp.analysis.bifurcation import arclength, branch_points

from conftest import R3


@pytest.fixture(scope="module")
def r3_90(r3_90_diagram):
    """R3's psi0 = 90 diagram, undamped (conftest.py: computed once per session)."""
    return r3_90_diagram.table, r3_90_diagram.special_table


def test_r3_pitchfork_and_higher_branch_points(r3_90):
    """The paper's model puts R3's pitchfork near U = 27 m/s; further up the symmetric branch
    the next branch point (a higher mode) is listed too."""
    _, sp = r3_90
    r3 = rodnlp.specimen("R3")
    sp = sp[sp.kind == "branch point"].reset_index(drop=True)
    assert len(sp) >= 2 and (sp.branch == 0).all()
    assert r3.speed(sp.cauchy[0]) == pytest.approx(27.0, abs=1.0)     # measured 27.63 m/s
    assert sp.cauchy[0] == pytest.approx(32.5572, rel=1e-5)
    assert sp.cauchy[1] > 100.0                                        # measured 179.14
    for r in sp.itertuples():   # located to 1e-8 inside its bracket
        assert r.lo <= r.cauchy <= r.hi and math.log(r.hi / r.lo) < 1e-8


def test_reversed_branch_finds_the_same_point(r3_90):
    _, sp = r3_90
    sp = sp[sp.kind == "branch point"].reset_index(drop=True)
    back = branch_points(rodnlp.Scene(psi0=90.0, **R3), np.geomspace(60.0, 10.0, 25)).special
    assert len(back) == 1
    assert back[0].value == pytest.approx(sp.cauchy[0], rel=1e-8)


def test_switching_gives_two_mirror_branches(r3_90):
    br, sp = r3_90
    a, b, sym = br[br.branch == 1], br[br.branch == 2], br[br.branch == 0]
    assert a.cauchy.iloc[-1] == pytest.approx(1000.0) and b.cauchy.iloc[-1] == pytest.approx(1000.0)
    ya, yb = a.y_tip.iloc[-1], b.y_tip.iloc[-1]
    assert abs(ya) > 0.05 and ya == pytest.approx(-yb, rel=1e-8)
    # between the pitchfork and the next branch point the asymmetric state drags less
    for c in (40.0, 60.0, 100.0, 150.0):
        ra = np.interp(math.log(c), np.log(a.cauchy), a.R)
        rs = np.interp(math.log(c), np.log(sym.cauchy), sym.R)
        assert ra < rs
    # largest tip excursion, paper about +-31 mm (Fig. 6b); measured 28.9 mm at 38.7 m/s
    assert 250.0 * a.y_tip.abs().max() == pytest.approx(31.0, abs=3.0)


@pytest.mark.parametrize("scene", [dict(psi0=0.0, **R3), dict(psi0=90.0, lam=1.0, eta=1.2, weight=3.716)])
def test_no_branch_point_when_planar(scene):
    """psi0 = 0 or lam = 1, solved with the full 3-D model: det J never changes sign."""
    br = branch_points(rodnlp.Scene(**scene), np.geomspace(0.1, 1000.0, 40), full_model=True,
                       dynamics=rodnlp.Dynamics(mass_number=0.0))
    assert [sp for sp in br.special if sp.kind == "branch point"] == []
    # the only loss of stability is a flutter at C_Y = 492.16 undamped (the stability map's value), the
    # same for both: the isotropic rod at psi0 = 90 is the psi0 = 0 problem
    (fl,) = br.special
    assert fl.kind == "flutter" and fl.value == pytest.approx(492.160, rel=1e-5)


@pytest.mark.parametrize("eta", [1.0, 4.0])
def test_lateral_torsional_buckling_limit(eta, ltb_branch_points):
    """W = 0, lam = 0.001: the pitchfork tends to the cantilever's lateral-torsional buckling
    under a uniform load at the centroid, C_Y,crit = 12.85 / sqrt(eta) (docs/model.md); measured
    0.19% and 0.11% above it (lam is not exactly 0).  (The sweep over C_Y 1-30: conftest.py.)"""
    sp = ltb_branch_points(eta)
    assert sp[0].value == pytest.approx(12.85 / math.sqrt(eta), rel=5e-3)


def test_arclength_passes_folds_and_finds_them_again():
    """lam = 0.01, eta = 0.1, psi0 = 85 (W = 0): the natural continuation stops at C_Y = 120.88
    (tests of the forward solver's corners); pseudo-arclength passes the fold, turns back at
    a second one (an S) and goes on; run backwards from the end it finds the first fold
    again (golden-section location of the parameter's extremum, to 1e-8)."""
    from rodnlp.analysis.bifurcation import arclength
    sc = rodnlp.Scene(lam=0.01, eta=0.1, weight=0.0, psi0=85.0)
    # from C_Y = 40 (2.7 s of CPU against 4.6 s from 10): the branch rises monotonically to the
    # first fold; measured, the same folds to every digit from either start
    branch = arclength(sc, "cauchy", 40.0, 130.0)
    br, sp = branch.table, branch.special_table
    folds = sp[sp.kind == "fold"].cauchy.to_numpy()
    assert len(folds) == 2 and folds[0] == pytest.approx(120.88296, rel=1e-6) and folds[1] < folds[0]
    assert br.cauchy.iloc[-1] >= 130.0
    last = br.iloc[-1]
    back = arclength(sc, "cauchy", float(last.cauchy), 100.0, start_w=branch.states[-1],
                     ds_first=1e-3).special_table
    assert np.min(np.abs(back[back.kind == "fold"].cauchy.to_numpy() - folds[0])) < 1e-8 * folds[0]


def test_arclength_locates_the_r3_pitchfork(r3_90):
    from rodnlp.analysis.bifurcation import arclength
    _, sp = r3_90
    sp = sp[sp.kind == "branch point"].reset_index(drop=True)
    arc = arclength(rodnlp.Scene(psi0=90.0, **R3), "cauchy", 10.0, 60.0).special_table
    assert list(arc.kind) == ["branch point"]
    assert arc.cauchy[0] == pytest.approx(sp.cauchy[0], rel=1e-8)


def test_critical_map_tracks_the_first_branch_point():
    """Tracked values equal independent sweeps to 1e-8; lam -> 0 gives the buckling limit;
    NaN where no branch point exists below the search limit.  On 8 intervals instead of the
    default 24 (2.3 s of CPU against 5 s), the map and the sweeps alike: measured, tracked and
    swept agree to 3e-11 on it (1e-10 on the default mesh) and the buckling ratios are the
    default mesh's to 4e-10 (1.00302, 1.00190, 1.00135)."""
    from rodnlp.analysis.bifurcation import critical_map
    small = rodnlp.Discretisation(5, 8, 3.0)
    etas = [0.5, 1.0, 2.0]
    m = critical_map([0.001, 0.2], etas, cauchy_max=100.0, disc=small)
    assert (m[m.lam == 0.001].how.tolist()) == ["swept", "tracked", "tracked"]
    for r in m[m.how == "tracked"].itertuples():
        sp = branch_points(rodnlp.Scene(lam=r.lam, eta=r.eta, weight=0.0, psi0=90.0),
                           np.geomspace(0.1, 100.0, 24), disc=small).special
        assert r.cauchy_crit == pytest.approx(sp[0].value, rel=1e-8)
    ltb = m[m.lam == 0.001]
    assert np.allclose(ltb.cauchy_crit * np.sqrt(ltb.eta) / 12.85, 1.0, atol=5e-3)
    assert math.isnan(m[(m.lam == 0.2) & (m.eta == 0.5)].cauchy_crit.iloc[0])   # none below 100


def test_branch_point_in_another_parameter():
    """Pseudo-arclength in eta at psi0 = 90, C_Y = 20, W = 0: the symmetric branch crosses the
    pitchfork (C_Y = 20 is below the critical value at eta = 0.3 and above it at eta = 3); the
    crossing is located to 1e-8 by bisection in ln eta and, at that eta, the C_Y location
    gives back C_Y = 20 to 1e-7."""
    from rodnlp.analysis.bifurcation import arclength
    sp = arclength(rodnlp.Scene(cauchy=20.0, psi0=90.0, lam=0.21, weight=0.0), "eta", 0.3, 3.0,
                   ds=0.1).special_table
    assert list(sp.kind) == ["branch point"]
    r = sp.iloc[0]
    assert r.lo <= r.eta <= r.hi and (r.hi - r.lo) / r.eta < 1e-8
    # cross-check against the C_Y location at that eta
    c = branch_points(rodnlp.Scene(psi0=90.0, lam=0.21, eta=float(r.eta), weight=0.0),
                      np.geomspace(5.0, 60.0, 25)).special
    assert c[0].value == pytest.approx(20.0, rel=1e-7)


def test_stability_along_the_diagram(r3_90):
    """Every row of R3's psi0 = 90 diagram says whether it is stable (undamped, j = 0): the
    symmetric branch only below the pitchfork; both asymmetric branches from the pitchfork to
    a flutter point (C_Y = 128.97, located by bisection, the mirrors agreeing), stable again
    between C_Y = 592.5 and a second flutter at 764.0 (regression values, default mesh)."""
    br, sp = r3_90
    c1 = sp[sp.kind == "branch point"].cauchy.iloc[0]
    prim = br[br.branch == 0]
    assert (prim.stable == (prim.cauchy < c1)).all()
    assert (prim[prim.cauchy > c1].n_unstable >= 1).all()
    for b in (1, 2):
        rows, pts = br[br.branch == b], sp[sp.branch == b]
        assert list(pts.kind) == ["flutter", "restabilised", "flutter"]
        f1, r, f2 = pts.cauchy
        assert (f1, r, f2) == pytest.approx((128.97, 592.5, 764.0), rel=2e-4)
        expect = (rows.cauchy < f1) | ((rows.cauchy > r) & (rows.cauchy < f2))
        assert (rows.stable == expect).all()
    a, b = (sp[sp.branch == k].cauchy.to_numpy() for k in (1, 2))
    assert np.allclose(a, b, rtol=1e-5)                       # the mirror branches agree
    assert br[br.branch == 1].y_tip.iloc[-1] > 0 > br[br.branch == 2].y_tip.iloc[-1]   # side +1 / -1


@pytest.mark.parametrize("scene, stop, y_end", [
    # jumped branch silently: y_tip +0.0082 at C_Y 2.14 to -0.117 at 8.05 (-0.101 at 21)
    (dict(cauchy=1117.0021642294732, lam=0.025295449702027403, eta=25.39419423610037,
          weight=5.535298012626252, psi0=87.95971082943419), 20.0, 0.10265041),
    # overshot: the corrector left the range of C_Y (InputError "got 2.45e10")
    (dict(cauchy=1051.3876501022874, lam=0.04644613789554443, eta=1.4157853068777946,
          weight=8.206127199567856, psi0=89.5), 20.0, 0.22427531),
    # stalled at C_Y = 2.41 to 1117 (and at 24.7 with the refusal alone); to 40 it ended at
    # y_tip 0.0118 for 0.0555 in 24 s; aiming at corrections of a fifth of the step instead of a
    # tenth goes round seven spurious branch points to a wrong end
    (dict(cauchy=8355.256669756838, lam=0.06338264089662042, eta=57.652816650717114,
          weight=7.219364668700923, psi0=89.9), 40.0, 0.05550462)])
def test_arclength_keeps_to_its_branch_and_ends_on_the_stop(scene, stop, y_end):
    """Fuzz scenes (issue 20) where pseudo-arclength from C_Y = 0.1 with ds_max = 0.3 failed (each
    fails this test on the code before): a correction larger than half the step is refused and
    the step halved (with the exact tangent tried before), the step aims at corrections of a
    tenth of it, and the last row is solved at the stop itself.  The end agrees with `solve` (a
    ramp) to 1e-8, y_tip keeps its sign, and no special point is invented.  (To the scenes' own
    C_Y, 1117, 1051 and 8355, they end on solve's 0.04126556, 0.13072994, 0.01464061.)"""
    sc = rodnlp.Scene(**scene)
    br = arclength(sc, "cauchy", 0.1, stop, ds_max=0.3, stability=False)
    t = br.table
    assert t.cauchy.iloc[-1] == pytest.approx(stop, rel=1e-12)
    assert t.y_tip.iloc[-1] == pytest.approx(y_end, abs=1e-8)
    assert t.y_tip.iloc[-1] == pytest.approx(rodnlp.solve(sc.replace(cauchy=stop), check_stability=False).y_tip,
                                             abs=1e-8)
    assert (t.y_tip > 0).all() and br.special == ()
