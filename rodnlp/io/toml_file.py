"""Reading TOML problem files, with errors that name the file, the line and the key.

Shared by the design files (:mod:`.design_file`) and the study files (:mod:`.study_file`).
"""

from __future__ import annotations

import re
import sys

from ..checks import input_text
from ..errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["read_toml", "toml_error", "at", "nth_header", "line_after"]


def _line_of(text: str, table: str | None, key: str) -> int | None:
    """Line number (1-based) of ``key =`` inside ``[table]`` (or anywhere if table is None)."""
    current = None
    for n, line in enumerate(text.splitlines(), 1):
        m = re.match(r"\s*\[\[?\s*([A-Za-z_]+)\s*\]\]?", line)
        if m:
            current = m.group(1)
            if (table is not None and key is None and current == table) or \
                    (table is None and current == key):
                return n
            continue
        if (table is None or current == table) and re.match(rf"\s*{re.escape(key)}\s*=", line):
            return n
    return None


def toml_error(path: str, text: str, table: str | None, key: str | None, msg: str) -> InputError:
    """An InputError naming the file, the line (where found) and the key `table.key`."""
    line = _line_of(text, table, key) if key else _line_of(text, table, None) if table else None
    where = f"{path}" + (f", line {line}" if line else "")
    k = f"{table}.{key}" if table and key else (table or key or "")
    return InputError(f"{where}: `{k}`: {msg}", argument=k or None)


def at(path: str, text: str, table: str, key: str, check) -> None:
    """Run ``check()``; turn its InputError into one naming the file, line and key."""
    try:
        check()
    except InputError as e:
        raise toml_error(path, text, table, key, str(e)) from None


def nth_header(text: str, table: str, n: int) -> int | None:
    """Line (1-based) of the n-th ``[[table]]`` header."""
    k = -1
    for i, line in enumerate(text.splitlines(), 1):
        if re.match(rf"\s*\[\[\s*{table}\s*\]\]", line):
            k += 1
            if k == n:
                return i
    return None


def line_after(text: str, start: int | None, key: str) -> int | None:
    """Line of ``key =`` after line ``start`` (before the next table header)."""
    if start is None:
        return None
    for i, line in enumerate(text.splitlines()[start:], start + 1):
        if re.match(r"\s*\[", line):
            return None
        if re.match(rf"\s*{re.escape(key)}\s*=", line):
            return i
    return None


def read_toml(path: str, what: str) -> tuple[str, dict]:
    """The text and the parsed tables of a TOML file, or an InputError naming the file
    (and, for syntax errors, tomllib's line and column)."""
    text = input_text(path, what, argument="file")
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path}: not valid TOML: {e}") from None
