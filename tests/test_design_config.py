"""Design problems from TOML files, and their errors (file, line, key)."""

import json
import textwrap

import pytest

import rodnlp
from rodnlp.cli import main
from rodnlp.io.design_file import load_design_config

GOOD = """
[scene]
cauchy = 30.0
weight = 3.716
psi0 = 45.0
lam = 0.21
eta = 1.2

[vary]
lam = [0.05, 1.0]
eta = [0.2, 20.0]

[design]
objective = "R"
constraints = ["z_tip >= 0.7"]
starts = 1

[discretisation]
degree = 4
intervals = 12
"""


def _write(tmp_path, text):
    p = tmp_path / "d.toml"
    p.write_text(textwrap.dedent(text))
    return str(p)


def test_config_round_trip_and_cli(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    cfg = load_design_config(path)
    assert cfg["scene"] == rodnlp.Scene(cauchy=30.0, weight=3.716, psi0=45.0, lam=0.21, eta=1.2)
    assert cfg["vary"] == {"lam": (0.05, 1.0), "eta": (0.2, 20.0)}
    assert cfg["disc"] == rodnlp.Discretisation(4, 12)
    out = tmp_path / "out"
    assert main(["design", "--config", path, "--out", str(out)]) == 0
    res = json.loads((out / "design.json").read_text())
    direct = rodnlp.design(cfg["scene"], cfg["vary"], constraints=cfg["constraints"], disc=cfg["disc"],
                           starts=1)
    assert res["objective"] == pytest.approx(direct.objective, abs=1e-12)
    assert "active: z_tip >= 0.7" in capsys.readouterr().out
    assert (out / "constraints.csv").exists() and (out / "equilibria.csv").exists()


def test_specimen_table(tmp_path):
    path = _write(tmp_path, """
        [specimen]
        name = "R3"
        U = 20.0
        psi0 = 45.0
        [vary]
        lam = [0.05, 1.0]
        [design]
        objective = "drag"
        """)
    cfg = load_design_config(path)
    assert cfg["specimen"].name == "R3"
    assert cfg["scene"].cauchy == pytest.approx(rodnlp.specimen("R3").cauchy(20.0))


@pytest.mark.parametrize("text, msg", [
    ("[scene]\ncauchy = 30.0\nlam = 2.0\n[vary]\nlam = [0.1, 1]\n", r"line 3: `scene.lam`: `lam` must lie"),
    ("[scene]\ncauchy = 30.0\nlamda = 0.2\n[vary]\nlam = [0.1, 1]\n", r"line 3: `scene.lamda`: unknown key"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = 0.5\n", r"line 4: `vary.lam`: expected \[lower, upper\]"),
    ("[scene]\ncauchy = 30.0\n", r"`vary`: a \[vary\] table"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[design]\nstarts = 0\n", r"line 6: `design.starts`"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[design]\nconstraints = \"z_tip >= 1\"\n",
     r"line 6: `design.constraints`: expected a list"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[design]\ngoal = \"R\"\n", r"line 6: `design.goal`"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[design]\nmethod = \"fast\"\n",
     r"line 6: `design.method`: `method` must be one of"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[design]\nconstraints = [\"stable\"]\nmethod = \"reduced\"\n",
     r"line 7: `design.method`: .*cannot take a stability"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[solver]\nx = 1\n", r"line 5: `solver`: unknown table"),
    ("[scene]\ncauchy = = 30.0\n", r"not valid TOML.*line 2"),
    ("[specimen]\nname = \"R9\"\nU = 3\n[vary]\nlam = [0.1, 1]\n", r"line 2: `specimen.name`: unknown specimen"),
    ("[scene]\ncauchy = 30.0\n[vary]\nlam = [0.1, 1]\n[discretisation]\ndegree = 0\n",
     r"line 6: `discretisation.degree`"),
])
def test_malformed_files(tmp_path, text, msg):
    path = _write(tmp_path, text)
    with pytest.raises(rodnlp.InputError, match=msg):
        load_design_config(path)


def test_missing_file_and_cli_error(tmp_path, capsys):
    with pytest.raises(rodnlp.InputError, match="cannot read the design file"):
        load_design_config(str(tmp_path / "nope.toml"))
    assert main(["design", "--config", str(tmp_path / "nope.toml"), "--out", str(tmp_path)]) == 2
    assert "cannot read the design file" in capsys.readouterr().err
