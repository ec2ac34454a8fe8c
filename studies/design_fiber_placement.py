"""Where should the fibres go?  Pareto front of drag against uprightness for an R3-like rod.

For each of two flow speeds, minimise the drag of specimen R3 (its L, d, (EI)_y, mass;
lam = (EI)_y/(EI)_x and eta = (EI)_y/GJ free, i.e. the fibre layout) subject to
z_tip >= z_min, sweeping z_min up to the largest value any design can reach.  The fibre
direction faces the flow at psi0 = 45 deg; a second pass also frees psi0 (the orientation
of the reinforcement) in [0, 90].

Writes ``pareto.csv``, ``pareto.png`` and ``discussion.md`` to ``--out``.  Every design's
equilibrium is checked for stability (columns ``stable``, ``stability``); with ``--stable``
only the psi0-free fronts are run, each design with the constraint ``stable`` (the tracked
lowest mode of the linearised dynamics), and the discussion compares them with the
unconstrained fronts.

    python studies/design_fiber_placement.py [--out studies/results/design] [--points 8]
    python studies/design_fiber_placement.py --stable --out studies/results/design_stable

The first takes about 30 s of CPU (4 fronts x 8 designs x 3 starts, method "auto" = the
reduced-space method; about 7 minutes with the simultaneous NLP, which produced the committed
results: the 32 designs agree to 1e-9 in drag), the second about 20 minutes (2 fronts x 8
designs, each with and without the constraint: the stability constraint needs the
simultaneous NLP).
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import pandas as pd

import rodnlp

BOX = {"lam": (0.02, 1.0), "eta": (0.2, 50.0)}


def front(sp, U: float, psi0: float, zs, vary: dict, stable: bool = False) -> list[dict]:
    import warnings
    rows = []
    sc = sp.scene(U=U, psi0=psi0)
    for z in zs:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rodnlp.StabilityWarning)   # recorded in the table
                res = rodnlp.design(sc, vary, specimen=sp, objective="drag",
                                    constraints=[f"z_tip >= {z:.6f}"] + (["stable"] if stable else []),
                                    starts=3)
        except rodnlp.SolveError:
            rows.append(dict(U=U, z_min=z, feasible=False, free_psi0="psi0" in vary, stable_required=stable))
            continue
        eq = res.equilibria[0]
        c = res.constraints.iloc[0]
        rows.append(dict(U=U, z_min=z, feasible=True, free_psi0="psi0" in vary,
                         drag_N=res.objective, R=eq.R, z_tip=eq.z_tip, y_tip=eq.y_tip,
                         root_twist=eq.root_twist, lam=res.design["lam"], eta=res.design["eta"],
                         psi0=res.design.get("psi0", psi0), active=bool(c.active),
                         multiplier_N=c.multiplier, zeta=res.design["eta"] * (1 - res.design["lam"])
                         / res.design["lam"], stable_required=stable, stable=bool(eq.stable),
                         stability=eq.stability.kind, growth=eq.stability.growth,
                         cpu_s=res.stats.cpu_s))
        print(f"U = {U:g} m/s  z_min = {z:.3f}{' (stable)' if stable else ''}: drag {res.objective:.5f} N, "
              f"lam {res.design['lam']:.4f}, eta {res.design['eta']:.4g}, psi0 {rows[-1]['psi0']:.2f}, "
              f"twist {eq.root_twist:.3f}, {eq.stability.kind}", flush=True)
    return rows


def run(outdir: str = "studies/results/design", points: int = 8, stable: bool = False) -> pd.DataFrame:
    os.makedirs(outdir, exist_ok=True)
    sp = rodnlp.specimen("R3")
    rows = []
    for U in (20.0, 30.0):
        # the unconstrained optimum's z_tip is the left end of the front
        free = rodnlp.design(sp.scene(U=U, psi0=45.0), BOX, specimen=sp, objective="drag")
        z0 = free.equilibria[0].z_tip
        free_box = dict(BOX, psi0=(0.0, 90.0))
        if stable:
            for req in (False, True):
                rows += front(sp, U, 45.0, np.linspace(z0, z0 + 0.35, points), free_box, req)
                pd.DataFrame(rows).to_csv(os.path.join(outdir, "pareto.csv"), index=False)
            continue
        # at psi0 = 45 the reachable range is narrow (fibre past a point lowers z_tip again)
        rows += front(sp, U, 45.0, np.linspace(z0, z0 + 0.045, points), BOX)
        rows += front(sp, U, 45.0, np.linspace(z0, z0 + 0.35, points), free_box)
        path = os.path.join(outdir, "pareto.csv")
        pd.DataFrame(rows).to_csv(path, index=False)   # written as it goes
    df = pd.DataFrame(rows)
    if stable:
        _plot_stable(df, os.path.join(outdir, "pareto.png"))
        _discuss_stable(df, os.path.join(outdir, "discussion.md"))
    else:
        _plot(df, os.path.join(outdir, "pareto.png"))
        _discuss(df, os.path.join(outdir, "discussion.md"))
    return df


def _plot_stable(df: pd.DataFrame, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for (U, req), g in df[df.feasible].groupby(["U", "stable_required"]):
        lab = f"U = {U:g} m/s" + (", stability required" if req else ", unconstrained")
        ls = "-" if req else ":"
        g = g.sort_values("z_min")
        ax[0].plot(g.z_min, g.drag_N, ls, marker="o", ms=3, label=lab)
        ax[1].plot(g.z_min, g.psi0, ls, marker="o", ms=3, label=lab)
        ax[2].semilogy(g.z_min, g.eta, ls, marker="o", ms=3, label=lab)
        bad = g[~g.stable.astype(bool)]
        ax[0].plot(bad.z_min, bad.drag_N, "x", color="r", ms=7)
    ax[0].plot([], [], "rx", label="unstable equilibrium")
    ax[0].set_ylabel("least drag (N)")
    ax[1].set_ylabel("optimal psi0 (deg)")
    ax[2].set_ylabel("optimal eta = (EI)_y/GJ")
    for a in ax:
        a.set_xlabel("required z_tip / L")
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle("R3-like rod, psi0 free: least drag with and without the stability constraint")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _discuss_stable(df: pd.DataFrame, path: str) -> None:
    ok = df[df.feasible]
    lines = ["# The psi0-free fibre-placement study, with stability required\n",
             "Generated by `studies/design_fiber_placement.py --stable`; numbers from `pareto.csv` "
             "(R3's L, d, (EI)_y and mass; lam, eta, psi0 free; least drag at z_tip >= z_min; the "
             "stability of every optimum checked with the specimen's dynamics: solid circular "
             "section, mass number 0.028).\n", "| U (m/s) | z_min | unconstrained: drag (N), psi0, eta, "
             "stable | stability required: drag (N), psi0, eta, stable | drag cost |", "|---|---|---|---|---|"]
    for U, g in ok.groupby("U"):
        a = g[~g.stable_required].set_index("z_min")
        b = g[g.stable_required].set_index("z_min")
        for z in sorted(set(a.index) | set(b.index)):
            ra = a.loc[z] if z in a.index else None
            rb = b.loc[z] if z in b.index else None
            fa = (f"{ra.drag_N:.4f}, {ra.psi0:.2f}, {ra.eta:.3g}, {'yes' if ra.stable else 'NO (' + ra.stability + ')'}"
                  if ra is not None else "infeasible")
            fb = (f"{rb.drag_N:.4f}, {rb.psi0:.2f}, {rb.eta:.3g}, {'yes' if rb.stable else 'NO'}"
                  if rb is not None else "infeasible")
            cost = (f"{100 * (rb.drag_N / ra.drag_N - 1):+.2f} %" if ra is not None and rb is not None else "")
            lines.append(f"| {U:g} | {z:.3f} | {fa} | {fb} | {cost} |")
    un, con = ok[~ok.stable_required], ok[ok.stable_required]
    n_ok = int(con.stable.astype(bool).sum())
    lines += ["", f"Unconstrained, {int((~un.stable.astype(bool)).sum())} of {len(un)} optima are unstable "
              "equilibria (a real rod would leave them).  With the constraint "
              + (f"every optimum is stable ({n_ok} of {len(con)} verified)." if n_ok == len(con) else
                 f"{n_ok} of {len(con)} optima are verified stable; the others are marked NO above.")
              + "  At psi0 = 90 the rod does not twist, so eta (the torsional stiffness) does not "
              "change the drag: the optimiser may return any eta, and the stability constraint "
              "picks a stable one at no cost in drag."]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _plot(df: pd.DataFrame, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for (U, fp), g in df[df.feasible].groupby(["U", "free_psi0"]):
        lab = f"U = {U:g} m/s" + (", psi0 free" if fp else ", psi0 = 45")
        ls = "--" if fp else "-"
        ax[0].plot(g.z_min, g.drag_N, ls, marker="o", ms=3, label=lab)
        ax[1].plot(g.z_min, g.lam, ls, marker="o", ms=3, label=lab)
        ax[2].semilogy(g.z_min, g.eta, ls, marker="o", ms=3, label=lab)
    ax[0].set_ylabel("least drag (N)")
    ax[1].set_ylabel("optimal lam = (EI)_y/(EI)_x")
    ax[2].set_ylabel("optimal eta = (EI)_y/GJ")
    for a in ax:
        a.set_xlabel("required z_tip / L")
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _discuss(df: pd.DataFrame, path: str) -> None:
    ok = df[df.feasible]
    lines = ["# Fibre placement for least drag at a required uprightness (R3-like rod)\n",
             "Generated by `studies/design_fiber_placement.py`; numbers from `pareto.csv`.\n"]
    for (U, fp), g in ok.groupby(["U", "free_psi0"]):
        g = g.sort_values("z_min")
        first, last = g.iloc[0], g.iloc[-1]
        lines.append(f"- U = {U:g} m/s, psi0 {'free' if fp else 'fixed at 45 deg'}: from z_tip = "
                     f"{first.z_min:.3f} (drag {first.drag_N:.4f} N, lam {first.lam:.3f}, eta "
                     f"{first.eta:.3g}, psi0 {first.psi0:.1f}) to z_tip = {last.z_min:.3f} (drag "
                     f"{last.drag_N:.4f} N, lam {last.lam:.3f}, eta {last.eta:.3g}, psi0 "
                     f"{last.psi0:.1f}, root twist {last.root_twist:.3f}); drag per unit of "
                     f"z_tip at the stiff end {last.multiplier_N:.3f} N.")
        infeas = df[(df.U == U) & (df.free_psi0 == fp) & (~df.feasible)]
        if len(infeas):
            lines.append(f"  No design reaches z_tip >= {infeas.z_min.min():.3f}.")
    fixed, free = ok[~ok.free_psi0], ok[ok.free_psi0]
    at_lo = (np.abs(fixed.eta - BOX["eta"][0]) < 1e-6).mean() if len(fixed) else np.nan
    constrained = fixed[fixed.z_min > fixed.groupby("U").z_min.transform("min") + 1e-9]
    lines += ["", "What the optimum does (read off the table):", "",
              f"- Without a constraint the least drag is the unreinforced rod: lam = "
              f"{ok.sort_values('z_min').groupby(['U', 'free_psi0']).lam.first().round(3).tolist()} "
              "at the left end of each front (where psi0 is free and ends at 0 the soft side "
              "faces the flow and lam has no effect).  Reinforcement only stiffens; the drag "
              "reduction of the free rod comes from bending.",
              f"- At psi0 = 45 the constrained optima add fibre (lam from "
              f"{constrained.lam.max() if len(constrained) else float('nan'):.3f} down to "
              f"{constrained.lam.min() if len(constrained) else float('nan'):.3f}) and put eta at its "
              f"lower bound (GJ as high as allowed) in {100 * at_lo:.0f}% of the points: torsional "
              "stiffness keeps the rod from twisting its soft direction into the flow, which would "
              f"bend it down.  It suppresses twist rather than using it (largest |root twist| "
              f"{fixed.root_twist.abs().max():.3f}).  The reachable z_tip range is narrow: more fibre "
              "also raises the bend-twist coupling zeta = eta (1 - lam)/lam, so past a point "
              "extra fibre lowers z_tip again, and each front ends infeasible.",
              f"- With psi0 free, every constrained optimum turns the stiff direction into the flow "
              f"(psi0 = 90 in {int((np.abs(free.psi0 - 90) < 1e-3).sum())} of {len(free)} points), "
              "and z_tip then rises steadily as fibre is added; eta no longer matters there (no "
              "twist on the symmetric state), which is why its value wanders.  This is where "
              "the psi0 = 90 pitchfork enters: above the critical Cauchy number of the chosen "
              "(lam, eta) the symmetric state is unstable, and the design NLP, like the forward "
              "solver, follows it regardless.  These psi0 = 90 designs are physical only below "
              "their critical speed; adding stability as a constraint needs the continuation "
              "issue's test functions."]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/results/design")
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--stable", action="store_true", help="psi0-free fronts with and without 'stable'")
    a = ap.parse_args()
    run(a.out, a.points, a.stable)
