"""Writing results: output targets checked before any work, files written by what they are,
tables written row by row, progress bars on long runs.

Every file rodnlp writes goes through :func:`write_bytes` (and :func:`write_text`,
:func:`write_table`, :func:`write_json`, :func:`save_figure` on top of it), so the same rules
hold everywhere:

* a target is checked before the work starts (:mod:`rodnlp.targets`): a folder where a file is
  wanted, an unwritable path, an empty name are refused with an :class:`~rodnlp.InputError`
  naming the argument;
* a plain file (or a name that does not exist yet) is replaced atomically: written to a
  temporary file beside it, unique to the process and thread, then renamed over it, so it is
  whole or absent;
* a symbolic link is followed: the file it points to is replaced and the link stays;
* anything else (a FIFO, a character device such as /dev/null, a terminal) is written
  through: opened and written in place, never replaced;
* a failure to write (a full disk, a closed pipe, a read-only place) is an
  :class:`~rodnlp.InputError` naming the path and the reason, not a traceback.
"""

from __future__ import annotations

import io
import json
import os
import stat
import sys
import threading
from contextvars import ContextVar

from .errors import InputError
from .lazy import pandas as pd

__all__ = ["RowWriter", "progress_bar", "FIGURE_SUFFIXES", "write_bytes", "write_text", "write_table", "write_json",
           "save_figure", "is_regular_target", "TEMP_MARK", "table_meta", "split_diagnostics", "diagnostics_path",
           "special_path", "write_split_table", "COMMAND", "TABLE_FORMATS", "Progress", "INPUTS", "file_id",
           "in_notebook"]

TEMP_MARK = ".rodnlp-tmp-"
"""The mark of rodnlp's temporary files (``.<name>.rodnlp-tmp-<pid>-<thread>``): a study folder's
clean-up removes only files that carry it."""

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
COMMAND: ContextVar[str | None] = ContextVar("rodnlp_command", default=None)
"""The command line being run (set by ``rodnlp``), recorded in every table's metadata."""


def _make_folder(folder: str) -> None:
    """Create ``folder`` (and the folders above it) for a file about to be written."""
    if folder and not os.path.isdir(folder):
        os.makedirs(folder, exist_ok=True)


TABLE_FORMATS = {".parquet": ("Parquet", "pyarrow"), ".nc": ("netCDF", "xarray")}
"""Table formats other than CSV, chosen by the file's suffix, and the optional package each needs
(``pip install "rodnlp[formats]"``)."""


def is_regular_target(path: str) -> bool:
    """True when ``path`` is a plain file or does not exist yet (after following links): such a
    target is replaced atomically; anything else is written through."""
    try:
        st = os.stat(path)
    except OSError:                 # missing, or a parent is not a folder: writing it reports why
        return True
    return stat.S_ISREG(st.st_mode)


def _fail(path: str, e: OSError) -> InputError:
    return InputError(f"cannot write {path!r}: {e.strerror or e}.", argument=path)


INPUTS: ContextVar[set | None] = ContextVar("rodnlp_inputs", default=None)
"""The files (device, inode) the running command has read (``rodnlp`` sets a set; the input
reader, :func:`rodnlp.checks.input_text`, adds to it): :func:`write_bytes` never writes over
one of them, whatever the command's own checks missed."""


def file_id(path) -> tuple[int, int] | None:
    """(device, inode) of the file ``path`` names (links followed), or None if there is none."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def write_bytes(path, data: bytes) -> str:
    """Write ``data`` to ``path`` by what it is (module docstring); returns the path.  A file
    that is replaced keeps its mode (and its owner and group where this user may set them); a
    file with other hard links is written in place, so that every link sees the new content."""
    p = os.fspath(path)
    if os.path.isdir(p):
        raise InputError(f"cannot write {p!r}: it is a folder.", argument=p)
    protected = INPUTS.get()
    if protected and file_id(p) in protected:
        raise InputError(f"refused to write {p!r}: it is an input of this command.", argument=p)
    try:
        st = os.stat(p)
    except OSError:
        st = None
    if st is not None and (not stat.S_ISREG(st.st_mode) or st.st_nlink > 1):
        try:
            with open(p, "wb") as fh:           # a FIFO, a device, a hard-linked file: write through
                fh.write(data)
        except OSError as e:
            raise _fail(p, e) from None
        return p
    real = os.path.realpath(p)                 # a link: replace the file it points to
    folder, name = os.path.split(real)
    tmp = os.path.join(folder, f".{name}{TEMP_MARK}{os.getpid()}-{threading.get_ident()}")
    try:
        _make_folder(folder)
        # a new file gets the umask's mode; a replacement is private while written, then the old mode
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0),
                     0o666 if st is None else 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if st is not None:
                _keep_owner_and_mode(fh.fileno(), st)
            os.fsync(fh.fileno())
        os.replace(tmp, real)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise _fail(p, e) from None
    return p


def _keep_owner_and_mode(fd: int, st: os.stat_result) -> None:
    """Give the new file (``fd``) the replaced file's owner and group where allowed, then its
    mode (after chown, which clears set-id bits)."""
    if hasattr(os, "fchown"):
        try:
            os.fchown(fd, st.st_uid, st.st_gid)
        except OSError:
            try:
                os.fchown(fd, -1, st.st_gid)       # a group the user is in
            except OSError:
                pass
    os.fchmod(fd, stat.S_IMODE(st.st_mode))


def write_text(path, text: str) -> str:
    """:func:`write_bytes` of UTF-8 text."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path, obj) -> str:
    """:func:`write_bytes` of an indented JSON document."""
    return write_text(path, json.dumps(obj, indent=2) + "\n")


