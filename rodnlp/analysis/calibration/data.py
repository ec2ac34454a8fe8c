"""Measurements to calibrate against: one row per measured value, checked row by row.

Columns (a CSV file or a DataFrame): ``psi0`` (deg), ``U`` (m/s), ``quantity``, ``value`` and,
optionally, ``std`` (the measurement's standard deviation, same unit as the value).
``quantity`` is one of a sweep's dimensional columns: drag_N, x_tip_mm, y_tip_mm, z_tip_mm,
torque_Nm.  Without ``std`` the fit is unweighted and the residual variance estimates the
noise (so all rows should then be of one quantity, or of comparable size).
"""

from __future__ import annotations

import io
import math
import os

import numpy as np

from ...checks import input_text
from ...errors import InputError
from ...lazy import pandas as pd

__all__ = ["QUANTITIES", "COLUMNS", "read_measurements"]

QUANTITIES = ("drag_N", "x_tip_mm", "y_tip_mm", "z_tip_mm", "torque_Nm")
"""What can be measured: the SI columns of a specimen's sweep."""
COLUMNS = ("psi0", "U", "quantity", "value", "std")
MIN_RELATIVE_STD = 1e-9
"""A std below this fraction of the largest |value| of its quantity is refused."""
MAX_ROWS = 100_000


def _fail(source: str, row: int | None, column: str | None, msg: str) -> InputError:
    where = source + (f", row {row}" if row is not None else "") + (f", column `{column}`" if column else "")
    return InputError(f"{where}: {msg}", argument=column or "data")


def _number(source, row, col, v, *, lo=None, hi=None, lo_open=False) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise _fail(source, row, col, f"expected a number, got {v!r}.") from None
    if isinstance(v, bool) or not math.isfinite(x):
        raise _fail(source, row, col, f"expected a finite number, got {v!r}.")
    if lo is not None and (x <= lo if lo_open else x < lo):
        raise _fail(source, row, col, f"must be {'>' if lo_open else '>='} {lo:g}, got {x:g}.")
    if hi is not None and x > hi:
        raise _fail(source, row, col, f"must be <= {hi:g}, got {x:g}.")
    return x


def read_measurements(data, source: str | None = None) -> pd.DataFrame:
    """The measurements as a checked DataFrame (columns psi0, U, quantity, value, std; std NaN
    where none was given), from a CSV path or a DataFrame.  Every bad row is an InputError
    naming the file (or ``source``), the row (as a spreadsheet counts it: the header is row 1)
    and the column."""
    if isinstance(data, (str, os.PathLike)):
        source = source or os.fspath(data)
        text = input_text(data, "measurements", argument="data")
        try:
            df = pd.read_csv(io.StringIO(text))
        except (OSError, ValueError, UnicodeDecodeError) as e:
            raise InputError(f"cannot read the measurements file {source!r}: {e}", argument="data") from None
    elif isinstance(data, pd.DataFrame):
        source, df = source or "the measurements", data.copy()
    else:
        raise InputError(f"`data` must be a CSV path or a DataFrame, got {type(data).__name__}.", argument="data")
    missing = [c for c in COLUMNS[:-1] if c not in df.columns]
    if missing:
        raise _fail(source, None, missing[0], f"the column is missing; expected {', '.join(COLUMNS)} "
                    "(std optional).")
    extra = [c for c in df.columns if c not in COLUMNS]
    if extra:
        raise _fail(source, None, str(extra[0]), f"unknown column; expected {', '.join(COLUMNS)}.")
    if len(df) == 0:
        raise _fail(source, None, None, "no measurements.")
    if len(df) > MAX_ROWS:
        raise _fail(source, None, None, f"{len(df)} rows; at most {MAX_ROWS}.")
    has_std = "std" in df.columns and df["std"].notna().any()
    rows = []
    for i, r in enumerate(df.to_dict("records")):
        row = i + 2
        q = r["quantity"]
        if q not in QUANTITIES:
            raise _fail(source, row, "quantity", f"{q!r} is not one of {', '.join(QUANTITIES)}.")
        out = {"psi0": _number(source, row, "psi0", r["psi0"], lo=0.0, hi=90.0),
               "U": _number(source, row, "U", r["U"], lo=0.0, lo_open=True),
               "quantity": q, "value": _number(source, row, "value", r["value"]), "std": math.nan}
        if has_std:
            s = r.get("std")
            if s is None or (isinstance(s, float) and math.isnan(s)):
                raise _fail(source, row, "std", "missing: give every row a std, or none (unweighted).")
            out["std"] = _number(source, row, "std", s, lo=0.0, lo_open=True)
        rows.append(out)
    out = pd.DataFrame(rows, columns=list(COLUMNS))
    if has_std:                       # 1/std weights the residuals: it must be a plausible precision
        scale = out.groupby("quantity")["value"].transform(lambda v: v.abs().max())
        tiny = np.flatnonzero((out["std"] < MIN_RELATIVE_STD * scale).to_numpy() & (scale > 0).to_numpy())
        if len(tiny):
            i = int(tiny[0])
            raise _fail(source, i + 2, "std", f"{out['std'][i]:g} is below {MIN_RELATIVE_STD:g} of the largest "
                        f"|value| of {out['quantity'][i]} ({scale[i]:g}): no measurement is that precise (the "
                        "model itself is accurate to about 1e-8); give the measurement's real standard deviation.")
    dup = out.duplicated(["psi0", "U", "quantity"], keep=False)
    if dup.any():
        i = int(np.flatnonzero(dup.to_numpy())[1])
        raise _fail(source, i + 2, "quantity", "repeats an earlier row's psi0, U and quantity; average "
                    "repeated measurements into one row with their std.")
    return out
