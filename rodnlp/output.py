"""Writing results: output targets checked before any work, files written by what they are,
tables written row by row, progress bars on long runs.

Every file rodnlp writes goes through :func:`write_bytes` (and :func:`write_text`,
:func:`write_table`, :func:`write_json`, :func:`save_figure` on top of it), so the same rules
hold everywhere:

* a target is checked before the work starts (:func:`check_file_target`,
  :func:`check_folder_target`): a folder where a file is wanted, an unwritable path, an empty
  name are refused with an :class:`~rodnlp.InputError` naming the argument;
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

__all__ = ["check_file_target", "check_table_target", "check_figure_target", "check_folder_target", "RowWriter", "progress_bar",
           "FIGURE_SUFFIXES", "write_bytes", "write_text", "write_table", "write_json", "save_figure",
           "is_regular_target", "TEMP_MARK", "table_meta", "split_diagnostics", "diagnostics_path",
           "write_split_table", "COMMAND", "TABLE_FORMATS", "Progress", "INPUTS", "check_apart",
           "check_twins", "twin_paths", "file_id", "CSV_SUFFIXES", "special_path"]

TEMP_MARK = ".rodnlp-tmp-"
"""The mark of rodnlp's temporary files (``.<name>.rodnlp-tmp-<pid>-<thread>``): a study folder's
clean-up removes only files that carry it."""

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
COMMAND: ContextVar[str | None] = ContextVar("rodnlp_command", default=None)
"""The command line being run (set by ``rodnlp``), recorded in every table's metadata."""


def _check_folder_chain(folder: str, argument: str) -> None:
    """The folder ``folder`` can be made and written: it is a writable folder, or the nearest
    part of its path that exists is one (nothing is created here: a refused input leaves no
    trace; :func:`write_bytes` creates missing folders when it writes)."""
    p = os.path.abspath(folder)
    while not os.path.lexists(p):
        p = os.path.dirname(p)
    if not os.path.isdir(p):
        what = "exists and is not a folder" if p == os.path.abspath(folder) else f"is below {p!r}, a file"
        raise InputError(f"`{argument}`: {folder!r} {what}.", argument=argument)
    if not os.access(p, os.W_OK | os.X_OK):
        raise InputError(f"`{argument}` {folder!r} cannot be written (no permission in {p!r}).", argument=argument)


def _make_folder(folder: str) -> None:
    """Create ``folder`` (and the folders above it) for a file about to be written."""
    if folder and not os.path.isdir(folder):
        os.makedirs(folder, exist_ok=True)


def check_file_target(path, argument: str, suffixes: tuple[str, ...] | None = None) -> str:
    """A file that will be written: not empty, not a folder, a known suffix if asked, and
    writable (its folder is created if missing).  Returns the path; InputError otherwise."""
    if path is None or not isinstance(path, (str, os.PathLike)):
        raise InputError(f"`{argument}` must be a file path, got {path!r}.", argument=argument)
    p = os.fspath(path)
    if not p.strip():
        raise InputError(f"`{argument}` must be a file path, got an empty string.", argument=argument)
    if p == "-":
        raise InputError(f"`{argument}` '-': rodnlp prints its report on standard output and writes "
                         "results to files; give a file name.", argument=argument)
    if os.path.isdir(p):
        raise InputError(f"`{argument}` {p!r} is a folder; give a file name.", argument=argument)
    if suffixes is not None and not p.lower().endswith(suffixes):
        raise InputError(f"`{argument}` {p!r} must end with one of {', '.join(suffixes)}.", argument=argument)
    if p.endswith(os.sep) or (os.altsep and p.endswith(os.altsep)):
        raise InputError(f"`{argument}` {p!r} ends with a folder separator; give a file name.", argument=argument)
    _check_folder_chain(os.path.dirname(os.path.abspath(p)), argument)
    if os.path.exists(p) and not os.access(p, os.W_OK):
        raise InputError(f"`{argument}` {p!r} cannot be written (no permission).", argument=argument)
    return p


TABLE_FORMATS = {".parquet": ("Parquet", "pyarrow"), ".nc": ("netCDF", "xarray")}
"""Table formats other than CSV, chosen by the file's suffix, and the optional package each needs
(``pip install "rodnlp[formats]"``)."""
OTHER_TABLE_FORMATS = (".pq", ".feather", ".arrow", ".xlsx", ".xls", ".ods", ".json", ".h5",
                       ".hdf5", ".hdf", ".pkl", ".pickle", ".npy", ".npz", ".mat") + FIGURE_SUFFIXES
"""Suffixes that name a format rodnlp does not write tables in."""


CSV_SUFFIXES = (".csv", ".txt", ".dat", "")
"""Names a CSV table may have (no suffix: ``/dev/stdout``, a FIFO)."""


