"""Figures from result tables (no solving in here)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
import matplotlib.pyplot as plt  # noqa: E402
from ..lazy import pandas as pd  # noqa: E402
from ..output import save_figure  # noqa: E402

__all__ = ["plot_sweep", "plot_bifurcation", "plot_critical", "plot_modes", "plot_calibration"]


def plot_sweep(df: pd.DataFrame, path: str | os.PathLike, title: str | None = None) -> None:
    """R against C_Y (log-log, with the rigid bar and the -1/3 slope) and tip positions.

    For a dimensional sweep (column ``U``) the tip positions are in mm against U.
    """
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    c, R = df["cauchy"].to_numpy(), df["R"].to_numpy()
    a.loglog(c, R, "o-", ms=3, label="rodnlp")
    if "stable" in df and not df["stable"].astype(bool).all():
        bad = ~df["stable"].astype(bool).to_numpy()
        a.loglog(c[bad], R[bad], "o", ms=6, mfc="none", mec="r", label="unstable equilibrium")
    a.axhline(1.0, color="0.5", lw=0.8, ls="--", label="rigid bar")
    big = c >= max(c.max() / 10, c.min())
    if big.sum() >= 2 and c.max() > 30:   # the large-load asymptote, through the last point
        c1, r1 = c[-1], R[-1]
        a.loglog(c[big], 1.3 * r1 * (c[big] / c1) ** (-1 / 3), "k:", lw=1, label="slope -1/3")
    a.set_xlabel("Cauchy number $C_Y$")
    a.set_ylabel("reconfiguration number \u211b")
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
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def segments(x, y, stable, changes=()):
    """Split a curve into runs of equal stability: [(x, y, stable), ...].  Runs meet at the
    located change of stability between two rows when ``changes`` (abscissae) has one there,
    the curve interpolated to it; otherwise they overlap by a point."""
    import numpy as np
    x, y = np.asarray(x, float), np.asarray(y, float)
    changes = np.sort(np.asarray(changes, float))
    out, start, head = [], 0, []
    for i in range(1, len(x) + 1):
        if i < len(x) and stable[i] == stable[start]:
            continue
        pts = head + list(zip(x[start:i], y[start:i]))
        head = []
        if i < len(x):                       # where this run meets the next
            lo, hi = sorted((x[i - 1], x[i]))
            c = changes[(changes > lo) & (changes < hi)]
            if c.size:
                t = (c[0] - x[i - 1]) / (x[i] - x[i - 1])
                head = [(c[0], y[i - 1] + t * (y[i] - y[i - 1]))]
                pts += head
            else:
                pts.append((x[i], y[i]))
        xs, ys = (np.array(v) for v in zip(*pts))
        out.append((xs, ys, bool(stable[start])))
        start = i
    return out


def plot_bifurcation(branches: pd.DataFrame, special: pd.DataFrame, path, title: str | None = None,
                     specimen=None) -> None:
    """Bifurcation diagram: y_tip and R against C_Y, one colour per branch, stable parts solid
    and unstable parts dashed (column ``stable``, if present), special points marked."""
    import numpy as np
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    scale = (specimen.L * 1e3, "y_tip (mm)") if specimen is not None else (1.0, "y_tip / L")
    names = {0: "primary", 1: "side +1", 2: "side -1"}
    for k, g in branches.groupby("branch"):
        c = g.cauchy.to_numpy()
        st = g.stable.to_numpy(bool) if "stable" in g else np.ones(len(g), bool)
        colour = f"C{int(k)}"
        own = special[(special.branch == k) & special.kind.isin(["flutter", "restabilised", "divergence"])] \
            if len(special) else special
        ch = own.cauchy.to_numpy(float) if len(own) else ()
        for j, (xs, ys, ok) in enumerate(segments(c, g.y_tip.to_numpy() * scale[0], st, ch)):
            a.semilogx(xs, ys, "-" if ok else "--", color=colour, lw=1.6 if ok else 1.1,
                       label=names.get(int(k), f"branch {k}") if j == 0 else None)
        for xs, ys, ok in segments(c, g.R.to_numpy(), st, ch):
            b.loglog(xs, ys, "-" if ok else "--", color=colour, lw=1.6 if ok else 1.1)
    marks = {"branch point": ("ko", "branch point"), "flutter": ("r^", "flutter"),
             "restabilised": ("gv", "restabilised"), "fold": ("ks", "fold")}
    for kind, grp in special.groupby("kind"):
        style, lab = marks.get(kind, ("kx", kind))
        for r in grp.itertuples():
            row = branches[(branches.branch == r.branch)]
            y = np.interp(np.log(r.cauchy), np.log(row.cauchy), row.y_tip) * scale[0] if len(row) else 0.0
            a.plot([r.cauchy], [y], style, ms=5)
        a.plot([], [], style, ms=5, label=lab)
    a.plot([], [], "k-", lw=1.6, label="stable")
    a.plot([], [], "k--", lw=1.1, label="unstable")
    a.set_xlabel("Cauchy number $C_Y$")
    a.set_ylabel(scale[1])
    b.set_xlabel("Cauchy number $C_Y$")
    b.set_ylabel("\u211b")
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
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
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def plot_modes(m, path, n: int = 4, amplitude: float = 0.15, title: str | None = None) -> None:
    """The lowest mode shapes in 3-D: the equilibrium centreline (grey) and the centreline
    displaced by ``amplitude`` (units L) times each mode's shape, one panel per mode."""
    import numpy as np
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
    n = min(n, len(m.table))
    prof = m.eq.profile(101)
    fig = plt.figure(figsize=(3.4 * n, 4.0))
    for i in range(n):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        sh = m.shape(i, prof.s.to_numpy())
        ax.plot(prof.x, prof.y, prof.z, color="0.6", lw=2, label="equilibrium")
        for sgn, ls in ((1, "-"), (-1, ":")):
            ax.plot(prof.x + sgn * amplitude * sh.ux, prof.y + sgn * amplitude * sh.uy,
                    prof.z + sgn * amplitude * sh.uz, ls, color="C0", lw=1.4)
        r = m.table.iloc[i]
        hz = f", {r.frequency_hz:.3g} Hz" if "frequency_hz" in m.table else ""
        state = "unstable" if r.unstable else "stable"
        ax.set_title(f"mode {i}: omega = {r.omega:.4g}{hz}\ngrowth {r.growth:.2g} ({state})\n{r.kind}",
                     fontsize=8)
        ax.set_xlabel("X / L", fontsize=7)
        ax.set_ylabel("Y / L", fontsize=7)
        ax.set_zlabel("Z / L", fontsize=7)
        ax.tick_params(labelsize=6)
        lim = max(np.ptp(prof.x), np.ptp(prof.y), np.ptp(prof.z), 0.5) / 2 + amplitude
        cx, cy, cz = (np.mean(prof[k]) for k in ("x", "y", "z"))
        ax.set_xlim(cx - lim, cx + lim)
        ax.set_ylim(cy - lim, cy + lim)
        ax.set_zlim(cz - lim, cz + lim)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def plot_calibration(res, path_stem: str) -> list[str]:
    """Model against data after a calibration: one panel per measured quantity, one colour per
    angle; measurements with their error bars, the calibrated model and its band at the
    result's level.  Writes ``<path_stem>.png`` and ``.svg``; returns the paths."""
    import numpy as np
    data, curves = res.residuals, res.curves
    quantities = sorted(set(data.quantity))
    unit = {"drag_N": "drag (N)", "x_tip_mm": "X tip (mm)", "y_tip_mm": "Y tip (mm)", "z_tip_mm": "Z tip (mm)",
            "torque_Nm": "root torque (N m)"}
    n = len(quantities)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False)
    angles = sorted(set(data.psi0))
    for ax, q in zip(axes.ravel(), quantities):
        for i, a in enumerate(angles):
            colour = f"C{i % 10}"
            c = curves[(curves.psi0 == a) & (curves.quantity == q)]
            d = data[(data.psi0 == a) & (data.quantity == q)]
            if len(c):
                ax.fill_between(c.U, c.band_low, c.band_high, color=colour, alpha=0.25, lw=0)
                ax.plot(c.U, c.model, color=colour, lw=1.4, label=f"model, psi0 = {a:g}")
            if len(d):
                err = d["std"] if d["std"].notna().all() else None
                ax.errorbar(d.U, d.value, yerr=err, fmt="o", ms=4, mfc="none", color=colour, capsize=2, lw=0.8,
                            label=f"measured, psi0 = {a:g}")
        ax.set_xlabel("flow speed U (m/s)")
        ax.set_ylabel(unit.get(q, q))
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle(f"{res.initial.name} calibrated (band: {100 * res.level:g} % of the model's uncertainty)", fontsize=10)
    fig.tight_layout()
    out = [f"{path_stem}.png", f"{path_stem}.svg"]
    save_figure(fig, out[0], dpi=130)
    save_figure(fig, out[1])
    plt.close(fig)
    return out
