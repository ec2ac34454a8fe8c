"""The figures of the paper's reproduction: one function per figure, from the computed curves.

Each writes a PNG, an SVG and a CSV of the curves it draws; stable parts solid, unstable parts
dashed, special points marked, measured data overlaid where given.
"""

from __future__ import annotations

import math
import os

import numpy as np

import matplotlib.pyplot as plt

from ..analysis.sensitivity import equivalent, loglog_vogel, torsion_length
from ..plot import segments, symbols
from ..lazy import pandas as pd
from ..model.scene import Scene
from ..output import save_figure, write_table

__all__ = ["fig5", "fig6_8", "fig9_10", "fig11", "fig12", "table3", "B90_NAMES", "SPEEDS", "PSI_ALL",
           "TABLE3_PAPER", "RANGES"]

PSI_ALL = (0, 15, 30, 45, 60, 75, 85, 90)
TABLE3_PAPER = {0: (-0.76, -0.72, -0.70), 15: (-0.76, -0.72, -0.72), 30: (-0.76, -0.72, -0.72),
                45: (-0.76, -0.72, -0.72), 60: (-0.74, -0.70, -0.70), 75: (-0.74, -0.68, -0.68),
                90: (-0.76, -0.68, -0.68)}
RANGES = ((100.0, 300.0), (300.0, 500.0), (500.0, 1000.0))
SPEEDS = np.linspace(5.0, 65.0, 61)
STYLES = [dict(color=f"C{i % 10}", ls=("-", "--", "-.", ":")[i // 10 % 4]) for i in range(40)]
MARKERS = "osD^v<>ph*"
B90_NAMES = {0: "psi0 = 90, symmetric", 1: "psi0 = 90, side +1", 2: "psi0 = 90, side -1"}


def _save(fig, out: str, name: str) -> None:
    from matplotlib.text import Text
    for t in fig.findobj(Text):
        t.set_text(symbols(t.get_text()))
    save_figure(fig, os.path.join(out, f"{name}.png"), dpi=150)
    save_figure(fig, os.path.join(out, f"{name}.svg"))
    plt.close(fig)


def _line(ax, x, y, stable, label, style, log=False, changes=()):
    """A model curve: solid where stable, dashed where not (same colour), one legend entry;
    the parts meet at the located changes of stability (abscissae ``changes``)."""
    for j, (xs, ys, ok) in enumerate(segments(np.asarray(x), np.asarray(y), np.asarray(stable, bool), changes)):
        ax.plot(xs, ys, ls=style["ls"] if ok else (0, (4, 3)), color=style["color"],
                lw=1.6 if ok else 1.0, label=label if j == 0 else None)
    if log:
        ax.set_xscale("log")


SPECIAL_STYLE = {"branch point": {"marker": "o", "mfc": "none", "color": "k"},
                 "flutter": {"marker": "x", "color": "C3"}, "restabilised": {"marker": "+", "color": "C2"}}


def _mark_special(ax, res, ycol: str, xkind: str = "U", scale: float = 1.0) -> None:
    """Mark the psi0 = 90 special points (branch points, flutter, restabilisation) on the
    curve they lie on; ``xkind`` is the abscissa (U, or C_Y divided by ``scale``)."""
    sp, b90 = res["special"], res["b90"]
    xmax = 65.5 if xkind == "U" else math.inf
    seen, kinds = set(), {ln.get_label() for ln in ax.get_lines()}
    for r in sp.itertuples():
        x = r.U if xkind == "U" else r.cauchy / scale
        if x > xmax:
            continue
        g = b90[b90.branch == r.branch].sort_values("cauchy")
        y = float(np.interp(math.log(r.cauchy), np.log(g.cauchy), g[ycol]))
        key = (r.kind, round(r.cauchy, 6), round(y, 9))
        if key in seen:               # a branch point lies on the symmetric branch and both mirrors
            continue
        seen.add(key)
        ax.plot([x], [y], ls="none", ms=7, mew=1.4, label=None if r.kind in kinds else r.kind,
                zorder=5, **SPECIAL_STYLE[r.kind])
        kinds.add(r.kind)


def _curve(ax, g, specials, xcol: str, ycol: str, label: str, style, log: bool = False) -> None:
    """A sweep's curve (:func:`_line`), split at and marked with its own special points."""
    g = g.sort_values("cauchy")
    lc = np.log(g.cauchy.to_numpy(float))
    ch = [float(np.interp(math.log(sp.value), lc, g[xcol].to_numpy(float))) for sp in specials
          if str(sp.kind) in ("flutter", "restabilised", "divergence")
          and len(g) > 1 and lc[0] <= math.log(sp.value) <= lc[-1]]
    _line(ax, g[xcol], g[ycol], g.stable, label, style, log=log, changes=ch)
    _mark_points(ax, g, specials, xcol, ycol)


def _mark_points(ax, g, specials, xcol: str, ycol: str) -> None:
    """Mark a sweep's own special points (flutter, restabilisation, branch points) on its curve
    ``g`` (rows with ``cauchy``, ``xcol``, ``ycol``), interpolated in ln C_Y."""
    g = g.sort_values("cauchy")
    if len(g) < 2:
        return
    lc = np.log(g.cauchy.to_numpy(float))
    have = {ln.get_label() for ln in ax.get_lines()}
    for sp in specials:
        kind = str(sp.kind)
        if kind not in SPECIAL_STYLE or not lc[0] <= math.log(sp.value) <= lc[-1]:
            continue
        x = float(np.interp(math.log(sp.value), lc, g[xcol].to_numpy(float)))
        y = float(np.interp(math.log(sp.value), lc, g[ycol].to_numpy(float)))
        ax.plot([x], [y], ls="none", ms=7, mew=1.4, label=None if kind in have else kind, zorder=5,
                **SPECIAL_STYLE[kind])
        have.add(kind)


def _legend(ax, **kw):
    ax.legend(fontsize=7, frameon=True, framealpha=0.85, **kw)


def _overlay(ax, data, fig_id: str, xkind: str) -> None:
    if data is None:
        return
    d = data[data.figure == fig_id]
    for i, (psi, g) in enumerate(d.groupby("psi0")):
        ax.errorbar(g.x, g.value, yerr=g.uncertainty if g.uncertainty.notna().any() else None, fmt=MARKERS[i],
                    ms=5, mfc="none", color="k", capsize=2, lw=0.8, label=f"measured, psi0 = {psi:g}")


def _b90_curves(b90: pd.DataFrame):
    """(label, rows) of the psi0 = 90 branches: symmetric, side +1, side -1."""
    return [(B90_NAMES[int(k)], g) for k, g in b90.groupby("branch")]


def fig6_8(res, out, data) -> None:
    df, b90, r3 = res["speed"], res["b90"], res["r3"]
    b90u = b90[(b90.U >= 4.9) & (b90.U <= 65.5)]
    keep = pd.concat([df.assign(curve=df.psi0.map(lambda p: f"psi0 = {p:g}")),
                      b90u.assign(psi0=90.0, curve=b90u.branch.map(lambda k: B90_NAMES[int(k)]))],
                     ignore_index=True)
    write_table(os.path.join(out, "fig6_7_8_r3_vs_speed.csv"), keep)
    # Fig. 6: tips for the angles the figure and its text discuss
    fig, ax = plt.subplots(1, 3, figsize=(15, 5.4))
    for a, k, name in zip(ax, ("x", "y", "z"), ("6a", "6b", "6c")):
        for i, psi in enumerate((0, 30, 45, 60)):
            _curve(a, df[df.psi0 == psi], res.get("sweep_special", {}).get(("speed", psi), ()), "U",
                   f"{k}_tip_mm", f"psi0 = {psi}", STYLES[i])
        for j, (lab, g) in enumerate(_b90_curves(b90u)):
            if k != "y" and j == 2:
                continue                  # the mirrors have the same X and Z
            _line(a, g.U, g[f"{k}_tip_mm"], g.stable, lab + (" and -1" if k != "y" and j == 1 else ""),
                  STYLES[4 + j])
        _mark_special(a, res, f"{k}_tip_mm")
        if k != "y":
            a.text(0.98, 0.02 if k == "x" else 0.97, "psi0 = 90: the side -1 branch is the mirror image of\n"
                   "side +1 (same X and Z), drawn once", transform=a.transAxes, ha="right",
                   va="bottom" if k == "x" else "top", fontsize=8, color=STYLES[5]["color"])
        _overlay(a, data, name, "U")
        a.set_xlabel("flow speed U (m/s)")
        a.set_ylabel({"x": "X_tip", "y": "Y_tip", "z": "Z_tip"}[k] + " of R3 (mm)")
        a.set_title(f"Fig. {name}")
        a.grid(alpha=0.3)
    handles, labels = ax[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle("R3: tip position against U (solid: stable, dashed: unstable)", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    _save(fig, out, "fig6_tips")
    # Figs. 7 and 8: every angle
    for col, name, lab, fig_id in (("drag_N", "fig7_drag", "drag D (N)", "7"),
                                   ("torque_Nm", "fig8_torque", "root torque M_Z (N m)", "8")):
        fig, a = plt.subplots(figsize=(7.5, 5.2))
        for i, psi in enumerate(PSI_ALL[:-1]):
            _curve(a, df[df.psi0 == psi], res.get("sweep_special", {}).get(("speed", psi), ()), "U", col,
                   f"psi0 = {psi}", STYLES[i])
        for j, (labb, g) in enumerate(_b90_curves(b90u)):
            if col == "drag_N" and j == 2:
                continue                  # the mirrors have the same drag
            _line(a, g.U, g[col], g.stable, labb + (" and -1" if col == "drag_N" and j == 1 else ""),
                  STYLES[7 + j])
        if col == "drag_N":
            a.plot(SPEEDS, r3.drag_scale * SPEEDS ** 2, color="0.2", ls=(0, (1, 1)), lw=1.2,
                   label="rigid rod")
        _mark_special(a, res, col)
        _overlay(a, data, fig_id, "U")
        a.set_xlabel("flow speed U (m/s)")
        a.set_ylabel(lab)
        a.set_title(f"Fig. {fig_id}: R3")
        a.grid(alpha=0.3)
        _legend(a, loc="upper left", ncol=2)
        fig.tight_layout()
        _save(fig, out, name)


def fig9_10(res, out, data) -> None:
    df, b90, r3 = res["collapse"], res["b90"], res["r3"]
    side = b90[b90.branch.isin([0, 1])]
    rows = [df.assign(curve=df.psi0.map(lambda p: f"psi0 = {p:g}"))]
    for lab, g in _b90_curves(side):
        rows.append(g.assign(curve=lab, psi0=90.0))
    allc = pd.concat(rows, ignore_index=True)
    allc["cauchy_eq"] = [equivalent(Scene(cauchy=c, lam=r3.lam, eta=r3.eta, psi0=p))["cauchy_eq"]
                         for c, p in zip(allc.cauchy, allc.psi0)]
    write_table(os.path.join(out, "fig9_10_collapse.csv"), allc)
    ratio90 = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=90.0))["EI_eq_ratio"]
    xx = np.geomspace(100, 1000, 5)
    sets = (("fig9", "9", "cauchy", (0.0, 45.0), "Fig. 9: R3, psi0 = 0, 45 and 90", "Cauchy number $C_Y$"),
            ("fig10a", "10a", "cauchy", (0.0,), "Fig. 10a: R3, psi0 = 0 and 90", "Cauchy number $C_Y$"),
            ("fig10b", "10b", "cauchy_eq", (0.0,), "Fig. 10b: R3, psi0 = 0 and 90",
             "equivalent Cauchy number $C_Y^*$ (Eq. 41)"))
    for name, fid, x, psis, title, xlabel in sets:
        fig, a = plt.subplots(figsize=(7.0, 5.0))
        k = 0
        for psi in psis:
            g = allc[(allc.curve == f"psi0 = {psi:g}")]
            _curve(a, g, res.get("sweep_special", {}).get(("collapse", psi), ()), x, "R", f"psi0 = {psi:g}",
                   STYLES[k], log=True)
            k += 1
        for lab in ("psi0 = 90, symmetric", "psi0 = 90, side +1"):
            g = allc[allc.curve == lab]
            _line(a, g[x], g.R, g.stable, lab + (" (and -1)" if "side" in lab else ""), STYLES[k], log=True)
            k += 1
        a.axhline(1.0, color="0.4", lw=0.8, ls=(0, (1, 1)), label="rigid bar")
        a.plot(xx, 0.89 * xx ** (-1 / 3), color="k", lw=1.4, ls=(0, (6, 2, 1, 2)), label="slope -1/3")
        _mark_special(a, res, "R", "cauchy", ratio90 if x == "cauchy_eq" else 1.0)
        _overlay(a, data, fid, "cauchy")
        a.set_yscale("log")
        a.set_xlabel(xlabel)
        a.set_ylabel("reconfiguration number \u211b")
        a.set_title(title)
        a.grid(alpha=0.3, which="both")
        _legend(a, loc="lower left")
        fig.tight_layout()
        _save(fig, out, name)


def fig11(res, out) -> None:
    df = res["twist"]
    write_table(os.path.join(out, "fig11_twist.csv"), df)
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.6), sharey=False)
    for a, psi in zip(ax, (45.0, 90.0)):
        g = df[df.psi0 == psi]
        for i, (cstar, h) in enumerate(g.groupby("cauchy_eq")):
            lab = f"C_Y* = {cstar:g}" + ("" if h.stable.iloc[0] else " (unstable)") + \
                (f", side {int(h.side.iloc[0]):+d}" if h.side.iloc[0] else "")
            a.plot(h.s, h.tau, ls=STYLES[i]["ls"] if h.stable.iloc[0] else (0, (4, 3)),
                   color=STYLES[i]["color"], lw=1.5, label=lab, marker=MARKERS[i], markevery=25, ms=4)
        a.set_title(f"Fig. 11: R3, psi0 = {psi:g}" + (" (tau = 0 below the pitchfork)" if psi == 90 else ""))
        a.set_xlabel("s / L")
        a.set_ylabel("twist tau L")
        a.grid(alpha=0.3)
        _legend(a, loc="best")
    fig.tight_layout()
    _save(fig, out, "fig11_twist")


def fig12(res, out, data) -> pd.DataFrame:
    df, b90, r3 = res["torsion"], res["b90"], res["r3"]
    rows = []
    for psi, g in df.groupby("psi0"):
        ratio = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=psi))["EI_eq_ratio"]
        rows.append(g.assign(cauchy_eq=g.cauchy / ratio, curve=f"psi0 = {psi:g}",
                             torsion_length=[torsion_length(Scene(lam=r3.lam, eta=r3.eta, psi0=psi), t)
                                             for t in g.root_torque]))
    ratio90 = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=90.0))["EI_eq_ratio"]
    for lab, g in _b90_curves(b90[b90.branch.isin([0, 1])]):
        tl = [torsion_length(Scene(lam=r3.lam, eta=r3.eta, psi0=90.0), t if abs(t) > 1e-9 else 0.0)
              for t in g.root_torque]
        rows.append(g.assign(cauchy_eq=g.cauchy / ratio90, curve=lab, psi0=90.0, torsion_length=tl))
    allc = pd.concat(rows, ignore_index=True)
    write_table(os.path.join(out, "fig12_torsion_length.csv"), allc)
    fig, a = plt.subplots(figsize=(7.0, 5.0))
    for i, (lab, g) in enumerate(allc.groupby("curve", sort=False)):
        fin = np.isfinite(g.torsion_length.to_numpy())
        if fin.any():
            _line(a, g.cauchy_eq[fin], g.torsion_length[fin], g.stable[fin], lab, STYLES[i], log=True)
    c1 = res["special"]
    c1 = c1[(c1.kind == "branch point") & (c1.branch == 0)].cauchy.min() / ratio90
    a.axvline(c1, color="0.3", lw=0.8, ls=(0, (2, 2)))
    a.annotate("psi0 = 90: infinite below the pitchfork", (c1, 30), xytext=(0.2, 30), fontsize=7,
               arrowprops=dict(arrowstyle="->", lw=0.8))
    ref = allc[allc.curve == "psi0 = 45"]
    xx = np.geomspace(100, 1000, 5)
    a.plot(xx, ref.torsion_length.iloc[-1] * (xx / ref.cauchy_eq.iloc[-1]) ** (-1 / 3), color="k",
           ls=(0, (6, 2, 1, 2)), lw=1.4, label="slope -1/3")
    _overlay(a, data, "12", "cauchy")
    a.set_yscale("log")
    a.set_xlabel("equivalent Cauchy number $C_Y^*$")
    a.set_ylabel("torsion length (Eq. 42)")
    a.set_title("Fig. 12: R3")
    a.grid(alpha=0.3, which="both")
    _legend(a, loc="lower left")
    fig.tight_layout()
    _save(fig, out, "fig12_torsion_length")
    return allc