def check_table_target(path, argument: str, twins: tuple[str, ...] = ("meta",)) -> str:
    """:func:`check_file_target` for a table: CSV text (``.csv``, ``.txt``, ``.dat`` or no
    suffix), or Parquet (``.parquet``) or netCDF (``.nc``) by the suffix when their package is
    installed; any other suffix (``x.xlsx``, ``x.png``, ``study.toml``) is refused rather than
    given CSV text.  ``twins``: the files written beside it ("meta": ``<path>.meta.json``,
    "diagnostics": :func:`diagnostics_path`, "special": :func:`special_path`), checked like it
    (:func:`check_twins`)."""
    p = check_file_target(path, argument)
    suffix = os.path.splitext(p)[1].lower()
    if suffix in TABLE_FORMATS:
        name, package = TABLE_FORMATS[suffix]
        _check_format_package(p, argument, name, package)
    elif suffix not in CSV_SUFFIXES and is_regular_target(p):      # a FIFO or a device: CSV text, any name
        raise InputError(f"`{argument}` {p!r}: tables are written as CSV text (.csv), Parquet (.parquet) or netCDF "
                         f"(.nc), not {suffix}; give a name ending in .csv, .parquet or .nc.", argument=argument)
    check_twins(p, argument, twins)
    return p


def _check_format_package(p: str, argument: str, name: str, package: str) -> None:
    """The package that writes ``name`` works (imported, and for netCDF its engine too): found
    before the work, not after it."""
    try:
        __import__(package)
        if package == "xarray":
            import netCDF4  # noqa: F401  (xarray's engine for .nc; a broken install fails here)
    except Exception as e:                      # ImportError, or a broken binary install
        raise InputError(f"`{argument}` {p!r}: writing {name} needs {package} and netCDF4, which do not load "
                         f"({type(e).__name__}: {str(e)[:120]}): pip install 'rodnlp[formats]' (or give a name "
                         "ending in .csv).", argument=argument) from None


def twin_paths(path: str, twins: tuple[str, ...]) -> list[str]:
    """The files rodnlp writes beside the table ``path`` (a plain file's only)."""
    out = []
    for kind, name in (("diagnostics", diagnostics_path(path)), ("special", special_path(path))):
        if kind in twins:
            out += [name] + ([name + ".meta.json"] if not name.lower().endswith(tuple(TABLE_FORMATS)) else [])
    if "meta" in twins and not path.lower().endswith(tuple(TABLE_FORMATS)):
        out.append(path + ".meta.json")
    return out


def _ours(path: str) -> bool:
    """Whether the existing plain file ``path`` was written by rodnlp: a metadata file that
    says so, a table whose metadata file (or embedded metadata) says so."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(1 << 20)
    except OSError:
        return False
    if path.endswith(".meta.json"):
        return b'"rodnlp_version"' in head
    if path.lower().endswith(tuple(TABLE_FORMATS)):
        try:
            with open(path, "rb") as fh:
                return b"rodnlp_version" in fh.read(64 << 20)
        except OSError:
            return False
    return os.path.isfile(path + ".meta.json") and _ours(path + ".meta.json")


def check_twins(path: str, argument: str, twins: tuple[str, ...] = ("meta",)) -> None:
    """The files written beside ``path`` (:func:`twin_paths`) are checked like it, and named:
    none may be a folder, a FIFO or a device (rodnlp would wait on it), and one that exists
    must have been written by rodnlp (a file of the user's that happens to have a twin's name
    is never replaced)."""
    if not is_regular_target(path):
        return                                    # a FIFO or device table is written alone
    for t in twin_paths(path, twins):
        if not os.path.lexists(t):
            continue
        why = None
        if os.path.isdir(t):
            why = "a folder"
        elif not is_regular_target(t):
            why = "a FIFO or a device (rodnlp would wait on it)"
        elif not _ours(t):
            why = "a file rodnlp did not write"
        if why:
            raise InputError(f"`{argument}` {path!r}: rodnlp also writes {t!r} beside it, and that is {why}; "
                             f"move it or choose another name for `{argument}`.", argument=argument)


def check_apart(outputs: list[tuple[str, str]], inputs: list[tuple[str, object]]) -> None:
    """No output is an input: each output path (argument, path), and the files written beside
    it, against each input file (argument, path); an InputError naming both otherwise."""
    ids = {}
    for arg, path in inputs:
        if isinstance(path, (str, os.PathLike)):
            fid = file_id(path)
            if fid is not None:
                ids[fid] = (arg, os.fspath(path))
    for arg, path in outputs:
        fid = file_id(path)
        if fid in ids:
            iarg, ipath = ids[fid]
            raise InputError(f"`{arg}` would write {os.fspath(path)!r}, which is the `{iarg}` input {ipath!r}; "
                             f"choose another `{arg}`.", argument=arg)


def check_figure_target(path, argument: str) -> str:
    """:func:`check_file_target` for a figure (png, pdf, svg, jpg)."""
    return check_file_target(path, argument, FIGURE_SUFFIXES)


def check_folder_target(path, argument: str) -> str:
    """A folder that will be written into (created when the first file is written, not here);
    refused if it is a file, below a file, or cannot be written.  Returns the path;
    InputError otherwise."""
    if path is None or not isinstance(path, (str, os.PathLike)):
        raise InputError(f"`{argument}` must be a folder path, got {path!r}.", argument=argument)
    p = os.fspath(path)
    if not p.strip():
        raise InputError(f"`{argument}` must be a folder path, got an empty string.", argument=argument)
    if os.path.exists(p) and not os.path.isdir(p):
        raise InputError(f"`{argument}` {p!r} is a file; give a folder (it is created if missing).",
                         argument=argument)
    _check_folder_chain(p, argument)
    return p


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