def write_table(path, df: "pd.DataFrame", meta: dict | None = None) -> str:
    """A DataFrame through :func:`write_bytes` (no index), in the format of the suffix: CSV
    text, Parquet (``.parquet``) or netCDF (``.nc``).  With ``meta`` (:func:`table_meta`) the
    table describes itself: a CSV gets the metadata file ``<path>.meta.json`` beside it (a
    plain file only), Parquet carries it in its schema (key ``rodnlp``, and each field its
    unit), netCDF in its attributes (``units`` and ``long_name`` of every variable)."""
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    full = _column_meta(df, meta) if meta is not None else None
    if suffix == ".parquet":
        return write_bytes(path, _parquet(df, full))
    if suffix == ".nc":
        return write_bytes(path, _netcdf(df, full))
    out = write_text(path, df.to_csv(index=False))
    if full is not None and is_regular_target(os.fspath(path)):
        write_json(os.fspath(path) + ".meta.json", full)
    return out


def table_meta(call: str | None = None, scene=None, specimen=None, dynamics=None, **extra) -> dict:
    """The metadata of a table rodnlp writes: its version, when, the command or call that made
    it, the scene, the specimen and the dynamics of its stability verdicts (``extra`` is
    added as given).  :func:`write_table` adds the unit, role and description of every column."""
    import datetime
    from .version import VERSION
    meta = {"rodnlp_version": VERSION,
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "call": COMMAND.get() or " ".join(x for x in (call, "from python", os.path.basename(sys.argv[0])
                                                           if sys.argv and sys.argv[0] else "") if x)}
    if scene is not None:
        meta["scene"] = {k: (list(v.values) if hasattr(v, "values") and hasattr(v, "breaks") else v)
                         for k, v in scene.as_dict().items()}
        if scene.breaks:
            meta["scene"]["breaks"] = list(scene.breaks)
    if specimen is not None:
        meta["specimen"] = specimen.to_dict()
    if dynamics is not None:
        meta["dynamics"] = dynamics.label
    meta.update(extra)
    return _jsonable(meta)


def _jsonable(obj):
    import math
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)                   # inf (a clamp), nan: JSON has no such numbers
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        return _jsonable(obj.item())
    return obj


def _column_meta(df, meta: dict) -> dict:
    from .columns import describe
    cols = {}
    for c in df.columns:
        unit, role, desc = describe(str(c))
        cols[str(c)] = {"unit": unit, "role": role, "description": desc}
    return dict(meta, rows=len(df), columns=cols)


def _parquet(df, meta) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    if meta is not None:
        fields = [f.with_metadata({"unit": meta["columns"][f.name]["unit"],
                                   "description": meta["columns"][f.name]["description"]}) for f in table.schema]
        schema = pa.schema(fields, metadata=dict(table.schema.metadata or {}, rodnlp=json.dumps(meta)))
        table = table.cast(schema)
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    return buf.getvalue().to_pybytes()


def _netcdf(df, meta) -> bytes:
    import tempfile
    import xarray as xr
    # the dimension: the swept variable (a specimen's speed U, else C_Y), so that ds.R.plot()
    # draws R against it; the diagnostics' own row index where it has one
    dim = "row" if "row" in df else "U" if "U" in df else "cauchy" if "cauchy" in df else "row"
    data = {}
    for c in df.columns:
        if c == dim:
            continue
        v = df[c]
        if v.dtype == object:
            v = v.astype(str)
        data[str(c)] = (dim, v.to_numpy())
    ds = xr.Dataset(data, coords={dim: df[dim].to_numpy() if dim in df else range(len(df))})
    if meta is not None:
        for c, d in meta["columns"].items():
            if c == "row" and dim == "row":
                continue
            if d["unit"]:
                ds[c].attrs["units"] = d["unit"]
            ds[c].attrs["long_name"] = d["description"] or c
            ds[c].attrs["role"] = d["role"]
        ds.attrs.update({k: v for k, v in meta.items() if isinstance(v, (str, int, float)) and k != "columns"})
        ds.attrs["rodnlp_metadata"] = json.dumps({k: v for k, v in meta.items() if k != "columns"})
    with tempfile.TemporaryDirectory(prefix="rodnlp-nc-") as tmp:
        f = os.path.join(tmp, "t.nc")
        ds.to_netcdf(f)
        with open(f, "rb") as fh:
            return fh.read()


