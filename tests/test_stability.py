"""Linearised dynamics about an equilibrium against what is known independently."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import rodnlp
from rodnlp.analysis.stability import modes, stability

from conftest import R3

UNDAMPED = rodnlp.Dynamics(mass_number=0.0)


def _beam_roots(n):
    """(beta_k L)^2 of the clamped-free beam: roots of cos b cosh b = -1, to machine precision."""
    f = lambda b: math.cos(b) * math.cosh(b) + 1.0          # noqa: E731
    return np.array([brentq(f, (k - 0.5) * math.pi - 0.6, (k - 0.5) * math.pi + 0.6, xtol=1e-15) ** 2
                     for k in range(1, n + 1)])


def _connected(scene, disc=None):
    """The equilibrium on the branch connected to the unloaded rod, stable or not (the
    symmetric branch at psi0 = 90), without the stability check of solve."""
    return rodnlp.solve(scene, follow="connected", check_stability=False, error_estimate=False, disc=disc)


def _sigma2(row):
    """sigma^2 of a mode row (negative for an oscillation, positive for a divergence)."""
    return row.growth ** 2 - row.omega ** 2


def test_unloaded_rod_closed_forms():
    """C_Y = 0, W = 0: bending about e_y at (beta_n L)^2, about e_x the same / sqrt(lam), torsion
    at (2n - 1)(pi/2)/sqrt(eta j_z).  Default mesh: measured within 4e-10 (bending, the third
    mode) and 1e-13 (torsion), so 1e-8 leaves room."""
    lam, eta, jz = 0.5, 2.0, 0.01
    eq = rodnlp.solve(rodnlp.Scene(cauchy=0.0, lam=lam, eta=eta))
    t = modes(eq, n=10, dynamics=rodnlp.Dynamics(j_z=jz, mass_number=0.0)).table
    beam = _beam_roots(3)
    by = t[t.kind == "bending about e_y"].omega.to_numpy()[:3]
    bx = t[t.kind == "bending about e_x"].omega.to_numpy()[:3]
    tz = t[t.kind == "torsion"].omega.to_numpy()[:2]
    assert by == pytest.approx(beam, rel=1e-8)
    assert bx == pytest.approx(beam / math.sqrt(lam), rel=1e-8)
    assert tz == pytest.approx([(2 * k - 1) * math.pi / 2 / math.sqrt(eta * jz) for k in (1, 2)], rel=1e-10)
    assert np.all(np.abs(t.growth) < 1e-9 * t.omega)          # undamped: on the imaginary axis
    assert (t.damping_ratio.abs() < 1e-9).all()


@pytest.mark.parametrize("degree, Ns", [(3, [4, 8, 16])])
def test_frequencies_converge_at_order_2d(degree, Ns):
    """The third bending frequency converges at order 2d (measured ratios 57, 61 for d = 3)."""
    ref = _beam_roots(3)[2]
    errs = []
    for N in Ns:
        eq = rodnlp.solve(rodnlp.Scene(cauchy=0.0, lam=0.5), disc=rodnlp.Discretisation(degree, N, 1.0),
                          tol=None)
        t = modes(eq, n=6).table
        errs.append(abs(t[t.kind == "bending about e_y"].omega.iloc[2] / ref - 1))
    slope = np.polyfit(np.log(1.0 / np.array(Ns)), np.log(errs), 1)[0]
    assert slope == pytest.approx(2 * degree, abs=0.3), errs


def _hanging_frequencies(W, n):
    """Independent shooting for the heavy hanging rod: w'''' - (W (1 - s) w')' = omega^2 w,
    w(0) = w'(0) = 0, w''(1) = w'''(1) = 0."""
    def end(om):
        def rhs(s, y):
            w, w1, w2, w3 = y[:4], y[4:8], y[8:12], y[12:16]
            # y = (w, w', w'', w''') for two shots; w'''' = omega^2 w + W (1 - s) w'' - W w'
            return np.concatenate([w1, w2, w3, om ** 2 * w + W * (1 - s) * w2 - W * w1])
        y0 = np.zeros(16)
        y0[8], y0[13] = 1.0, 1.0           # shot 1: w''(0) = 1; shot 2: w'''(0) = 1
        y = solve_ivp(rhs, (0, 1), y0, rtol=1e-12, atol=1e-14, method="DOP853").y[:, -1]
        w2, w3 = y[8:12], y[12:16]
        return w2[0] * w3[1] - w2[1] * w3[0]
    grid = np.linspace(0.5, 80.0, 120)
    vals = [end(g) for g in grid]
    roots = [brentq(end, a, b, xtol=1e-13) for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:])
             if fa * fb < 0]
    return np.array(roots[:n])


@pytest.mark.parametrize("W", [1.0, 5.0, 20.0])
def test_heavy_hanging_rod(W):
    """No flow, own weight (tension W (1 - s)): the in-plane frequencies against shooting."""
    eq = rodnlp.solve(rodnlp.Scene(cauchy=0.0, lam=0.5, eta=1.0, weight=W))
    t = modes(eq, n=8, dynamics=UNDAMPED).table
    ours = t[t.kind == "bending about e_y"].omega.to_numpy()[:3]
    assert ours == pytest.approx(_hanging_frequencies(W, 3), rel=1e-8)
    assert ours[0] > _beam_roots(1)[0]                      # tension stiffens


@pytest.fixture(scope="module")
def r3_90_points(r3_90_diagram):
    """The branch points of R3's symmetric psi0 = 90 branch below C_Y = 300, from the session's
    diagram (conftest.py; det J's sign changes do not depend on the dynamics)."""
    return [s for s in r3_90_diagram.primary.special if s.kind == "branch point" and s.value < 300.0]


def test_lowest_eigenvalue_crosses_zero_at_the_branch_points(r3_90_points):
    """At both branch points of R3's symmetric psi0 = 90 branch (C_Y = 32.557, 179.13) the
    smallest |sigma^2| changes sign and vanishes linearly (sigma^2 ~ C_Y - C*).  The probes on 8
    intervals rather than 24 (1 s of CPU less): the branch points move by 3e-9 with the mesh,
    nothing against the probes' 5e-4."""
    assert [bp.value for bp in r3_90_points] == pytest.approx([32.5572, 179.1356], rel=1e-5)
    small = rodnlp.Discretisation(5, 8, 3.0)
    for bp in r3_90_points:
        s2 = []
        for f in (1 - 1e-3, 1 - 5e-4, 1 + 5e-4, 1 + 1e-3):
            t = modes(_connected(rodnlp.Scene(cauchy=bp.value * f, psi0=90.0, **R3), small), n=6).table
            s2.append(min((_sigma2(r) for r in t.itertuples()), key=abs))
        assert s2[0] < 0 < s2[3] and s2[1] < 0 < s2[2]
        assert s2[0] / s2[1] == pytest.approx(2.0, rel=2e-2) and s2[3] / s2[2] == pytest.approx(2.0, rel=2e-2)


@pytest.mark.parametrize("eta", [1.0, 4.0])
def test_zero_crossing_at_lateral_torsional_buckling(eta, ltb_branch_points):
    """lam = 0.001, W = 0: the divergence appears at the buckling load 12.85/sqrt(eta) (the det J
    branch point, 0.1-0.2 % above the lam -> 0 limit; swept once per session, conftest.py)."""
    sc = rodnlp.Scene(lam=0.001, eta=eta, weight=0.0, psi0=90.0)
    bp = ltb_branch_points(eta)[0].value
    assert bp == pytest.approx(12.85 / math.sqrt(eta), rel=5e-3)
    below = stability(_connected(sc.replace(cauchy=bp * 0.999)))
    above = stability(_connected(sc.replace(cauchy=bp * 1.001)))
    assert below.stable and not above.stable and above.kind == "divergence"


def test_r3_symmetric_branch_stable_below_the_pitchfork_only(r3_90_points):
    """(On 8 intervals rather than 24, 1.4 s of CPU against 2.6 s: the verdicts are 0.2 % and more
    from the branch points, which move by 3e-9 with the mesh; measured, the same verdicts.)"""
    c1, c2 = (bp.value for bp in r3_90_points)
    small = rodnlp.Discretisation(5, 8, 3.0)
    for c in (1.0, 10.0, 30.0, 32.5):
        assert stability(_connected(rodnlp.Scene(cauchy=c, psi0=90.0, **R3), small)).stable
    for c in (32.6, 40.0, 60.0, 100.0, 178.0, 180.0, 300.0):
        st = stability(_connected(rodnlp.Scene(cauchy=c, psi0=90.0, **R3), small))
        assert not st.stable and st.kind in ("divergence", "quasi-static torsion"), c
        assert st.n_unstable == (1 if c < c2 else 2), c


def test_damping_moves_every_stable_eigenvalue_left():
    """With the mass number of R3 (0.028) every eigenvalue of a stable equilibrium has a
    negative real part (undamped they sit on the imaginary axis)."""
    r3 = rodnlp.specimen("R3")
    eq = rodnlp.solve(r3.scene(U=15.0, psi0=45.0))
    m = modes(eq, n=6, specimen=r3)
    assert m.stability.stable
    assert (m.table.growth < -1e-3).all() and (m.table.damping_ratio > 0).all()
    und = modes(eq, n=6, dynamics=r3.dynamics().with_mass_number(0.0))
    assert (und.table.growth.abs() < 1e-9 * und.table.omega).all()
    assert (m.table.frequency_hz > 0).all()
    T = math.sqrt(r3.mass / r3.L * r3.L ** 4 / r3.EI_y)
    assert m.table.frequency_hz[0] == pytest.approx(m.table.omega[0] / (2 * math.pi * T), rel=1e-14)


def test_solve_returns_the_stable_equilibrium_of_a_slowly_increasing_load():
    """The three cases of the stability issue.  (1) R3 at psi0 = 90 past the pitchfork: the
    side +1 asymmetric branch (stable, the mirror noted), not the symmetric one; side = -1 the
    mirror.  (2) psi0 = 89.99, C_Y = 60: the branch grown from the unloaded rod, y_tip ~ +0.115,
    R ~ 0.461 (not the near-symmetric y_tip = -7.3e-5, R = 0.48675).  (3) a cold solve that used
    to land on another equilibrium (R = 0.4604, y_tip = 0.0339) now gives the 1600-step sweep's
    R = 0.22872, y_tip = 0.06652."""
    for c in (40.0, 60.0, 100.0):
        eq = rodnlp.solve(rodnlp.Scene(cauchy=c, psi0=90.0, **R3))
        assert eq.stable and eq.y_tip > 0.08
        assert eq.branch.side == 1 and eq.branch.mirror
        assert eq.branch.branch_point == pytest.approx(32.5572, rel=1e-5)
        mirror = rodnlp.solve(rodnlp.Scene(cauchy=c, psi0=90.0, **R3), side=-1)
        assert mirror.y_tip == pytest.approx(-eq.y_tip, rel=1e-8) and mirror.R == pytest.approx(eq.R, rel=1e-10)
    eq = rodnlp.solve(rodnlp.Scene(cauchy=60.0, psi0=89.99, **R3))
    assert eq.y_tip == pytest.approx(0.1154, abs=1e-3) and eq.R == pytest.approx(0.4606, abs=1e-3)
    assert eq.stable and not eq.branch
    sc = rodnlp.Scene(cauchy=103.10993053517309, lam=0.06919397295277702, eta=35.12929982348864,
                      weight=2.806148171228186, psi0=89.0)
    eq = rodnlp.solve(sc)
    # the slowly increasing load: 100 steps (a factor 1.07 apart; 0.5 s of CPU against 1.7 s for
    # 400) follow the same branch, measured: R and y_tip the 400-step sweep's to 2e-15
    ref = rodnlp.sweep(sc, cauchy=np.geomspace(0.1, sc.cauchy, 100), error_estimate=False, tol=None,
                       stability=False).iloc[-1]
    assert eq.R == pytest.approx(ref.R, abs=1e-10) and eq.y_tip == pytest.approx(ref.y_tip, abs=1e-10)
    assert eq.R == pytest.approx(0.22872, abs=1e-5) and eq.y_tip == pytest.approx(0.06652, abs=1e-5)


def test_unstable_answers_warn():
    """A warm start on the symmetric branch past the pitchfork is followed (the guess decides),
    and the answer is flagged: StabilityWarning naming the kind, stats['stable'] False."""
    sc = rodnlp.Scene(psi0=90.0, **R3)
    sym = _connected(sc.replace(cauchy=40.0))
    with pytest.warns(rodnlp.StabilityWarning, match="divergence.*from the given guess"):
        eq = rodnlp.solve(sc.replace(cauchy=41.0), guess=sym)
    assert abs(eq.y_tip) < 1e-12 and not eq.stable and eq.stability.kind == "divergence"
    s = rodnlp.sensitivities(eq)
    assert s.unstable is True and s.table.attrs["unstable"] is True


@pytest.mark.parametrize("h, most", [
    (lambda x: (x - 0.3137) * (1 + 0.2 * (x - 0.3137)), 10),      # smooth margin: secant, few probes
    (lambda x: 1.0, 40),                                            # no information: bisection
    (lambda x: math.inf if x > 0.3137 else -0.05, 31),             # quasi-static torsion on one side
    (lambda x: max(x - 0.3137, -0.05), 10),                         # flat where another mode leads
    (lambda x: math.sqrt(x - 0.3137) if x > 0.3137 else -1.2e-6, 8),   # Krein collision (undamped)
    (lambda x: math.sqrt(0.3137 - x) * (1 + 2 * (0.3137 - x)) if x < 0.3137 else 1.2e-6, 20),
])
def test_bracket_change_keeps_the_change_inside(h, most):
    """Changes of stability are located by rodnlp.numerics.search.bracket_change: whatever the margin
    looks like, the final bracket holds the change and is at most tol wide; with a smooth
    margin it takes far fewer probes than bisection's 30 (measured 9, 9, 5 and 16 here; 30
    with a margin of no use or an infinite one).  The sqrt cases are flutter of an undamped
    rod: growth rises like sqrt(C - C*) past the collision and the stable side is flat
    (brentq took 35 probes on the R3 psi0 = 45 sweep's flutter point; this takes 10)."""
    from rodnlp.numerics.search import bracket_change
    calls = []

    def probe(x):
        calls.append(x)
        return x < 0.3137, h(x)

    a, b = bracket_change(probe, 0.0, 1.0, h(0.0), h(1.0), tol=1e-9)
    assert a < 0.3137 <= b and b - a <= 1e-9
    assert len(calls) <= most


def test_sparse_sweep_does_not_step_over_a_flutter_window():
    """R3 at psi0 = 90 on the side +1 branch flutters from C_Y = 126.8 to 526.2 (R3's own
    dynamics).  Four points far apart (fewer than StabilityOptions.check_every): the checks made
    because C_Y moved by more than a factor e (check_span) find the window; before, only the first and
    last point were checked, both stable, and the row at C_Y = 200 was reported stable."""
    r3 = rodnlp.specimen("R3")
    with pytest.warns(rodnlp.StabilityWarning):
        df = rodnlp.sweep(r3, cauchy=[1.0, 60.0, 200.0, 600.0], psi0=90.0, error_estimate=False, tol=None)
    assert df.stable.tolist() == [True, True, False, True]
    kinds = [s.kind for s in df.attrs["special"]]
    assert kinds == ["branch point", "flutter", "restabilised"]
    flutter = df.attrs["special"][1]
    assert flutter.value == pytest.approx(126.829, rel=1e-5)     # as in the bifurcation diagram
    assert df.attrs["special"][2].value == pytest.approx(526.192, rel=1e-5)
    assert all(s.status == "located" for s in df.attrs["special"])


def test_continue_in_gives_every_row_its_verdict_and_locates_the_flutter():
    """Natural continuation in C_Y at psi0 = 0 with R3's weight, undamped: stable at 480,
    flutter at 500, and the onset located between them at 492.176 (three independent codes
    written from the equations: 492.176)."""
    W = rodnlp.specimen("R3").weight
    br = rodnlp.continue_in(rodnlp.Scene(cauchy=480.0, lam=0.21, eta=1.2, weight=W, psi0=0.0), "cauchy",
                            [480.0, 500.0], dynamics=UNDAMPED)
    assert br.table.stable.tolist() == [True, False] and br.table.growth.iloc[1] > 0.1
    fl = [s for s in br.special if s.kind == "flutter"]
    assert len(fl) == 1 and fl[0].value == pytest.approx(492.176, abs=2e-3)
    assert "stable" not in rodnlp.continue_in(rodnlp.Scene(cauchy=1.0), "lam", [0.5, 0.6], stability=False).table


def test_destabilisation_paradox_onsets():
    """psi0 = 0, R3's weight, j = 0: the onset of flutter tends to 481.4156 as the damping tends
    to zero (481.416 by the independent codes; the growth vanishes at 481.41559), is 492.176
    undamped, 493.630 with R3's damping alone (M_a = 0.0281437), 467.101 with its rotary inertia
    alone (j_y = 2.4964e-4) and 470.316 with both.  The default (a plain Scene) is the limit:
    unstable at 485, where the undamped verdict is stable but marked marginal."""
    W = rodnlp.specimen("R3").weight
    sc = rodnlp.Scene(cauchy=470.0, lam=0.21, eta=1.2, weight=W, psi0=0.0)
    r3 = rodnlp.specimen("R3").dynamics()
    onsets = {}
    for name, dyn, pts in (("limit", None, [478.0, 485.0]), ("damping", rodnlp.Dynamics(mass_number=r3.mass_number),
                                                              [490.0, 497.0]),
                           ("rotary", r3.with_mass_number(0.0), [460.0, 475.0]), ("both", r3, [465.0, 475.0])):
        br = rodnlp.continue_in(sc.replace(cauchy=pts[0]), "cauchy", pts, dynamics=dyn, error_estimate=False)
        fl = [s for s in br.special if s.kind == "flutter"]
        assert br.table.stable.tolist() == [True, False] and len(fl) == 1, name
        onsets[name] = fl[0].value
    assert onsets["limit"] == pytest.approx(481.4157, abs=1e-4)     # the threshold's shift: 1e-4
    assert onsets["damping"] == pytest.approx(493.6302, abs=2e-3)
    assert onsets["rotary"] == pytest.approx(467.1014, abs=2e-3)
    assert onsets["both"] == pytest.approx(470.3160, abs=2e-3)
    eq = rodnlp.solve(sc.replace(cauchy=485.0), check_stability=False)
    st = stability(eq)
    assert not st.stable and st.kind == "flutter" and st.dynamics == rodnlp.Dynamics()
    und = stability(eq, dynamics=UNDAMPED)
    assert und.stable and und.marginal and und.kind == "marginal" and "marginal" in und.verdict
    assert "small-damping limit" in st.verdict
    below = stability(rodnlp.solve(sc.replace(cauchy=478.0), check_stability=False), dynamics=UNDAMPED)
    assert below.stable and not below.marginal and below.kind == "stable"


def test_one_dynamics_rule_same_verdict_at_every_entry_point(capsys):
    """R3 at 56.3 m/s, psi0 = 85: every entry point uses R3's own dynamics (a specimen's scenes
    carry them) and says so.  Before, `solve`, `continue_in`, `branch` and a scene passed to
    `rodnlp.solve` used the undamped default and called it stable, `modes` and `sweep` said
    flutter (growth 0.0366, measured 0.03657)."""
    from rodnlp.analysis.bifurcation import branch_points
    from rodnlp.cli import main
    r3 = rodnlp.specimen("R3")
    sc = r3.scene(U=56.3, psi0=85.0)
    assert sc.dynamics == r3.dynamics()
    with pytest.warns(rodnlp.StabilityWarning, match="flutter"):
        eq = rodnlp.solve(sc)
    growths = {"solve": eq.stability.growth, "stability": stability(eq).growth,
               "modes": modes(eq).stability.growth, "specimen": stability(eq, specimen=r3).growth}
    # stability() computes the mode shape of the mode it names only: the same object as modes'
    # (its least stable row classified, "bending about e_y" here, with the frequency in Hz)
    assert stability(eq) == modes(eq).stability and stability(eq).least_stable["kind"] != "unclassified"
    assert "frequency_hz" in stability(eq).least_stable
    row = rodnlp.continue_in(sc, "psi0", [85.0]).table.iloc[0]
    growths["continue_in"] = row.growth
    br = branch_points(sc, [sc.cauchy * 0.999, sc.cauchy]).table.iloc[-1]
    growths["branch_points"] = br.growth
    with pytest.warns(rodnlp.StabilityWarning):
        sw = rodnlp.sweep(r3, speed=[56.0, 56.3], psi0=85.0).iloc[-1]
    growths["sweep"] = sw.growth
    assert not row.stable and not br.stable and not sw.stable and not eq.stability.stable
    assert all(g == pytest.approx(0.03657, rel=1e-3) for g in growths.values()), growths
    assert sw.dynamics == r3.dynamics().label and "mass number M_a = 0.02814" in eq.stability.verdict
    assert main(["solve", "--specimen", "R3", "--speed", "56.3", "--psi0", "85"]) == 0
    cap = capsys.readouterr()
    assert "UNSTABLE: flutter" in cap.out and "mass number M_a = 0.02814" in cap.out
    assert "warning: the equilibrium at C_Y = 135.162 (U = 56.3 m/s) is unstable" in cap.err


def test_every_sweep_row_has_its_own_verdict():
    """The issue's sweep, R3 at psi0 = 90 over 60 points (a factor 1.17 apart): the side branch
    flutters at 126.83, restabilises at 526.19 and flutters again at 907.38 (R3's dynamics; the
    independent codes: 126.8290, 526.192, 907.383).  The rows at C_Y 535.57-855.47 lie in the
    stable window and are stable; with checks every 16 rows they copied "unstable".  Every row
    was checked at its own point, and every change between two rows is located."""
    r3 = rodnlp.specimen("R3")
    with pytest.warns(rodnlp.StabilityWarning, match=r"U = 54.54 m/s"):
        df = rodnlp.sweep(r3, cauchy=np.geomspace(0.1, 1000, 60), psi0=90.0, error_estimate=False, tol=None)
    assert df.stability_checked.all() and (df.dynamics == r3.dynamics().label).all()
    win = df[(df.cauchy > 530) & (df.cauchy < 900)]
    assert win.cauchy.round(2).tolist() == [535.57, 626.05, 731.82, 855.47] and win.stable.all()
    sp = [s for s in df.attrs["special"] if s.kind != "branch point"]
    assert [s.kind for s in sp] == ["flutter", "restabilised", "flutter"]
    assert [s.value for s in sp] == pytest.approx([126.8290, 526.192, 907.383], rel=2e-6)
    changes = np.flatnonzero(np.diff(df.stable.to_numpy(int)))
    assert len(changes) == 3 and all(df.cauchy[i] < s.value < df.cauchy[i + 1] for i, s in zip(changes, sp))
    # the old trade, checks every 16 rows, is still there when asked: rows between copy and say so
    opts = rodnlp.Options(stability=rodnlp.StabilityOptions(check_every=16))
    with pytest.warns(rodnlp.StabilityWarning):
        sparse = rodnlp.sweep(r3, cauchy=np.geomspace(0.1, 1000, 60), psi0=90.0, error_estimate=False, tol=None,
                              options=opts)
    assert 0 < sparse.stability_checked.sum() < 30 and sparse.growth[~sparse.stability_checked].isna().all()


def test_a_plain_scene_gets_the_same_limit_verdict_everywhere():
    """A plain Scene (no dynamics given: the small-damping limit) at psi0 = 0, C_Y = 485, R3's
    weight: flutter at every entry point, with the same growth (1.026e-4 measured: first order
    in the limit's stand-in damping 3e-3), where the undamped verdict is stable."""
    from rodnlp.analysis.bifurcation import branch_points
    W = rodnlp.specimen("R3").weight
    sc = rodnlp.Scene(cauchy=485.0, lam=0.21, eta=1.2, weight=W, psi0=0.0)
    with pytest.warns(rodnlp.StabilityWarning, match="flutter"):
        eq = rodnlp.solve(sc)
    g = {"solve": eq.stability.growth, "stability": stability(eq).growth, "modes": modes(eq).stability.growth,
         "continue_in": rodnlp.continue_in(sc, "cauchy", [485.0]).table.growth.iloc[0],
         "branch_points": branch_points(sc, [484.0, 485.0]).table.growth.iloc[-1]}
    with pytest.warns(rodnlp.StabilityWarning):
        g["sweep"] = rodnlp.sweep(sc, cauchy=[484.0, 485.0]).growth.iloc[-1]
    assert all(v == pytest.approx(1.026e-4, rel=1e-3) for v in g.values()), g
    und = rodnlp.Dynamics(mass_number=0.0)
    assert stability(eq) == modes(eq).stability
    assert stability(eq, dynamics=und) == modes(eq, dynamics=und).stability
    assert stability(eq, dynamics=und).kind == "marginal"
    assert eq.stability.kind == "flutter" and eq.stability.dynamics == rodnlp.Dynamics()
