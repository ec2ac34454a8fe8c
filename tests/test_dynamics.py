"""The rod's motion in time (rodnlp.simulate): the nonlinear dynamic rod integrated from an
equilibrium perturbed along one of its modes.

Checks: near the equilibrium the simulated growth rate and frequency are the eigenvalue's
(R3's own dynamics at psi0 = 0, below and above the flutter onset 470.3); without drag and
damping the energy is kept to the scheme's order (second) and the frame stays orthonormal;
the command writes the time series and its figure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.analysis.dynamics import fit_mode
from rodnlp.cli import main

R3 = rodnlp.specimen("R3")


@pytest.mark.parametrize("cauchy, grows", [(450.0, False), (490.0, True)])
def test_growth_rate_and_frequency_are_the_eigenvalues(cauchy, grows):
    """Perturbed by 1e-4 L along the flutter pair (omega ~ 25, the in-plane pair that merges
    at 470.3), the tip's motion fitted to Re(c exp(sigma t)) over 2.3 periods: growth rate and
    frequency within 1 % of the eigenvalue's (measured: 0.4 % and 0.06 %; rtol 1e-4).  On 8
    intervals instead of the default 24 (2.3 s of CPU for both against 5-6 s), the equilibrium,
    its modes and the motion alike, as the check is of the motion against its own
    linearisation: measured, sigma is the default mesh's to 7e-7 and the fit as close to it
    (0.21 % and 0.48 % in the growth rate, 2.5e-5 and 9.5e-5 in the frequency)."""
    eq = rodnlp.solve(R3.scene(cauchy=cauchy, psi0=0.0), check_stability=False,
                      disc=rodnlp.Discretisation(5, 8, 3.0))
    m = rodnlp.modes(eq)
    k = int(m.table.iloc[np.argmin(np.abs(m.table.omega - 24.5))]["mode"])
    sim = rodnlp.simulate(eq, 0.6, perturbation=1e-4, mode=k)
    sig = sim.sigma
    assert (sig.real > 0) == grows and abs(sig.imag - 25) < 1.0
    fit = fit_mode(sim.table.t.to_numpy(), sim.table.x_tip.to_numpy(), sig)
    assert abs(fit.real - sig.real) <= 0.01 * abs(sig.real)
    assert abs(fit.imag - sig.imag) <= 0.01 * abs(sig.imag)
    tab = sim.table
    assert tab.orthonormality.max() < 1e-12 and {"t_s", "drag_N", "x_tip_mm"} <= set(tab)
    assert tab.t_s.iloc[-1] == pytest.approx(0.6 * R3.time_unit)


def test_energy_is_kept_to_the_schemes_order_without_drag():
    """C_Y = 0, undamped, a large (nonlinear) motion along the first mode of an anisotropic
    twisted rod: the energy's drift over one period falls by about 2^2 or more when the fixed
    step is halved (second order), and is small."""
    eq = rodnlp.solve(rodnlp.Scene(cauchy=0.0, lam=0.5, eta=1.0, weight=1.0, psi0=30.0), check_stability=False)
    drift = []
    for n in (40, 80):
        sim = rodnlp.simulate(eq, 1.8, perturbation=0.05, mode=1, dynamics=rodnlp.Dynamics(mass_number=0),
                              dt=1.8 / n, adaptive=False)
        e = sim.table.energy.to_numpy()
        drift.append(np.max(np.abs(e - e[0])) / abs(e[0] - _static_energy(eq)))
        assert sim.table.orthonormality.max() < 1e-12
    assert drift[1] < 1e-3 and drift[0] / drift[1] > 3.5, drift


def _static_energy(eq):
    """The energy of the equilibrium itself (elastic + weight, at rest)."""
    sim = rodnlp.simulate(eq, 1e-3, perturbation=1e-9, mode=1, dynamics=rodnlp.Dynamics(mass_number=0),
                          dt=1e-3, adaptive=False)
    return float(sim.table.energy.iloc[0])


def test_bad_input_is_refused():
    eq = rodnlp.solve(rodnlp.Scene(cauchy=1.0), check_stability=False)
    for kw, arg in ((dict(t_end=-1.0), "t_end"), (dict(t_end=1.0, perturbation=2.0), "perturbation"),
                    (dict(t_end=1.0, mode=99), "mode"), (dict(t_end=1.0, rho=1.0), "rho"),
                    (dict(t_end=1.0, cauchy=-2.0), "cauchy"), (dict(t_end=1.0, cauchy=float("nan")), "cauchy"),
                    (dict(t_end=1.0, monitor=3), "monitor")):
        with pytest.raises(rodnlp.InputError, match=arg):
            rodnlp.simulate(eq, **kw)
    with pytest.raises(rodnlp.InputError, match="eq"):
        rodnlp.simulate("x", 1.0)


@pytest.mark.slow
def test_simulate_command_writes_the_series_and_its_figure(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--lam", "0.5", "--psi0", "30", "--cauchy", "30", "--mass-number", "0.03",
                 "--t-end", "0.5", "--out", str(out), "--no-progress"]) == 0
    tab = pd.read_csv(out / "simulation.csv")
    assert {"t", "x_tip", "y_tip", "z_tip", "R", "energy", "dt"} <= set(tab) and tab.t.iloc[-1] == pytest.approx(0.5)
    assert (out / "simulation.csv.meta.json").exists() and (out / "simulation.png").stat().st_size > 20_000
    assert "frame orthonormal to" in capsys.readouterr().out


@pytest.mark.parametrize("scene", [
    rodnlp.Scene(cauchy=20.0, lam=rodnlp.Segments([0.4], [0.21, 0.6]), eta=rodnlp.Segments([0.4], [1.2, 3.0]),
                 weight=3.716, psi0=45.0),
    rodnlp.Scene(cauchy=20.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0, root_stiffness=5.0),
], ids=["graded", "spring root"])
def test_every_kind_of_rod_moves(scene):
    """A graded rod and a spring root: the motion starts at the asked excursion (the largest
    stage displacement, so the tip's is at most that) and keeps its frame."""
    eq = rodnlp.solve(scene, check_stability=False)
    sim = rodnlp.simulate(eq, 0.2, perturbation=1e-4, rtol=1e-4)
    first = sim.table.iloc[0]
    tip0 = max(abs(first.x_tip - eq.x_tip), abs(first.y_tip - eq.y_tip), abs(first.z_tip - eq.z_tip))
    assert 1e-5 < tip0 <= 1e-4 * (1 + 1e-3)          # the start put on the constraints moves it by O(delta^2)
    assert sim.table.orthonormality.max() < 1e-12 and sim.table.t.iloc[-1] == pytest.approx(0.2)
