"""Regenerate the model results of the paper (Figs. 5-12, Table 3) with rodnlp.

``rodnlp reproduce --out report/ [--data measured.csv]`` writes, per figure, a PNG, an SVG
and a CSV of the curves drawn, and a ``report.md`` that puts the paper's published values
beside ours.  Every curve set is the paper's own (its captions and text); psi0 = 90 is
drawn on its stable branches (both mirror branches where the paper shows the pitchfork),
with the unstable symmetric branch dashed, and every branch point and change of stability
(flutter) marked and tabulated.  The stability is that of the linearised dynamics with
R3's own dynamics (solid circular section, mass number 0.028; :mod:`rodnlp.analysis.stability`).

Measured data (``--data``) are overlaid on the matching figures and tabulated as model minus
data in report.md.  The CSV format (one row per measured point)::

    figure,quantity,specimen,psi0,x,value,uncertainty
    6b,y_tip_mm,R3,45,20.0,12.3,1.5

``figure``: 6a, 6b, 6c, 7, 8, 9, 10a, 10b or 12; ``quantity``: x_tip_mm, y_tip_mm, z_tip_mm,
drag_N, torque_Nm, R or torsion_length; ``x``: the figure's abscissa (U in m/s for Figs.
6-8, C_Y for 9 and 10a, C_Y* for 10b and 12); ``uncertainty`` optional (an error bar).
"""

from __future__ import annotations

import io
import math
import os
import sys
import time
import warnings

import numpy as np
from ..lazy import pandas as pd

from ..analysis.bifurcation import bifurcation_diagram
from ..analysis.forward import sweep
from ..analysis.sensitivity import equivalent
from ..checks import input_text
from ..errors import InputError, StabilityWarning
from ..model.scene import Scene, specimen
from .figures import B90_NAMES, PSI_ALL, RANGES, TABLE3_PAPER, fig5, fig6_8, fig9_10, fig11, fig12, table3
from ..output import write_table, write_text

__all__ = ["DATA_COLUMNS", "FIGURE_QUANTITIES", "read_data", "reproduce"]

TABLE3_EXP = {0: -0.70, 15: -0.62, 30: -0.66, 45: -0.66, 60: -0.68, 75: -0.86, 90: -0.86}
TABLE3_R2 = {0: 0.88, 15: 0.85, 30: 0.76, 45: 0.97, 60: 0.82, 75: 0.94, 90: 0.95}
FIT_POINTS = 21
"""Table 3 fits: 21 log-spaced C_Y in each range, both ends included."""
GRIDS = {"full": {"speeds": 61, "collapse": 60, "torsion": 50, "fit": FIT_POINTS, "diagram": 100,
                  "diagram_to": 1000.0},
         "quick": {"speeds": 21, "collapse": 20, "torsion": 16, "fit": 7, "diagram": 30,
                   "diagram_to": 150.0}}
"""Points per curve: ``full`` for the report; ``quick`` (about a third, and the psi0 = 90
diagram only to C_Y = 150, U = 59 m/s) to check a data file fast."""
DATA_COLUMNS = ("figure", "quantity", "specimen", "psi0", "x", "value", "uncertainty")
FIGURE_QUANTITIES = {"6a": "x_tip_mm", "6b": "y_tip_mm", "6c": "z_tip_mm", "7": "drag_N",
                     "8": "torque_Nm", "9": "R", "10a": "R", "10b": "R", "12": "torsion_length"}
LOG_Y_FIGURES = ("9", "10a", "10b")
"""Figures whose measured value is drawn on a logarithmic axis."""
FAST = dict(error_estimate=False, tol=None)   # the default mesh is within 1e-8 here (docs/numerics.md)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _dim(df: pd.DataFrame, r3) -> pd.DataFrame:
    df = df.copy()
    df["U"] = [r3.speed(c) for c in df.cauchy]
    df["drag_N"] = [r3.drag(R, u) for R, u in zip(df.R, df.U)]
    df["torque_Nm"] = [r3.torque(t) for t in df.root_torque]
    for k in ("x", "y", "z"):
        df[f"{k}_tip_mm"] = [r3.length_mm(v) for v in df[f"{k}_tip"]]
    return df


