"""Graded rods: lam and eta piecewise constant along s (rodnlp.Segments).

Across a break the moments are continuous and the curvatures jump; rodnlp writes that as a
scaling of its curvature states in the continuity equation of the interval that ends on
the break (the mesh has a node on every break).  Checked against an independent
multi-domain solve_bvp whose states are the moments themselves (rodnlp/reference.py)."""

import numpy as np
import pytest

import rodnlp
from rodnlp import Segments
from rodnlp.testing.reference import sweep_bvp_graded

KEYS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist")


def test_segments_validation():
    with pytest.raises(rodnlp.InputError, match="increasing points inside"):
        Segments([0.6, 0.4], [0.2, 0.5, 1.0])
    with pytest.raises(rodnlp.InputError, match="1 break.*need 2 value"):
        Segments([0.5], [0.2])
    with pytest.raises(rodnlp.InputError, match="`lam\\[1\\]` must lie in"):
        rodnlp.Scene(lam=Segments([0.5], [0.2, 1.5]))
    with pytest.raises(rodnlp.InputError, match="at least as many intervals"):
        rodnlp.solve(rodnlp.Scene(lam=Segments([0.2, 0.4, 0.6], [0.2, 0.4, 0.6, 0.8]), psi0=30.0),
                     disc=rodnlp.Discretisation(3, 3))
    sc = rodnlp.Scene(cauchy=5.0, lam=Segments([0.5], [0.2, 1.0]), psi0=45.0)
    with pytest.raises(rodnlp.InputError, match="needs a segment index"):
        rodnlp.design(sc, {"lam": (0.05, 1.0)}, constraints=["lam >= 0.1"])
    with pytest.raises(rodnlp.InputError, match="needs a graded rod"):
        rodnlp.design(sc.replace(lam=0.2), {"lam": (0.05, 1.0)}, constraints=["lam increasing"])
    with pytest.raises(rodnlp.InputError, match="one `lam` per segment"):
        rodnlp.continue_in(sc, "lam", [0.2, 0.3])
    with pytest.raises(rodnlp.InputError, match="has 2 segment"):
        rodnlp.continue_in(sc, "lam[2]", [0.2, 0.3])


def test_a_uniform_rod_written_as_segments_gives_todays_results():
    """No break: the same float (the same transcription, bit for bit).  Equal values on both
    sides of a break: a node moves onto the break and the answer agrees to rounding
    (measured 4e-16 in R; 1e-12 allowed)."""
    base = dict(cauchy=30.0, eta=1.2, weight=3.716, psi0=45.0)
    a = rodnlp.solve(rodnlp.Scene(lam=0.21, **base))
    assert rodnlp.Scene(lam=Segments([], [0.21]), **base).lam == 0.21
    b = rodnlp.solve(rodnlp.Scene(lam=Segments([0.5], [0.21, 0.21]), **base))
    assert 0.5 in b.transcription.mesh and b.transcription.mesh.size == a.transcription.mesh.size
    for k in KEYS:
        assert getattr(b, k) == pytest.approx(getattr(a, k), rel=1e-12, abs=1e-13), k


@pytest.mark.parametrize("lam, eta, psi0", [
    (Segments([0.4], [0.21, 0.6]), Segments([0.4], [1.2, 3.0]), 45.0),   # both jump, one break
    (Segments([0.3], [0.5, 0.15]), Segments([0.6], [0.8, 4.0]), 30.0),   # three segments
])
def test_graded_rod_against_multidomain_solve_bvp(lam, eta, psi0):
    """Two graded rods, psi0 neither 0 nor 90, against solve_bvp at tol 1e-8 over C_Y 0.1-10
    (each segment its own domain, junctions written out): measured agreement 1e-12; the
    bound 1e-9 is solve_bvp's (its tol bounds residuals, not errors)."""
    sc = rodnlp.Scene(lam=lam, eta=eta, psi0=psi0, weight=3.716)
    cs = np.geomspace(0.1, 10.0, 6)
    ref = sweep_bvp_graded(sc, cs, tol=1e-8)
    ours = rodnlp.sweep(sc, cauchy=cs)
    for i in (2, 5):
        for k in KEYS:
            assert ours[k].iloc[i] == pytest.approx(getattr(ref[i], k), abs=1e-9), (cs[i], k)
    assert abs(ours["y_tip"].iloc[-1]) > 0.05          # a twisted, 3-D state


