"""Regenerate the model results of the paper (Figs. 5-12, Table 3) with rodnlp.

``rodnlp reproduce --out report/`` writes one PNG and one CSV per figure and a
``report.md`` that puts the paper's published values beside ours.  What needs branch
switching at psi0 = 90 (the asymmetric post-bifurcation branches of Figs. 6-8, 11, 12)
is not produced yet; the report says so and shows the symmetric branch only.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
import pandas as pd

from .bifurcation import bifurcation_diagram
from .numerics import golden_section
from .plots import plt
from .scene import Scene, specimen
from .sensitivity import equivalent, loglog_vogel, sensitivities, torsion_length
from .solvers import solve, sweep

__all__ = ["reproduce"]

PSI_ALL = (0, 15, 30, 45, 60, 75, 85, 90)
TABLE3_PAPER = {0: (-0.76, -0.72, -0.70), 15: (-0.76, -0.72, -0.72), 30: (-0.76, -0.72, -0.72),
                45: (-0.76, -0.72, -0.72), 60: (-0.74, -0.70, -0.70), 75: (-0.74, -0.68, -0.68),
                90: (-0.76, -0.68, -0.68)}
FAST = dict(error_estimate=False, tol=None, stability=False)   # default mesh: < 1e-8 over this range (README)
MISSING_90 = ("psi0 = 90: Figs. 11 (twist profile) and 12 (torsion length) and the Fig. 5 "
              "shapes show the symmetric branch only; Figs. 6-8 and Table 3 have the asymmetric "
              "branches too. Pseudo-arclength continuation through folds is not in rodnlp yet.")


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _r3_branches_90() -> pd.DataFrame:
    """R3 at psi0 = 90: the symmetric branch and the two asymmetric ones (rodnlp branch)."""
    r3 = specimen("R3")
    diagram = bifurcation_diagram(r3.scene(cauchy=r3.cauchy(5.0), psi0=90.0), r3.cauchy(5.0),
                                  max(1000.0, r3.cauchy(65.0)), 80)
    br, sp = diagram.table(), diagram.special_table()
    br["U"] = [r3.speed(c) for c in br.cauchy]
    br["drag_N"] = [r3.drag(R, u) for R, u in zip(br.R, br.U)]
    br["torque_Nm"] = [r3.torque(t) for t in br.root_torque]
    for k in ("x", "y", "z"):
        br[f"{k}_tip_mm"] = [r3.length_mm(v) for v in br[f"{k}_tip"]]
    br.attrs["special"] = sp
    return br


def _r3_speed_sweeps(out: str) -> pd.DataFrame:
    r3 = specimen("R3")
    U = np.linspace(5.0, 65.0, 61)
    b90 = _r3_branches_90()
    b90[b90.U <= 65.0].to_csv(os.path.join(out, "fig6_7_8_r3_psi90_branches.csv"), index=False)
    frames = []
    for psi in PSI_ALL:
        df = sweep(r3, speed=U, psi0=float(psi), **FAST)
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    df.to_csv(os.path.join(out, "fig6_7_8_r3_vs_speed.csv"), index=False)
    df.attrs["b90"] = b90
    # Fig. 6: tips
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for psi in (0, 45, 90):
        g = df[df.psi0 == psi]
        for a, k in zip(ax, ("x", "y", "z")):
            a.plot(g.U, g[f"{k}_tip_mm"], label=f"psi0 = {psi}" + (" (symmetric, unstable past U*)"
                                                                   if psi == 90 else ""))
    for j in (1, 2):
        g = b90[(b90.branch == j) & (b90.U <= 65.0)]
        for a, k in zip(ax, ("x", "y", "z")):
            a.plot(g.U, g[f"{k}_tip_mm"], "k--", lw=1, label="psi0 = 90, asymmetric" if j == 1 else None)
    for a, k in zip(ax, ("X", "Y", "Z")):
        a.set_xlabel("U (m/s)")
        a.set_ylabel(f"{k}_tip (mm)")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle("Fig. 6: tip of R3")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig6_tips.png"), dpi=110)
    plt.close(fig)
    # Figs. 7, 8
    for col, name, lab in (("drag_N", "fig7_drag.png", "drag (N)"), ("torque_Nm", "fig8_torque.png",
                                                                      "root torque M_Z (N m)")):
        fig, a = plt.subplots(figsize=(6.5, 4.5))
        for psi in PSI_ALL:
            g = df[df.psi0 == psi]
            a.plot(g.U, g[col], label=f"psi0 = {psi}")
        g = b90[(b90.branch == 1) & (b90.U <= 65.0)]
        a.plot(g.U, g[col], "k--", lw=1, label="psi0 = 90, asymmetric")
        if col == "drag_N":
            a.plot(U, r3.drag_scale * U ** 2, "k--", lw=1, label="rigid rod")
        a.set_xlabel("U (m/s)")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
    return df


def _collapse(out: str) -> pd.DataFrame:
    cs = np.geomspace(0.1, 1000.0, 50)
    frames = []
    for name in ("R1", "R2", "R3"):
        sp = specimen(name)
        for psi in (0, 30, 60, 90):
            df = sweep(sp, cauchy=cs, psi0=float(psi), **FAST)
            df["cauchy_eq"] = [equivalent(Scene(cauchy=c, lam=sp.lam, eta=sp.eta, psi0=psi))["cauchy_eq"]
                               for c in df.cauchy]
            frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    df.to_csv(os.path.join(out, "fig9_10_collapse.csv"), index=False)
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for a, x, lab in ((ax[0], "cauchy", "$C_Y$"), (ax[1], "cauchy_eq", "$C_Y^*$ (Eq. 41)")):
        for (name, psi), g in df.groupby(["specimen", "psi0"]):
            a.loglog(g[x], g.R, label=f"{name} psi0 = {psi:g}", lw=1)
        a.axhline(1.0, color="k", ls="--", lw=0.8)
        xx = np.geomspace(100, 1000, 5)
        a.loglog(xx, 0.89 * xx ** (-1 / 3), "k:", lw=1.5, label="slope -1/3")
        a.set_xlabel(lab)
        a.set_ylabel("$\\mathcal{R}$")
        a.grid(alpha=0.3, which="both")
    ax[0].set_title("Fig. 9/10a: R against C_Y")
    ax[1].set_title("Fig. 10b: R against C_Y*")
    ax[1].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig9_10_collapse.png"), dpi=110)
    plt.close(fig)
    return df


def _twist_profiles(out: str) -> pd.DataFrame:
    r3 = specimen("R3")
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    for a, psi in zip(ax, (45.0, 90.0)):
        ratio = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=psi))["EI_eq_ratio"]
        eq = None
        for cstar in (1.0, 5.0, 10.0, 30.0, 100.0, 300.0):
            sc = r3.scene(cauchy=cstar * ratio, psi0=psi)
            eq = solve(sc, guess=eq, check_stability=False) if eq is not None else solve(sc)
            prof = eq.profile(np.linspace(0, 1, 201))
            a.plot(prof.s, prof.tau, label=f"C_Y* = {cstar:g}")
            rows += [dict(psi0=psi, cauchy_eq=cstar, s=s, tau=t) for s, t in zip(prof.s, prof.tau)]
        a.set_title(f"Fig. 11: R3, psi0 = {psi:g}" + (" (symmetric branch: no twist)" if psi == 90 else ""))
        a.set_xlabel("s / L")
        a.set_ylabel("twist tau L")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig11_twist.png"), dpi=110)
    plt.close(fig)
    df = pd.DataFrame(rows)
    df.to_csv(os.path.join(out, "fig11_twist.csv"), index=False)
    return df


def _torsion_length(out: str) -> pd.DataFrame:
    r3 = specimen("R3")
    frames = []
    fig, a = plt.subplots(figsize=(6.5, 4.5))
    for psi in (15.0, 45.0, 75.0):
        ratio = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=psi))["EI_eq_ratio"]
        df = sweep(r3, cauchy=np.geomspace(0.5, 1000.0, 50) * ratio, psi0=psi, **FAST)
        df["cauchy_eq"] = df.cauchy / ratio
        df["torsion_length"] = [torsion_length(Scene(lam=r3.lam, eta=r3.eta, psi0=psi), t)
                                for t in df.root_torque]
        frames.append(df)
        a.loglog(df.cauchy_eq, df.torsion_length, label=f"psi0 = {psi:g}")
    xx = np.geomspace(100, 1000, 5)
    ref = frames[1].set_index("cauchy_eq").torsion_length
    a.loglog(xx, ref.iloc[-1] * (xx / ref.index[-1]) ** (-1 / 3), "k:", label="slope -1/3")
    a.set_xlabel("$C_Y^*$")
    a.set_ylabel("torsion length (Eq. 42)")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    a.set_title("Fig. 12: R3")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig12_torsion_length.png"), dpi=110)
    plt.close(fig)
    df = pd.concat(frames, ignore_index=True)
    df.to_csv(os.path.join(out, "fig12_torsion_length.csv"), index=False)
    return df


def _table3(out: str) -> pd.DataFrame:
    r3 = specimen("R3")
    rows = []
    for psi, paper in TABLE3_PAPER.items():
        df = sweep(r3, cauchy=np.geomspace(100.0, 1000.0, 31), psi0=float(psi), **FAST)
        for (lo, hi), p in zip(((100, 300), (300, 500), (500, 1000)), paper):
            v = loglog_vogel(df, lo, hi)
            rows.append(dict(psi0=psi, range=v["range"], ours=round(v["fit"], 3), paper=p,
                             difference=round(v["fit"] - p, 3)))
    t = pd.DataFrame(rows)
    b90 = _r3_branches_90()
    asym = b90[b90.branch == 1]
    for (lo, hi), p in zip(((100, 300), (300, 500), (500, 1000)), TABLE3_PAPER[90]):
        v = loglog_vogel(asym, lo, hi)
        t = pd.concat([t, pd.DataFrame([dict(psi0="90 asym.", range=v["range"], ours=round(v["fit"], 3),
                                              paper=p, difference=round(v["fit"] - p, 3))])],
                      ignore_index=True)
    t.to_csv(os.path.join(out, "table3_vogel.csv"), index=False)
    return t


def _shapes(out: str) -> None:
    r3 = specimen("R3")
    fig, ax = plt.subplots(2, 3, figsize=(12, 7), sharey=True)
    for j, psi in enumerate((0.0, 45.0, 90.0)):
        for U in (10.0, 20.0, 30.0):
            eq = solve(r3.scene(U=U, psi0=psi), check_stability=False, follow="connected")
            prof = eq.profile(101)
            L = r3.L * 1e3
            ax[0, j].plot(prof.y * L, prof.z * L, label=f"U = {U:g}")
            ax[1, j].plot(prof.x * L, prof.z * L, label=f"U = {U:g}")
        ax[0, j].set_title(f"psi0 = {psi:g}: front view (Y-Z)")
        ax[1, j].set_title("side view (X-Z)")
        for a in ax[:, j]:
            a.set_aspect("equal")
            a.grid(alpha=0.3)
        ax[1, j].set_xlabel("mm")
    ax[0, 0].legend(fontsize=8)
    ax[0, 0].set_ylabel("Z (mm)")
    ax[1, 0].set_ylabel("Z (mm)")
    fig.suptitle("Fig. 5-style shapes of R3 (psi0 = 90: symmetric branch)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig5_shapes.png"), dpi=110)
    plt.close(fig)


def _pitchfork() -> tuple[float, float]:
    """C_Y and U of the pitchfork on R3's symmetric psi0 = 90 branch, at the minimum of the
    condition estimate (golden section; the estimate falls to zero at the singular point)."""
    r3 = specimen("R3")
    lo, hi = 25.0, 40.0
    eq = solve(r3.scene(cauchy=lo, psi0=90.0), check_stability=False)

    def rc(c):
        nonlocal eq
        eq = solve(r3.scene(cauchy=c, psi0=90.0), guess=eq, error_estimate=False, tol=None,
                   check_stability=False)
        return sensitivities(eq, table=False).rcond

    cy = golden_section(rc, lo, hi, tol=1e-6)
    return cy, r3.speed(cy)


def reproduce(out: str = "report") -> float:
    """Write all figures, CSVs and report.md to ``out``; return the CPU seconds it took."""
    import warnings

    from .errors import StabilityWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)   # the figures say where curves are unstable
        return _reproduce(out)


def _reproduce(out: str) -> float:
    os.makedirs(out, exist_ok=True)
    t0, c0 = time.perf_counter(), time.process_time()
    steps = [("Figs. 6-8: R3 against U, 8 angles", _r3_speed_sweeps),
             ("Figs. 9-10: R1-R3 collapse", _collapse),
             ("Fig. 11: twist profiles", _twist_profiles),
             ("Fig. 12: torsion length", _torsion_length),
             ("Table 3: Vogel exponents", _table3),
             ("Fig. 5: shapes", _shapes)]
    res = {}
    for i, (label, fn) in enumerate(steps, 1):
        _say(f"[{i}/{len(steps) + 1}] {label} ... ({time.perf_counter() - t0:.0f} s)")
        res[fn.__name__] = fn(out)
    _say(f"[{len(steps) + 1}/{len(steps) + 1}] pitchfork of R3 at psi0 = 90 ...")
    cy, U = _pitchfork()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    _write_report(out, res, cy, U, wall, cpu)
    _say(f"done in {wall:.1f} s ({cpu:.1f} s CPU); report in {os.path.join(out, 'report.md')}")
    return cpu


def _write_report(out, res, cy, U, wall, cpu) -> None:
    df = res["_r3_speed_sweeps"]
    t3 = res["_table3"]
    r3 = specimen("R3")
    g45 = df[df.psi0 == 45]
    peak = g45.loc[g45.y_tip_mm.idxmax()]
    t0_ = df[df.psi0 == 0]
    diffs = t3[t3.psi0.astype(str).isin([str(p) for p in PSI_ALL if p < 90])].difference
    b90 = df.attrs["b90"]
    asym = b90[(b90.branch == 1) & (b90.U <= 65.0)]
    i = asym.y_tip_mm.abs().idxmax()
    lines = ["# rodnlp: the paper's model results, regenerated\n",
             f"Made by `rodnlp reproduce` in {wall:.1f} s ({cpu:.1f} s CPU). Default discretisation "
             "(degree 5, 24 intervals), no per-point error estimate (the default mesh is within "
             "1e-8 over this range, see README). Each figure's data is in the CSV beside it.\n",
             "## Published values beside ours\n",
             "| quantity | paper | rodnlp |", "|---|---|---|",
             f"| pitchfork of R3 at psi0 = 90 (critical speed) | about 27 m/s (model), 26 m/s (exp.) | "
             f"{U:.2f} m/s (C_Y = {cy:.4f}, minimum of the condition estimate on the symmetric branch) |",
             f"| post-bifurcation tip excursion, psi0 = 90 (Fig. 6b) | about +-31 mm | +-{abs(asym.y_tip_mm[i]):.1f} mm "
             f"at U = {asym.U[i]:.1f} m/s (both mirror branches, `rodnlp branch`) |",
             f"| R3 weight number W | 3.72 | {r3.weight:.3f} |",
             f"| Y_tip of R3 at psi0 = 45 (Fig. 6b) | rises, then falls as the rod twists back | "
             f"rises to {peak.y_tip_mm:.1f} mm at U = {peak.U:.0f} m/s, {g45.y_tip_mm.iloc[-1]:.1f} mm "
             f"at 65 m/s |",
             f"| psi0 = 0: out-of-plane tip and torque (Figs. 6b, 8) | zero | largest Y_tip "
             f"{t0_.y_tip_mm.abs().max():.1e} mm, largest M_Z {t0_.torque_Nm.abs().max():.1e} N m |",
             "| large-C_Y slope of R (planar, W = 0) | -1/3 (theta = -2/3) | see Fig. 9 and README |",
             "", "## Table 3: Vogel exponents of R3 (log-log fits of R over C_Y ranges)\n",
             "| psi0 | range | ours | paper (model row) | ours - paper |", "|---|---|---|---|---|"]
    lines += [f"| {r.psi0} | {r.range} | {r.ours:.3f} | {r.paper:.2f} | {r.difference:+.3f} |"
              for r in t3.itertuples()]
    lines += ["", f"For psi0 <= 75 ours differ from the paper's model row by {diffs.min():+.3f} "
              f"to {diffs.max():+.3f} (the paper rounds to 0.02; its fits' point sets are not "
              "given). At psi0 = 90 the row '90' is our symmetric (unstable) branch and '90 asym.' "
              "the asymmetric branch that AUTO followed in the paper.", "",
              "## What is missing\n", f"- {MISSING_90}", "",
              "## Figures\n"]
    for f in ("fig5_shapes", "fig6_tips", "fig7_drag", "fig8_torque", "fig9_10_collapse",
              "fig11_twist", "fig12_torsion_length"):
        lines.append(f"![{f}]({f}.png)\n")
    with open(os.path.join(out, "report.md"), "w") as fh:
        fh.write("\n".join(lines))
