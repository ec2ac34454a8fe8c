"""Past the flutter point: does the motion saturate, and what is its mean drag?

R3 at psi0 = 0 with its own dynamics flutters from C_Y = 470.3 (the in-plane pair at
omega ~ 24.5 T^-1).  At C_Y = 490 the equilibrium is perturbed by 1e-3 L along that mode and
the nonlinear motion integrated to t = 30 T (rodnlp.simulate, rtol 1e-5; both can be set).  Printed: the
peak-to-peak tip excursion, the mean and rms of R over windows of 2 T, against the static
(unstable) equilibrium's R.  Written: studies/results/flutter/r3_psi0_0_cy490.csv (every 4th
step) and .png.

    python studies/flutter_saturation.py          # about 140 s of CPU
    python studies/flutter_saturation.py --rtol 3e-6 --t-end 40
"""

import argparse
import math
import os
import time

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import rodnlp  # noqa: E402

OUT = os.path.join(os.path.dirname(__file__), "results", "flutter")


def _peak(t, y, sign):
    """The extreme of sign*y, refined by a parabola through its sample and the two beside it."""
    i = int(np.argmax(sign * y))
    i = min(max(i, 1), len(y) - 2)
    co = np.polyfit(t[i - 1:i + 2], y[i - 1:i + 2], 2)
    return float(np.polyval(co, -co[1] / (2 * co[0])))


def _tmean(t, y) -> float:
    """The time average over the steps (trapezoid): the adaptive steps are not uniform along a
    cycle (dt 3e-4 to 4.5e-3 T at rtol 1e-5), so a plain mean of the rows is biased (by 3e-4 in
    R, measured)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def _period(t, y):
    """Mean spacing of the upward crossings of y's mean (linear interpolation)."""
    m = y - y.mean()
    k = np.flatnonzero((m[:-1] < 0) & (m[1:] >= 0))
    tc = t[k] - m[k] * (t[k + 1] - t[k]) / (m[k + 1] - m[k])
    return float(np.mean(np.diff(tc)))


def main(rtol: float, t_end: float) -> None:
    os.makedirs(OUT, exist_ok=True)
    r3 = rodnlp.specimen("R3")
    eq = rodnlp.solve(r3.scene(cauchy=490.0, psi0=0.0), check_stability=False)
    m = rodnlp.modes(eq)
    k = int(m.table.iloc[(m.table.omega - 24.5).abs().argmin()]["mode"])
    t0 = time.process_time()
    sim = rodnlp.simulate(eq, t_end, perturbation=1e-3, mode=k, rtol=rtol, max_steps=200000, progress=True)
    cpu = time.process_time() - t0
    t = sim.table
    print(f"{len(t)} steps, {cpu:.0f} s CPU; started along sigma = {sim.sigma:.6g}; static R = {eq.R:.6g}")
    print("window (T)   x_tip p-p (L)   z_tip p-p (L)   mean R      rms(R - mean)")
    for a in range(0, int(t_end), 4):
        w = t[(t.t >= a) & (t.t <= a + 2)]
        print(f"{a:3d}-{a + 2:<3d}      {w.x_tip.max() - w.x_tip.min():.4g}       {w.z_tip.max() - w.z_tip.min():.4g}"
              f"       {_tmean(w.t, w.R):.6g}   {math.sqrt(_tmean(w.t, (w.R - _tmean(w.t, w.R)) ** 2)):.3g}")
    t.iloc[::4].to_csv(os.path.join(OUT, "r3_psi0_0_cy490.csv"), index=False)
    # the motion settled on the limit cycle: its last 4 T at full resolution (peaks by a parabola
    # through the three samples around each extreme) against the cycle by collocation in time
    last = t[t.t >= t.t.iloc[-1] - 4.0]
    cyc = rodnlp.flutter(r3, cauchy=(490.0, 490.0), points=1, psi0=0.0, progress=False).table.iloc[0]
    rows = []
    for c in ("x_tip", "z_tip"):
        sim_pp = _peak(last.t.to_numpy(), last[c].to_numpy(), 1) - _peak(last.t.to_numpy(), last[c].to_numpy(), -1)
        rows.append(dict(quantity=f"{c} peak to peak (L)", simulation=sim_pp, cycle=cyc[f"amplitude_{c}"]))
    rows.append(dict(quantity="mean R", simulation=_tmean(last.t, last.R), cycle=cyc.mean_R))
    rows.append(dict(quantity="period (T)", simulation=_period(last.t.to_numpy(), last.z_tip.to_numpy()),
                     cycle=cyc.period))
    cmp_ = pd.DataFrame(rows)
    cmp_["relative_difference"] = (cmp_.simulation - cmp_.cycle) / cmp_.cycle
    cmp_["rtol"], cmp_["t_end"] = rtol, t_end
    print(cmp_.to_string(index=False))
    cmp_.to_csv(os.path.join(OUT, "settled_vs_cycle.csv"), index=False)
    sim.plot()
    plt.savefig(os.path.join(OUT, "r3_psi0_0_cy490.png"), dpi=110)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", type=float, default=1e-5, help="the simulation's local error per step")
    ap.add_argument("--t-end", type=float, default=30.0, help="its length, in T")
    a = ap.parse_args()
    main(a.rtol, a.t_end)