def test_collocation_order_is_kept_with_breaks_on_nodes():
    """Degree 3 (order 6 at the nodes and for R, the tips): the error against degree 7 on 48
    intervals falls by about 2^6 per halving of the mesh, breaks included (measured orders
    5.9 and 5.1 from N = 6, 12, 24: the intervals are shared among the segments by rounding,
    so the mesh is not an exact halving)."""
    sc = rodnlp.Scene(cauchy=20.0, lam=Segments([0.35], [0.21, 0.7]), eta=Segments([0.35], [1.2, 5.0]),
                      psi0=45.0, weight=3.716)
    ref = rodnlp.solve(sc, disc=rodnlp.Discretisation(7, 48), error_estimate=False, tol=None)
    errs = []
    for N in (6, 12, 24):
        eq = rodnlp.solve(sc, disc=rodnlp.Discretisation(3, N), error_estimate=False, tol=None)
        errs.append(max(abs(getattr(eq, k) - getattr(ref, k)) for k in ("R", "x_tip", "y_tip", "z_tip")))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 4.5), (errs, orders)


def test_sensitivities_to_every_segment_value_match_central_differences():
    """d(output)/d(lam[i]), d/d(eta[i]) of a two-segment rod by the implicit-function theorem
    against central differences of re-solves (step 1e-5: truncation ~1e-10, solve noise
    1e-13 / 1e-5 = 1e-8); measured worst 9.6e-9 relative."""
    sc = rodnlp.Scene(cauchy=20.0, lam=Segments([0.4], [0.21, 0.6]), eta=Segments([0.4], [1.2, 3.0]),
                      psi0=45.0, weight=3.716)
    eq = rodnlp.solve(sc)
    s = rodnlp.sensitivities(eq)
    assert list(s.jacobian.columns) == ["cauchy", "lam[0]", "lam[1]", "eta[0]", "eta[1]", "weight",
                                        "psi0", "root_stiffness"]
    h = 1e-5
    for name in ("lam", "eta"):
        prof = getattr(sc, name)
        for i in range(2):
            vals = [list(prof.values), list(prof.values)]
            vals[0][i] += h
            vals[1][i] -= h
            a, b = (rodnlp.solve(sc.replace(**{name: Segments(prof.breaks, v)}), guess=eq,
                                 error_estimate=False).values for v in vals)
            for k in KEYS:
                fd = (a[k] - b[k]) / (2 * h)
                assert s.jacobian.loc[k, f"{name}[{i}]"] == pytest.approx(fd, rel=5e-7, abs=1e-9), (name, i, k)
    tab = rodnlp.sensitivities(eq).table
    row = tab[(tab.output == "R") & (tab.input == "lam[1]")].iloc[0]
    assert row.input_value == 0.6 and row.elasticity == pytest.approx(row.derivative * 0.6 / row.value)


SMALL = rodnlp.Discretisation(4, 12, 3.0)


def test_graded_design_both_methods_agree_and_the_budget_binds():
    """Least deflection x_tip of a 3-segment rod (lam of each segment free) wants all the
    fibre it may have: the budget fibre = sum L_s (1/lam_s - 1) <= 1.5 binds, the grading
    constraint 'lam increasing' (stiffer toward the root) holds, and the reduced and the
    simultaneous methods find the same optimum (objective 1e-9, design 1e-6)."""
    br = (1 / 3, 2 / 3)
    sc = rodnlp.Scene(cauchy=30.0, psi0=45.0, weight=3.716, eta=1.2, lam=Segments(br, [0.5, 0.5, 0.5]))
    kw = dict(objective="x_tip", constraints=["fibre <= 1.5", "lam increasing"], disc=SMALL, starts=1)
    a = rodnlp.design(sc, {"lam": (0.05, 1.0)}, method="reduced", **kw)
    b = rodnlp.design(sc, {"lam": (0.05, 1.0)}, method="simultaneous", **kw)
    assert b.objective == pytest.approx(a.objective, rel=1e-9)
    lam = [a.design[f"lam[{i}]"] for i in range(3)]
    for i in range(3):
        assert b.design[f"lam[{i}]"] == pytest.approx(lam[i], rel=1e-6)
    assert lam[0] <= lam[1] + 1e-9 <= lam[2] + 2e-9
    fibre = sum((1 / v - 1) / 3 for v in lam)
    assert fibre == pytest.approx(1.5, rel=1e-8)
    row = a.constraints.set_index("constraint").loc["fibre <= 1.5"]
    assert row.active and row.multiplier < 0                  # more fibre, less deflection
    eq = a.equilibria[0]
    assert eq.scene.lam.values == pytest.approx(tuple(lam)) and eq.x_tip == pytest.approx(a.objective)


