"""Output targets checked before any work: a file, a table (and the files written beside it,
its twins), a figure, a folder; and a command's outputs against its inputs.  Nothing is created
here, so a refused command leaves no trace (:func:`rodnlp.output.write_bytes` makes missing
folders when it writes)."""

from __future__ import annotations

import os

from .errors import InputError
from .output import (FIGURE_SUFFIXES, TABLE_FORMATS, diagnostics_path, file_id, is_regular_target,
                     special_path)

__all__ = ["check_file_target", "check_table_target", "check_figure_target", "check_folder_target",
           "check_twins", "check_apart", "twin_paths", "CSV_SUFFIXES"]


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
