"""The condensed Newton iteration keeps its iterate's record itself: every fresh factorisation
solves J(w) dw = -G(w) at the iterate w, never with the residual of a refused trial point.

Before the fix a chord step that was refused (it did not lower the residual) left the trial
point's residual as the next right-hand side: on the sweep below 3 of 58 fresh steps solved
J(w) dw = -G(w_trial), off by up to 190 % (measured on commit 5593d62, before the fix: the
iterate's residual was a member of the solver that every trial evaluation overwrote)."""

import numpy as np

import rodnlp
from rodnlp.numerics.newton import CondensedNewton


def test_every_fresh_step_solves_with_the_residual_at_its_own_iterate(monkeypatch):
    checked, wrong = [0], []
    factorise = CondensedNewton.factorise

    def spy(self, w, p, rhs=None, **kw):
        if rhs is not None and not kw:                       # a Newton step's factorisation
            g = np.asarray(self.tr.G(w, p)).ravel()          # the transcription's own residual at w
            checked[0] += 1
            err = np.max(np.abs(rhs.ravel() + g)) / max(np.max(np.abs(g)), 1e-300)
            if err > 1e-12:
                wrong.append(err)
        return factorise(self, w, p, rhs, **kw)

    monkeypatch.setattr(CondensedNewton, "factorise", spy)
    rodnlp.clear_caches()
    rodnlp.sweep(rodnlp.Scene(psi0=60.0, lam=0.21, eta=1.2, weight=3.716), cauchy=np.geomspace(10, 2000, 6),
                 stability=False, error_estimate=False)
    rodnlp.clear_caches()
    assert checked[0] >= 30 and not wrong, f"{len(wrong)} of {checked[0]} fresh steps: {wrong[:3]}"


def test_a_sweep_rows_cost_counts_every_corrector_solve(monkeypatch):
    """A row's ``iterations`` is every Newton iteration spent reaching it, its halved and rejected
    substeps included: on this sweep the rows used to report 89 of the 384 iterations made (only
    each point's last substep, measured before the fix); now all of them."""
    made = []
    call = CondensedNewton.__call__

    def spy(self, *a, **k):
        r = call(self, *a, **k)
        made.append(r.iterations)
        return r

    monkeypatch.setattr(CondensedNewton, "__call__", spy)
    rodnlp.clear_caches()
    df = rodnlp.sweep(rodnlp.Scene(psi0=60.0, lam=0.21, eta=1.2, weight=3.716), cauchy=np.geomspace(10, 2000, 6),
                      stability=False, error_estimate=False, method="newton")
    rodnlp.clear_caches()
    assert len(made) > len(df) and int(df.iterations.sum()) == sum(made)