# ---------------------------------------------------------------------------
# The computations (each result once)
# ---------------------------------------------------------------------------
def _compute(out: str, grid: dict) -> dict:
    r3 = specimen("R3")
    dyn = r3.dynamics()
    res = {"r3": r3, "grid": grid}
    steps = [("R3's psi0 = 90 bifurcation diagram", "diagram"),
             ("R3 against U, 7 angles (Figs. 6-8)", "speed"),
             ("R against C_Y, psi0 = 0 and 45 (Figs. 9, 10)", "collapse"),
             ("twist profiles (Fig. 11)", "twist"),
             ("torsion length (Fig. 12)", "torsion"),
             ("Table 3 sweeps", "table3"),
             ("shapes (Fig. 5)", "shapes")]
    t0 = time.perf_counter()
    for i, (label, key) in enumerate(steps, 1):
        _say(f"[{i}/{len(steps)}] {label} ... ({time.perf_counter() - t0:.0f} s)")
        if key == "diagram":
            d = bifurcation_diagram(r3.scene(cauchy=0.1, psi0=90.0), 0.1, grid["diagram_to"], grid["diagram"],
                                    dynamics=dyn)
            res["b90"] = _dim(d.table, r3)
            sp = d.special_table
            sp["U"] = [r3.speed(c) for c in sp.cauchy]
            res["special"] = sp
        elif key == "speed":
            frames = []
            for psi in PSI_ALL[:-1]:
                df = sweep(r3, speed=np.linspace(5.0, 65.0, grid["speeds"]), psi0=float(psi), **FAST)
                res.setdefault("sweep_special", {})[("speed", psi)] = df.attrs["special"]
                frames.append(df)
            res["speed"] = pd.concat(frames, ignore_index=True)
        elif key == "collapse":
            cs = np.geomspace(0.1, 1000.0, grid["collapse"])
            frames = []
            for psi in (0.0, 45.0):
                df = sweep(r3, cauchy=cs, psi0=psi, **FAST)
                res.setdefault("sweep_special", {})[("collapse", psi)] = df.attrs["special"]
                frames.append(df)
            df = pd.concat(frames, ignore_index=True)
            res["collapse"] = df
        elif key == "twist":
            res["twist"] = _twist(r3)
        elif key == "torsion":
            frames = []
            for psi in (15.0, 45.0, 75.0):
                ratio = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=psi))["EI_eq_ratio"]
                df = sweep(r3, cauchy=np.geomspace(0.5, 1000.0, grid["torsion"]) * ratio, psi0=psi, **FAST)
                frames.append(df)
            res["torsion"] = pd.concat(frames, ignore_index=True)
        elif key == "table3":
            pts = np.unique(np.concatenate([np.geomspace(lo, hi, grid["fit"]) for lo, hi in RANGES]))
            res["t3_sweeps"] = pd.concat([sweep(r3, cauchy=pts, psi0=float(psi), **FAST)
                                          for psi in TABLE3_PAPER], ignore_index=True)
        elif key == "shapes":
            res["shapes"] = _shapes_data(r3)
    res["wall"] = time.perf_counter() - t0
    return res


def _states(r3, psi: float, **points) -> list:
    """(Equilibrium, stable, side) at each point: one sweep on the stable branch a slowly
    increasing load reaches (one ramp per angle, not one per point)."""
    eqs: list = []
    df = sweep(r3, psi0=psi, callback=eqs.append, **FAST, **points)
    sides = [int(b.split()[1]) if b.startswith("side") else 0 for b in df.branch]
    return list(zip(eqs, df.stable.astype(bool), sides))


def _twist(r3) -> pd.DataFrame:
    rows = []
    cstars = (1.0, 5.0, 10.0, 30.0, 100.0, 300.0)
    for psi in (45.0, 90.0):
        ratio = equivalent(Scene(lam=r3.lam, eta=r3.eta, psi0=psi))["EI_eq_ratio"]
        for cstar, (eq, stable, side) in zip(cstars, _states(r3, psi, cauchy=np.array(cstars) * ratio)):
            prof = eq.profile(np.linspace(0, 1, 201))
            tau = prof.tau.to_numpy()
            tau = np.where(np.abs(tau) < 1e-9, 0.0, tau)      # rounding on a symmetric state is no twist
            rows += [dict(psi0=psi, cauchy_eq=cstar, cauchy=eq.scene.cauchy, s=s, tau=t, stable=stable,
                          side=side) for s, t in zip(prof.s, tau)]
    return pd.DataFrame(rows)