def test_command_line_takes_a_graded_rod(tmp_path, capsys):
    """--lam / --eta with one value per segment and --breaks: the same answer as the API;
    counts that do not match the breaks are refused naming the argument."""
    import pandas as pd
    from rodnlp.cli import main
    sc = rodnlp.Scene(cauchy=20.0, lam=Segments([0.4], [0.21, 0.6]), eta=Segments([0.4], [1.2, 3.0]),
                      psi0=45.0, weight=3.716)
    out = tmp_path / "g.csv"
    assert main(["sweep", "--lam", "0.21,0.6", "--eta", "1.2,3", "--breaks", "0.4", "--weight", "3.716",
                 "--psi0", "45", "--cauchy", "5", "20", "--points", "3", "--table", str(out)]) == 0
    df = pd.read_csv(out)
    assert df["R"].iloc[-1] == pytest.approx(rodnlp.solve(sc).R, rel=1e-12)
    # numeric columns per segment, not a string
    assert df[["lam[0]", "lam[1]", "eta[0]", "eta[1]", "break[0]"]].iloc[0].tolist() == [0.21, 0.6, 1.2, 3.0, 0.4]
    assert "lam" not in df and df["lam[1]"].dtype == float
    capsys.readouterr()
    for argv, msg in ((["--lam", "0.21,0.6"], "give --breaks"),
                      (["--lam", "0.21,0.6,0.5", "--breaks", "0.4"], "--lam has 3 value"),
                      (["--breaks", "0.4"], "--breaks needs --lam or --eta")):
        assert main(["solve", "--cauchy", "5", "--psi0", "45", *argv]) == 2
        assert msg in capsys.readouterr().err


def test_design_file_with_a_graded_scene(tmp_path):
    from rodnlp.io.design_file import load_design_config
    path = tmp_path / "g.toml"
    path.write_text('[scene]\ncauchy = 30.0\npsi0 = 45.0\nlam = [0.3, 0.6]\nbreaks = [0.5]\n'
                    '[vary]\nlam = [0.05, 1.0]\n[design]\nobjective = "x_tip"\n'
                    'constraints = ["fibre <= 1.0", "lam increasing"]\nstarts = 1\n')
    cfg = load_design_config(str(path))
    assert cfg["scene"].lam == Segments([0.5], [0.3, 0.6])
    bad = tmp_path / "b.toml"
    bad.write_text('[scene]\ncauchy = 30.0\nlam = [0.3, 0.6]\nbreaks = [0.5, 0.7]\n[vary]\nlam = [0.05, 1.0]\n')
    with pytest.raises(rodnlp.InputError, match=r"line 3: `scene.lam`: `lam` has 2 value"):
        load_design_config(str(bad))


def test_branch_points_of_graded_rods():
    """The pitchfork of R3 at psi0 = 90 (C_Y = 32.5572) is found again on the uniform rod
    written as two equal segments (to 1e-8), and moves to 39.754 when the outer half is
    softer in bending across (lam 0.6) and in torsion (eta 3).  Below it the stable state is
    symmetric (y_tip = 0); just above it the rod leaves the plane (side +1: y_tip > 0)."""
    from rodnlp.analysis.bifurcation import branch_points
    cs = np.geomspace(1.0, 100.0, 20)
    u = rodnlp.Scene(lam=0.21, eta=1.2, weight=3.716, psi0=90.0)
    g = u.replace(lam=Segments([0.5], [0.21, 0.21]))
    c_u = branch_points(u, cs, stability=False).special[0].value
    assert branch_points(g, cs, stability=False).special[0].value == pytest.approx(c_u, rel=1e-8)
    g2 = u.replace(lam=Segments([0.5], [0.21, 0.6]), eta=Segments([0.5], [1.2, 3.0]))
    bp = [s for s in branch_points(g2, cs, stability=False).special if s.kind == "branch point"]
    assert len(bp) == 1 and bp[0].value == pytest.approx(39.7537, rel=1e-4)
    below = rodnlp.solve(g2.replace(cauchy=0.95 * bp[0].value))
    above = rodnlp.solve(g2.replace(cauchy=1.05 * bp[0].value), side=1)
    assert abs(below.y_tip) < 1e-10 and above.y_tip > 1e-3 and above.stable


