"""The written sensitivity report of ``rodnlp sensitivity``: the tidy table with units,
every output's ranking, a tornado chart per output and a Markdown report."""

from __future__ import annotations

import math
import os

import numpy as np

from ..analysis.ranking import derivative_unit, groups, ranked, report_text, state_lines, unit_of, where
from ..lazy import pandas as pd
from ..output import save_figure, write_table, write_text
from .markdown import markdown_table as _markdown

__all__ = ["write_report"]


def write_report(s, outdir: str) -> str:
    """``sensitivity.csv`` (tidy, with units), ``ranked.csv`` (every output's ranking),
    ``tornado.png`` (a chart per output) and ``report.md`` in ``outdir``; returns the text to print."""
    from .. import plot
    import matplotlib.pyplot as plt
    os.makedirs(outdir, exist_ok=True)
    spec = s.specimen is not None
    tab = s.table.copy()
    tab.insert(tab.columns.get_loc("value") + 1, "output_unit", [unit_of(o, False) for o in tab["output"]])
    tab.insert(tab.columns.get_loc("input_value") + 1, "input_unit", [unit_of(x, spec) for x in tab["input"]])
    tab.insert(tab.columns.get_loc("derivative") + 1, "derivative_unit",
               [derivative_unit(o, x, spec) for o, x in zip(tab["output"], tab["input"])])
    from ..output import table_meta
    meta = table_meta(scene=s.eq.scene, specimen=s.specimen, rcond=s.rcond, singular=s.singular, vogel=s.vogel)
    write_table(os.path.join(outdir, "sensitivity.csv"), tab, meta)
    outs = list(dict.fromkeys(s.table["output"]))
    ranks = pd.concat([ranked(s, o).assign(output=o, rank=lambda d: np.arange(1, len(d) + 1)) for o in outs],
                      ignore_index=True)
    ranks["inputs"] = ranks["inputs"].map(" ".join)
    write_table(os.path.join(outdir, "ranked.csv"),
                ranks[["output", "rank", "label", "elasticity", "derivative", "unit", "input_value", "input_unit"]],
                meta)
    cols = 3
    rows = int(math.ceil(len(outs) / cols))
    n_in = len(ranked(s, outs[0]))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, (0.36 * n_in + 1.3) * rows), squeeze=False)
    for ax, o in zip(axes.ravel(), outs):
        plot.sensitivity(s, o, ax=ax)
        u = unit_of(o, False)
        ax.set_title(f"{o} = {ranked(s, o).attrs['value']:.4g}" + ("" if u == "1" else f" {u}"), fontsize=10)
        ax.set_xlabel("d ln(output) / d ln(input)", fontsize=9)
    for ax in axes.ravel()[len(outs):]:
        ax.set_visible(False)
    g = groups(s)
    fig.suptitle(f"Elasticities at {where(s)}" + (f"\n{', '.join(g[0])} act only through $C_Y$ (one bar)"
                                                    if g else ""), fontsize=11)
    fig.tight_layout()
    save_figure(fig, os.path.join(outdir, "tornado.png"), dpi=110)
    plt.close(fig)
    md = ["# Sensitivity report\n", f"{where(s)}\n"] + [f"- {x}" for x in state_lines(s)] + [
        "- method: implicit-function theorem on the collocation equations (exact derivatives of the "
        "discrete solution)",
        "- elasticity = d ln(output) / d ln(input): +0.5 means 1 % more of the input gives 0.5 % more of the output",
    ] + [f"- {', '.join(grp)} act only through C_Y (their elasticities are equal for every output); they are "
         "shown as one row" for grp in g] + ["", "![tornado charts](tornado.png)", ""]
    for o in outs:
        r = ranked(s, o)
        u = unit_of(o, False)
        md += [f"## {o} = {r.attrs['value']:.6g} {'' if u == '1' else u}\n",
               _markdown(r[["label", "elasticity", "derivative", "unit", "input_value", "input_unit"]]
                         .rename(columns={"label": "input", "unit": "derivative unit"}), index=False), ""]
    write_text(os.path.join(outdir, "report.md"), "\n".join(md))
    return report_text(s) + (f"\n\nwritten sensitivity.csv (tidy, with units), ranked.csv, tornado.png and report.md "
                             f"to {outdir}")
