"""Markdown for the written reports."""

from __future__ import annotations

import numpy as np

from ..lazy import pandas as pd

__all__ = ["markdown_table"]


def markdown_table(df: pd.DataFrame, index: bool = True) -> str:
    """A DataFrame as a GitHub Markdown table (numbers to 6 significant digits)."""
    def cell(v) -> str:
        return f"{v:.6g}" if isinstance(v, (float, np.floating)) else str(v)
    cols = ([df.index.name or ""] if index else []) + [str(c) for c in df.columns]
    rows = [([cell(i)] if index else []) + [cell(v) for v in r] for i, r in zip(df.index, df.to_numpy())]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    return "\n".join(out + ["| " + " | ".join(r) + " |" for r in rows])
