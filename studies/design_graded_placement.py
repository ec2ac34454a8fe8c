"""Where along the rod should the fibres go?  Least drag of an R3-like rod at equal fibre,
uniform against 5 and 10 segments.

The rod: R3's dimensionless groups (W = 3.716, psi0 = 45 deg; C_Y of R3 at U = 10, 20 and
30 m/s).  The fibre: lam = (EI)_y/(EI)_x of each segment and eta = (EI)_y/GJ free in
[0.05, 1] x [0.2, 20]; the amount of fibre, sum_s L_s (1/lam_s - 1) (Eq. 33 integrated
along s), held at R3's own, 1/0.21 - 1 = 3.762 ("fibre" in the design constraints, both
bounds).  For each number of segments (1, 5, 10) four designs: the least R at each speed
alone, and the least mean R over the three speeds.  method = "auto" (the reduced-space
method), 3 starts each.

Writes ``graded.csv`` (one row per design and segment), ``graded.png`` (lam(s), eta(s)
of the optima; drag saved against the uniform rod) and ``discussion.md`` to ``--out``.
The table is written after every design, so an interruption keeps what finished.

    python studies/design_graded_placement.py [--out studies/results/graded] [--starts 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import time
import warnings

import numpy as np
import pandas as pd

import rodnlp

BOX = {"lam": (0.05, 1.0), "eta": (0.2, 20.0)}
R3 = dict(weight=3.716, psi0=45.0)
FIBRE = 1.0 / 0.21 - 1.0
SPEEDS = (10.0, 20.0, 30.0)
SEGMENTS = (1, 5, 10)


def scene(S: int, cauchy: float) -> rodnlp.Scene:
    """The R3-like rod cut into S equal segments, all at R3's lam and eta (the start)."""
    if S == 1:
        return rodnlp.Scene(cauchy=cauchy, lam=0.21, eta=1.2, **R3)
    br = tuple(np.linspace(0.0, 1.0, S + 1)[1:-1])
    return rodnlp.Scene(cauchy=cauchy, lam=rodnlp.Segments(br, [0.21] * S),
                        eta=rodnlp.Segments(br, [1.2] * S), **R3)


def one(S: int, cauchys: list[float], starts: int, method: str = "auto") -> rodnlp.DesignResult:
    ops = [{"cauchy": c} for c in cauchys]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rodnlp.StabilityWarning)     # recorded in the table
        return rodnlp.design(scene(S, cauchys[0]), BOX, operating_points=ops, objective="mean R",
                             constraints=[f"fibre <= {FIBRE:.12g}", f"fibre >= {FIBRE:.12g}"],
                             starts=starts, method=method)


def run(outdir: str = "studies/results/graded", starts: int = 3) -> pd.DataFrame:
    os.makedirs(outdir, exist_ok=True)
    r3 = rodnlp.specimen("R3")
    cs = [r3.cauchy(U) for U in SPEEDS]
    cases = [(f"U = {U:g} m/s", [c]) for U, c in zip(SPEEDS, cs)] + [("mean of the 3 speeds", cs)]
    rows = []
    for S in SEGMENTS:
        for name, pts in cases:
            t0 = time.process_time()
            res = one(S, pts, starts)
            cpu = time.process_time() - t0
            edges = np.linspace(0.0, 1.0, S + 1)
            for s in range(S):
                k = (lambda n: f"{n}[{s}]") if S > 1 else (lambda n: n)
                rows.append(dict(case=name, segments=S, segment=s, s_from=edges[s], s_to=edges[s + 1],
                                 lam=res.design[k("lam")], eta=res.design[k("eta")],
                                 fibre_density=1.0 / res.design[k("lam")] - 1.0,
                                 objective_R=res.objective, R_points=";".join(f"{e.R:.10g}" for e in res.equilibria),
                                 stable=all(bool(e.stable) for e in res.equilibria),
                                 cpu_s=cpu, iterations=res.stats.iterations, method=res.stats.method))
            pd.DataFrame(rows).to_csv(os.path.join(outdir, "graded.csv"), index=False)
            print(f"{S:2d} segment(s), {name:22s}: mean R {res.objective:.6f}, lam "
                  f"{[round(rows[-S + i]['lam'], 3) for i in range(S)]}, {cpu:.1f} s CPU", flush=True)
    df = pd.DataFrame(rows)
    _plot(df, os.path.join(outdir, "graded.png"))
    _discuss(df, os.path.join(outdir, "discussion.md"))
    return df


def _saving(df: pd.DataFrame) -> pd.DataFrame:
    best = df.groupby(["case", "segments"]).objective_R.first().unstack()
    return pd.DataFrame({S: 1.0 - best[S] / best[1] for S in SEGMENTS if S > 1})


