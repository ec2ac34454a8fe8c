"""The simultaneous design NLP against brute force, KKT conditions, multipliers, limits."""

import math

import numpy as np
import pytest

import rodnlp
from rodnlp.analysis.design import design

from conftest import R3

SMALL = rodnlp.Discretisation(4, 12, 3.0)
"""A coarser mesh for the brute-force comparisons: the design and the grid use the same
discrete problem, so their optima are comparable exactly."""
BOX = {"lam": (0.05, 1.0), "eta": (0.2, 20.0)}
BASE = rodnlp.Scene(cauchy=30.0, psi0=45.0, **R3)


@pytest.fixture(scope="module")
def upright():
    """Minimise R at C_Y = 30 subject to z_tip >= 0.7 (the stem stays upright)."""
    return design(BASE, BOX, constraints=["z_tip >= 0.7"], disc=SMALL)


def test_optimum_beats_brute_force_grid(upright):
    lams = np.linspace(0.05, 1.0, 12)
    etas = np.geomspace(0.2, 20.0, 12)
    best = math.inf
    for eta in etas:
        eq = None
        for lam in lams:
            eq = rodnlp.solve(BASE.replace(lam=float(lam), eta=float(eta)), disc=SMALL, guess=eq,
                              error_estimate=False, tol=None)
            if eq.z_tip >= 0.7:
                best = min(best, eq.R)
    assert upright.objective <= best + 1e-10
    # the grid (spacing 0.086 in lam) is within its resolution of the optimum
    assert best - upright.objective < 5e-3
    eq = upright.equilibria[0]
    assert eq.z_tip >= 0.7 - 1e-8 and abs(eq.R - upright.objective) < 1e-8
    assert upright.stats.status.ok


def test_kkt_conditions_with_exact_gradients(upright):
    """grad R = mu grad z_tip in the free variable (lam); in eta, which sits at its lower
    bound, the remainder is the bound's multiplier.  Gradients from rodnlp.sensitivities."""
    J = rodnlp.sensitivities(upright.equilibria[0]).jacobian
    c = upright.constraints.iloc[0]
    assert c.active and c.multiplier > 0
    mu = c.multiplier
    assert J.loc["R", "lam"] - mu * J.loc["z_tip", "lam"] == pytest.approx(0.0, abs=1e-6)
    b = upright.bounds.set_index(["variable", "side"])
    assert b.loc[("eta", "lower"), "active"]
    resid = J.loc["R", "eta"] - mu * J.loc["z_tip", "eta"]
    assert resid == pytest.approx(b.loc[("eta", "lower"), "multiplier"], rel=1e-5, abs=1e-9)
    assert resid > 0  # raising the lower bound would cost drag


def test_multiplier_matches_shifted_constraint(upright):
    """Central difference of the optimum in the bound.  Measured: 2.70284, 2.697746,
    2.6976949 for shifts 1e-3, 1e-4, 1e-5 (second-order convergence to the multiplier
    2.6976944), so the 1e-5 shift is within 2e-7 of it."""
    d = 1e-5
    hi = design(BASE, BOX, constraints=[f"z_tip >= {0.7 + d}"], disc=SMALL, starts=1)
    lo = design(BASE, BOX, constraints=[f"z_tip >= {0.7 - d}"], disc=SMALL, starts=1)
    fd = (hi.objective - lo.objective) / (2 * d)
    assert upright.constraints.multiplier.iloc[0] == pytest.approx(fd, rel=1e-6)


def test_unconstrained_gives_the_softest_rod():
    """No active constraint: the isotropic rod (lam = 1, no reinforcement) has least drag."""
    res = design(BASE, BOX, disc=SMALL)
    assert res.design["lam"] == pytest.approx(1.0, abs=1e-8)
    ref = rodnlp.solve(BASE.replace(lam=1.0), disc=SMALL, error_estimate=False, tol=None)
    # the reference is solved with the planar model (lam = 1), the design with the 3-D one:
    # on this coarse mesh their discretisation errors differ by 4e-10
    assert res.objective == pytest.approx(ref.R, abs=1e-8)
    assert res.constraints.empty
    b = res.bounds.set_index(["variable", "side"])
    assert b.loc[("lam", "upper"), "active"] and b.loc[("lam", "upper"), "multiplier"] < 0


@pytest.mark.parametrize("objective", ["mean R", "max R"])
def test_coinciding_operating_points_agree_with_single_point(upright, objective):
    res = design(BASE, BOX, constraints=["z_tip >= 0.7"], disc=SMALL, starts=1,
                 operating_points=[{"cauchy": 30.0}, {"cauchy": 30.0}], objective=objective)
    assert res.objective == pytest.approx(upright.objective, abs=1e-9)
    for k in ("lam", "eta"):
        assert res.design[k] == pytest.approx(upright.design[k], rel=1e-6)


