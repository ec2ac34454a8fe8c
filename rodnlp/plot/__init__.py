"""Figures of rodnlp's results, from Python or the command line.

Every function draws on matplotlib Axes and returns them: pass ``ax=`` (or ``axes=``) to draw
into a figure of your own, or leave it out for a new figure (shown in a notebook as usual).
The command line calls the same functions and saves the figure.  Labels use the symbols
of the documentation (C_Y, psi_0, lambda, eta, the reconfiguration number R) and say their
units; stable parts of a curve are solid, unstable parts dashed, and special points
(branch points, folds, flutter, restabilisation) are marked.

    import rodnlp, rodnlp.plot
    df = rodnlp.sweep(rodnlp.specimen("R3"), speed=np.linspace(5, 65, 31), psi0=45.0)
    rodnlp.plot.sweep(df)                          # drag and tips against U
    rodnlp.plot.branch(rodnlp.bifurcation_diagram(...))
    rodnlp.plot.shape([eq1, eq2])                   # centrelines in 3-D
    rodnlp.plot.modes(rodnlp.modes(eq, n=6))        # mode shapes, twist shown by the section marks
    rodnlp.plot.sensitivity(rodnlp.sensitivities(eq, r3), "drag_N")   # a tornado chart
    rodnlp.plot.shapes_html([eq1, eq2], "shapes.html")                # interactive (plotly)
    rodnlp.plot.cycles(rodnlp.flutter(r3, cauchy=(470, 700), psi0=0.0))   # limit cycles

The result objects have ``.plot()`` methods that call these (``eq.plot()``, ``branch.plot()``,
``m.plot()``, ``s.plot()``, ``res.plot()``).
"""

from __future__ import annotations

import math
import os

import numpy as np

__all__ = ["sweep", "branch", "shape", "modes", "sensitivity", "calibration", "critical", "shapes_html", "simulation",
           "cycles", "label", "segments", "symbols", "LABELS"]

LABELS = {
    "cauchy": ("$C_Y$", ""), "U": ("$U$", "m/s"), "R": ("\u211b", ""),
    "x_tip": ("$X_{tip}/L$", ""), "y_tip": ("$Y_{tip}/L$", ""), "z_tip": ("$Z_{tip}/L$", ""),
    "x_tip_mm": ("$X_{tip}$", "mm"), "y_tip_mm": ("$Y_{tip}$", "mm"), "z_tip_mm": ("$Z_{tip}$", "mm"),
    "drag_N": ("drag $F$", "N"), "torque_Nm": ("root torque $M_Z$", "N m"),
    "root_torque": (r"root torque $M_Z L/(EI)_y$", ""), "root_twist": (r"root twist $\tau(0) L$", ""),
    "alpha_s": (r"root rotation $\alpha_s$", "rad"), "psi0": (r"$\psi_0$", "deg"), "lam": (r"$\lambda$", ""),
    "eta": (r"$\eta$", ""), "weight": ("$W$", ""), "root_stiffness": ("$k_s L/(EI)_y$", ""),
    "vogel": (r"Vogel exponent $\vartheta$", ""), "omega_1": (r"$\omega_1$", ""),
    "L": ("$L$", "m"), "d": ("$d$", "m"), "EI_y": ("$(EI)_y$", "N m$^2$"), "EI_x": ("$(EI)_x$", "N m$^2$"),
    "GJ": ("$GJ$", "N m$^2$"), "mass": ("mass $m$", "kg"), "rho": (r"$\rho$", "kg/m$^3$"), "C_D": ("$C_D$", ""),
}
"""Symbol and unit of each column that the figures label."""

_KIND_MARKS = {"branch point": ("o", "k", "branch point"), "fold": ("s", "k", "fold"),
               "flutter": ("^", "r", "flutter"), "restabilised": ("v", "g", "restabilised"),
               "divergence": ("D", "m", "divergence"), "quasi-static torsion": ("x", "m", "quasi-static torsion")}
_BRANCH_NAMES = {0: "primary", 1: "side +1", 2: "side -1"}


def _plt():
    import matplotlib.pyplot as plt
    return plt


def label(column: str) -> str:
    """Axis label of a column: its symbol and, if it has one, its unit (``"$U$ (m/s)"``)."""
    sym, unit = LABELS.get(column, (column.replace("_", " "), ""))
    return f"{sym} ({unit})" if unit else sym


