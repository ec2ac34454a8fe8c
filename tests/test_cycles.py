"""Limit cycles by Fourier collocation in time (rodnlp.flutter): against the Hopf point's normal
form (amplitude^2 linear in C_Y - C_H, period -> 2 pi / omega), a long time integration that
settled on the cycle, spectral convergence in the harmonics, the Floquet exponents' trivial
one, and bad input.

R3 at psi0 = 0 with its own dynamics: supercritical flutter at C_Y = 470.316 (the onset the
stability issue's three independent codes confirmed)."""

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.analysis import cycles as C
from rodnlp.analysis.spacetime import floquet, solve_cycle

HERE = os.path.dirname(__file__)
SETTLED = os.path.join(HERE, "..", "studies", "results", "flutter", "settled_vs_cycle.csv")


SMALL = rodnlp.Discretisation(5, 8, 3.0)
"""The default mesh's degree and grading on 8 intervals instead of 24 (the compiled kernels are
the default mesh's: a kernel is one interval's), in space; the checks here are in time.  The
cycle at C_Y = 490 costs 6 s of CPU on it against 13.4 s, and measured against the default
mesh every quantity checked is far inside its tolerance: the onset 470.31609 against
470.31610 (1e-3 allowed), the amplitudes to 6e-7 relative (1e-3), mean_R to 2e-9 (3e-5), the
period to 1e-8 (1.5e-4), the largest Floquet exponent -0.0170418 either way.  At 480 the
errors in the harmonics are 4.913e-3, 4.861e-6, 4.23e-8 on it (4.913e-3, 4.864e-6, 4.16e-8 on
the default mesh) and the slowest Floquet exponents the same to 1e-5 omega (5 s against 13 s)."""


@pytest.fixture(scope="module")
def r3_cycles():
    return rodnlp.flutter(rodnlp.specimen("R3"), cauchy=(490.0, 490.0), points=1, psi0=0.0, progress=False,
                          disc=SMALL)


def test_onset_and_normal_form(r3_cycles):
    h, br = r3_cycles.hopf, r3_cycles.branch
    assert h["cauchy"] == pytest.approx(470.316, abs=1e-3)          # the located flutter onset
    assert h["kind"] == "supercritical"
    # near the onset C - C_H = k A^2 (1 + O(A^2)): the slope from A = 2e-3 and 5e-3 agrees to the
    # O(A^2) correction (measured 0.4 %); a linear law (C - C_H ~ A) would differ by 2.5x
    a, c = br.A.to_numpy()[1:3], br.cauchy.to_numpy()[1:3]
    k1, k2 = (c - h["cauchy"]) / a ** 2
    assert k1 > 0 and abs(k2 / k1 - 1) < 0.02
    # the period tends to 2 pi / omega at the onset: the first cycle's is within O(A^2) of it
    assert br.period.iloc[0] == pytest.approx(2 * np.pi / h["omega"], rel=1e-12)
    assert abs(br.period.iloc[1] / h["period"] - 1) < 5 * (a[0] / a[1]) ** 2 * abs(br.period.iloc[2] / h["period"] - 1)


def test_cycle_is_the_settled_motion(r3_cycles):
    """`studies/flutter_saturation.py --rtol 3e-6 --t-end 40` integrated the motion for 40 T
    from the equilibrium perturbed by 1e-3 L; its last 4 T are on the cycle.  The amplitudes
    differ by 5.4e-4 (the issue: 1e-3) and the period by 8.9e-5: the simulation's own time
    error, second order (1.0e-3 and 1.9e-4 at rtol 1e-5, 4.0e-3 and 7.5e-4 at 1e-4: each
    ~ rtol^(2/3)); the time-averaged R by 8e-6."""
    row = r3_cycles.table.iloc[0]
    ref = pd.read_csv(SETTLED).set_index("quantity").simulation
    assert row.amplitude_z_tip == pytest.approx(ref["z_tip peak to peak (L)"], rel=1e-3)
    assert row.amplitude_x_tip == pytest.approx(ref["x_tip peak to peak (L)"], rel=1e-3)
    assert row.mean_R == pytest.approx(ref["mean R"], rel=3e-5)
    assert row.period == pytest.approx(ref["period (T)"], rel=1.5e-4)
    assert bool(row.stable) and row.multiplier_max < 1.0
    # the mean drag of the fluttering rod is the static one to O(amplitude^2)
    assert abs(row.mean_R / row.static_R - 1) < 1e-3