def _plot(df: pd.DataFrame, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for (case, S), g in df[df.segments > 1].groupby(["case", "segments"]):
        if S != max(SEGMENTS) and case != "mean of the 3 speeds":
            continue
        s = np.r_[g.s_from.to_numpy(), g.s_to.to_numpy()[-1]]
        ls = "-" if S == max(SEGMENTS) else "--"
        ax[0].step(s, np.r_[g.lam.to_numpy(), g.lam.to_numpy()[-1]], where="post", ls=ls, label=f"{case}, {S} seg.")
        ax[1].step(s, np.r_[g.eta.to_numpy(), g.eta.to_numpy()[-1]], where="post", ls=ls, label=f"{case}, {S} seg.")
    ax[0].axhline(0.21, color="k", lw=0.8, ls=":", label="R3 (uniform, same fibre)")
    ax[0].set_xlabel("s (root 0, tip 1)")
    ax[0].set_ylabel("lam = (EI)_y/(EI)_x  (lower: more fibre)")
    ax[1].set_xlabel("s")
    ax[1].set_ylabel("eta = (EI)_y/GJ")
    ax[1].set_yscale("log")
    sav = _saving(df)
    x = np.arange(len(sav.index))
    for j, S in enumerate(sav.columns):
        ax[2].bar(x + 0.35 * j, 100 * sav[S].to_numpy(), width=0.35, label=f"{S} segments")
    ax[2].set_xticks(x + 0.175, sav.index, rotation=15)
    ax[2].set_ylabel("drag saved against the best uniform rod (%)")
    for a in ax:
        a.legend(fontsize=7)
    ax[0].set_title("optimal lam(s): where the fibre goes")
    ax[1].set_title("optimal eta(s)")
    ax[2].set_title(f"equal fibre ({FIBRE:.3f}, R3's)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _range(v) -> str:
    return f"{v.min():.3g}-{v.max():.3g}"


def _discuss(df: pd.DataFrame, path: str) -> None:
    sav = _saving(df)
    best = df.groupby(["case", "segments"]).objective_R.first().unstack()
    lines = ["# Graded fibre placement: least drag at equal fibre", "",
             f"R3-like rod (W = 3.716, psi0 = 45 deg), fibre sum L_s (1/lam_s - 1) = {FIBRE:.4f} "
             "(R3's own), lam in [0.05, 1] and eta in [0.2, 20] per segment; objective R (mean R "
             "for the three speeds).  `python studies/design_graded_placement.py`.", "",
             "| case | R, uniform | R, 5 segments | R, 10 segments | saved, 5 | saved, 10 |",
             "|---|---|---|---|---|---|"]
    for case in best.index:
        lines.append(f"| {case} | {best.loc[case, 1]:.6f} | {best.loc[case, 5]:.6f} | "
                     f"{best.loc[case, 10]:.6f} | {100 * sav.loc[case, 5]:.2f} % | {100 * sav.loc[case, 10]:.2f} % |")
    g = df[(df.segments == max(SEGMENTS)) & (df.case == "mean of the 3 speeds")]
    root, tip = g.fibre_density.iloc[: len(g) // 2].mean(), g.fibre_density.iloc[len(g) // 2:].mean()
    heavy = g.sort_values("fibre_density", ascending=False).head(3)
    unstable = df[~df.stable.astype(bool)][["case", "segments"]].drop_duplicates()
    cpu = df.groupby(["segments"]).cpu_s.apply(lambda c: c.unique().sum())
    lines += ["",
              f"- Where the fibres go (10 segments, mean of the speeds): mean fibre density "
              f"1/lam - 1 = {root:.2f} on the root half against {tip:.2f} on the tip half; the three "
              f"densest segments are those starting at s = "
              f"{', '.join(f'{v:.1f}' for v in heavy.s_from)} (lam {', '.join(f'{v:.3f}' for v in heavy.lam)}).",
              f"- eta (torsional compliance) of the same design: {_range(g.eta.iloc[: len(g) // 2])} on "
              f"the root half, {_range(g.eta.iloc[len(g) // 2:])} on the tip half; mostly at a bound "
              "of [0.2, 20].  Even where a segment has no fibre (lam = 1, isotropic in bending) its "
              "torsional stiffness matters: it carries the twist to the anisotropic segments.",
              f"- Unstable optima: {'none' if unstable.empty else unstable.to_dict('records')} "
              "(every equilibrium checked by the linearised dynamics).",
              f"- CPU: {', '.join(f'{S} segment(s) {c:.1f} s' for S, c in cpu.items())} for the four "
              "designs with 3 starts each (method auto = reduced).",
              f"- Ten segments against five: mean design R lower by "
              f"{best.loc['mean of the 3 speeds', 5] - best.loc['mean of the 3 speeds', 10]:.1e}; "
              f"largest gain in saving {100 * (sav[10] - sav[5]).max():.2f} % ({(sav[10] - sav[5]).idxmax()}).",
              "- Not tested here, a reading of the optima: the unreinforced, torsionally stiff root "
              "lets the rod bend over freely, and the fibre placed beyond mid-span stiffens only "
              "the part that must resist the flow's twisting; a uniform rod spends fibre where it "
              "only stiffens the bend near the root."]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/results/graded")
    ap.add_argument("--starts", type=int, default=3)
    a = ap.parse_args()
    run(a.out, a.starts)