def symbols(text: str) -> str:
    """Code names in a figure's text as symbols: ``psi0 = 45 deg`` -> psi_0 = 45°, ``X_tip`` ->
    X with subscript tip, ``tau L`` -> tau L (text that has TeX already is left alone)."""
    import re
    if "$" in text:
        return text
    text = re.sub(r"psi0 = (-?[\d.]+)( deg)?", lambda m: f"$\\psi_0$ = {m.group(1)}°", text)
    text = re.sub(r"\bpsi0\b", lambda m: "$\\psi_0$", text)
    text = re.sub(r"\b([XYZ])_tip\b", lambda m: f"${m.group(1)}_{{tip}}$", text)
    return re.sub(r"\btau L\b", lambda m: "$\\tau L$", text)


def _symbol(name: str) -> str:
    """The symbol of a column or input, ``EI_x[1]`` as ``$(EI)_x$[1]``."""
    base, _, rest = name.partition("[")
    sym = LABELS.get(base, (base.replace("_", " "), ""))[0]
    return sym + (f"[{rest}" if rest else "")


def _plain_log(ax, axis: str = "both") -> None:
    """Log axes with plain tick labels (0.1, 1, 10, 200), no labels like 6x10^-1; an axis that
    spans less than a factor 30 labels its minor ticks 2, 3, 5 too (else it would show one number)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    fmt = FuncFormatter(lambda v, _: f"{v:g}")

    def minor(v, _):
        lead = f"{v:.0e}"[0]
        return f"{v:g}" if lead in "235" else ""
    for name in ("x", "y") if axis == "both" else (axis,):
        a = ax.xaxis if name == "x" else ax.yaxis
        if (ax.get_xscale() if name == "x" else ax.get_yscale()) == "log":
            lo, hi = sorted(ax.get_xlim() if name == "x" else ax.get_ylim())
            a.set_major_formatter(fmt)
            a.set_minor_formatter(FuncFormatter(minor) if lo > 0 and hi / lo < 30 else NullFormatter())


def _new(n: int = 1, figsize=(6, 4.2), **kw):
    plt = _plt()
    fig, axes = plt.subplots(1, n, figsize=figsize, squeeze=False, **kw)
    return list(axes.ravel())


def segments(x, y, stable, changes=()):
    """Split a curve into runs of equal stability: [(x, y, stable), ...].  Runs meet at the
    located change of stability between two rows when ``changes`` (abscissae) has one there,
    the curve interpolated to it; otherwise they overlap by a point."""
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


def _special_list(special) -> list:
    """Special points as (kind, cauchy-or-param value, branch) from SpecialPoint objects or a table."""
    if special is None:
        return []
    if hasattr(special, "itertuples"):
        col = next((c for c in ("cauchy", "value") if c in special), None)
        return [(str(r.kind), float(getattr(r, col)), int(getattr(r, "branch", 0) or 0))
                for r in special.itertuples()] if col else []
    return [(str(p.kind), float(p.value), int(getattr(p, "branch", 0) or 0)) for p in special]


def _curve(ax, x, y, stable, changes, colour, lab, logx, logy, lw=1.6):
    """One curve, solid where stable and dashed where not; returns nothing."""
    for j, (xs, ys, ok) in enumerate(segments(x, y, stable, changes)):
        ax.plot(xs, ys, "-" if ok else "--", color=colour, lw=lw if ok else 0.8 * lw,
                label=lab if j == 0 else None)
    ax.set_xscale("log" if logx else "linear")
    ax.set_yscale("log" if logy else "linear")


def _legend_stability(ax, any_unstable: bool) -> None:
    if any_unstable:
        ax.plot([], [], "k-", lw=1.6, label="stable")
        ax.plot([], [], "k--", lw=1.2, label="unstable")


# ---------------------------------------------------------------------------
# Sweeps and branches
# ---------------------------------------------------------------------------
def sweep(df, x: str | None = None, axes=None, title: str | None = None):
    """A sweep (a :func:`rodnlp.sweep` table): the drag and the tip positions against one
    abscissa, ``U`` for a specimen's sweep (drag in N, tips in mm) or ``cauchy``.

    Left: R against C_Y on log axes with the rigid bar (R = 1) and the large-load slope
    -1/3, or for a specimen the drag in N against U with the rigid rod's U^2 drag.  Right:
    X, Y, Z of the tip.  Unstable rows are dashed on both panels, changes of stability marked
    where the sweep located them.  Returns the two Axes.
    """
    x = x or ("U" if "U" in df else "cauchy")
    if x not in df:
        from ..errors import InputError
        raise InputError(f"`x` must be a column of the sweep ({', '.join(c for c in ('cauchy', 'U') if c in df)}), "
                         f"got {x!r}.", argument="x")
    a, b = axes if axes is not None else _new(2, figsize=(11, 4.2))
    xs = df[x].to_numpy(float)
    stable = df["stable"].to_numpy(bool) if "stable" in df else np.ones(len(df), bool)
    special = _special_list(df.attrs.get("special"))
    ch_c = [v for k, v, _ in special if k in ("flutter", "restabilised", "divergence", "quasi-static torsion")]
    changes = np.interp(np.log(ch_c), np.log(df["cauchy"]), xs) if ch_c and x != "cauchy" else ch_c
    dim = x == "U" and "drag_N" in df
    logx = x == "cauchy" or (xs.min() > 0 and xs.max() / xs.min() > 30)
    if dim:
        _curve(a, xs, df["drag_N"].to_numpy(float), stable, changes, "C0", "drag", logx, True)
        U0, F0 = xs[0], df["drag_N"].iloc[0] / df["R"].iloc[0]
        if U0 > 0:
            a.plot(xs, F0 * (xs / U0) ** 2, color="0.5", lw=0.8, ls=":", label="rigid rod, $\\propto U^2$")
        a.set_ylabel(label("drag_N"))
    else:
        R = df["R"].to_numpy(float)
        _curve(a, xs, R, stable, changes, "C0", label("R"), logx, True)
        a.axhline(1.0, color="0.5", lw=0.8, ls=":", label="rigid rod, \u211b = 1")
        c = df["cauchy"].to_numpy(float)
        big = c >= max(c.max() / 10, c.min())
        if big.sum() >= 2 and c.max() > 30:
            a.plot(xs[big], 1.3 * R[-1] * (c[big] / c[-1]) ** (-1 / 3), "k:", lw=1,
                   label=r"slope $-1/3$ in $C_Y$")
        a.set_ylabel("reconfiguration number " + label("R"))
    tips = [f"{k}_tip_mm" for k in "xyz"] if dim else [f"{k}_tip" for k in "xyz"]
    for i, col in enumerate(tips):
        _curve(b, xs, df[col].to_numpy(float), stable, changes, f"C{i}", label(col).split(" (")[0], logx, False)
    b.set_ylabel("tip position (mm)" if dim else "tip position / $L$")
    for ax in (a, b):
        for kind, val, _ in special:
            if kind not in _KIND_MARKS:
                continue
            m, col, _lab = _KIND_MARKS[kind]
            xv = float(np.interp(math.log(val), np.log(df["cauchy"]), xs)) if x != "cauchy" else val
            ax.axvline(xv, color=col, lw=0.7, ls="-.", alpha=0.7)
        ax.set_xlabel(label(x))
        ax.grid(True, which="both", alpha=0.3)
        _plain_log(ax)
    _legend_stability(b, not stable.all())
    for kind in dict.fromkeys(k for k, _, _ in special if k in _KIND_MARKS):
        b.plot([], [], color=_KIND_MARKS[kind][1], lw=0.7, ls="-.", label=_KIND_MARKS[kind][2])
    a.legend(fontsize=9)
    b.legend(fontsize=9)
    if title:
        a.figure.suptitle(symbols(title))
    a.figure.tight_layout()
    return np.array([a, b])


def branch(obj, y: str = "y_tip", axes=None, specimen=None, title: str | None = None):
    """A :class:`rodnlp.Branch`, a :class:`rodnlp.BifurcationDiagram`, or a table with a
    ``branch`` column: ``y`` (default the tip's Y, in mm for a specimen) and R against the
    continuation parameter, one colour per branch, stable solid and unstable dashed, every
    special point marked.  Returns the two Axes."""
    table, special, param = _branch_parts(obj)
    a, b = axes if axes is not None else _new(2, figsize=(11, 4.2))
    scale, ylab = (specimen.L * 1e3, label(f"{y}_mm")) if specimen is not None and y.endswith("_tip") \
        else (1.0, label(y))
    logx = param in ("cauchy", "eta", "weight") and (table[param] > 0).all()
    groups = table.groupby("branch") if "branch" in table else [(0, table)]
    any_unstable = False
    for k, g in groups:
        xs = g[param].to_numpy(float)
        st = g["stable"].to_numpy(bool) if "stable" in g else np.ones(len(g), bool)
        any_unstable |= not st.all()
        ch = [v for kind, v, br in special if br == int(k) and kind in ("flutter", "restabilised", "divergence")]
        name = _BRANCH_NAMES.get(int(k), f"branch {k}") if "branch" in table else None
        _curve(a, xs, g[y].to_numpy(float) * scale, st, ch, f"C{int(k) % 10}", name, logx, False)
        _curve(b, xs, g["R"].to_numpy(float), st, ch, f"C{int(k) % 10}", None, logx, True)
    for kind, v, br in special:
        m, col, _ = _KIND_MARKS.get(kind, ("x", "k", kind))
        g = table[table["branch"] == br] if "branch" in table else table
        if not len(g):
            continue
        order = np.argsort(g[param].to_numpy(float))
        xs = g[param].to_numpy(float)[order]
        interp = (lambda c: np.interp(np.log(v), np.log(xs), g[c].to_numpy(float)[order])) if logx else \
            (lambda c: np.interp(v, xs, g[c].to_numpy(float)[order]))
        a.plot([v], [interp(y) * scale], m, color=col, ms=6, mfc="none" if m != "x" else None, mew=1.4)
        b.plot([v], [interp("R")], m, color=col, ms=6, mfc="none" if m != "x" else None, mew=1.4)
    for kind in dict.fromkeys(k for k, _, _ in special):
        m, col, lab = _KIND_MARKS.get(kind, ("x", "k", kind))
        a.plot([], [], m, color=col, ms=6, mfc="none" if m != "x" else None, mew=1.4, label=lab)
    if "branch" in table and {1, 2} <= set(table["branch"]):
        g1, g2 = (table[table["branch"] == k].sort_values(param) for k in (1, 2))
        x1, x2 = g1[param].to_numpy(float), g2[param].to_numpy(float)
        inside = (x1 >= x2.min()) & (x1 <= x2.max())
        if inside.sum() > 2 and np.allclose(np.interp(x1[inside], x2, g2["R"].to_numpy(float)),
                                            g1["R"].to_numpy(float)[inside], rtol=1e-5):
            b.text(0.03, 0.03, "side +1 and side -1 are mirror images: the same R (drawn over each other)",
                   transform=b.transAxes, fontsize=8, color="C2")
    _legend_stability(a, any_unstable)
    a.set_ylabel(ylab)
    b.set_ylabel(label("R"))
    for ax in (a, b):
        ax.set_xlabel(label(param))
        ax.grid(True, which="both", alpha=0.3)
        _plain_log(ax)
    a.legend(fontsize=9)
    if title:
        a.figure.suptitle(symbols(title))
    a.figure.tight_layout()
    return np.array([a, b])


def _branch_parts(obj):
    """(table, special points as (kind, value, branch), parameter) of a Branch, a
    BifurcationDiagram or a table."""
    if hasattr(obj, "special_table") and hasattr(obj, "param"):            # Branch
        tab = obj.table
        return tab, [(str(p.kind), float(p.value), int(p.branch or 0)) for p in obj.special], obj.param
    if hasattr(obj, "special_table"):                                       # BifurcationDiagram
        sp = obj.special_table
        return obj.table, _special_list(sp), "cauchy"
    param = "cauchy" if "cauchy" in obj else obj.columns[0]
    return obj, _special_list(obj.attrs.get("special")), param


def critical(m, cauchy_max: float | None = None, ax=None):
    """A critical map (:func:`rodnlp.critical_map`): the first branch point's C_Y against eta,
    one line per lambda, with the lateral-torsional buckling limit 12.85 / sqrt(eta)."""
    ax = ax or _new(1, figsize=(6.5, 4.5))[0]
    for lam, g in m.groupby("lam"):
        ax.loglog(g.eta, g.cauchy_crit, "o-", ms=4, label=rf"$\lambda$ = {lam:.3g}")
    eta = np.geomspace(m.eta.min(), m.eta.max(), 50)
    ax.loglog(eta, 12.85 / np.sqrt(eta), "k:", label=r"$12.85/\sqrt{\eta}$ ($\lambda \to 0$, $W = 0$)")
    if cauchy_max is not None:
        ax.axhline(cauchy_max, color="0.5", lw=0.8, ls="--", label="search limit (no branch point above)")
    ax.set_xlabel(r"$\eta = (EI)_y / GJ$")
    ax.set_ylabel("critical Cauchy number $C_Y$")
    ax.grid(True, which="both", alpha=0.3)
    _plain_log(ax)
    ax.legend(fontsize=8)
    ax.figure.tight_layout()
    return ax


# ---------------------------------------------------------------------------
# Shapes and modes
# ---------------------------------------------------------------------------
def _equal_3d(ax, pts, pad: float = 0.0) -> None:
    """Equal scales on the three axes around the points (n, 3)."""
    lo, hi = pts.min(0), pts.max(0)
    c, r = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 0.25) + pad
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))


def _axes3d(ax, figsize=(5.5, 5)):
    if ax is not None:
        return ax
    fig = _plt().figure(figsize=figsize)
    return fig.add_subplot(projection="3d")


def shape(eqs, ax=None, labels=None, sections: int = 0):
    """Centrelines of one equilibrium or a list of them in 3-D, equal scales, in units of L
    (the flow along +X, the rod clamped at the origin pointing up +Z).  ``sections`` > 0
    draws that many marks of the section's e_x direction, which show the twist."""
    eqs = list(eqs) if isinstance(eqs, (list, tuple)) else [eqs]
    ax = _axes3d(ax)
    pts = []
    for i, eq in enumerate(eqs):
        p = eq.profile(101)
        lab = labels[i] if labels else _eq_label(eq)
        ax.plot(p.x, p.y, p.z, color=f"C{i % 10}", lw=2, label=lab)
        pts.append(p[["x", "y", "z"]].to_numpy())
        if sections:
            sp = eq.profile(sections + 1)
            for p0, dv in zip(sp[["x", "y", "z"]].to_numpy(), _section_dirs(sp)):
                ax.plot(*np.c_[p0 - dv, p0 + dv], color=f"C{i % 10}", lw=1.0)
    ax.plot([0], [0], [0], "ks", ms=5)
    _equal_3d(ax, np.vstack(pts + [np.zeros((1, 3))]))
    ax.set_xlabel("$X/L$ (flow)")
    ax.set_ylabel("$Y/L$")
    ax.set_zlabel("$Z/L$")
    ax.legend(fontsize=9)
    return ax


def _eq_label(eq, tex: bool = True) -> str:
    """``U = 35 m/s, psi_0 = 90°`` (a specimen's scene) or ``C_Y = 30, psi_0 = 45°``."""
    sc = eq.scene
    sp = getattr(sc, "specimen", None)
    cy, psi = ("$C_Y$", r"$\psi_0$") if tex else ("C_Y", "psi0")
    where = f"U = {sp.speed(sc.cauchy):.3g} m/s" if sp is not None else f"{cy} = {sc.cauchy:.4g}"
    return f"{where}, {psi} = {sc.psi0:g}°"


def _section_dirs(prof, length: float = 0.06, theta=None, amplitude: float = 0.0):
    """Short segments along each section's e_x (c11, c12, c13) direction, rotated by
    ``amplitude * theta`` (small rotation, fixed frame) if given."""
    ex = prof[["c11", "c12", "c13"]].to_numpy()
    if theta is not None:
        ex = ex + amplitude * np.cross(theta, ex)
        ex /= np.linalg.norm(ex, axis=1, keepdims=True)
    return ex * length


def modes(m, n: int | None = None, amplitude: float = 0.15, title: str | None = None, fig=None):
    """The mode shapes of a :class:`rodnlp.Modes` in 3-D, one panel per mode (all of them
    unless ``n``), numbered from 1 as in the printed table: the equilibrium in grey, the
    centreline displaced by +-``amplitude`` L times the shape (solid, dotted), and marks
    along the section's e_x direction at both extremes, which show the twist of torsional
    modes.  Each title gives the frequency (Hz for a specimen, else in units of
    sqrt((EI)_y/(mu L^4))), the growth rate, the verdict and the energy shares.  Returns
    the Axes."""
    plt = _plt()
    n = len(m.table) if n is None else min(int(n), len(m.table))
    prof = m.eq.profile(101)
    marks = m.eq.profile(11)
    cols = min(n, 3)
    rows = int(math.ceil(n / cols))
    fig = fig or plt.figure(figsize=(4.3 * cols, 4.5 * rows + 0.6))
    axes = []
    hz = "frequency_hz" in m.table
    for i in range(n):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        sh = m.mode_shape(i + 1, prof.s.to_numpy())
        shm = m.mode_shape(i + 1, marks.s.to_numpy())
        ax.plot(prof.x, prof.y, prof.z, color="0.6", lw=2.2)
        pts = [prof[["x", "y", "z"]].to_numpy()]
        for sgn, ls, colour in ((1, "-", "C0"), (-1, ":", "C3")):
            X = prof.x + sgn * amplitude * sh.ux
            Y = prof.y + sgn * amplitude * sh.uy
            Z = prof.z + sgn * amplitude * sh.uz
            ax.plot(X, Y, Z, ls, color=colour, lw=1.5)
            pts.append(np.c_[X, Y, Z])
            th = shm[["theta_x", "theta_y", "theta_z"]].to_numpy()
            base = np.c_[marks.x + sgn * amplitude * shm.ux, marks.y + sgn * amplitude * shm.uy,
                         marks.z + sgn * amplitude * shm.uz]
            d = _section_dirs(marks, theta=sgn * th, amplitude=amplitude * 3)
            for p0, dv in zip(base, d):
                ax.plot(*np.c_[p0 - dv, p0 + dv], color=colour, lw=1.0)
        r = m.table.iloc[i]
        freq = f"{r.frequency_hz:.4g} Hz" if hz else rf"$\omega$ = {r.omega:.4g}"
        state = "unstable" if r.unstable else "stable"
        shares = f"bend x {r.share_bx:.2f}, bend y {r.share_by:.2f}, twist {r.share_t:.2f}"
        ax.set_title(f"mode {i + 1}: {freq}, growth {r.growth:.2g} ({state})\n{r.kind}; {shares}", fontsize=9)
        ax.set_xlabel("$X/L$", fontsize=9, labelpad=2)
        ax.set_ylabel("$Y/L$", fontsize=9, labelpad=2)
        ax.set_zlabel("$Z/L$", fontsize=9, labelpad=2)
        ax.tick_params(labelsize=8, pad=0)
        _equal_3d(ax, np.vstack(pts))
        axes.append(ax)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="0.6", lw=2.2, label="equilibrium"),
               Line2D([], [], color="C0", lw=1.5, label=f"+{amplitude:g} L x mode shape"),
               Line2D([], [], color="C3", ls=":", lw=1.5, label=f"-{amplitude:g} L x mode shape"),
               Line2D([], [], color="k", lw=1.0, label="section's $e_x$ (shows the twist, rotation x3)")]
    unit = "" if hz else r"; $\omega$ in units of $\sqrt{(EI)_y/(\mu L^4)}$"
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9, frameon=False)
    br = m.eq.branch
    side = (f", on the side {br.side:+d} branch past the branch point at $C_Y$ = {br.branch_point:.5g}"
            if br is not None else "")
    head = symbols(title) if title else f"modes at {_eq_label(m.eq)}"
    fig.suptitle(head + side + unit + f"\n{m.stability.verdict}", fontsize=10)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.08, top=0.86 if rows == 1 else 0.9, wspace=0.15, hspace=0.3)
    return np.array(axes)


