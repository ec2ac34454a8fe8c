"""Random scenes over the documented box, and the checks of a forward solve on each.

Used by ``tests/test_fuzz.py`` (about 200 scenes in CI) and ``studies/fuzz_campaign.py``
(thousands, on Dask).  The box is the documented range (docs/numerics.md): C_Y 1e-2..1e4, lam
0.01..1, eta 0.1..100, W 0..10, psi0 0..90, sampled log-uniformly where the range spans
decades, with edge values (psi0 0, 90 and near 90, lam 1, W 0, the corners of C_Y) mixed
in, and a spring root in one scene out of five.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..numerics.collocation import Discretisation
from ..numerics.point import relative_error
from ..errors import SolveError, StabilityWarning
from ..model.scene import Scene
from ..analysis.forward import solve

__all__ = ["random_scenes", "check_scene", "REFERENCE", "WRONG"]

REFERENCE = Discretisation(degree=7, intervals=64, grading=3.0)
"""The finer mesh every returned equilibrium is compared with."""
WRONG = 1e-7
"""A returned equilibrium whose relative error (R and the tips, against REFERENCE) exceeds
this counts as wrong (the documented accuracy is 1e-8)."""


def random_scenes(n: int, seed: int = 0) -> list[Scene]:
    """``n`` scenes, reproducibly from ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)

    def logu(lo, hi):
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))

    out = []
    for _ in range(n):
        edge = rng.random()
        c = logu(1e-2, 1e4) if rng.random() > 0.1 else float(rng.choice([1e-2, 1e4]))
        lam = 1.0 if edge < 0.08 else logu(0.01, 1.0)
        eta = logu(0.1, 100.0)
        w = 0.0 if rng.random() < 0.2 else float(rng.uniform(0.0, 10.0))
        r = rng.random()
        psi = 0.0 if r < 0.1 else 90.0 if r < 0.2 else float(rng.choice([89.0, 89.9])) if r < 0.25 \
            else float(rng.uniform(0.0, 90.0))
        ks = logu(0.5, 50.0) if rng.random() < 0.2 else math.inf
        out.append(Scene(cauchy=c, lam=lam, eta=eta, weight=w, psi0=psi, root_stiffness=ks))
    return out


def check_scene(scene: Scene, options=None) -> dict:
    """Solve ``scene`` with the defaults (or ``options``) and check the answer: residual and
    frame recorded, relative error against REFERENCE (warm-started from the answer), or, if
    the solve is refused, that the refusal is a SolveError with advice.  Returns one result
    row."""
    row = dict(scene.as_dict())
    t0 = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)       # recorded as `stable`
            eq = solve(scene, options=options)
    except SolveError as e:
        row.update(outcome="refused", message=str(e)[:300], advice="try" in str(e).lower(),
                   cpu_s=time.process_time() - t0, error=math.nan)
        return row
    cpu = time.process_time() - t0
    try:
        ref = solve(scene, disc=REFERENCE, guess=eq, error_estimate=False, tol=None, check_stability=False)
        err = relative_error(ref.values, {k: abs(eq.values[k] - ref.values[k]) for k in eq.values})
    except SolveError as e:
        err, ref = math.nan, None
        row["message"] = f"reference failed: {str(e)[:200]}"
    row.update(outcome="returned" if not (err > WRONG) else "wrong", error=err, estimate=eq.max_error,
               residual=eq.stats.residual, orthonormality=eq.stats.orthonormality,
               stable=eq.stable, intervals=eq.disc.intervals, cpu_s=cpu,
               R=eq.R, y_tip=eq.y_tip)
    return row