def _shapes_data(r3) -> pd.DataFrame:
    rows = []
    L = r3.L * 1e3
    for psi in (0.0, 45.0, 90.0):
        for U, (eq, stable, side) in zip((10.0, 20.0, 30.0), _states(r3, psi, speed=[10.0, 20.0, 30.0])):
            prof = eq.profile(101)
            rows += [dict(psi0=psi, U=U, s=s, x_mm=x * L, y_mm=y * L, z_mm=z * L, stable=stable, side=side)
                     for s, x, y, z in zip(prof.s, prof.x, prof.y, prof.z)]
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------
# Measured data
# ---------------------------------------------------------------------------
def read_data(path: str) -> pd.DataFrame:
    """Read a measured-data CSV (module docstring); InputError naming the file, row and column."""
    text = input_text(path, "data", argument="data")
    try:
        df = pd.read_csv(io.StringIO(text))
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read the data file {path!r}: {e}", argument="data") from None
    missing = [c for c in DATA_COLUMNS[:-1] if c not in df]
    if missing:
        raise InputError(f"{path}: missing column(s) {missing}; expected {', '.join(DATA_COLUMNS)} "
                         "(uncertainty optional).", argument="data")
    if "uncertainty" not in df:
        df["uncertainty"] = np.nan
    df["figure"] = df["figure"].astype(str)
    for i, r in df.iterrows():
        where = f"{path}, row {i + 2}"
        if r.figure not in FIGURE_QUANTITIES:
            raise InputError(f"{where}: figure {r.figure!r} is not one of {', '.join(FIGURE_QUANTITIES)}.",
                             argument="data")
        if r.quantity != FIGURE_QUANTITIES[r.figure]:
            raise InputError(f"{where}: figure {r.figure} shows {FIGURE_QUANTITIES[r.figure]}, not "
                             f"{r.quantity!r}.", argument="data")
        if str(r.specimen).upper() != "R3":
            raise InputError(f"{where}: only specimen R3 is drawn, got {r.specimen!r}.", argument="data")
        for c in ("psi0", "x", "value"):
            try:
                v = float(r[c])
            except (TypeError, ValueError):
                v = math.nan
            if not math.isfinite(v):
                raise InputError(f"{where}: `{c}` must be a finite number, got {r[c]!r}.", argument="data")
        if not 0 <= float(r.psi0) <= 90:
            raise InputError(f"{where}: `psi0` must lie in [0, 90], got {r.psi0!r}.", argument="data")
        if not float(r.x) > 0:
            raise InputError(f"{where}: `x` (the flow speed or C_Y) must be > 0, got {r.x!r}.", argument="data")
        if r.figure in LOG_Y_FIGURES and not float(r.value) > 0:
            raise InputError(f"{where}: figure {r.figure} has a logarithmic axis for {r.quantity}; `value` "
                             f"must be > 0, got {r.value!r}.", argument="data")
    return df


def _model_at(res, curves12, fig_id: str, psi: float, x: float, value: float) -> float:
    """The model value a data point is compared with: the figure's curve at that psi0 (for
    psi0 = 90 past the pitchfork, the mirror branch whose sign matches the data)."""
    q = FIGURE_QUANTITIES[fig_id]
    if fig_id == "12":
        g = curves12[np.isclose(curves12.psi0, psi)]
        g = g[np.isfinite(g.torsion_length)]
        return float(np.interp(math.log(x), np.log(g.cauchy_eq), g.torsion_length)) if len(g) else math.nan
    if psi == 90:
        b = res["b90"]
        cands = [b[b.branch == k] for k in (1, 2, 0)]
        xs = "U" if fig_id in ("6a", "6b", "6c", "7", "8") else "cauchy"
        vals = [float(np.interp(x, g[xs], g[q])) if xs == "U" else
                float(np.interp(math.log(x), np.log(g[xs]), g[q])) for g in cands if len(g)]
        lo = res["special"]
        c1 = lo[(lo.kind == "branch point") & (lo.branch == 0)].cauchy.min()
        xc = res["r3"].cauchy(x) if xs == "U" else x
        if fig_id == "10b":
            xc = x * equivalent(Scene(lam=res["r3"].lam, eta=res["r3"].eta, psi0=90.0))["EI_eq_ratio"]
        if xc < c1:
            return vals[2]
        return min(vals[:2], key=lambda v: abs(v - value))
    if fig_id in ("6a", "6b", "6c", "7", "8"):
        g = res["speed"][res["speed"].psi0 == psi]
        return float(np.interp(x, g.U, g[q])) if len(g) else math.nan
    g = res["collapse"][res["collapse"].psi0 == psi]
    if not len(g):
        return math.nan
    xs = np.log(g.cauchy)
    if fig_id == "10b":
        ratio = equivalent(Scene(lam=res["r3"].lam, eta=res["r3"].eta, psi0=psi))["EI_eq_ratio"]
        xs = np.log(g.cauchy / ratio)
    return float(np.interp(math.log(x), xs, g.R))