# ---------------------------------------------------------------------------
# Sensitivities and calibration
# ---------------------------------------------------------------------------
def sensitivity(s, output: str = "R", ax=None, top: int | None = None):
    """A tornado chart of one output of a :class:`rodnlp.Sensitivity`: the elasticity
    d ln(output) / d ln(input) of every input, largest magnitude on top (a 1 % change of an
    input changes the output by about that many per cent).  Inputs that act only through C_Y
    (for a specimen: d, rho, C_D) are drawn as one bar, and the chart says so."""
    from ..analysis.ranking import ranked
    r = ranked(s, output)
    if top:
        r = r.head(int(top))
    ax = ax or _new(1, figsize=(6.5, 0.45 * len(r) + 1.6))[0]
    y = np.arange(len(r))[::-1]
    e = r["elasticity"].to_numpy(float)
    ax.barh(y, e, color=np.where(e >= 0, "C0", "C3"), height=0.6)
    ax.set_yticks(y, [", ".join(_symbol(x) for x in g) for g in r["inputs"]])
    ax.axvline(0, color="k", lw=0.8)
    for yi, v in zip(y, e):
        if np.isfinite(v):
            ax.text(v, yi, f" {v:+.3g} ", va="center", ha="left" if v >= 0 else "right", fontsize=8)
    lo, hi = np.nanmin(np.r_[e, 0]), np.nanmax(np.r_[e, 0])
    span = max(hi - lo, 1e-12)
    ax.set_xlim(lo - 0.25 * span, hi + 0.25 * span)
    ax.set_xlabel(f"elasticity of {label(output).split(' (')[0]}: d ln(output) / d ln(input)")
    ax.grid(True, axis="x", alpha=0.3)
    note = r.attrs.get("through_cauchy")
    if note:
        ax.set_title(f"{', '.join(note)} act only through $C_Y$ (one bar)", fontsize=9)
    ax.figure.tight_layout()
    return ax