def fig5(res, out) -> None:
    df = res["shapes"]
    write_table(os.path.join(out, "fig5_shapes.csv"), df)
    fig, ax = plt.subplots(2, 3, figsize=(13, 9))
    for j, psi in enumerate((0.0, 45.0, 90.0)):
        g = df[df.psi0 == psi]
        for i, (U, h) in enumerate(g.groupby("U")):
            lab = f"U = {U:g} m/s" + (f" (side {int(h.side.iloc[0]):+d})" if h.side.iloc[0] else "")
            st = dict(color=STYLES[i]["color"], ls=STYLES[i]["ls"], marker=MARKERS[i], markevery=20, ms=4)
            ax[0, j].plot(h.y_mm, h.z_mm, label=lab, **st)
            ax[1, j].plot(h.x_mm, h.z_mm, label=lab, **st)
        ax[0, j].set_title(f"psi0 = {psi:g} deg: front view (Y-Z)")
        ax[1, j].set_title("side view (X-Z)")
        for a, xl in ((ax[0, j], "Y (mm)"), (ax[1, j], "X, downstream (mm)")):
            a.set_aspect("equal", adjustable="box")
            a.set_xlabel(xl)
            a.set_ylabel("Z (mm)")
            a.grid(alpha=0.3)
        ax[0, j].set_xlim(-130, 130)            # the same, readable width for every front view
        ax[1, j].set_xlim(-10, 250)
        ax[0, j].set_ylim(-5, 260)
        ax[1, j].set_ylim(-5, 260)
        _legend(ax[0, j], loc="lower left")
    fig.suptitle("Fig. 5: shapes of R3 (psi0 = 90 at 30 m/s: past the pitchfork, on the side +1 branch)")
    fig.tight_layout()
    _save(fig, out, "fig5_shapes")


def table3(res, out) -> pd.DataFrame:
    df = res["t3_sweeps"]
    rows = []
    for psi, paper in TABLE3_PAPER.items():
        g = df[df.psi0 == psi]
        for (lo, hi), p in zip(RANGES, paper):
            v = loglog_vogel(g, lo, hi)
            sel = g[(g.cauchy >= lo * (1 - 1e-12)) & (g.cauchy <= hi * (1 + 1e-12))]
            rows.append(dict(psi0=psi, range=v["range"], points=v["points"], lo=sel.cauchy.min(),
                             hi=sel.cauchy.max(), ours=round(v["fit"], 4), paper=p,
                             difference=round(v["fit"] - p, 4), all_stable=bool(sel.stable.all()),
                             branch="; ".join(sorted(set(sel.branch)))))
    t = pd.DataFrame(rows)
    write_table(os.path.join(out, "table3_vogel.csv"), t)
    return t
