"""`rodnlp reproduce`: every figure (PNG and SVG), CSV and the report, the paper's numbers
beside ours, psi0 = 90 drawn on its stable branches, and measured data compared with the model.

One quick run (module fixture: a third of the points per curve, about 15 s CPU against 27 s for
the full report) serves every check; it carries a data file so the overlay and the
model-minus-data table are exercised in the same run.  That run is end to end: its tests are in the
slow tier (pytest -m slow, CI's second step); the numbers it shows are checked in the default tier
(the pitchfork, the excursion and the stability of the psi0 = 90 branches by test_bifurcation.py,
Table 3's Vogel exponents by test_sensitivity.py)."""

import re

import numpy as np
import pandas as pd
import pytest

from rodnlp import InputError, solve, specimen
from rodnlp.cli import main
from rodnlp.paper.reproduce import read_data

FIGURES = ("fig5_shapes", "fig6_tips", "fig7_drag", "fig8_torque", "fig9", "fig10a", "fig10b",
           "fig11_twist", "fig12_torsion_length")
# measured points (figure, quantity, psi0, x, value or offset): the first two are made from an
# independent solve plus a known offset; the psi0 = 90 ones test which mirror branch is used
DATA = [("6b", "y_tip_mm", 45, 20.0, 1.5), ("7", "drag_N", 0, 32.0, -0.02),   # on the quick grid
        ("6b", "y_tip_mm", 90, 40.0, 25.0), ("6b", "y_tip_mm", 90, 40.0, -25.0),
        ("6b", "y_tip_mm", 90, 20.0, 3.0)]


def _independent(q, psi0, U):
    """The model value at one data point from a plain solve (not the report's sweeps)."""
    r3 = specimen("R3")
    eq = solve(r3.scene(U=U, psi0=psi0))
    return r3.length_mm(eq.y_tip) if q == "y_tip_mm" else r3.drag(eq.R, U)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    base = tmp_path_factory.mktemp("reproduce")
    data = base / "measured.csv"
    rows = [dict(figure=f, quantity=q, specimen="R3", psi0=p, x=x, uncertainty=1.0,
                 value=_independent(q, p, x) + v if i < 2 else v) for i, (f, q, p, x, v) in enumerate(DATA)]
    pd.DataFrame(rows).to_csv(data, index=False)
    out = base / "report"
    assert main(["reproduce", "--out", str(out), "--data", str(data), "--quick"]) == 0
    return out, (out / "report.md").read_text()


@pytest.mark.slow
def test_every_figure_written_as_png_and_svg_with_its_data(run):
    out, report = run
    for f in FIGURES:
        assert (out / f"{f}.png").stat().st_size > 10_000 and (out / f"{f}.svg").stat().st_size > 10_000
        assert f"![{f}]({f}.png)" in report
    d = pd.read_csv(out / "fig6_7_8_r3_vs_speed.csv")
    assert set(d.psi0) == {0, 15, 30, 45, 60, 75, 85, 90}
    # psi0 = 90 has the symmetric branch and both mirror branches past the pitchfork
    assert set(d[d.psi0 == 90].curve) == {f"psi0 = 90, {b}" for b in ("symmetric", "side +1", "side -1")}
    assert {"stable", "U", "y_tip_mm"} <= set(d.columns)


@pytest.mark.slow
def test_pitchfork_and_excursion_against_the_paper(run):
    out, report = run
    row = next(line for line in report.splitlines() if line.startswith("| pitchfork"))
    U = float(row.split("|")[3].split("m/s")[0])
    assert U == pytest.approx(27.63, abs=0.01)   # paper: about 27 m/s (model); C_Y 32.557 tests/test_bifurcation
    exc = float(re.search(r"\| \+-(\d+\.\d) mm at U", report).group(1))
    assert exc == pytest.approx(31.0, abs=3.0)   # paper: about +-31 mm; measured 28.9
    d = pd.read_csv(out / "fig6_7_8_r3_vs_speed.csv")
    sym = d[d.curve == "psi0 = 90, symmetric"]
    # the symmetric branch is stable before the pitchfork and unstable after it
    assert sym[sym.U < 27.0].stable.all() and not sym[sym.U > 28.5].stable.any()
    side = d[(d.curve == "psi0 = 90, side +1") & (d.U > 29) & (d.U < 50)]
    assert len(side) > 5 and side.stable.all() and (side.y_tip_mm > 0).all()


@pytest.mark.slow
def test_table3_within_the_papers_rounding(run):
    out, report = run
    t3 = pd.read_csv(out / "table3_vogel.csv")
    assert len(t3) == 21 and (t3.points == 7).all()      # 7 angles x 3 ranges, 7 points (quick)
    # full report: -0.022..+0.035; quick grid within 1e-3 of it (the paper rounds to 0.02)
    assert t3.difference.abs().max() < 0.04
    assert "`rodnlp reproduce --quick`" in report
    assert "| paper, experiment (C_Y > 100) | -0.70 |" in report


@pytest.mark.slow
def test_model_minus_data(run):
    out, report = run
    cmp = pd.read_csv(out / "model_minus_data.csv")
    assert np.allclose(cmp.model_minus_data, cmp.model - cmp.value, atol=1e-12)
    # away from psi0 = 90: model minus data is minus the known offset
    for i in range(2):
        assert cmp.model_minus_data[i] == pytest.approx(-DATA[i][4], rel=1e-6)
    # psi0 = 90 past the pitchfork: compared with the mirror branch on the data's side
    assert cmp.model[2] > 20 and cmp.model[3] < -20 and cmp.model[2] == pytest.approx(-cmp.model[3], rel=1e-6)
    assert abs(cmp.model[4]) < 1e-6                      # before the pitchfork: the symmetric state
    assert "## Measured data against the model" in report and "| model - data |" in report
    svg = (out / "fig6_tips.svg").read_text()
    assert "measured, $\\psi_0$ = 45°" in svg          # the legend says it in symbols


@pytest.mark.parametrize("row, message", [
    ("6z,y_tip_mm,R3,45,20,1,", "figure '6z'"),
    ("6b,drag_N,R3,45,20,1,", "shows y_tip_mm"),
    ("6b,y_tip_mm,R7,45,20,1,", "only specimen R3"),
    ("6b,y_tip_mm,R3,95,20,1,", "`psi0` must lie in [0, 90]"),
    ("6b,y_tip_mm,R3,45,abc,1,", "`x` must be a finite number"),
])
def test_bad_data_file_names_row_and_column(tmp_path, row, message):
    f = tmp_path / "bad.csv"
    f.write_text("figure,quantity,specimen,psi0,x,value,uncertainty\n6b,y_tip_mm,R3,45,20,1,\n" + row + "\n")
    with pytest.raises(InputError, match="row 3") as e:
        read_data(str(f))
    assert message in str(e.value) and e.value.argument == "data"
