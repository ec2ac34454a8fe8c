"""The Vogel exponent of a sweep over a range of loads (:func:`vogel`).

The drag of a reconfiguring rod grows like U^(2 + theta): theta = 0 for a rigid body, -2/3 for a
flexible plate at large load.  Since R = F / F_rigid and C_Y ~ U^2, theta = d ln R / d ln U =
2 d ln R / d ln C_Y.  Over a range it is fitted as twice the least-squares slope of ln R against
ln C_Y (as the paper's Table 3), with a Student-t interval from the slope's standard error; the
local exponent (exact where the table has it: ``vogel`` of a sensitivity sweep; else centred
differences of ln R between rows) says how far from a power law the drag is over that range.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..checks import real
from ..errors import InputError
from ..lazy import pandas as pd

__all__ = ["vogel", "Vogel"]


@dataclass(frozen=True)
class Vogel:
    """The Vogel exponent of a sweep over a range.

    Attributes
    ----------
    exponent : float
        Twice the least-squares slope of ln R against ln C_Y over the range.
    low, high : float
        Its interval at ``level`` (Student t, n - 2 degrees of freedom; the scatter about the
        straight line: how far the drag is from one power law, the table's values being exact).
    level : float
    local_min, local_max : float
        The range of the local exponent 2 d ln R / d ln C_Y over the rows in the range.
    local : str
        "exact" (the table's ``vogel`` column) or "differences" (centred, between rows).
    cauchy_min, cauchy_max : float
        The rows' range of C_Y (and ``speed_min``, ``speed_max`` in m/s where the table has U).
    points : int
    """

    exponent: float
    low: float
    high: float
    level: float
    local_min: float
    local_max: float
    local: str
    cauchy_min: float
    cauchy_max: float
    points: int
    speed_min: float = math.nan
    speed_max: float = math.nan

    def _repr_html_(self) -> str:
        import html
        return f"<p>{html.escape(str(self))}</p>"

    def __str__(self) -> str:
        where = f"C_Y {self.cauchy_min:.4g}-{self.cauchy_max:.4g}"
        if math.isfinite(self.speed_min):
            where += f" (U {self.speed_min:.4g}-{self.speed_max:.4g} m/s)"
        return (f"Vogel exponent {self.exponent:.4f} [{self.low:.4f}, {self.high:.4f}] at {100 * self.level:g} % "
                f"over {where}, {self.points} points; local exponent {self.local_min:.4f} to "
                f"{self.local_max:.4f} ({self.local})")


def _table(table) -> "pd.DataFrame":
    if isinstance(table, (str, os.PathLike)):
        p = os.fspath(table)
        suffix = os.path.splitext(p)[1].lower()
        try:
            if suffix == ".parquet":
                return pd.read_parquet(p)
            if suffix == ".nc":
                import xarray as xr
                with xr.open_dataset(p) as ds:
                    return ds.to_dataframe().reset_index()
            from ..checks import input_text
            import io
            return pd.read_csv(io.StringIO(input_text(p, "table", argument="table")))
        except InputError:
            raise
        except (OSError, ValueError, ImportError) as e:
            raise InputError(f"cannot read the table {p!r}: {e}", argument="table") from None
    if not isinstance(table, pd.DataFrame):
        raise InputError(f"`table` must be a sweep's DataFrame or a table file, got {type(table).__name__}.",
                         argument="table")
    return table


def vogel(table, *, above: float | None = None, below: float | None = None, level: float = 0.95) -> Vogel:
    """The Vogel exponent theta = 2 d ln R / d ln C_Y of a sweep over above <= C_Y <= below.

    Parameters
    ----------
    table : DataFrame or path
        A sweep's table (columns ``cauchy`` and ``R``; a sensitivity sweep's ``vogel`` is used
        for the local exponent), or its file (CSV, Parquet, netCDF).
    above, below : float, optional
        The range of C_Y (default: the whole table).
    level : float
        Of the interval (default 95 %).

    Returns
    -------
    Vogel
        The fitted exponent with its interval, and the range of the local exponent.

    Examples
    --------
    >>> import numpy as np, pandas as pd, rodnlp
    >>> c = np.geomspace(100, 1000, 10)
    >>> v = rodnlp.vogel(pd.DataFrame({"cauchy": c, "R": 0.89 * c ** (-1 / 3)}))
    >>> round(v.exponent, 6), round(v.local_min, 6)
    (-0.666667, -0.666667)
    """
    df = _table(table)
    missing = [c for c in ("cauchy", "R") if c not in df]
    if missing:
        raise InputError(f"`table` has no column {missing[0]!r}: give a sweep's table (columns cauchy and R).",
                         argument="table")
    lo = -math.inf if above is None else real("above", above, lo=0.0, lo_open=True)
    hi = math.inf if below is None else real("below", below, lo=0.0, lo_open=True)
    if not lo < hi:
        raise InputError(f"`above` ({lo:g}) must be below `below` ({hi:g}).", argument="above")
    level = real("level", level, lo=0.5, hi=1.0, hi_open=True)
    c, R = df["cauchy"].to_numpy(float), df["R"].to_numpy(float)
    sel = (c >= lo * (1 - 1e-12)) & (c <= hi * (1 + 1e-12)) & (c > 0) & (R > 0) & np.isfinite(R)
    if sel.sum() < 3:
        raise InputError(f"the table has {int(sel.sum())} rows with C_Y in [{lo:g}, {hi:g}] and R > 0; a Vogel "
                         "exponent with an interval needs at least 3.", argument="above")
    order = np.argsort(c[sel])
    x, y = np.log(c[sel][order]), np.log(R[sel][order])
    if np.ptp(x) == 0:
        raise InputError("the rows in the range all have the same C_Y.", argument="table")
    A = np.vstack([x, np.ones_like(x)]).T
    (slope, icept), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - (slope * x + icept)
    n = len(x)
    se = math.sqrt(float(resid @ resid) / (n - 2) / float(((x - x.mean()) ** 2).sum()))
    from ..lazy import scipy_stats as stats
    q = float(stats.t.ppf(0.5 + level / 2, n - 2))
    if "vogel" in df and np.all(np.isfinite(df["vogel"].to_numpy(float)[sel])):
        loc, how = df["vogel"].to_numpy(float)[sel], "exact"
    else:
        loc, how = 2.0 * np.gradient(y, x), "differences"
    U = df["U"].to_numpy(float)[sel] if "U" in df else None
    return Vogel(2.0 * slope, 2.0 * (slope - q * se), 2.0 * (slope + q * se), level, float(np.min(loc)),
                 float(np.max(loc)), how, float(np.exp(x[0])), float(np.exp(x[-1])), n,
                 float(np.min(U)) if U is not None else math.nan, float(np.max(U)) if U is not None else math.nan)