# ---------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------
def reproduce(out: str = "report", data: str | None = None, quick: bool = False) -> float:
    """Write all figures (PNG, SVG), CSVs and report.md to ``out``; overlay ``data`` (a CSV of
    measured points, module docstring) if given.  ``quick`` takes about a third of the points
    per curve and stops the psi0 = 90 diagram at C_Y = 150 (:data:`GRIDS`; the pitchfork is located by
    bisection either way).  Returns the CPU seconds."""
    measured = read_data(data) if data is not None else None
    os.makedirs(out, exist_ok=True)
    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)   # the figures show where curves are unstable
        res = _compute(out, GRIDS["quick" if quick else "full"])
        _say("figures ...")
        fig5(res, out)
        fig6_8(res, out, measured)
        fig9_10(res, out, measured)
        fig11(res, out)
        curves12 = fig12(res, out, measured)
        t3 = table3(res, out)
    comparison = None
    if measured is not None:
        comparison = measured.copy()
        comparison["model"] = [_model_at(res, curves12, r.figure, float(r.psi0), float(r.x), float(r.value))
                               for r in measured.itertuples()]
        comparison["model_minus_data"] = comparison.model - comparison.value
        write_table(os.path.join(out, "model_minus_data.csv"), comparison)
    cpu = time.process_time() - c0
    _write_report(out, res, t3, comparison, cpu)
    _say(f"done in {res['wall']:.1f} s ({cpu:.1f} s CPU); report in {os.path.join(out, 'report.md')}")
    return cpu


