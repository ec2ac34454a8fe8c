"""rodnlp.vogel: the Vogel exponent of a sweep over a range, against a closed form (an exact
power law), the large-load limit of the flexible rod (theta -> -2/3: R C_Y^(1/3) -> 0.89), the
paper's Table 3 method (loglog_vogel), and the exact local exponent of a sensitivity sweep."""

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.analysis.sensitivity import loglog_vogel
from rodnlp.cli import main


def test_a_power_law_gives_its_exponent_exactly():
    c = np.geomspace(10, 1000, 15)
    v = rodnlp.vogel(pd.DataFrame({"cauchy": c, "R": 0.89 * c ** (-1 / 3)}), above=100)
    assert v.exponent == pytest.approx(-2 / 3, abs=1e-12) and v.high - v.low < 1e-10
    assert v.local_min == pytest.approx(-2 / 3, abs=1e-10) and v.local_max == pytest.approx(-2 / 3, abs=1e-10)
    assert v.points == 8 and v.cauchy_min == pytest.approx(100) and v.local == "differences"


def test_noise_is_covered_by_the_interval():
    """Scatter about the power law: the 95 % interval holds the true exponent in about 95 % of
    seeded draws (between 88 and 99 of 100)."""
    rng = np.random.default_rng(7)
    c = np.geomspace(10, 1000, 12)
    hits = 0
    for _ in range(100):
        R = 0.5 * c ** (-0.4) * np.exp(0.01 * rng.standard_normal(c.size))
        v = rodnlp.vogel(pd.DataFrame({"cauchy": c, "R": R}))
        hits += v.low <= -0.8 <= v.high
    assert 88 <= hits <= 99


def test_the_flexible_rods_large_load_limit():
    df = rodnlp.sweep(rodnlp.Scene(psi0=0.0, lam=1.0, eta=1.0, weight=0.0), cauchy=np.geomspace(1e3, 1e4, 8),
                      stability=False)
    v = rodnlp.vogel(df)
    assert abs(v.exponent + 2 / 3) < 1e-3 and v.low < v.high      # -0.6662 here: R C_Y^(1/3) -> 0.89


def test_the_fit_is_table_3s_and_the_local_exponent_the_exact_one():
    with pytest.warns(rodnlp.StabilityWarning):
        s = rodnlp.sensitivity_sweep(rodnlp.Scene(psi0=45.0, lam=0.21, eta=1.2, weight=3.716),
                                     np.geomspace(50, 500, 25))
    v = rodnlp.vogel(s)
    assert v.exponent == pytest.approx(loglog_vogel(s, 50, 500)["fit"], rel=1e-12) and v.local == "exact"
    assert (v.local_min, v.local_max) == (s.vogel.min(), s.vogel.max())
    d = rodnlp.vogel(s.drop(columns=["vogel"]))                    # centred differences between rows
    assert d.local == "differences" and abs(d.local_max - v.local_max) < 5e-3


def test_the_command_line_and_bad_input(tmp_path, capsys):
    c = np.geomspace(10, 1000, 15)
    t = tmp_path / "r.csv"
    pd.DataFrame({"cauchy": c, "R": c ** -0.5, "U": np.sqrt(c)}).to_csv(t, index=False)
    assert main(["vogel", str(t), "--above", "100"]) == 0
    out = capsys.readouterr().out
    assert "Vogel exponent -1.0000 [-1.0000, -1.0000] at 95 %" in out and "U 10-31.62 m/s" in out
    for kw, arg in ((dict(above=1000, below=10), "above"), (dict(above=2000), "above"), (dict(level=1.0), "level")):
        with pytest.raises(rodnlp.InputError) as e:
            rodnlp.vogel(t, **kw)
        assert e.value.argument == arg
    with pytest.raises(rodnlp.InputError, match="no column 'R'"):
        rodnlp.vogel(pd.DataFrame({"cauchy": c}))
