"""Every kind of argument is checked by one checker (rodnlp/checks.py) in every public function:
the inputs a careless user gives that used to be accepted silently, to reach a traceback, or to
be refused wrongly -- each with the argument the error names."""

import math
import os
import warnings

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.analysis.design import design
from rodnlp.checks import input_text

SC = rodnlp.Scene(cauchy=30.0, lam=0.2, eta=1.2, psi0=45.0)
GRADED = SC.replace(lam=rodnlp.Segments([0.5], [0.2, 0.3]))
TWO = [{"cauchy": 10.0}, {"cauchy": 20.0}]


@pytest.fixture(scope="module")
def r3_eq():
    return rodnlp.solve(rodnlp.specimen("R3").scene(U=20.0, psi0=45.0))


@pytest.mark.parametrize("call, arg, msg", [
    (lambda: rodnlp.Scene(cauchy=np.complex128(5 + 3j)), "cauchy", "got the complex number"),
    (lambda: rodnlp.Scene(lam=np.bool_(True)), "lam", "got the boolean"),
    (lambda: rodnlp.Scene(root_stiffness=10 ** 400), "root_stiffness", r"too large .* got 1000000.*\.\.\.\.$"),
    (lambda: rodnlp.Segments([0.5], ["0.2", "1"]), "values", r"`values\[0\]` must be a real number, got the string"),
    (lambda: rodnlp.Segments([0.5], [True, 1.0]), "values", "got the boolean True"),
    (lambda: rodnlp.Scene().with_value("foo", 1.0), "foo", "not a field of a Scene"),
    (lambda: rodnlp.Scene().replace(cauchi=1.0), "cauchi", "not a field of a Scene"),
    (lambda: rodnlp.solve(SC, error_estimate="no"), "error_estimate", "must be True or False, got 'no'"),
    (lambda: rodnlp.sweep(SC, cauchy=[1, 2], stability="yes"), "stability", "True or False"),
    (lambda: rodnlp.solve(SC, disc=rodnlp.Discretisation(breaks=(0.3,))), "disc", "not the rod's breaks"),
    (lambda: rodnlp.arclength(SC, "cauchy", 0.1, 10, max_steps=0), "max_steps", "whole number in"),
    (lambda: rodnlp.arclength(SC, "cauchy", 0.1, 10, max_steps=-5), "max_steps", "whole number in"),
    (lambda: rodnlp.arclength(SC, "cauchy", 0.1, 10, ds=math.nan), "ds", "got NaN"),
    (lambda: rodnlp.arclength(SC, "cauchy", 0.1, 10, ds_max=0), "ds_max", r"must lie in \(0, 10\]"),
    (lambda: rodnlp.arclength(SC, "cauchy", 0.1, -5), "stop", "`stop`: `cauchy` must lie in"),
    (lambda: rodnlp.arclength(SC, "height", 0.1, 10), "param", "must be one of"),
    (lambda: rodnlp.bifurcation_diagram(SC, points=2.5), "points", "whole number in"),
    (lambda: rodnlp.branch_points("x", [1, 2]), "scene", "must be a rodnlp.Scene, got str"),
    (lambda: rodnlp.critical_map([0.1], [1.0], cauchy_max=0), "cauchy_max", "search starts at C_Y = 0.1"),
    (lambda: rodnlp.critical_map([0.1], [1.0], cauchy_max=-5), "cauchy_max", "got -5"),
    (lambda: rodnlp.critical_map(np.linspace(0.1, 1, 101), np.linspace(1, 2, 100)), "lams", "at most 10000"),
    (lambda: design(SC, {"lam[0]": (0.05, 1.0)}), "vary", "a uniform rod: vary 'lam'"),
    (lambda: design(GRADED, {"lam[x]": (0.05, 1.0)}), "vary", "is not a design variable"),
    (lambda: design(GRADED, {"lam[5]": (0.05, 1.0)}), "vary", "names segment 5 of lam, but the rod has 2"),
    (lambda: design(SC, {"lam": (0.05, 1.0)}, operating_points=TWO, weights="11"), "weights", "got '11'"),
    (lambda: design(SC, {"lam": (0.05, 1.0)}, operating_points=[{"cauchy": 10.0, "lam": 0.3}]),
     "operating_points", "which `vary` makes a design variable"),
])
def test_a_bad_argument_is_named(call, arg, msg):
    with pytest.raises(rodnlp.InputError, match=msg) as e:
        call()
    assert e.value.argument == arg