def test_two_speeds_worst_case_for_a_specimen():
    r3 = rodnlp.specimen("R3")
    sc = r3.scene(U=15.0, psi0=45.0)
    res = design(sc, BOX, specimen=r3, operating_points=[{"U": 15.0}, {"U": 25.0}],
                 objective="max drag", constraints=["z_tip[1] >= 0.6", "abs(root_twist) <= 3"],
                 disc=SMALL, starts=2)
    drags = [r3.drag(e.R, r3.speed(e.scene.cauchy)) for e in res.equilibria]
    assert res.objective == pytest.approx(max(drags), rel=1e-8)
    # the worst case through an epigraph variable, in both methods (auto = reduced here)
    sim = design(sc, BOX, specimen=r3, operating_points=[{"U": 15.0}, {"U": 25.0}],
                 objective="max drag", constraints=["z_tip[1] >= 0.6", "abs(root_twist) <= 3"],
                 disc=SMALL, starts=2, method="simultaneous")
    assert res.stats.method == "reduced" and sim.objective == pytest.approx(res.objective, rel=1e-9)
    assert res.equilibria[1].z_tip >= 0.6 - 1e-8
    assert all(abs(e.root_twist) <= 3 + 1e-8 for e in res.equilibria)


def test_fibre_budget_constraint_on_design_variables():
    """Least deflection (objective x_tip) wants all the fibre it can get; the budget
    1/lam - 1 <= 1 (Eq. 33: fibre rigidity at most the matrix's) binds at lam = 0.5."""
    res = design(BASE, BOX, objective="x_tip", constraints=["1/lam - 1 <= 1"], disc=SMALL, starts=2)
    assert res.design["lam"] == pytest.approx(0.5, rel=1e-8)
    row = res.constraints.iloc[0]
    assert row.active and row.multiplier < 0      # more budget, less deflection


def test_infeasible_design_fails_clearly():
    with pytest.raises(rodnlp.SolveError, match="Infeasible_Problem_Detected.*'z_tip >= 0.99'"):
        design(BASE.replace(cauchy=100.0), BOX, constraints=["z_tip >= 0.99"], disc=SMALL, starts=1)


