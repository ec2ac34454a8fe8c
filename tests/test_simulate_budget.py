"""simulate's step budget: a default run is given the steps its motion needs (so it reaches its
t_end), refused before it starts where that is over the limit, and a run stopped by its step
limit keeps what it computed."""

import pytest

import rodnlp
from rodnlp.analysis.dynamics import steps_needed


@pytest.fixture(scope="module")
def eq():
    return rodnlp.solve(rodnlp.Scene(cauchy=20.0, lam=0.21, eta=1.2, weight=3.716, psi0=30.0))


def test_the_estimate_is_the_steps_taken(eq):
    """steps_needed from the excited mode's frequency against the steps an adaptive run takes
    (mode 1, omega = 7.1 rad/T): within the default budget's margin of 1.5 either way
    (rodnlp.analysis.dynamics.STEP_FACTOR names the three measurements it was set from)."""
    sim = rodnlp.simulate(eq, 1.0, mode=1)
    omega = max(abs(sim.sigma.imag), abs(sim.sigma))
    taken, need = len(sim.table) - 1, steps_needed(omega, 1.0, 1e-5)
    assert sim.table.t.iloc[-1] == pytest.approx(1.0) and not sim.stopped
    assert 1 / 1.5 < taken / need < 1.5, (taken, need)


def test_too_long_a_run_is_refused_before_it_starts(eq):
    with pytest.raises(rodnlp.InputError, match="needs about .* steps .* over the limit of 200000"):
        rodnlp.simulate(eq, 1e5)


def test_a_run_stopped_by_its_limit_keeps_what_it_computed(eq):
    with pytest.raises(rodnlp.SolveError, match="40 steps reached") as e:
        rodnlp.simulate(eq, 3.0, max_steps=40)
    part = e.value.partial
    assert isinstance(part, rodnlp.Simulation) and part.stopped and len(part.table) == 41
    assert 0 < part.table.t.iloc[-1] < 3.0 and part.table.t.is_monotonic_increasing
