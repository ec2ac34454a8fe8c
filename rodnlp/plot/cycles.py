"""Figures of limit cycles (:class:`rodnlp.Cycles`): the bifurcation diagram of the static
branch with the cycles' tip excursions, and the mean drag in flutter beside the static drag."""

from __future__ import annotations

import numpy as np

__all__ = ["cycles"]


def cycles(cyc, kind: str = "bifurcation", axes=None):
    """``kind="bifurcation"``: the tip coordinate that moves most (Z, say) of the static branch
    (stable solid, unstable dashed) with the cycles' largest and smallest excursion (filled:
    stable cycles, open: unstable), the onset marked; ``kind="drag"``: the drag against C_Y
    (U and N for a specimen), static and the cycles' mean, with the rms band.  Returns the Axes."""
    from . import label, segments
    if kind not in ("bifurcation", "drag"):
        from ..errors import InputError
        raise InputError(f"`kind` must be 'bifurcation' or 'drag', got {kind!r}.", argument="kind")
    if axes is None:
        import matplotlib.pyplot as plt
        _, axes = plt.subplots(figsize=(6.4, 4.4))
    ax = axes
    st, tab, h = cyc.static.sort_values("cauchy"), cyc.table, cyc.hopf
    first = min([h["cauchy"]] + list(tab.cauchy)) if len(tab) else h["cauchy"]
    st = st[st.cauchy >= 0.85 * first]
    dim = "U" in st and cyc.specimen is not None
    xs = "U" if dim else "cauchy"
    stable = st["stable"].to_numpy(bool) if "stable" in st else np.ones(len(st), bool)
    st = st.assign(stable=stable)
    stable = st["stable"].to_numpy(bool)
    if kind == "bifurcation":
        amp = {c: tab[f"amplitude_{c}"].max() if len(tab) else 0.0 for c in ("x_tip", "y_tip", "z_tip")}
        comp = max(amp, key=amp.get)
        scale, unit = (cyc.specimen.L * 1e3, "_mm") if dim else (1.0, "")
        y = st[comp].to_numpy(float) * scale
        xh = h.get("U", h["cauchy"]) if dim else h["cauchy"]
        for xx, yy, ok in segments(st[xs].to_numpy(float), y, stable, [xh]):
            ax.plot(xx, yy, "k-" if ok else "k--", lw=1.5)
        if len(tab):
            mid = tab[f"{comp}_mean"]
            half = tab[f"amplitude_{comp}"] / 2
            ok = tab["stable"].fillna(True).to_numpy(bool) if "stable" in tab else np.ones(len(tab), bool)
            br = cyc.branch
            xb = br[xs].to_numpy(float)
            inside = (xb >= st[xs].min()) & (xb <= 1.03 * st[xs].max())
            for sign in (1, -1):
                yy = (mid + sign * half).to_numpy(float) * scale
                yb = (br[f"{comp}_mean"] + sign * br[f"amplitude_{comp}"] / 2).to_numpy(float) * scale
                ax.plot(xb[inside], yb[inside], "-", color="C3", lw=0.8,
                        label="the family from the onset" if sign > 0 else None)
                ax.plot(tab[xs][ok], yy[ok], "o", color="C3", ms=5, label="cycle extremes (stable)" if sign > 0 else None)
                ax.plot(tab[xs][~ok], yy[~ok], "o", mfc="none", color="C3", ms=5,
                        label="cycle extremes (unstable)" if sign > 0 and (~ok).any() else None)
        ax.plot([], [], "k-", label="static, stable")
        ax.plot([], [], "k--", label="static, unstable")
        ax.set_ylabel(label(comp + unit) + ": static, and the cycle's extremes")
    else:
        col, f = ("drag_N", "mean_drag_N") if dim and "drag_N" in st else ("R", "mean_R")
        ax.plot(st[xs][stable], st[col][stable], "k-", lw=1.5, label="static, stable")
        ax.plot(st[xs][~stable], st[col][~stable], "k--", lw=1.2, label="static, unstable")
        if len(tab):
            rms = tab[f.replace("mean_", "rms_")]
            ax.plot(tab[xs], tab[f], "o-", color="C3", ms=4, label="mean in flutter")
            ax.fill_between(tab[xs], tab[f] - rms, tab[f] + rms, color="C3", alpha=0.2, label="+- rms in flutter")
        ax.set_ylabel(label(col))
        if not dim:
            ax.set_yscale("log")
    xh = h.get("U", h["cauchy"]) if dim else h["cauchy"]
    ax.axvline(xh, color="r", lw=0.8, ls=":", label=f"{h['kind']} flutter onset")
    ax.set_xlabel(label(xs))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.figure.tight_layout()
    return ax
