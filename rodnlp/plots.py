"""Figures from result tables (no solving in here)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["plot_sweep"]


def plot_sweep(df: pd.DataFrame, path: str | os.PathLike, title: str | None = None) -> None:
    """R against C_Y (log-log, with the rigid bar and the -1/3 slope) and tip positions.

    For a dimensional sweep (column ``U``) the tip positions are in mm against U.
    """
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    c, R = df["cauchy"].to_numpy(), df["R"].to_numpy()
    a.loglog(c, R, "o-", ms=3, label="rodnlp")
    a.axhline(1.0, color="0.5", lw=0.8, ls="--", label="rigid bar")
    big = c >= max(c.max() / 10, c.min())
    if big.sum() >= 2 and c.max() > 30:   # the large-load asymptote, through the last point
        c1, r1 = c[-1], R[-1]
        a.loglog(c[big], 1.3 * r1 * (c[big] / c1) ** (-1 / 3), "k:", lw=1, label="slope -1/3")
    a.set_xlabel("Cauchy number $C_Y$")
    a.set_ylabel("reconfiguration number $\\mathcal{R}$")
    a.grid(True, which="both", alpha=0.3)
    a.legend()
    if "U" in df:
        x = df["U"].to_numpy()
        for k in ("x", "y", "z"):
            b.plot(x, df[f"{k}_tip_mm"], "o-", ms=3, label=f"{k}_tip")
        b.set_xlabel("flow speed U (m/s)")
        b.set_ylabel("tip position (mm)")
    else:
        for k in ("x", "y", "z"):
            b.semilogx(c, df[f"{k}_tip"], "o-", ms=3, label=f"{k}_tip")
        b.set_xlabel("Cauchy number $C_Y$")
        b.set_ylabel("tip position / L")
    b.grid(True, alpha=0.3)
    b.legend()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_bifurcation(branches: pd.DataFrame, special: pd.DataFrame, path, title: str | None = None,
                     specimen=None) -> None:
    """Bifurcation diagram: y_tip and R against C_Y, one line per branch, branch points marked."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    scale = (specimen.L * 1e3, "y_tip (mm)") if specimen is not None else (1.0, "y_tip / L")
    for k, g in branches.groupby("branch"):
        lab = "primary (symmetric)" if k == 0 else f"branch {k}"
        a.semilogx(g.cauchy, g.y_tip * scale[0], lw=1.5, label=lab)
        b.loglog(g.cauchy, g.R, lw=1.5, label=lab)
    for r in special.itertuples():
        a.axvline(r.cauchy, color="k", ls=":", lw=0.8)
        b.axvline(r.cauchy, color="k", ls=":", lw=0.8)
    if len(special):
        a.plot(special.cauchy, 0 * special.cauchy, "ko", ms=5, label="branch points")
    a.set_xlabel("Cauchy number $C_Y$")
    a.set_ylabel(scale[1])
    b.set_xlabel("Cauchy number $C_Y$")
    b.set_ylabel("$\\mathcal{R}$")
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_critical(m: pd.DataFrame, path, cauchy_max: float) -> None:
    """Critical C_Y against eta, one line per lam, with the lateral-torsional buckling limit."""
    import numpy as np
    fig, a = plt.subplots(figsize=(6.5, 4.5))
    for lam, g in m.groupby("lam"):
        a.loglog(g.eta, g.cauchy_crit, "o-", ms=4, label=f"lam = {lam:.3g}")
    eta = np.geomspace(m.eta.min(), m.eta.max(), 50)
    a.loglog(eta, 12.85 / np.sqrt(eta), "k:", label="12.85/sqrt(eta) (lam -> 0, W = 0)")
    a.axhline(cauchy_max, color="0.5", lw=0.8, ls="--", label="search limit (no branch point above)")
    a.set_xlabel("eta = (EI)_y / GJ")
    a.set_ylabel("critical Cauchy number")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
