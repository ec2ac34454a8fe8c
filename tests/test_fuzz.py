"""The forward solver under random scenes over the documented box (a seeded campaign).

80 scenes (rodnlp.testing.campaign.random_scenes, seed 2026; about 12 s of CPU, mostly cold solves):
every returned equilibrium agrees with a finer mesh (degree 7, 64 intervals) to the
documented 1e-8 and has a small residual and an orthonormal frame; every refusal is a
SolveError with advice.  Measured on this seed: 80 returned, worst relative error 4.9e-10,
the error estimate within a factor 0.99-1.001 of the error wherever that is above 1e-11
(200 scenes: 200 returned, worst 1.25e-9).  The longer campaign (2000 scenes, 1987
returned, 13 refused with advice, none wrong) is studies/fuzz_campaign.py.

The 80 scenes are split between the tiers, each checked once: the first 40 in the default run
(worst error 7.8e-11; each corner of the box among them: C_Y 1e-2 and 1e4, psi0 0 and 90,
lam 1, W 0, spring roots), the other 40 in the slow tier (pytest -m slow; worst 4.9e-10).
"""

import math

import pandas as pd
import pytest

from rodnlp.testing.campaign import check_scene, random_scenes


SCENES = random_scenes(80, seed=2026)
QUICK = 40
"""Scenes checked in the default run (SCENES[:QUICK]); the rest are the slow tier's."""


@pytest.fixture(scope="module")
def campaign():
    return pd.DataFrame([check_scene(s) for s in SCENES[:QUICK]])


def test_returned_equilibria_are_right(campaign):
    _returned_are_right(campaign)


@pytest.mark.slow
def test_the_rest_of_the_campaign():
    """The other 40 scenes: the same checks (and their refusals, none on this seed, advise)."""
    rest = pd.DataFrame([check_scene(s) for s in SCENES[QUICK:]])
    _returned_are_right(rest)
    ref = rest[rest.outcome == "refused"]
    assert len(ref) <= 0.05 * len(rest)
    assert all(r.advice and ("try" in r.message.lower() or "pseudo-arclength" in r.message.lower())
               for r in ref.itertuples())


def _returned_are_right(campaign):
    ok = campaign[campaign.outcome != "refused"]
    assert len(ok) >= 0.95 * len(campaign)                 # at most 5 % refused (4 of 80)
    assert (ok.outcome == "returned").all(), ok[ok.outcome != "returned"]
    assert ok.error.max() <= 1e-8
    assert (ok.residual <= 1e-9).all() and (ok.orthonormality <= 1e-8).all()
    # the estimate is an upper bound within a factor 10 where the error is above rounding
    big = ok[ok.error > 1e-11]
    assert (big.estimate >= big.error / 10).all()


def test_refusals_give_advice(campaign, folding_refusal):
    """The campaign's refusals (none on this seed) and a scene that is refused (the branch
    connected to the unloaded rod folds at C_Y = 89.19, lam = 0.033, psi0 = 89, and the rod
    does not come to rest past it: refused here at the fold, snap_time 0; the simulated
    refusal is tests/test_hard_cases.py's) are SolveErrors whose message says what to try."""
    ref = campaign[campaign.outcome == "refused"]
    assert len(ref) <= 0.05 * len(campaign)
    # check_scene(Scene(**FOLDING), snap_time 0) solves exactly conftest.py's folding_refusal (once
    # per session): its row, as check_scene makes it of a SolveError
    msg = str(folding_refusal)
    folded = dict(outcome="refused", message=msg[:300], advice="try" in msg.lower())
    assert "89.1" in folded["message"]
    ref = pd.concat([ref, pd.DataFrame([folded])], ignore_index=True)
    assert ref.advice.all(), ref.message.tolist()
    assert ref.message.str.contains("pseudo-arclength|try", case=False).all()


def test_the_box_is_covered():
    c = pd.DataFrame([s.as_dict() for s in SCENES])           # the generator's, no solve needed
    assert c.cauchy.min() <= 1e-2 * 1.0001 and c.cauchy.max() >= 1e4 / 1.0001
    assert (c.psi0 == 0).any() and (c.psi0 == 90).any() and (c.lam == 1).any() and (c.weight == 0).any()
    assert (c.root_stiffness != math.inf).sum() >= 8      # one in five: 11 of 80
