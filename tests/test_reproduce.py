"""`rodnlp reproduce`: every figure, CSV and the report, with the paper's numbers beside ours."""

import pandas as pd
import pytest

from rodnlp.cli import main


def test_reproduce_writes_everything(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["reproduce", "--out", str(out)]) == 0
    for f in ("fig5_shapes", "fig6_tips", "fig7_drag", "fig8_torque", "fig9_10_collapse",
              "fig11_twist", "fig12_torsion_length"):
        assert (out / f"{f}.png").stat().st_size > 10_000
    report = (out / "report.md").read_text()
    assert "What is missing" in report and "symmetric branch only" in report
    # the pitchfork of R3 at psi0 = 90: the paper's model puts it near 27 m/s
    row = next(line for line in report.splitlines() if line.startswith("| pitchfork"))
    U = float(row.split("|")[3].split("m/s")[0])
    assert U == pytest.approx(27.0, abs=1.0)
    t3 = pd.read_csv(out / "table3_vogel.csv")
    num = pd.to_numeric(t3.psi0, errors="coerce")
    assert t3[num < 90].difference.abs().max() < 0.04
    # psi0 = 90 on the asymmetric branch (the one AUTO followed): measured -0.769/-0.702/-0.686
    assert t3[t3.psi0 == "90 asym."].difference.abs().max() < 0.03
    import re
    exc = float(re.search(r"\| \+-(\d+\.\d) mm at U", report).group(1))
    assert exc == pytest.approx(31.0, abs=3.0)   # paper: about +-31 mm; measured 28.9
    d = pd.read_csv(out / "fig6_7_8_r3_vs_speed.csv")
    assert set(d.psi0) == {0, 15, 30, 45, 60, 75, 85, 90} and len(d) == 8 * 61
    assert "done in" in capsys.readouterr().err