def test_the_specimen_must_be_the_rod_that_was_solved(r3_eq):
    """An R3 equilibrium with R1's units would give R1's Hz and R1's chain rule, silently."""
    r1, r3 = rodnlp.specimen("R1"), rodnlp.specimen("R3")
    for call in (lambda: rodnlp.sensitivities(r3_eq, r1), lambda: rodnlp.modes(r3_eq, specimen=r1)):
        with pytest.raises(rodnlp.InputError, match="R1 is not the rod that was solved") as e:
            call()
        assert e.value.argument == "specimen"
    assert rodnlp.modes(r3_eq, n=2, specimen=r3).table.frequency_hz.iloc[0] > 0
    # a design's equilibrium (lam changed, the same rod otherwise) keeps the specimen's units
    eq = rodnlp.solve(r3_eq.scene.replace(lam=0.15))
    assert rodnlp.modes(eq, n=1, specimen=r3).table.frequency_hz.iloc[0] > 0
    with pytest.raises(rodnlp.InputError, match="its lam is 0.21"):
        rodnlp.sensitivities(eq, r3)


def test_values_that_were_refused_wrongly_now_work(r3_eq, tmp_path):
    """np.float32 tolerances, degree 9 with its error estimate, g = 0, a byte-order mark."""
    ref = rodnlp.solve(SC)
    assert rodnlp.solve(SC, tol=np.float32(1e-8)).R == pytest.approx(ref.R, abs=1e-9)
    d9 = rodnlp.solve(SC, disc=rodnlp.Discretisation(9, 12))
    assert abs(d9.R - ref.R) < 1e-9 and d9.error["R"] < 1e-9       # estimated on twice the intervals
    sp = rodnlp.Specimen.from_dict({**rodnlp.specimen("R3").to_dict(), "g": 0.0})
    assert sp.weight == 0.0
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf[study]\nname = 'x'\n")
    assert input_text(str(bom), "study", "file").startswith("[study]")


def test_nothing_is_extrapolated_or_read_forever(r3_eq):
    one = r3_eq.profile(0.5)
    assert len(one) == 1 and one.s.iloc[0] == 0.5
    pd.testing.assert_frame_equal(one, r3_eq.profile([0.5]))
    assert len(r3_eq.profile(5)) == 5
    m = rodnlp.modes(r3_eq, n=1)
    with pytest.raises(rodnlp.InputError, match="nothing is extrapolated"):
        m.mode_shape(1, [0.5, 1.5])
    assert len(m.mode_shape(1, 0.5)) == 1
    for bad in (0.5, 0, 2):
        with pytest.raises(rodnlp.InputError, match="`mode` must be a mode number in"):
            m.mode_shape(bad)
    if os.path.exists("/dev/zero"):
        with pytest.raises(rodnlp.InputError, match="larger than 64 MiB .or endless"):
            input_text("/dev/zero", "study", "file")


def test_sweeps_from_and_down_to_zero_load():
    """C_Y = 0 is the unloaded straight rod (a ZeroDivisionError before)."""
    up = rodnlp.sweep(SC, cauchy=[0.0, 5.0, 10.0])
    down = rodnlp.sweep(SC, cauchy=[10.0, 5.0, 0.0])
    assert up.R.iloc[0] == pytest.approx(1.0, abs=2e-16) and abs(up.x_tip.iloc[0]) < 1e-12 and up.z_tip.iloc[0] == pytest.approx(1.0)
    assert abs(down.x_tip.iloc[-1]) < 1e-12 and up.stable.all() and down.stable.all()
    np.testing.assert_allclose(up.R.iloc[1:].to_numpy(), down.R.iloc[:2].to_numpy()[::-1], rtol=0, atol=1e-10)
    r3 = rodnlp.sweep(rodnlp.specimen("R3"), speed=[0.0, 30.0], psi0=45.0)
    assert r3.drag_N.iloc[0] == 0.0 and r3.drag_N.iloc[1] > 0


