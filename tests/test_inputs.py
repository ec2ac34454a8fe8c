"""Bad input gets a clear error naming the argument (never a CasADi traceback)."""

import math

import numpy as np
import pytest

import rodnlp


@pytest.mark.parametrize("kw, name", [
    ({"cauchy": -1.0}, "cauchy"), ({"cauchy": float("nan")}, "cauchy"), ({"cauchy": math.inf}, "cauchy"),
    ({"cauchy": "big"}, "cauchy"), ({"lam": 0.0}, "lam"), ({"lam": 1.5}, "lam"), ({"lam": -0.2}, "lam"),
    ({"eta": 0.0}, "eta"), ({"eta": -1.0}, "eta"), ({"weight": -0.1}, "weight"),
    ({"psi0": 91.0}, "psi0"), ({"psi0": -5.0}, "psi0"), ({"psi0": float("nan")}, "psi0"),
    ({"root_stiffness": 0.0}, "root_stiffness"), ({"root_stiffness": -2.0}, "root_stiffness"),
    ({"lam": True}, "lam"),
])
def test_scene_rejects(kw, name):
    with pytest.raises(rodnlp.InputError, match=f"`{name}`"):
        rodnlp.Scene(**kw)


def test_input_error_is_a_value_error():
    with pytest.raises(ValueError):
        rodnlp.Scene(lam=2.0)


@pytest.mark.parametrize("kw, name", [
    ({"L": -0.25}, "L"), ({"d": 0.0}, "d"), ({"EI_y": float("nan")}, "EI_y"), ({"lam": 1.2}, "lam"),
    ({"eta": 0.0}, "eta"), ({"mass": -1.0}, "mass"), ({"rho": 0.0}, "rho"), ({"C_D": -0.9}, "C_D"),
    ({"root_stiffness": 0.0}, "root_stiffness"),
])
def test_specimen_rejects(kw, name):
    base = dict(name="X", L=0.25, d=0.0158, EI_y=0.0033, eta=1.2, lam=0.21, mass=0.02)
    base.update(kw)
    with pytest.raises(rodnlp.InputError, match=f"`{name}`"):
        rodnlp.Specimen(**base)


def test_unknown_specimen():
    with pytest.raises(rodnlp.InputError, match="unknown specimen 'R7'.*R1, R2, R3"):
        rodnlp.specimen("R7")


def test_specimen_scene_arguments():
    r3 = rodnlp.specimen("R3")
    with pytest.raises(rodnlp.InputError, match="exactly one of `U`"):
        r3.scene()
    with pytest.raises(rodnlp.InputError, match="`U`"):
        r3.scene(U=-3.0)


def test_solve_and_sweep_reject():
    sc = rodnlp.Scene(cauchy=1.0)
    with pytest.raises(rodnlp.InputError, match="`scene`"):
        rodnlp.solve({"cauchy": 1.0})
    with pytest.raises(rodnlp.InputError, match="`method`"):
        rodnlp.solve(sc, method="bvp4c")
    with pytest.raises(rodnlp.InputError, match="`disc`"):
        rodnlp.solve(sc, disc=(4, 20))
    with pytest.raises(rodnlp.InputError, match="`tol`"):
        rodnlp.solve(sc, tol=0.0)
    with pytest.raises(rodnlp.InputError, match="`guess`"):
        rodnlp.solve(sc, guess=np.zeros(3))
    with pytest.raises(rodnlp.InputError, match=r"`cauchy\[1\]` must be a number, got NaN") as e:
        rodnlp.sweep(sc, cauchy=[1.0, float("nan")])
    assert e.value.argument == "cauchy"
    with pytest.raises(rodnlp.InputError, match="`cauchy`"):
        rodnlp.sweep(sc, cauchy=[])
    with pytest.raises(rodnlp.InputError, match=r"`cauchy\[0\]` must lie in \[0, inf\]"):
        rodnlp.sweep(sc, cauchy=[-1.0, 2.0])
    with pytest.raises(rodnlp.InputError, match="for a Specimen"):
        rodnlp.sweep(sc, speed=[1.0, 2.0])
    with pytest.raises(rodnlp.InputError, match="exactly one of `speed`"):
        rodnlp.sweep(rodnlp.specimen("R3"))
    with pytest.raises(rodnlp.InputError, match="`target`"):
        rodnlp.sweep("R3", cauchy=[1.0])
    with pytest.raises(rodnlp.InputError, match="`s`"):
        rodnlp.solve(sc).profile([0.5, 1.5])


def test_failed_solve_raises_with_advice():
    """A solve that cannot converge (C_Y = 1e5 straight from a nearly unloaded guess) raises
    SolveError saying what failed (both solvers, with status) and what to try.  A coarse mesh
    keeps the failing IPOPT run (200 iterations) cheap: 0.3 s instead of 10 s."""
    coarse = rodnlp.Discretisation(2, 4, 1.0)
    sc = rodnlp.Scene(cauchy=1e5, psi0=45.0, lam=0.01, eta=100.0)
    far = rodnlp.solve(sc.replace(cauchy=0.01), disc=coarse, tol=None)
    with pytest.raises(rodnlp.SolveError, match="did not converge at C_Y = 100000.*newton: "
                       "[a-z_]+ after.*ipopt: Maximum_Iterations_Exceeded.*Try a sweep") as info:
        rodnlp.solve(sc, guess=far, disc=coarse, tol=None)
    assert info.value.stage == rodnlp.Stage.IPOPT == "ipopt"
    assert [t["status"] for t in info.value.details["tries"]][-1] == \
        rodnlp.SolverStatus.MAXIMUM_ITERATIONS_EXCEEDED
