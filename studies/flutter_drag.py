"""Study: does flutter prevent drag reduction by reconfiguration?  R3's limit cycles past its
flutter onsets (psi0 = 0, 75, 85, and the side +1 branch at 90): amplitude and mean drag of
the fluttering rod against U, beside the (unstable) static drag.

    python studies/flutter_drag.py [--points 6] [--angles 0 75 85 90]

Writes studies/results/flutter/drag_psi0_<angle>.csv (the cycles) as each angle finishes,
summary.csv (per angle: onset, largest amplitude, largest change of the mean drag) and
flutter_drag.png.  The ranges start at the onsets the stability issue measured and span
about 15 m/s.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

import rodnlp  # noqa: E402

OUT = os.path.join(os.path.dirname(__file__), "results", "flutter")
RANGES = {0.0: (106.0, 125.0), 75.0: (61.0, 75.0), 85.0: (57.5, 72.0), 90.0: (55.0, 70.0)}
"""U ranges (m/s), from just past each onset (105.0, ~60, ~57, 54.5 m/s)."""


def _merge_summary(row: dict) -> None:
    """summary.csv keeps one row per angle: this run's replaces an earlier one (runs of other
    angles may write it too)."""
    path = os.path.join(OUT, "summary.csv")
    old = pd.read_csv(path) if os.path.exists(path) else pd.DataFrame()
    if len(old) and "psi0" in old:
        old = old[old.psi0 != row["psi0"]]
    pd.concat([old, pd.DataFrame([row])], ignore_index=True).sort_values("psi0").to_csv(path, index=False)


def _figure() -> None:
    """Amplitude and mean drag against U for every angle whose cycles are in OUT."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, psi0 in enumerate(sorted(RANGES)):
        path = os.path.join(OUT, f"drag_psi0_{psi0:g}.csv")
        if not os.path.exists(path):
            continue
        t = pd.read_csv(path)
        colour = f"C{k}"
        amp = t[["amplitude_x_tip_mm", "amplitude_y_tip_mm", "amplitude_z_tip_mm"]].max(axis=1)
        lab = rf"$\psi_0$ = {psi0:g}$\degree$" + (" (side branch)" if psi0 == 90 else "")
        a.plot(t.U, amp, "o-", color=colour, label=lab)
        b.plot(t.U, t.mean_drag_N, "o-", color=colour, label=lab + ": mean in flutter")
        b.plot(t.U, t.static_drag_N, "--", color=colour, lw=1, label="static (unstable)")
    a.set_xlabel("$U$ (m/s)")
    a.set_ylabel("largest peak-to-peak tip excursion (mm)")
    b.set_xlabel("$U$ (m/s)")
    b.set_ylabel("drag $F$ (N)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("R3's limit cycles: amplitude, and the mean drag of the fluttering rod beside the static drag")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "flutter_drag.png"), dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=6)
    ap.add_argument("--angles", type=float, nargs="+", default=list(RANGES))
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from the tables in OUT")
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    if args.plot_only:
        _figure()
        return
    r3 = rodnlp.specimen("R3")
    for psi0 in args.angles:
        t0 = time.process_time()
        try:
            cyc = rodnlp.flutter(r3, speed=RANGES[psi0], psi0=psi0, points=args.points, progress=True)
        except rodnlp.SolveError as e:
            print(f"psi0 = {psi0:g}: {e}")
            _merge_summary(dict(psi0=psi0, note=str(e)))
            continue
        t = cyc.table
        t.to_csv(os.path.join(OUT, f"drag_psi0_{psi0:g}.csv"), index=False)
        gain = (t.mean_drag_N / t.static_drag_N - 1)
        row = dict(psi0=psi0, onset_U=cyc.hopf["U"], kind=cyc.hopf["kind"], cycles=len(t),
                   stable=int(t.stable.sum()), max_amplitude_z_mm=t.amplitude_z_tip_mm.max(),
                   max_amplitude_y_mm=t.amplitude_y_tip_mm.max(), max_mean_drag_change=float(gain.abs().max()),
                   max_harmonics=int(t.harmonics.max()), cpu_s=time.process_time() - t0, note="")
        _merge_summary(row)
        print(pd.DataFrame([row]).to_string(index=False))
        _figure()


if __name__ == "__main__":
    main()
