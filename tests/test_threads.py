"""Built solvers are owned by their problem and kept per thread: the same call gives the same
answer and the same iteration counts whatever ran before, caches can be cleared, and several
threads may solve different scenes at once with the answers of a serial run."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import rodnlp
from rodnlp.numerics.cache import cache_info

from conftest import R3

SCENES = [rodnlp.Scene(cauchy=30.0, psi0=45.0, **R3), rodnlp.Scene(cauchy=60.0, psi0=90.0, **R3),
          rodnlp.Scene(cauchy=5.0, lam=0.5, eta=3.0, psi0=30.0, root_stiffness=2.0),
          rodnlp.Scene(cauchy=100.0, lam=0.3, eta=0.8, weight=1.0, psi0=75.0)]


def _run(sc: rodnlp.Scene):
    eq = rodnlp.solve(sc)
    df = rodnlp.sweep(sc, cauchy=np.geomspace(0.5, sc.cauchy, 6), stability=False)
    return (dict(eq.values), dict(eq.error), eq.stats.iterations, eq.stable,
            df[["R", "y_tip", "iterations"]].to_numpy().tolist())


@pytest.fixture(scope="module")
def serial():
    """Each scene's results, one after the other in this process (SCENES[0] first): shared by
    the two tests below, which computed the same serial runs each."""
    return [_run(sc) for sc in SCENES]


def test_same_call_same_answer_whatever_ran_before(serial):
    """A solve's values, error estimate and iteration counts do not depend on what was solved
    before it (no factorisation is kept between calls), nor on a cleared cache."""
    first = serial[0]                                  # solved before the other three scenes
    assert _run(SCENES[0]) == first                    # and after them
    rodnlp.clear_caches()
    assert all(n == 0 for n, _ in cache_info().values())
    assert _run(SCENES[0]) == first
    assert cache_info()["problems"][0] >= 2          # the d and d + 1 problems were rebuilt


def test_four_threads_give_the_serial_answers(serial):
    """Four threads solving different scenes at once (each builds its own solvers) return
    exactly the serial results, iteration counts included."""
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(_run, SCENES))
    assert threaded == serial


def test_equilibria_pickle_without_their_solvers():
    """An Equilibrium pickles without its built CasADi functions (a few kB, not MB) and
    rebuilds its problem when unpickled: its profile is the same."""
    import pickle
    eq = rodnlp.solve(SCENES[0])
    data = pickle.dumps(eq)
    assert len(data) < 100_000
    back = pickle.loads(data)
    assert back.values == eq.values and back.stats == eq.stats and back.stability == eq.stability
    assert np.array_equal(back.profile(11).to_numpy(), eq.profile(11).to_numpy())


def test_options_are_checked_and_reach_the_solver():
    """Options are frozen and checked by field; a Newton limit of 1 iteration makes a cold
    solve fail with the solver's status named, and the error carries the last iterate."""
    with pytest.raises(rodnlp.InputError, match=r"NewtonOptions.max_iter"):
        rodnlp.NewtonOptions(max_iter=0)
    with pytest.raises(rodnlp.InputError, match="`options` must be a rodnlp.Options"):
        rodnlp.solve(SCENES[0], options=rodnlp.NewtonOptions())
    tight = rodnlp.Options(newton=rodnlp.NewtonOptions(max_iter=1))
    with pytest.raises(rodnlp.SolveError, match="max_iteration_reached") as e:
        rodnlp.solve(SCENES[0].replace(cauchy=0.5), method="newton", options=tight)
    assert e.value.iterate is not None and e.value.iterate.shape == (rodnlp.solve(SCENES[0]).w.size,)


def test_blas_is_limited_inside_rodnlp_calls_and_restored_after(monkeypatch):
    """A library user's BLAS threads are one inside rodnlp's calls (the stability checks' small
    operations only spin with more) and theirs again after; a user's explicit choice is kept."""
    from threadpoolctl import ThreadpoolController
    ctl = ThreadpoolController()
    if not ctl.select(user_api="blas").lib_controllers:
        pytest.fail("threadpoolctl finds no BLAS to control")
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "RODNLP_BLAS_THREADS"):
        monkeypatch.delenv(k, raising=False)

    def threads():
        return {c.num_threads for c in ThreadpoolController().select(user_api="blas").lib_controllers}

    seen = []
    with ctl.limit(limits=2, user_api="blas"):
        assert threads() == {2}
        rodnlp.sweep(SCENES[0], cauchy=[1.0, 2.0], callback=lambda eq: seen.append(threads()))
        assert seen == [{1}, {1}] and threads() == {2}
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")           # the user chose: left alone
        seen.clear()
        rodnlp.sweep(SCENES[0], cauchy=[1.0, 2.0], callback=lambda eq: seen.append(threads()))
        assert seen == [{2}, {2}]