def test_specimen_from_per_segment_rigidities():
    """A graded specimen from its rigidities: R3's (EI)_y, the root half at R3's (EI)_x and
    GJ, the tip half half as stiff; its scene carries lam = (EI)_y/(EI)_x per segment and a
    sweep over the flow speed gives the drag in N as R times the drag scale times U^2."""
    r3 = rodnlp.specimen("R3")
    sp = rodnlp.Specimen.from_rigidities("R3 graded", L=r3.L, d=r3.d, EI_y=r3.EI_y, mass=r3.mass,
                                         EI_x=[r3.EI_x, r3.EI_x / 2], GJ=[r3.GJ, r3.GJ / 2], breaks=(0.5,))
    sc = sp.scene(U=20.0, psi0=45.0)
    assert sc.lam.values == pytest.approx((r3.lam, 2 * r3.lam)) and sc.eta.values == pytest.approx((r3.eta, 2 * r3.eta))
    assert sp.EI_x.values == pytest.approx((r3.EI_x, r3.EI_x / 2)) and sc.cauchy == pytest.approx(r3.cauchy(20.0))
    df = rodnlp.sweep(sp, speed=[10.0, 20.0], psi0=45.0)
    assert df["drag_N"].iloc[-1] == pytest.approx(df["R"].iloc[-1] * sp.drag_scale * 400.0, rel=1e-12)
    assert df["R"].iloc[-1] == pytest.approx(rodnlp.solve(sc).R, rel=1e-10)
    with pytest.raises(rodnlp.InputError, match="`GJ` has 1 value"):
        rodnlp.Specimen.from_rigidities("x", L=1, d=0.1, EI_y=1, mass=1, EI_x=[2, 2], GJ=[1], breaks=(0.5,))


def test_study_grid_of_graded_rods(tmp_path):
    """A study grid may list lam profiles (one value per segment of grid.breaks) beside plain
    values; each task's sweep is the graded rod's; a profile of the wrong length is refused
    naming the key."""
    import pandas as pd
    from rodnlp.io.study import run_task
    from rodnlp.io.study_file import load_study, task_scene
    path = tmp_path / "g.toml"
    path.write_text('[study]\nname = "g"\n[grid]\nbreaks = [0.5]\nlam = [[0.21, 0.6], 0.3]\npsi0 = [45]\n'
                    '[sweep]\ncauchy = [1, 30]\npoints = 3\n')
    st = load_study(str(path))
    assert [t for _, t in st.tasks] == [{"lam": [0.21, 0.6], "psi0": 45.0, "breaks": [0.5]},
                                        {"lam": 0.3, "psi0": 45.0, "breaks": [0.5]}]
    out = tmp_path / "out"
    (out / "parts").mkdir(parents=True)
    (out / "failed").mkdir()
    tid, fields = st.tasks[0]
    assert run_task(tid, fields, st.kind, st.points, st.columns, st.disc, str(out))["ok"]
    df = pd.read_csv(out / "parts" / f"task_{tid}.csv")
    sc = task_scene(fields, cauchy=30.0)
    assert sc.lam == Segments([0.5], [0.21, 0.6])
    assert df["R"].iloc[-1] == pytest.approx(rodnlp.solve(sc).R, rel=1e-10)
    path.write_text('[study]\nname = "g"\n[grid]\nbreaks = [0.5]\nlam = [[0.21, 0.6, 0.9]]\n'
                    '[sweep]\ncauchy = [1, 30]\npoints = 3\n')
    with pytest.raises(rodnlp.InputError, match="grid.lam.*has 3 value"):
        load_study(str(path))