def test_spectral_convergence_and_floquet():
    r3 = rodnlp.specimen("R3")
    eq = rodnlp.solve(r3.scene(cauchy=480.0, psi0=0.0), check_stability=False, disc=SMALL)
    fam = C._Family(eq, r3.dynamics(), 6)
    fam.adaptive = False
    pts = C._continue(fam, 470.316, 480.0, 480.0, C.Progress(1, False, ""))
    W6, om = C._at(fam, pts, 480.0)[0]
    # the family's preconditioner, reused from a neighbour, gives the cycle a fresh one gives
    # to 1e-9 of the largest entry (both end at the Newton tolerance 1e-10 on the residual,
    # relative to it; measured 2.5e-10)
    assert fam._pre is not None
    (A, Wg, omg), i = next((C._quadratic_guess(pts, i, 480.0), i) for i in range(1, len(pts) - 1)
                           if min(pts[i][3], pts[i + 1][3]) <= 480.0 <= max(pts[i][3], pts[i + 1][3]))
    Wf, omf, _, rep = solve_cycle(fam.stm, Wg, omg, 480.0, fam.p0, fam.j)
    assert rep.iterations >= 1 and np.max(np.abs(Wf - W6)) < 1e-9 * (1 + np.max(np.abs(W6)))
    assert abs(omf / om - 1) < 1e-10
    amp = {6: fam.outputs(W6, om, 480.0, False)["amplitude_z_tip"]}
    for H in (2, 3, 4):                 # the same cycle on coarser meshes in time
        fam.set_harmonics(H)
        W, om_h, _, _ = fam.solve(C.resample(W6, 2 * H + 1), om, 480.0)
        amp[H] = fam.outputs(W, om_h, 480.0, False)["amplitude_z_tip"]
    e = {H: abs(amp[H] / amp[6] - 1) for H in (2, 3, 4)}
    # spectral: each added harmonic gains more than a factor 10 (measured 2e-4, 4e-6, 8e-8)
    assert e[3] < e[2] / 10 and e[4] < e[3] / 10 and e[4] < 1e-6
    # the error estimate in time (the two highest harmonics against the first) bounds the error
    # (measured at H = 4: 2.0e-4 against 8e-8; with a slowly decaying spectrum, psi0 = 75, it is
    # within a factor 3-10 of it)
    assert e[4] < fam.time_error(W) < 1e-3
    # Hill's method: the phase's exponent is 0 (a cycle of the collocated system), the others decay
    fam.set_harmonics(6)
    fs = fam.floquet_system()
    p, par = fs.params(fam.p0, 480.0)
    sig = floquet(fs, fs.linearise(C.resample(W6, fs.M), om, p, par), n=4)
    sig = sig[np.argsort(np.abs(sig))]
    assert abs(sig[0]) < 1e-6 * om
    assert np.all(sig[1:].real < 0)


@pytest.mark.parametrize("kw, msg", [
    (dict(cauchy=5.0), "range"),
    (dict(cauchy=(500, 400)), "cauchy"),
    (dict(cauchy=(1, 2), speed=(1, 2)), "exactly one"),
    (dict(cauchy=(480, 490), points=0), "points"),
    (dict(cauchy=(480, 490), harmonics=1), "harmonics"),
    (dict(cauchy=(480, 490), stability="yes"), "stability"),
])
def test_bad_input(kw, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        rodnlp.flutter(rodnlp.specimen("R3"), psi0=0.0, **kw)


def test_no_onset_is_said():
    with pytest.raises(rodnlp.SolveError, match="no flutter onset"):
        rodnlp.flutter(rodnlp.Scene(cauchy=1.0, lam=0.5, eta=1.0, psi0=0.0), cauchy=(5.0, 20.0), points=2)


def test_the_onset_of_the_range_is_taken():
    """R3 at psi0 = 90 (own dynamics: flutter 126.83, restabilised 526.19, flutter 907.38): the
    cycles at 910-1000 come from the last onset, not the first (they did: a family continued
    from 126.8 for minutes); a range inside the stable window has none, and says why."""
    from rodnlp.results import SpecialPoint
    sc = rodnlp.Scene(psi0=90.0)
    sp = [SpecialPoint("branch point", "cauchy", 32.557, 32.557, 32.557)] + [
        SpecialPoint(k, "cauchy", v, v, v) for k, v in
        (("flutter", 126.829), ("restabilised", 526.192), ("flutter", 907.383))]
    assert C._pick_onset(sp, 910.0, 1000.0, sc) == 907.383
    assert C._pick_onset(sp, 130.0, 500.0, sc) == 126.829
    assert C._pick_onset(sp, 600.0, 1000.0, sc) == 907.383
    assert C._pick_onset(sp, 100.0, 200.0, sc) == 126.829
    with pytest.raises(rodnlp.SolveError, match="no flutter onset .* 600 to C_Y = 800"):
        C._pick_onset(sp, 600.0, 800.0, sc)
    with pytest.raises(rodnlp.SolveError, match="by divergence, which is not flutter"):
        C._pick_onset([SpecialPoint("divergence", "cauchy", 50.0, 50.0, 50.0)], 60.0, 80.0, sc)


@pytest.mark.slow
def test_cli(tmp_path):
    out = tmp_path / "f"
    p = subprocess.run([sys.executable, "-m", "rodnlp.cli", "flutter", "--specimen", "R3", "--psi0", "0", "--cauchy",
                        "490", "490", "--points", "1", "--no-floquet", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "supercritical flutter onset at C_Y = 470.31" in p.stdout
    tab = pd.read_csv(out / "cycles.csv")
    for c in ("cauchy", "U", "period", "amplitude_x_tip", "amplitude_y_tip", "mean_R", "rms_R", "stable", "kind"):
        assert c in tab
    assert list(tab.cauchy) == [490.0]
    assert (out / "bifurcation.png").stat().st_size > 10_000 and (out / "drag.png").stat().st_size > 10_000
    bad = subprocess.run([sys.executable, "-m", "rodnlp.cli", "flutter", "--specimen", "R3", "--cauchy", "485",
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--cauchy" in bad.stderr and "Traceback" not in bad.stderr


def test_fold_of_cycles_located():
    """A family whose C_Y turns back (C = 500 - 4e4 (A - 0.05)^2, a fold at A = 0.05, C = 500):
    the parabola through the three points around the turn finds it exactly."""
    A = np.linspace(0.02, 0.09, 8)
    pts = [(a, None, 1.0, 500.0 - 4e4 * (a - 0.05) ** 2) for a in A]
    (f,) = C._folds(pts)
    assert f["A"] == pytest.approx(0.05, rel=1e-12) and f["cauchy"] == pytest.approx(500.0, rel=1e-12)
    assert C._folds(pts[:3]) == []