def calibration(res, axes=None):
    """Model against data after a calibration: one panel per measured quantity, one colour per
    angle; measurements with their error bars, the calibrated model and its band at the
    result's level.  Returns the Axes."""
    data, curves = res.residuals, res.curves
    quantities = sorted(set(data.quantity))
    n = len(quantities)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    if axes is None:
        fig, axes = _plt().subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False)
    axes = np.asarray(axes).ravel()
    angles = sorted(set(data.psi0))
    for ax, q in zip(axes, quantities):
        for i, a in enumerate(angles):
            colour = f"C{i % 10}"
            c = curves[(curves.psi0 == a) & (curves.quantity == q)]
            d = data[(data.psi0 == a) & (data.quantity == q)]
            if len(c):
                ax.fill_between(c.U, c.band_low, c.band_high, color=colour, alpha=0.25, lw=0)
                ax.plot(c.U, c.model, color=colour, lw=1.4, label=rf"model, $\psi_0$ = {a:g}°")
            if len(d):
                err = d["std"] if d["std"].notna().all() else None
                ax.errorbar(d.U, d.value, yerr=err, fmt="o", ms=4, mfc="none", color=colour, capsize=2, lw=0.8,
                            label=rf"measured, $\psi_0$ = {a:g}°")
        ax.set_xlabel(label("U"))
        ax.set_ylabel(label(q))
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].legend(fontsize=8)
    axes[0].figure.suptitle(f"{res.initial.name} calibrated (band: {100 * res.level:g} % of the model's "
                            "uncertainty)", fontsize=10)
    axes[0].figure.tight_layout()
    return axes[:n]


