"""A study keeps its sweeps' special points: each task's record holds the branch points and
changes of stability its sweep located, `collect` returns them (``attrs["special"]``) and the
command line writes them beside the joined table (they used to be dropped with the attrs)."""

import re

import pandas as pd
import pytest

from rodnlp.cli import main
from rodnlp.io.study import _Folder, collect, run_task
from rodnlp.io.study_file import load_study

STUDY = """
[study]
name = "pitchfork"
[grid]
lam = [0.21]
eta = [1.2]
weight = [3.716]
psi0 = [90, 45]
[sweep]
cauchy = [20, 50]
points = 4
"""


def test_the_special_points_of_every_task_are_kept(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(STUDY)
    study, out = load_study(str(f)), tmp_path / "o"
    folder = _Folder(str(out))
    folder.prepare(study)
    for tid, t in study.tasks:                         # as a run records them (no cluster needed)
        folder.record(dict(run_task(tid, t, study.kind, study.points, study.columns, study.disc, str(out)),
                           spec=folder.specs[tid]))
    df = collect(str(out))
    sp = df.attrs["special"]
    at90 = [t for t, fields in study.tasks if fields["psi0"] == 90][0]
    bp = sp[(sp.task == at90) & (sp.kind == "branch point")]
    assert len(bp) == 1 and bp.value.iloc[0] == pytest.approx(32.5572024, rel=1e-8)   # the sweep's pitchfork
    assert main(["study", "collect", str(out)]) == 0
    assert "special points (1 branch point" in capsys.readouterr().out
    written = pd.read_csv(out / "study.special.csv", dtype={"task": str})
    assert list(written.task) == list(sp.task) and list(written.kind) == list(sp.kind)


def test_a_study_resumed_by_another_version_is_refused(tmp_path, monkeypatch):
    """The fingerprint of every task includes rodnlp's version, and so does the manifest: a
    folder made by another version is refused, never resumed into a mix of two versions."""
    import rodnlp.version
    from rodnlp import InputError
    from rodnlp.io.study import task_spec
    f = tmp_path / "s.toml"
    f.write_text(STUDY)
    study, out = load_study(str(f)), tmp_path / "o"
    _Folder(str(out)).prepare(study)
    spec = task_spec(study, study.tasks[0][1])
    _Folder(str(out)).check_study(study)                      # the same version: the same study
    made = rodnlp.version.VERSION
    monkeypatch.setattr(rodnlp.version, "VERSION", "9.9.9")
    assert task_spec(study, study.tasks[0][1]) != spec
    with pytest.raises(InputError, match=rf"made by rodnlp {re.escape(made)}; this is rodnlp 9\.9\.9.*never mixed"):
        _Folder(str(out)).check_study(study)
