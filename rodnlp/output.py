"""Writing results as they come: output targets checked before any work, tables written row by
row, progress bars on long runs.

Every command and every long analysis writes through these, so the same rules hold
everywhere: a target is checked before the work starts (a folder where a file is wanted, an
unwritable path, an empty name are refused with an :class:`~rodnlp.InputError` naming the
argument), and a table written as it grows keeps every row finished before an interruption.
"""

from __future__ import annotations

import os
import sys

from .errors import InputError
from .lazy import pandas as pd

__all__ = ["check_file_target", "check_figure_target", "check_folder_target", "RowWriter", "progress_bar",
           "FIGURE_SUFFIXES"]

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
    if os.path.isdir(p):
        raise InputError(f"`{argument}` {p!r} is a folder; give a file name.", argument=argument)
    if suffixes is not None and not p.lower().endswith(suffixes):
        raise InputError(f"`{argument}` {p!r} must end with one of {', '.join(suffixes)}.", argument=argument)
    folder = os.path.dirname(os.path.abspath(p))
    _make_folder(folder, argument)
    if not os.access(folder, os.W_OK) or (os.path.exists(p) and not os.access(p, os.W_OK)):
        raise InputError(f"`{argument}` {p!r} cannot be written (no permission).", argument=argument)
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


class RowWriter:
    """A CSV table written as its rows arrive: the new row is appended; when earlier rows
    changed (a sweep corrected the stability of rows behind a located change), the whole table
    is rewritten to a temporary file and renamed over the old one."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = os.fspath(path)
        self.written = 0

    def write(self, rows: list[dict], rewrite: bool = False) -> None:
        if rewrite or self.written == 0:
            tmp = self.path + ".tmp"
            pd.DataFrame(rows).to_csv(tmp, index=False)
            os.replace(tmp, self.path)
        else:
            pd.DataFrame(rows[self.written:]).to_csv(self.path, mode="a", header=False, index=False)
        self.written = len(rows)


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