def simulation(sim, axes=None):
    """A :class:`rodnlp.analysis.dynamics.Simulation`: the tip's excursion from the equilibrium
    (X, Y, Z) and the drag R against time, with the equilibrium's drag and the started mode's
    linear envelope ``exp(growth t)``.  Seconds and mm for a specimen.  Returns the two Axes."""
    a, b = axes if axes is not None else _new(2, figsize=(11, 4.2))
    tab, eq = sim.table, sim.eq
    dim = "t_s" in tab
    t = tab["t_s" if dim else "t"].to_numpy(float)
    scale = eq.scene.specimen.L * 1e3 if dim and eq.scene.specimen is not None else 1.0
    for i, k in enumerate("xyz"):
        a.plot(t, (tab[f"{k}_tip"] - getattr(eq, f"{k}_tip")) * scale,
               color=f"C{i}", lw=1.2, label=f"${k.upper()}_{{tip}}$")
    amp = float(np.max(np.abs(tab[["x_tip", "y_tip", "z_tip"]].iloc[0].to_numpy(float)
                              - np.array([eq.x_tip, eq.y_tip, eq.z_tip])))) * scale
    tt = tab["t"].to_numpy(float)
    env = amp * np.exp(sim.sigma.real * tt)
    top = float(np.max(np.abs(tab[["x_tip", "y_tip", "z_tip"]].to_numpy(float)
                              - np.array([eq.x_tip, eq.y_tip, eq.z_tip])))) * scale
    env = np.where(env <= 1.3 * max(top, amp), env, np.nan)      # the linear growth, while it is in view
    a.plot(t, env, "k:", lw=0.9, label=rf"linear envelope, growth {sim.sigma.real:.3g}")
    a.plot(t, -env, "k:", lw=0.9)
    a.set_ylabel("tip excursion from the equilibrium" + (" (mm)" if dim else " / $L$"))
    b.plot(t, tab["R"], color="C3", lw=1.2, label=label("R") + "(t)")
    b.axhline(eq.R, color="0.4", ls="--", lw=0.9, label="the equilibrium's")
    b.set_ylabel("drag " + label("R") + " (units of the rigid rod's)")
    b.ticklabel_format(axis="y", useOffset=False)
    for ax in (a, b):
        ax.set_xlabel("time (s)" if dim else r"time $t/T$, $T = \sqrt{\mu L^4/(EI)_y}$")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    a.figure.suptitle(f"motion from {_eq_label(eq)}, started along sigma = {sim.sigma.real:.4g} "
                      f"{'+' if sim.sigma.imag >= 0 else '-'} {abs(sim.sigma.imag):.4g}i; {sim.dynamics.label}",
                      fontsize=10)
    a.figure.tight_layout()
    return np.array([a, b])


