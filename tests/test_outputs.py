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
    assert main(SWEEP + ["--table", str(fifo)]) == 0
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
        main(SWEEP + ["--table", str(tmp_path / "r.csv"), "--plot", str(tmp_path / "r.png")])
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
                     ("x.xlsx", "not .xlsx; give a name ending in .csv, .parquet or .nc"),
                     ("x.png", "not .png")):
        assert main(SWEEP + ["--table", out]) == 2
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


# ---------------------------------------------------------------------------
# Self-describing tables: units, metadata, diagnostics apart, formats by suffix
# ---------------------------------------------------------------------------
R3_SWEEP = ["sweep", "--specimen", "R3", "--psi0", "45", "--speed", "10", "30", "--points", "3"]


def test_a_sweep_table_describes_itself_with_its_diagnostics_apart(tmp_path, capsys):
    import pandas as pd
    t = tmp_path / "r.csv"
    assert main(R3_SWEEP + ["--table", str(t)]) == 0
    phys, diag = pd.read_csv(t), pd.read_csv(tmp_path / "r.diagnostics.csv")
    assert {"U", "drag_N", "x_tip_mm", "stable", "dynamics"} <= set(phys)
    assert not {"iterations", "residual", "cpu_s", "err_R", "model"} & set(phys)
    assert list(diag.columns[:2]) == ["row", "cauchy"] and {"iterations", "err_R", "cpu_s"} <= set(diag)
    assert diag["cauchy"].tolist() == phys["cauchy"].tolist() and len(phys) == 3
    meta = json.loads((tmp_path / "r.csv.meta.json").read_text())
    assert meta["rodnlp_version"] == rodnlp.__version__ and meta["rows"] == 3
    assert meta["call"] == "rodnlp " + " ".join(R3_SWEEP + ["--table", str(t)])
    assert meta["specimen"]["name"] == "R3" and meta["scene"]["psi0"] == 45.0
    assert meta["dynamics"].startswith("mass number M_a = 0.02814") and meta["diagnostics"] == "r.diagnostics.csv"
    cols = meta["columns"]
    assert set(cols) == set(phys.columns)
    assert (cols["U"]["unit"], cols["drag_N"]["unit"], cols["x_tip_mm"]["unit"], cols["torque_Nm"]["unit"]) == \
        ("m/s", "N", "mm", "N m")
    assert cols["x_tip"]["unit"].startswith("L") and cols["stable"]["role"] == "stability"
    out = capsys.readouterr().out
    assert "metadata in r.csv.meta.json" in out and "-0 " not in out


@pytest.mark.parametrize("suffix", [".parquet", ".nc"])
def test_parquet_and_netcdf_tables_carry_their_units(tmp_path, suffix):
    import pandas as pd
    t = tmp_path / f"r{suffix}"
    assert main(R3_SWEEP + ["--table", str(t)]) == 0
    ref = rodnlp.sweep(rodnlp.specimen("R3"), speed=[10.0, 20.0, 30.0], psi0=45.0)
    if suffix == ".parquet":
        import pyarrow.parquet as pq
        tab = pq.read_table(t)
        meta = json.loads(tab.schema.metadata[b"rodnlp"])
        assert tab.schema.field("drag_N").metadata[b"unit"] == b"N"
        got = tab.to_pandas()
    else:
        import xarray as xr
        with xr.open_dataset(t) as ds:
            assert ds["drag_N"].attrs["units"] == "N" and ds["U"].attrs["units"] == "m/s"
            meta = json.loads(ds.attrs["rodnlp_metadata"])
            got = ds.to_dataframe().reset_index(drop=True)
    assert meta["specimen"]["name"] == "R3"
    assert got["drag_N"].to_numpy() == pytest.approx(ref["drag_N"].to_numpy(), rel=1e-12)
    assert (tmp_path / f"r.diagnostics{suffix}").exists()
    assert not (tmp_path / f"r{suffix}.meta.json").exists()          # the metadata is inside the file
    assert isinstance(pd.DataFrame(got), pd.DataFrame)


def test_out_is_a_folder_for_the_sweep_too(tmp_path, capsys):
    d = tmp_path / "o"
    assert main(R3_SWEEP + ["--out", str(d)]) == 0
    assert {"sweep.csv", "sweep.csv.meta.json", "sweep.diagnostics.csv", "sweep.png"} <= set(os.listdir(d))
    old = tmp_path / "old.csv"                       # the old spelling --out FILE.csv still works, with a note
    assert main(R3_SWEEP + ["--out", str(old)]) == 0 and old.exists()
    assert "--out is a folder in every command" in capsys.readouterr().err


def test_errors_after_parsing_show_the_subcommand_usage(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--cauchy", "1", "1", "--points", "5"])
    err = capsys.readouterr().err
    assert err.startswith("usage: rodnlp sweep") and "needs two different values" in err


def test_modes_prints_its_table_without_out(capsys):
    assert main(["modes", "--specimen", "R3", "--speed", "35", "--psi0", "90", "--n", "3"]) == 0
    out = capsys.readouterr().out
    assert "on the side +1 branch past the branch point" in out and "frequency_hz" in out and "share_t" in out
    assert "give --out DIR" in out


def test_help_lines_say_their_defaults_and_units(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    h = " ".join(capsys.readouterr().out.split())
    for piece in ("collocation degree d (Gauss-Legendre, order 2d) (default 5)", "(default 24)",
                  "finer at the root) (default 3)", "in degrees [0, 90] (default 0)", "flow speed U in m/s"):
        assert piece in h, piece
    with pytest.raises(SystemExit):
        main(["critical", "--help"])
    h = " ".join(capsys.readouterr().out.split())
    assert "range of lambda" in h and "critical.csv and critical.png" in h and "--specimen NAME" in h