def test_reductions_and_per_segment_bounds():
    """psi0 = 0: the soft direction faces the flow and a graded rod stays planar, where lam
    and eta do not enter; the planar model agrees with the 3-D one to 1e-10.  The
    vibration modes of a graded rod are computed on its own segments.  Per-segment bounds in
    `vary` (a list of pairs) hold at the optimum."""
    sc = rodnlp.Scene(cauchy=30.0, weight=3.716, psi0=0.0, lam=Segments([0.5], [0.21, 0.6]),
                      eta=Segments([0.5], [1.2, 3.0]))
    a, b = rodnlp.solve(sc), rodnlp.solve(sc, full_model=True)
    assert not a.variant.spatial and b.variant.spatial
    for k in ("R", "x_tip", "z_tip", "root_torque"):
        assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-10, abs=1e-12), k
    m = rodnlp.modes(rodnlp.solve(sc.replace(psi0=45.0)), n=3)
    assert m.stability.stable and len(m.table) >= 3
    g = sc.replace(psi0=45.0)
    res = rodnlp.design(g, {"lam": [(0.05, 0.3), (0.5, 1.0)]}, objective="x_tip", disc=SMALL, starts=1)
    shared = rodnlp.design(g, {"lam": (0.05, 1.0)}, objective="x_tip", disc=SMALL, starts=1)
    # with one box for both segments the outer one goes to 0.05; its own box holds it at its
    # lower bound 0.5 (active in the optimiser's own iterate, with a positive multiplier), and
    # the smaller feasible set costs objective
    assert shared.design["lam[1]"] == pytest.approx(0.05, abs=1e-9)
    b = res.bounds.set_index(["variable", "side"])
    assert b.loc[("lam[1]", "lower"), "active"] and b.loc[("lam[1]", "lower"), "multiplier"] > 1e-5
    assert b.loc[("lam[0]", "lower"), "active"] and not b.loc[("lam[1]", "upper"), "active"]
    assert res.objective > shared.objective + 1e-5


def test_dimensional_sensitivities_and_design_of_a_graded_specimen():
    """R3 cut into two equal halves: the derivative with respect to R3's EI_x is the sum of
    those with respect to each half's EI_x[i] (and GJ alike), the other inputs' derivatives
    are R3's (both to 1e-8); a drag design of the graded specimen over two speeds returns the
    mean drag in N of its equilibria."""
    r3 = rodnlp.specimen("R3")
    g = rodnlp.Specimen.from_rigidities("R3 halves", L=r3.L, d=r3.d, EI_y=r3.EI_y, mass=r3.mass,
                                        EI_x=[r3.EI_x, r3.EI_x], GJ=[r3.GJ, r3.GJ], breaks=(0.5,))
    a = rodnlp.sensitivities(rodnlp.solve(r3.scene(U=20.0, psi0=45.0)), r3).physical
    b = rodnlp.sensitivities(rodnlp.solve(g.scene(U=20.0, psi0=45.0)), g).physical
    for out in ("drag_N", "torque_Nm", "y_tip_mm"):
        for x in ("U", "L", "d", "EI_y", "mass", "psi0"):
            assert b.loc[out, x] == pytest.approx(a.loc[out, x], rel=1e-8), (out, x)
        for x in ("EI_x", "GJ"):
            assert b.loc[out, f"{x}[0]"] + b.loc[out, f"{x}[1]"] == pytest.approx(a.loc[out, x], rel=1e-8)
    sc = g.scene(U=20.0, psi0=45.0)
    res = rodnlp.design(sc, {"lam": (0.05, 1.0)}, specimen=g, objective="drag", disc=SMALL, starts=1,
                        operating_points=[{"U": 20.0}, {"U": 30.0}], constraints=["fibre <= 3.76"])
    drags = [g.drag(e.R, g.speed(e.scene.cauchy)) for e in res.equilibria]
    assert res.objective == pytest.approx(np.mean(drags), rel=1e-9)


