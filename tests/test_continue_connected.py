"""continue_in tracks det J's sign as a sweep does: across R3's pitchfork at psi0 = 90 it names
the branch point with the sweep's kind and value (it used to call it a divergence) and warns that
the rows past it, on the branch connected to its start, are unstable (where sweep switches onto
the stable side branch)."""

import numpy as np
import pytest

import rodnlp

SC = rodnlp.Scene(psi0=90.0, lam=0.21, eta=1.2, weight=3.716, cauchy=20.0)
C = [20.0, 30.0, 40.0, 50.0]


def test_continue_in_names_the_pitchfork_as_sweep_does_and_warns():
    with pytest.warns(rodnlp.StabilityWarning, match="crossed a branch point at cauchy = 32.5572.*unstable"):
        br = rodnlp.continue_in(SC, "cauchy", C)
    df = rodnlp.sweep(SC, cauchy=C)
    a = [s for s in br.special]
    b = [s for s in df.attrs["special"]]
    assert [s.kind for s in a] == [s.kind for s in b] == [rodnlp.SpecialKind.BRANCH_POINT]
    assert a[0].value == pytest.approx(b[0].value, rel=1e-9)       # both located to ~1e-10
    assert list(br.table.stable) == [True, True, False, False]         # the symmetric branch, unstable past it
    assert np.allclose(br.table.y_tip, 0.0, atol=1e-12) and (df.y_tip.iloc[2:] > 0.09).all()