def split_diagnostics(df) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """(physics, diagnostics) of a table: the diagnostic columns (:mod:`rodnlp.columns`) apart,
    with ``row`` and, if present, ``cauchy`` to join them back."""
    from .columns import role
    diag = [c for c in df.columns if role(str(c)) == "diagnostic"]
    phys = df[[c for c in df.columns if c not in diag]]
    keys = [k for k in ("cauchy",) if k in df]
    d = df[keys + diag].copy()
    d.insert(0, "row", range(len(df)))
    return phys, d


def special_path(path) -> str:
    """``study.csv`` -> ``study.special.csv``: the special points beside a joined table."""
    stem, suffix = os.path.splitext(os.fspath(path))
    return f"{stem}.special{suffix or '.csv'}"


def diagnostics_path(path) -> str:
    """``r3.csv`` -> ``r3.diagnostics.csv`` (the same format as the table)."""
    stem, suffix = os.path.splitext(os.fspath(path))
    return f"{stem}.diagnostics{suffix or '.csv'}"


def write_split_table(path, df: "pd.DataFrame", meta: dict | None = None) -> list[str]:
    """The physics of ``df`` to ``path`` and its diagnostics to :func:`diagnostics_path` (a plain
    file only), both with ``meta``; returns the paths written."""
    phys, diag = split_diagnostics(df)
    out = [write_table(path, phys, None if meta is None else dict(meta, diagnostics=os.path.basename(
        diagnostics_path(path)) if diag.shape[1] > 1 and is_regular_target(os.fspath(path)) else None))]
    if diag.shape[1] > 1 and is_regular_target(os.fspath(path)):
        out.append(write_table(diagnostics_path(path), diag, meta))
    return out


def save_figure(fig, path, **kwargs) -> str:
    """A matplotlib figure saved through :func:`write_bytes` (the format from the suffix)."""
    buf = io.BytesIO()
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kwargs)
    return write_bytes(path, buf.getvalue())


class RowWriter:
    """A table written as its rows arrive, its diagnostics apart (:func:`write_split_table`)
    and its metadata beside it (``meta``, :func:`table_meta`).

    A CSV in a plain file: the new rows are appended (and the metadata file rewritten); when
    earlier rows changed (a sweep corrected the stability of rows behind a located change) the
    whole table is rewritten atomically.  Parquet and netCDF cannot be appended to: they are
    rewritten whole, atomically, at every row, so an interruption loses nothing done.  To
    anything else (a FIFO, a device) nothing can be rewritten, so the table is written through
    once, whole, by :meth:`close`."""

    def __init__(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        self.path = os.fspath(path)
        self.meta = meta
        self.written = 0
        self.regular = is_regular_target(self.path)
        self.csv = os.path.splitext(self.path)[1].lower() not in TABLE_FORMATS
        self.rows: list[dict] = []

    def write(self, rows: list[dict], rewrite: bool = False) -> None:
        self.rows = rows
        if not self.regular:
            return
        df = pd.DataFrame(rows)
        if rewrite or self.written == 0 or not self.csv:
            write_split_table(self.path, df, self.meta)
        else:
            phys, diag = split_diagnostics(df)
            try:
                with open(self.path, "a") as fh:
                    fh.write(phys.iloc[self.written:].to_csv(header=False, index=False))
                if diag.shape[1] > 1:
                    with open(diagnostics_path(self.path), "a") as fh:
                        fh.write(diag.iloc[self.written:].to_csv(header=False, index=False))
            except OSError as e:
                raise _fail(self.path, e) from None
            if self.meta is not None:
                write_json(self.path + ".meta.json", _column_meta(phys, dict(
                    self.meta, diagnostics=os.path.basename(diagnostics_path(self.path)))))
        self.written = len(rows)

    def close(self) -> None:
        """Write a non-regular target's table (a plain file is already complete)."""
        if not self.regular and self.rows:
            write_table(self.path, pd.DataFrame(self.rows))


def in_notebook() -> bool:
    """Whether this process is a Jupyter kernel (its stderr is no terminal, yet a person watches)."""
    return "ipykernel" in sys.modules


def progress_bar(total: int, show: bool | None, desc: str, unit: str = "pt"):
    """A tqdm progress bar, or None: ``show`` None shows it on a terminal or in a Jupyter
    notebook (a widget where ipywidgets is installed, else text) for 20 steps or more."""
    watched = sys.stderr.isatty() or in_notebook()
    if show is None:
        show = total >= 20 and watched if unit == "pt" else watched
    if not show:
        return None
    try:
        if in_notebook():
            try:
                import ipywidgets  # noqa: F401  (tqdm.auto's widget needs it; text otherwise)
                from tqdm.auto import tqdm
            except ImportError:
                from tqdm import tqdm
        else:
            from tqdm import tqdm
    except ImportError:  # tqdm is a dependency; stay usable without it
        return None
    return tqdm(total=total, unit=unit, desc=desc, leave=False)


class Progress:
    """A progress bar that may be off: ``with Progress(n, show, "rodnlp branch") as bar:
    bar.update()``; :func:`progress_bar` decides whether it is shown."""

    def __init__(self, total: int, show: bool | None, desc: str, unit: str = "pt") -> None:
        self.bar = progress_bar(total, show, desc, unit) if show is not False else None

    def update(self, n: int = 1, note: str | None = None) -> None:
        if self.bar is not None:
            if note:
                self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