def test_weights_are_scaled_before_they_are_summed():
    """[1e308, 1e308] overflowed to inf and gave objective 0 and 'success'.  (8 intervals, not
    24: the weights' scaling is what is checked, not the mesh; 1 s of CPU against 1.9 s.)"""
    small = rodnlp.Discretisation(5, 8, 3.0)
    a = design(SC, {"lam": (0.05, 1.0)}, operating_points=TWO, weights=[1e308, 1e308],
               constraints=["z_tip >= 0.5"], disc=small)
    b = design(SC, {"lam": (0.05, 1.0)}, operating_points=TWO, constraints=["z_tip >= 0.5"], disc=small)
    assert a.objective == pytest.approx(b.objective, rel=1e-10) and a.objective > 0.1


def test_an_unreached_arclength_stop_is_said():
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        br = rodnlp.arclength(SC, "cauchy", 0.1, 1e6, max_steps=3, stability=False)
    assert br.table.cauchy.iloc[-1] < 1e6
    assert any(issubclass(w.category, rodnlp.ContinuationWarning) and "short of stop = 1e+06" in str(w.message)
               for w in got)


def test_measured_data_off_a_log_axis_fail_before_work(tmp_path):
    from rodnlp.paper.reproduce import read_data
    p = tmp_path / "m.csv"
    for row, msg in (("9,R,R3,45,0,0.5,", "`x` .* must be > 0"), ("9,R,R3,45,10,-0.5,", "logarithmic axis")):
        p.write_text("figure,quantity,specimen,psi0,x,value,uncertainty\n" + row + "\n")
        with pytest.raises(rodnlp.InputError, match=msg):
            read_data(str(p))


def test_design_expressions_fail_with_their_file_line_or_their_name(tmp_path):
    from rodnlp.io.design_file import load_design_config
    head = "[scene]\ncauchy = 30.0\npsi0 = 45.0\n[vary]\nlam = [0.05, 1.0]\n"
    for cons, msg in (("['z_tip >= 0.3', 'foo >= 1']", "line 7: `design.constraints`: .*unknown name 'foo'"),
                      ("['0/0 >= 1']", "line 7: .* divides by zero"), ("['2 >= 1']", "is a constant")):
        p = tmp_path / "d.toml"
        p.write_text(head + f"[design]\nconstraints = {cons}\n")
        with pytest.raises(rodnlp.InputError, match=msg):
            load_design_config(str(p))
    p.write_text(head + "".join(f"[[operating_points]]\ncauchy = {1 + i / 100}\n" for i in range(101)))
    with pytest.raises(rodnlp.InputError, match=r"line 206: 101 \[\[operating_points\]\]; a design has at most 100"):
        load_design_config(str(p))


def test_a_constraint_that_is_not_finite_is_named_not_called_infeasible():
    sc = rodnlp.Scene(cauchy=30.0, psi0=45.0)
    small = rodnlp.Discretisation(5, 8, 3.0)                 # the messages do not depend on the mesh
    with pytest.raises(rodnlp.SolveError, match=r"constraint 'exp\(1000\*lam\) <= 1e300' evaluates to NaN or inf"):
        design(sc, {"lam": (0.1, 1.0)}, constraints=["exp(1000*lam) <= 1e300"], method="reduced", disc=small)
    with pytest.raises(rodnlp.SolveError, match="Invalid_Number_Detected: .* evaluated to NaN or infinity"):
        design(sc, {"lam": (0.1, 1.0)}, constraints=["1/(lam - lam) >= 1"], method="simultaneous", disc=small)


def test_a_one_interval_mesh_has_a_stability_verdict_and_says_how_many_modes_it_has():
    """ARPACK needs k + 1 < ncv <= n: 200 modes asked of a 1-interval mesh raised a ValueError."""
    eq = rodnlp.solve(SC, disc=rodnlp.Discretisation(5, 1), error_estimate=False)
    ref = rodnlp.modes(rodnlp.solve(SC), n=1).table.omega.iloc[0]
    with pytest.warns(rodnlp.AccuracyWarning, match="modes returned of the 200 asked for"):
        m = rodnlp.modes(eq, n=200)
    assert 6 <= len(m.table) < 200 and eq.stable
    assert m.table.omega.iloc[0] == pytest.approx(ref, rel=2e-3)      # the lowest mode, even so coarse
