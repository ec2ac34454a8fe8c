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

from .errors import InputError
from .lazy import pandas as pd

__all__ = ["check_file_target", "check_table_target", "check_figure_target", "check_folder_target", "RowWriter", "progress_bar",
           "FIGURE_SUFFIXES", "write_bytes", "write_text", "write_table", "write_json", "save_figure",
           "is_regular_target", "TEMP_MARK"]

TEMP_MARK = ".rodnlp-tmp-"
"""The mark of rodnlp's temporary files (``.<name>.rodnlp-tmp-<pid>-<thread>``): a study folder's
clean-up removes only files that carry it."""

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def _make_folder(folder: str, argument: str) -> None:
    try:
        os.makedirs(folder, exist_ok=True)
    except FileExistsError:
        raise InputError(f"`{argument}`: {folder!r} exists and is not a folder.", argument=argument) from None
    except OSError as e:
        raise InputError(f"`{argument}`: cannot create the folder {folder!r} ({e.strerror}).",
                         argument=argument) from None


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
    folder = os.path.dirname(os.path.abspath(p))
    _make_folder(folder, argument)
    if not os.access(folder, os.W_OK) or (os.path.exists(p) and not os.access(p, os.W_OK)):
        raise InputError(f"`{argument}` {p!r} cannot be written (no permission).", argument=argument)
    return p


OTHER_TABLE_FORMATS = (".parquet", ".pq", ".feather", ".arrow", ".xlsx", ".xls", ".ods", ".json", ".h5",
                       ".hdf5", ".hdf", ".pkl", ".pickle", ".npy", ".npz", ".mat", ".nc") + FIGURE_SUFFIXES
"""Suffixes that name another format than the CSV text rodnlp's tables are written as."""


def check_table_target(path, argument: str) -> str:
    """:func:`check_file_target` for a CSV table: a name whose suffix says another format
    (``x.parquet``, ``x.xlsx``, ``x.png``) is refused rather than given CSV text."""
    p = check_file_target(path, argument)
    suffix = os.path.splitext(p)[1].lower()
    if suffix in OTHER_TABLE_FORMATS:
        raise InputError(f"`{argument}` {p!r}: tables are written as CSV text, not {suffix}; give a "
                         "name ending in .csv (or .txt, .dat).", argument=argument)
    return p


def check_figure_target(path, argument: str) -> str:
    """:func:`check_file_target` for a figure (png, pdf, svg, jpg)."""
    return check_file_target(path, argument, FIGURE_SUFFIXES)


def check_folder_target(path, argument: str) -> str:
    """A folder that will be written into: created if missing; refused if it is a file or
    cannot be written.  Returns the path; InputError otherwise."""
    if path is None or not isinstance(path, (str, os.PathLike)):
        raise InputError(f"`{argument}` must be a folder path, got {path!r}.", argument=argument)
    p = os.fspath(path)
    if not p.strip():
        raise InputError(f"`{argument}` must be a folder path, got an empty string.", argument=argument)
    if os.path.exists(p) and not os.path.isdir(p):
        raise InputError(f"`{argument}` {p!r} is a file; give a folder (it is created if missing).",
                         argument=argument)
    _make_folder(p, argument)
    if not os.access(p, os.W_OK):
        raise InputError(f"`{argument}` {p!r} cannot be written (no permission).", argument=argument)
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


def write_bytes(path, data: bytes) -> str:
    """Write ``data`` to ``path`` by what it is (module docstring); returns the path."""
    p = os.fspath(path)
    if os.path.isdir(p):
        raise InputError(f"cannot write {p!r}: it is a folder.", argument=p)
    if not is_regular_target(p):
        try:
            with open(p, "wb") as fh:           # a FIFO or a device: write through, never replace
                fh.write(data)
        except OSError as e:
            raise _fail(p, e) from None
        return p
    real = os.path.realpath(p)                 # a link: replace the file it points to
    folder, name = os.path.split(real)
    tmp = os.path.join(folder, f".{name}{TEMP_MARK}{os.getpid()}-{threading.get_ident()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, real)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise _fail(p, e) from None
    return p


def write_text(path, text: str) -> str:
    """:func:`write_bytes` of UTF-8 text."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path, obj) -> str:
    """:func:`write_bytes` of an indented JSON document."""
    return write_text(path, json.dumps(obj, indent=2) + "\n")


def write_table(path, df: "pd.DataFrame") -> str:
    """A DataFrame as CSV through :func:`write_bytes` (no index)."""
    return write_text(path, df.to_csv(index=False))


def save_figure(fig, path, **kwargs) -> str:
    """A matplotlib figure saved through :func:`write_bytes` (the format from the suffix)."""
    buf = io.BytesIO()
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kwargs)
    return write_bytes(path, buf.getvalue())


class RowWriter:
    """A CSV table written as its rows arrive.

    To a plain file: the new rows are appended; when earlier rows changed (a sweep corrected the
    stability of rows behind a located change) the whole table is rewritten atomically.  To
    anything else (a FIFO, a device) nothing can be rewritten, so the table is written through
    once, whole, by :meth:`close`."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = os.fspath(path)
        self.written = 0
        self.regular = is_regular_target(self.path)
        self.rows: list[dict] = []

    def write(self, rows: list[dict], rewrite: bool = False) -> None:
        self.rows = rows
        if not self.regular:
            return
        if rewrite or self.written == 0:
            write_table(self.path, pd.DataFrame(rows))
        else:
            try:
                with open(self.path, "a") as fh:
                    fh.write(pd.DataFrame(rows[self.written:]).to_csv(header=False, index=False))
            except OSError as e:
                raise _fail(self.path, e) from None
        self.written = len(rows)

    def close(self) -> None:
        """Write a non-regular target's table (a plain file is already complete)."""
        if not self.regular and self.rows:
            write_table(self.path, pd.DataFrame(self.rows))


def progress_bar(total: int, show: bool | None, desc: str, unit: str = "pt"):
    """A tqdm progress bar on stderr, or None: ``show`` None shows it on a terminal for 20 steps
    or more."""
    if show is None:
        show = total >= 20 and sys.stderr.isatty()
    if not show:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is a dependency; stay usable without it
        return None
    return tqdm(total=total, unit=unit, desc=desc, leave=False)
