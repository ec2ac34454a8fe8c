"""The forward solver under random scenes over the documented box (a seeded campaign).

80 scenes (rodnlp.testing.campaign.random_scenes, seed 2026; about 12 s of CPU, mostly cold solves):
every returned equilibrium agrees with a finer mesh (degree 7, 64 intervals) to the
documented 1e-8 and has a small residual and an orthonormal frame; every refusal is a
SolveError with advice.  Measured on this seed: 80 returned, worst relative error 4.9e-10,
the error estimate within a factor 0.99-1.001 of the error wherever that is above 1e-11
(200 scenes: 200 returned, worst 1.25e-9).  The longer campaign (2000 scenes, 1987
returned, 13 refused with advice, none wrong) is studies/fuzz_campaign.py.
"""

import math

import pandas as pd
import pytest

import rodnlp

from rodnlp.testing.campaign import check_scene, random_scenes


@pytest.fixture(scope="module")
def campaign():
    return pd.DataFrame([check_scene(s) for s in random_scenes(80, seed=2026)])


def test_returned_equilibria_are_right(campaign):
    ok = campaign[campaign.outcome != "refused"]
    assert len(ok) >= 76
    assert (ok.outcome == "returned").all(), ok[ok.outcome != "returned"]
    assert ok.error.max() <= 1e-8
    assert (ok.residual <= 1e-9).all() and (ok.orthonormality <= 1e-8).all()
    # the estimate is an upper bound within a factor 10 where the error is above rounding
    big = ok[ok.error > 1e-11]
    assert (big.estimate >= big.error / 10).all()


def test_refusals_give_advice(campaign):
    """The campaign's refusals (none on this seed) and a scene that is refused (the branch
    connected to the unloaded rod folds at C_Y = 89.19, lam = 0.033, psi0 = 89, and the rod
    does not come to rest past it: refused here at the fold, snap_time 0; the simulated
    refusal is tests/test_hard_cases.py's) are SolveErrors whose message says what to try."""
    ref = campaign[campaign.outcome == "refused"]
    assert len(ref) <= 4
    folded = check_scene(rodnlp.Scene(cauchy=7742.718744486046, lam=0.03279009819808509,
                                      eta=0.3629637879424604, weight=5.2630945453873395, psi0=89.0),
                         rodnlp.Options(continuation=rodnlp.ContinuationOptions(snap_time=0.0)))
    assert folded["outcome"] == "refused" and "89.1" in folded["message"]
    ref = pd.concat([ref, pd.DataFrame([folded])], ignore_index=True)
    assert ref.advice.all(), ref.message.tolist()
    assert ref.message.str.contains("pseudo-arclength|try", case=False).all()


def test_the_box_is_covered(campaign):
    c = campaign
    assert c.cauchy.min() <= 1e-2 * 1.0001 and c.cauchy.max() >= 1e4 / 1.0001
    assert (c.psi0 == 0).any() and (c.psi0 == 90).any() and (c.lam == 1).any() and (c.weight == 0).any()
    assert (c.root_stiffness != math.inf).sum() >= 8      # one in five: 11 of 80