@pytest.mark.parametrize("kw, msg", [
    (dict(vary={"stiffness": (0, 1)}), "unknown design variable 'stiffness'"),
    (dict(vary={"lam": (0.5, 0.2)}), "lower < upper"),
    (dict(vary={"lam": (0.0, 1.0)}), "`lam` must lie in"),
    (dict(vary=BOX, constraints=["z_tip > 0.5"]), "must contain '<=' or '>='"),
    (dict(vary=BOX, constraints=["height >= 0.5"]), "unknown name 'height'"),
    (dict(vary=BOX, constraints=["z_tip >= big"]), "must be a number"),
    (dict(vary=BOX, objective="drag"), "needs a `specimen`"),
    (dict(vary=BOX, objective="least R"), "`objective` must be"),
    (dict(vary=BOX, operating_points=[{"speed": 3}]), "unknown field"),
    (dict(vary=BOX, starts=0), "`starts`"),
    (dict(vary=BOX, method="fast"), "`method` must be one of"),
    (dict(vary=BOX, method="reduced", constraints=["stable"]), "cannot take a stability"),
])
def test_bad_design_input(kw, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        design(BASE, **kw)


def test_stability_constraint_on_the_psi0_free_design():
    """R3 at 30 m/s, fibre orientation free, eta fixed at R3's 1.2, z_tip >= 0.85: the least-drag
    design turns the stiff direction into the flow (psi0 = 90) and sits on the symmetric state
    past its pitchfork (unstable, a StabilityWarning).  With 'stable' the tracked lowest mode's
    omega^2 becomes a constraint: the optimum leaves psi0 = 90 (measured 86.41 deg, lam 0.1521)
    and pays drag for it (measured +4.1 %); its equilibrium is verified stable.  A margin
    omega_1 >= 2 moves it further (psi0 85.50, lam 0.1367), checked by an eigenvalue solve."""
    r3 = rodnlp.specimen("R3")
    box = {"lam": (0.02, 1.0), "psi0": (0.0, 90.0)}
    sc = r3.scene(U=30.0, psi0=45.0)
    with pytest.warns(rodnlp.StabilityWarning, match="unstable"):
        free = design(sc, box, specimen=r3, objective="drag", constraints=["z_tip >= 0.85"],
                      disc=SMALL, starts=2)
    assert free.design["psi0"] == pytest.approx(90.0, abs=1e-3)
    assert not free.equilibria[0].stable and free.equilibria[0].stability.kind == "divergence"
    # one start (the scene's own lam and psi0): 3.4 s of CPU against 7.4 s for two, and measured
    # the same optimum (lam 0.152085, psi0 86.4121, drag 1.329372 N) as the best of two
    safe = design(sc, box, specimen=r3, objective="drag", constraints=["z_tip >= 0.85", "stable"],
                  disc=SMALL, starts=1)
    eq = safe.equilibria[0]
    assert eq.stable and rodnlp.stability(eq, specimen=r3).stable
    assert safe.design["psi0"] < 89.0 and safe.objective > free.objective * 1.01
    assert eq.z_tip >= 0.85 - 1e-8
    row = safe.constraints.set_index("constraint").loc["stable"]
    assert row.active and row.value == pytest.approx(0.01, rel=1e-4) and row.multiplier > 0   # binds
    # a margin: the lowest undamped frequency at least 2 (sqrt((EI)_y/(mu L^4)) units).  The
    # design exists (lam 0.1367, psi0 85.50): its tracked mode is the lowest (retracking checked),
    # and it costs more than 'stable'.  Started near psi0 = 85: with casadi 3.8.2 / numpy 2.4 here
    # IPOPT from psi0 = 45 (three starts) or from the 'stable' optimum ends "infeasible", and which
    # starts succeed depends on what ran before in the process (issue 20's note); from psi0 = 85
    # it succeeded in every order tried -- until numpy 2.4.6 / scipy 1.17.1, where IPOPT ends
    # "infeasible" from exactly 85 (84 and 86 converge): the design now retries such a start
    # nudged 2 % towards the box's centre (simultaneous.NUDGE), which converges.
    margin = design(r3.scene(U=30.0, psi0=85.0), box, specimen=r3, objective="drag",
                    constraints=["z_tip >= 0.85", "omega_1 >= 2"], disc=SMALL, starts=1)
    row = margin.constraints.set_index("constraint").loc["omega_1 >= 2"]
    assert row.active and row.value == pytest.approx(2.0, rel=1e-6)
    assert margin.objective > safe.objective and margin.equilibria[0].stable
    d = r3.dynamics()
    undamped = rodnlp.modes(margin.equilibria[0], dynamics=rodnlp.Dynamics(d.j_x, d.j_y, d.j_z))
    assert undamped.table["omega"].min() == pytest.approx(2.0, rel=1e-6)


@pytest.mark.parametrize("case", [
    dict(vary=BOX, constraints=["z_tip >= 0.7"]),
    dict(vary={"eta": (0.2, 20.0), "root_stiffness": (0.5, 50.0)}, constraints=["z_tip >= 0.6"],
         operating_points=[{"cauchy": 50.0}]),
])
def test_reduced_and_simultaneous_designs_agree(case):
    """The two methods solve the same discrete problem: the same optimum (objective to 1e-9;
    designs to 1e-6 relative, IPOPT's tol 1e-10 on the scaled axis leaves ~1e-7 at an
    active bound), the same active set and multipliers (the reduced ones from the KKT
    conditions on the active set; 1e-5 relative)."""
    a = design(BASE, disc=SMALL, starts=1, method="simultaneous", **case)
    b = design(BASE, disc=SMALL, starts=1, method="reduced", **case)
    assert a.stats.method == "simultaneous" and b.stats.method == "reduced"
    assert b.objective == pytest.approx(a.objective, rel=1e-9)
    for k, v in a.design.items():
        assert b.design[k] == pytest.approx(v, rel=1e-6), k
    act_a, act_b = a.constraints[a.constraints.active], b.constraints[b.constraints.active]
    assert list(act_a.constraint) == list(act_b.constraint) and len(act_a) >= 1
    assert np.allclose(act_b.multiplier, act_a.multiplier, rtol=1e-5, atol=1e-9)
    ba, bb = a.bounds.set_index(["variable", "side"]), b.bounds.set_index(["variable", "side"])
    for key in ba.index[ba.active]:
        assert bb.loc[key, "active"]
        assert bb.loc[key, "multiplier"] == pytest.approx(ba.loc[key, "multiplier"], rel=1e-4, abs=1e-9)


def test_a_failed_start_keeps_its_advice():
    """When no start can even be solved forward (here: Newton allowed one iteration), the error
    says so and carries each start's own advice (what failed and what to try), not a bare
    'infeasible'."""
    tight = rodnlp.Options(newton=rodnlp.NewtonOptions(max_iter=1), ipopt=rodnlp.IpoptOptions(max_iter=1))
    with pytest.raises(rodnlp.SolveError, match=r"could even be solved forward \(.*did not converge.*Try") as e:
        design(rodnlp.Scene(cauchy=30.0, psi0=45.0, **R3), {"lam": (0.1, 1.0)}, disc=SMALL, starts=2,
               options=tight)
    assert "max_iteration_reached" in str(e.value)
