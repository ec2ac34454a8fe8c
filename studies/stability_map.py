"""Where does R3's equilibrium lose stability?  Sweeps over C_Y 0.1-1000 for psi0 = 0-90,
undamped (no rotary inertia, quasi-static torsion, mass number 0), in the small-damping limit
(``Dynamics()``, the default of a plain Scene: no rotary inertia, a vanishing damping) and with
the specimen's own dynamics (solid circular section, mass number 0.028), each following the
stable branch, every row checked.

Writes ``onsets.csv`` (every special point: branch points, flutter, restabilisation),
``sweeps.csv`` (every row) and ``stability.png`` to ``--out``.

    python studies/stability_map.py [--out studies/results/stability] [--points 60]

About 6 minutes of CPU.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import rodnlp  # noqa: E402

PSI = (0, 15, 30, 45, 60, 75, 85, 90)


def run(outdir: str, points: int) -> pd.DataFrame:
    os.makedirs(outdir, exist_ok=True)
    r3 = rodnlp.specimen("R3")
    cs = np.geomspace(0.1, 1000.0, points)
    rows, special = [], []
    for label, dyn in (("undamped, j = 0", rodnlp.Dynamics(mass_number=0.0)),
                       ("small-damping limit, j = 0", rodnlp.Dynamics()),
                       ("R3's own (damped, rotary inertia)", r3.dynamics())):
        for psi in PSI:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rodnlp.StabilityWarning)
                df = rodnlp.sweep(r3, cauchy=cs, psi0=float(psi), dynamics=dyn, error_estimate=False, tol=None)
            df["dynamics"] = label
            rows.append(df)
            for sp in df.attrs["special"]:
                special.append(dict(sp.as_row(), psi0=psi, dynamics=label, U=r3.speed(sp.value)))
            msg = ", ".join(f"{s.kind} at C_Y = {s.value:.6g}" for s in df.attrs["special"]) or "stable throughout"
            print(f"{label:36s} psi0 = {psi:2d}: {msg}", flush=True)
            pd.DataFrame(special).to_csv(os.path.join(outdir, "onsets.csv"), index=False)
    out = pd.concat(rows, ignore_index=True)
    out.to_csv(os.path.join(outdir, "sweeps.csv"), index=False)
    _plot(out, pd.DataFrame(special), os.path.join(outdir, "stability.png"))
    return pd.DataFrame(special)


def _plot(df: pd.DataFrame, sp: pd.DataFrame, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8), sharey=True)
    for a, (label, g) in zip(ax, df.groupby("dynamics", sort=False)):
        for k, (psi, h) in enumerate(g.groupby("psi0")):
            c, R, st = h.cauchy.to_numpy(), h.R.to_numpy(), h.stable.to_numpy(bool)
            a.loglog(c, R, "-", color=f"C{k}", lw=0.8, alpha=0.5)
            a.loglog(np.where(st, c, np.nan), np.where(st, R, np.nan), "-", color=f"C{k}", lw=2,
                     label=f"psi0 = {psi:g}")
        s = sp[sp.dynamics == label]
        for r in s.itertuples():
            h = g[g.psi0 == r.psi0]
            y = np.interp(np.log(r.cauchy), np.log(h.cauchy), h.R)
            a.plot([r.cauchy], [y], {"flutter": "r^", "branch point": "ko", "restabilised": "gv"}.get(r.kind, "kx"), ms=5)
        a.set_title(f"R3, {label}: thick = stable", fontsize=9)
        a.set_xlabel("Cauchy number $C_Y$")
        a.grid(True, which="both", alpha=0.3)
    ax[0].set_ylabel("reconfiguration number R")
    ax[0].plot([], [], "r^", label="flutter")
    ax[0].plot([], [], "ko", label="branch point")
    ax[0].plot([], [], "gv", label="restabilised")
    ax[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/results/stability")
    ap.add_argument("--points", type=int, default=60)
    a = ap.parse_args()
    run(a.out, a.points)