def _write_report(out, res, t3, comparison, cpu) -> None:
    df, b90, sp, r3 = res["speed"], res["b90"], res["special"], res["r3"]
    g45 = df[df.psi0 == 45]
    peak = g45.loc[g45.y_tip_mm.idxmax()]
    t0_ = df[df.psi0 == 0]
    side = b90[(b90.branch == 1) & (b90.U <= 65.5)]
    i = side.y_tip_mm.abs().idxmax()
    c1 = sp[(sp.kind == "branch point") & (sp.branch == 0)].cauchy.min()
    collapse = res["collapse"]
    planar = collapse[(collapse.psi0 == 0)]
    slope = 2 * np.polyfit(np.log(planar.cauchy[planar.cauchy >= 300]),
                           np.log(planar.R[planar.cauchy >= 300]), 1)[0] / 2
    quick = " --quick" if res["grid"] is GRIDS["quick"] else ""
    lines = ["# rodnlp: the paper's model results, regenerated\n",
             f"Made by `rodnlp reproduce{quick}` in {res['wall']:.1f} s "
             f"wall ({cpu:.1f} s CPU). Default "
             "discretisation (degree 5, 24 intervals), no per-point error estimate (the default mesh "
             "is within 1e-8 over this range, see docs/numerics.md). Stability from the linearised dynamics "
             "with R3's own dynamics (solid circular section, mass number 0.028): stable curves "
             "solid, unstable ones dashed. Each figure's data is in the CSV beside it (PNG and SVG).\n",
             "## Published values beside ours\n",
             "| quantity | paper | rodnlp |", "|---|---|---|",
             f"| pitchfork of R3 at psi0 = 90 (critical speed) | about 27 m/s (model), 26 m/s (exp.) | "
             f"{r3.speed(c1):.2f} m/s (C_Y = {c1:.4f}, det J changes sign, located by bisection) |",
             f"| post-bifurcation tip excursion, psi0 = 90 (Fig. 6b) | about +-31 mm | +-{abs(side.y_tip_mm[i]):.1f} mm "
             f"at U = {side.U[i]:.1f} m/s (both mirror branches, stable) |",
             f"| R3 weight number W | 3.72 | {r3.weight:.3f} |",
             f"| Y_tip of R3 at psi0 = 45 (Fig. 6b) | rises, then falls as the rod twists back | "
             f"rises to {peak.y_tip_mm:.1f} mm at U = {peak.U:.0f} m/s, {g45.y_tip_mm.iloc[-1]:.1f} mm "
             f"at 65 m/s |",
             f"| psi0 = 0: out-of-plane tip and torque (Figs. 6b, 8) | zero | largest Y_tip "
             f"{t0_.y_tip_mm.abs().max():.1e} mm, largest M_Z {t0_.torque_Nm.abs().max():.1e} N m |",
             f"| large-C_Y slope of R, psi0 = 0 (R3's weight), C_Y 300-1000 (Fig. 9) | -0.33 for pure bending "
             f"(W = 0) | {slope:.3f} (the weight steepens it; W = 0 tends to -1/3, tests/test_closed_forms.py) |",
             "", "## Special points of R3 at psi0 = 90 (and where stability is lost)\n",
             "| branch | kind | C_Y | U (m/s) |", "|---|---|---|---|"]
    for r in sp.itertuples():
        lines.append(f"| {B90_NAMES[int(r.branch)].removeprefix('psi0 = 90, ')} | {r.kind} | {r.cauchy:.6g} | {r.U:.2f} |")
    lost = []
    for psi in PSI_ALL[:-1]:
        g = df[df.psi0 == psi]
        bad = g[~g.stable.astype(bool)]
        if len(bad):
            lost.append(f"psi0 = {psi}: unstable (flutter) from U = {bad.U.min():.1f} m/s")
    lines += ["", "Along the speed sweeps (5-65 m/s): " + ("; ".join(lost) if lost else "every angle is stable") +
              ". The symmetric psi0 = 90 branch is unstable past the pitchfork (dashed in Figs. 6-10, 12); "
              "the rod follows either mirror branch.", "",
              "## Table 3: Vogel exponents of R3\n",
              f"Model rows: twice the least-squares slope of ln R against ln C_Y over {res['grid']['fit']} log-spaced "
              "C_Y in each range, both ends included (column points); psi0 = 90 on the branch a slowly "
              "increasing load reaches (side +1 past the pitchfork).\n",
              "| psi0 | range | points | ours | paper (model) | ours - paper | all stable |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r.psi0} | {r.range} | {r.points} | {r.ours:.3f} | {r.paper:.2f} | {r.difference:+.3f} | "
              f"{'yes' if r.all_stable else 'no (flutter)'} |" for r in t3.itertuples()]
    lines += ["", "| psi0 | " + " | ".join(str(p) for p in TABLE3_EXP) + " |",
              "|---|" + "---|" * len(TABLE3_EXP),
              "| paper, experiment (C_Y > 100) | " + " | ".join(f"{v:.2f}" for v in TABLE3_EXP.values()) + " |",
              "| paper, coefficient of determination R^2 | " + " | ".join(f"{v:.2f}" for v in TABLE3_R2.values()) + " |",
              "", f"Ours differ from the paper's model row by {t3.difference.min():+.3f} to "
              f"{t3.difference.max():+.3f}. What was tried: the exact range ends and a fixed sampling (above); "
              "the local exponent 2 dlnR/dlnC_Y averaged over each range agrees with the fit to 3e-3 "
              "(tests/test_sensitivity.py); the mesh (degree 7 on 64 intervals moves the exponents by less "
              "than 1e-12 at psi0 = 0 and 45); the air density (rho enters only through C_Y, so it shifts "
              "no exponent over a C_Y range); the weight (W = 3.716 from Table 2; with W = 0 the exponents "
              "are -0.672 / -0.659 / -0.662 at psi0 = 0, further from the paper, so the weight is needed). "
              "The remaining 0.01-0.04 is not explained: the paper rounds to 0.02 and does not give the "
              "points it fitted.", ""]
    if comparison is not None:
        lines += ["## Measured data against the model\n",
                  "| figure | quantity | psi0 | x | data | model | model - data |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {r.figure} | {r.quantity} | {r.psi0:g} | {r.x:g} | {r.value:.4g} | {r.model:.4g} | "
                  f"{r.model_minus_data:+.4g} |" for r in comparison.itertuples()]
        lines += ["", "Mean |model - data| per figure: " + ", ".join(
            f"{f}: {g.model_minus_data.abs().mean():.3g}" for f, g in comparison.groupby("figure")), ""]
    lines += ["## Figures\n"]
    for f in ("fig5_shapes", "fig6_tips", "fig7_drag", "fig8_torque", "fig9", "fig10a", "fig10b",
              "fig11_twist", "fig12_torsion_length"):
        lines.append(f"![{f}]({f}.png)\n")
    write_text(os.path.join(out, "report.md"), "\n".join(lines))