# ---------------------------------------------------------------------------
# Interactive 3-D (plotly, optional)
# ---------------------------------------------------------------------------
def shapes_html(obj, path: str | os.PathLike, amplitude: float = 0.15, title: str | None = None) -> str:
    """An interactive 3-D view as one standalone HTML file (plotly's script inside it, so it
    opens offline): the centrelines of an equilibrium or a list of them, or for a
    :class:`rodnlp.Modes` the equilibrium with each mode's extremes (one legend entry per
    mode, click to show or hide).  Needs plotly (``pip install "rodnlp[plotly]"``).
    Returns the path written."""
    try:
        import plotly.graph_objects as go
    except ImportError:
        from ..errors import InputError
        raise InputError("the interactive view needs plotly: pip install 'rodnlp[plotly]' (or plotly).",
                         argument="path") from None
    from ..output import write_text
    from ..targets import check_file_target
    path = check_file_target(path, "path", (".html", ".htm"))
    fig = go.Figure()
    if hasattr(obj, "vectors") and hasattr(obj, "mode_shape"):          # Modes
        prof = obj.eq.profile(101)
        fig.add_trace(go.Scatter3d(x=prof.x, y=prof.y, z=prof.z, mode="lines", name="equilibrium",
                                   line=dict(color="grey", width=6)))
        hz = "frequency_hz" in obj.table
        for i in range(len(obj.table)):
            sh = obj.mode_shape(i + 1, prof.s.to_numpy())
            r = obj.table.iloc[i]
            freq = f"{r.frequency_hz:.4g} Hz" if hz else f"omega {r.omega:.4g}"
            for sgn, dash in ((1, "solid"), (-1, "dot")):
                fig.add_trace(go.Scatter3d(
                    x=prof.x + sgn * amplitude * sh.ux, y=prof.y + sgn * amplitude * sh.uy,
                    z=prof.z + sgn * amplitude * sh.uz, mode="lines", legendgroup=f"m{i}",
                    name=f"mode {i + 1}: {freq}, {r.kind}", showlegend=sgn > 0, visible=True if i == 0 else "legendonly",
                    line=dict(color=f"hsl({(i * 57) % 360},70%,45%)", width=4, dash=dash)))
        title = title or f"modes at {_eq_label(obj.eq, tex=False)}: {obj.stability.verdict}"
    else:
        eqs = list(obj) if isinstance(obj, (list, tuple)) else [obj]
        for i, eq in enumerate(eqs):
            p = eq.profile(101)
            fig.add_trace(go.Scatter3d(x=p.x, y=p.y, z=p.z, mode="lines", name=_eq_label(eq, tex=False),
                                       line=dict(width=6)))
        title = title or "rodnlp equilibria"
    fig.update_layout(title=title, scene=dict(aspectmode="data", xaxis_title="X/L (flow)", yaxis_title="Y/L",
                                              zaxis_title="Z/L"), margin=dict(l=0, r=0, t=50, b=0))
    write_text(path, fig.to_html(include_plotlyjs=True, full_html=True))
    return path


from .cycles import cycles  # noqa: E402  (it draws with the helpers above)
