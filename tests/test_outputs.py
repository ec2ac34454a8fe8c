"""Outputs respect what a path is: a plain file is replaced atomically, a link's target is
written and the link kept, a FIFO is written through (never replaced), a failure to write is a
clear error; a study folder's clean-up removes only rodnlp's own temporaries; a torn log line
does not swallow the next record."""

import json
import os
import threading

import pytest

import rodnlp
from rodnlp.cli import main
from rodnlp.output import RowWriter, write_text

SWEEP = ["sweep", "--cauchy", "1", "10", "--points", "3", "--no-error-estimate"]


def test_a_plain_file_is_replaced_and_a_link_keeps_pointing(tmp_path):
    target = tmp_path / "target.csv"
    target.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and os.readlink(link) == str(target) and target.read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["link.csv", "target.csv"]       # no temporary left


def test_a_fifo_is_written_through_not_replaced(tmp_path, capsys):
    fifo = tmp_path / "rows.fifo"
    os.mkfifo(fifo)
    got = []

    def read():
        with open(fifo) as fh:
            got.append(fh.read())
    reader = threading.Thread(target=read)
    reader.start()
    assert main(SWEEP + ["--out", str(fifo)]) == 0
    reader.join(timeout=60)
    assert not reader.is_alive() and got and got[0].startswith("cauchy,")
    assert len(got[0].splitlines()) == 4                       # header and three rows, once
    assert fifo.is_fifo()


def test_write_failures_are_errors_not_tracebacks(tmp_path):
    (tmp_path / "plain").write_text("a file, not a folder")
    with pytest.raises(rodnlp.InputError, match="cannot write"):   # fails for root too
        write_text(tmp_path / "plain" / "x.csv", "a")
    with pytest.raises(rodnlp.InputError, match="it is a folder"):
        write_text(tmp_path, "a")
    assert sorted(os.listdir(tmp_path)) == ["plain"]


def test_table_and_figure_on_one_path_refused_before_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("rodnlp.cli.sweep", lambda *a, **k: pytest.fail("solved before checking"))
    (tmp_path / "r.png").symlink_to(tmp_path / "r.csv")         # a figure name that is the table
    with pytest.raises(SystemExit):
        main(SWEEP + ["--out", str(tmp_path / "r.csv"), "--plot", str(tmp_path / "r.png")])
    assert "name the same file" in capsys.readouterr().err


def test_row_writer_to_a_plain_file_streams_and_rewrites(tmp_path):
    w = RowWriter(tmp_path / "t.csv")
    w.write([{"a": 1}])
    w.write([{"a": 1}, {"a": 2}])
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a", "1", "2"]
    w.write([{"a": 0}, {"a": 2}], rewrite=True)
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a", "0", "2"]


def test_a_torn_log_line_does_not_swallow_the_next_record(tmp_path):
    from rodnlp.io.study import _Folder
    folder = _Folder(str(tmp_path))
    rec = {"task": "0001", "spec": "s", "rows": 3, "columns": ["a"], "sha256": "x", "cpu_s": 0.1}
    folder.record(rec)
    with open(folder.log, "a") as fh:
        fh.write('{"task": "0002", "ro')                      # a crash mid-write
    folder.record(dict(rec, task="0003"))
    assert set(folder.records()) == {"0001", "0003"}
    with open(folder.log) as fh:
        assert json.loads(fh.read().splitlines()[-1])["task"] == "0003"


def test_dash_and_foreign_table_suffixes_are_refused_before_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("rodnlp.cli.sweep", lambda *a, **k: pytest.fail("solved before checking"))
    monkeypatch.chdir(tmp_path)
    for out, msg in (("-", "prints its report on standard output"),
                     ("x.parquet", "written as CSV text, not .parquet"),
                     ("x.png", "written as CSV text, not .png")):
        assert main(SWEEP + ["--out", out]) == 2
        assert msg in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_a_reader_that_leaves_is_not_a_traceback(monkeypatch, capsys):
    """`rodnlp solve ... | head`: the pipe closes before the report is printed."""
    class Closed:
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            pass

    monkeypatch.setattr("sys.stdout", Closed())
    assert main(["solve", "--cauchy", "3", "--no-error-estimate"]) == 141


def test_figures_do_not_depend_on_the_working_folder(tmp_path, monkeypatch, capsys):
    """matplotlib opens a mathtext font it has no file for (\\mathcal's 'cal') as a path relative
    to the working folder: a folder named `cal` there crashed every figure with R in a label."""
    for name in ("cal", "rm", "it", "bf", "sf", "tt", "frak", "bb", "scr"):
        (tmp_path / name).mkdir()
    monkeypatch.chdir(tmp_path)
    assert main(SWEEP + ["--plot", "r.png"]) == 0
    assert (tmp_path / "r.png").stat().st_size > 10_000