def test_continuation_in_one_segments_value():
    """continue_in along lam[1] (the outer half's) and eta[0]: every point equals a cold solve
    of that graded rod (1e-10)."""
    sc = rodnlp.Scene(cauchy=20.0, lam=Segments([0.5], [0.21, 0.6]), eta=Segments([0.5], [1.2, 3.0]),
                      psi0=45.0, weight=3.716)
    for param, vals in (("lam[1]", [0.6, 0.45, 0.3]), ("eta[0]", [1.2, 2.0, 4.0])):
        df = rodnlp.continue_in(sc, param, vals).table
        for i, v in enumerate(vals):
            ref = rodnlp.solve(sc.with_value(param, v))
            assert df["R"].iloc[i] == pytest.approx(ref.R, rel=1e-10), (param, v)
            assert df["y_tip"].iloc[i] == pytest.approx(ref.y_tip, rel=1e-9, abs=1e-12), (param, v)


def test_profile_moment_uses_each_segments_own_stiffness():
    """M_Z along a graded rod is the moment of its own curvatures and frame with each segment's
    lam and eta, (kappa_x / lam) c13 + kappa_y c23 + (tau / eta) c33, and is continuous across
    the break (the curvatures jump, the moment does not).  At s = 0.754 on the outer segment it
    is -0.1128 (the root segment's values give -0.366 there)."""
    sc = rodnlp.Scene(cauchy=30.0, weight=3.716, psi0=45.0, lam=Segments([0.4], [0.21, 0.6]),
                      eta=Segments([0.4], [1.2, 3.0]))
    eq = rodnlp.solve(sc)
    pr = eq.profile(np.array([0.2, 0.4 - 1e-9, 0.4, 0.754]))
    lam, eta = np.array([0.21, 0.21, 0.6, 0.6]), np.array([1.2, 1.2, 3.0, 3.0])
    own = pr.kappa_x / lam * pr.c13 + pr.kappa_y * pr.c23 + pr.tau / eta * pr.c33
    assert np.allclose(pr.M_Z, own, rtol=1e-13, atol=1e-15)
    assert pr.M_Z.iloc[3] == pytest.approx(-0.11284, abs=1e-5)
    assert pr.M_Z.iloc[1] == pytest.approx(pr.M_Z.iloc[2], abs=1e-7)     # continuous at the break
    assert abs(pr.kappa_x.iloc[1] - pr.kappa_x.iloc[2]) > 1e-2              # the curvature jumps
    # at the root M_Z is the root torque
    assert eq.profile(np.array([0.0])).M_Z.iloc[0] == pytest.approx(eq.root_torque, rel=1e-12, abs=1e-14)


def test_stability_constrained_design_of_a_graded_rod():
    """The inertia operator of the design's tracked mode uses each interval's own lam and eta:
    for a graded rod with rotary inertia the lowest undamped mode of rodnlp.modes (computed
    from the linearisation) satisfies J x + omega^2 M(x) = 0 with the design's operator to
    rounding; and a stability-constrained design of the graded rod runs, its optimum verified
    stable and feasible."""
    from rodnlp.analysis.stability import lowest_mode
    from rodnlp.numerics.point import full_variant, to_variant
    import casadi as ca
    sc = rodnlp.Scene(cauchy=20.0, weight=3.716, psi0=45.0, lam=Segments([0.5], [0.21, 0.6]),
                      eta=Segments([0.5], [1.2, 3.0]))
    eq = rodnlp.solve(sc, disc=SMALL, check_stability=False)
    dyn = rodnlp.Dynamics.circle(0.063)
    pb = eq.problem.other(variant=full_variant(eq.variant, positions=True))
    w = to_variant(eq.problem, eq.w, pb, sc.psi0)
    om2, x = lowest_mode(pb, sc, w, dyn)
    p = pb.params(sc)
    Jx = np.array(ca.Function("jx", [pb.tr.w_sym, pb.tr.p_sym], [ca.jacobian(pb.tr.g_sym, pb.tr.w_sym)])(w, p)) @ x
    Mx = np.array(pb.mass_action(dyn)(w, x, p)).ravel()
    assert np.abs(Jx + om2 * Mx).max() < 1e-8 * np.abs(Jx).max()
    res = rodnlp.design(sc, {"lam": (0.05, 1.0)}, constraints=["stable", "z_tip >= 0.5"], disc=SMALL, starts=1)
    assert res.stats.method == "simultaneous" and res.stats.verified_stable == (True,)
    assert all(e.stable for e in res.equilibria) and res.equilibria[0].z_tip >= 0.5 - 1e-8
    assert set(res.design) == {"lam[0]", "lam[1]"}
