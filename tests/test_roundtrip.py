"""Tables that round-trip: the swept speeds come back exactly as given, netCDF has the swept
variable as its dimension coordinate, the message says where the metadata really is, and an
option given twice is refused rather than the last one kept."""

import numpy as np
import pandas as pd
import pytest

import rodnlp
from rodnlp.cli import main

R3 = ["sweep", "--specimen", "R3", "--psi0", "30", "--speed", "5", "60", "--points", "12", "--no-error-estimate"]


def test_the_speeds_asked_for_come_back_exactly(tmp_path):
    """speed(cauchy(U)) differs from U in the last bits for about a third of np.linspace(5, 60, 56)
    (16 of 56, the issue's count): the U column now carries the speeds as given, and the CSV
    keeps them (pandas writes floats by repr)."""
    sp = np.linspace(5, 60, 56)
    r3 = rodnlp.specimen("R3")
    assert sum(r3.speed(r3.cauchy(u)) != u for u in sp) > 0          # why the column was off
    df = rodnlp.sweep(r3, speed=sp, psi0=30.0, stability=False, error_estimate=False, out=tmp_path / "r.csv")
    assert np.array_equal(df.U.to_numpy(), sp) and len(df[df.U == 49]) == 1
    back = pd.read_csv(tmp_path / "r.csv")
    assert np.array_equal(back.U.to_numpy(), sp)
    assert df.drag_N.to_numpy() == pytest.approx([r3.drag(R, u) for R, u in zip(df.R, sp)], rel=1e-15)


def test_netcdf_has_the_speed_as_its_dimension(tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    t = tmp_path / "r.nc"
    assert main(R3 + ["--table", str(t)]) == 0
    out = capsys.readouterr().out
    assert "metadata inside the file" in out and "r.nc.meta.json" not in out
    with xr.open_dataset(t) as ds:
        assert ds.R.dims == ("U",) and ds.U.attrs["units"] == "m/s"
        assert np.array_equal(ds.U.to_numpy(), np.linspace(5, 60, 12))


@pytest.mark.parametrize("opt, a, b", [("--table", "a.csv", "b.csv"), ("--plot", "a.png", "b.png"),
                                       ("--psi0", "30", "45")])
def test_an_option_given_twice_is_refused(tmp_path, capsys, opt, a, b):
    with pytest.raises(SystemExit) as e:
        main(R3 + [opt, str(tmp_path / a) if "." in a else a, opt, str(tmp_path / b) if "." in b else b])
    assert e.value.code == 2 and f"{opt} given twice" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
