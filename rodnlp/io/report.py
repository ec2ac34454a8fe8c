"""The reporting layer: every file a command writes (CSV, JSON, Markdown, PNG) and the
text it prints.  The CLI only parses arguments, calls the public API and these."""

from __future__ import annotations

import math
import os

import numpy as np
from ..lazy import pandas as pd

from ..errors import InputError
from ..targets import check_figure_target, check_file_target, check_folder_target, check_table_target
from ..model.scene import Specimen
from ..analysis.sensitivity import loglog_vogel
from ..results import Equilibrium, dimensional_line
from ..output import save_figure, table_meta, write_json, write_table, write_text
from .markdown import markdown_table as _markdown

__all__ = ["sensitivity_report", "sensitivity_sweep_report", "solve_text", "write_profile",
           "sweep_text", "write_sweep_plot", "design_report", "branch_report", "critical_report",
           "collect_report", "modes_report", "calibration_report", "check_file_target", "check_table_target", "check_figure_target",
           "check_folder_target"]
# the output targets are checked by rodnlp.output (re-exported here for the command line)

_FMT = "{: .4g}".format


def sensitivity_report(sens, outdir: str) -> str:
    """The report of a :class:`rodnlp.Sensitivity` at one point (inputs ranked per output,
    tornado charts, units; :mod:`rodnlp.io.sensitivity_report`); returns the printed text."""
    from .sensitivity_report import write_report
    return write_report(sens, outdir)


def sensitivity_sweep_report(df: pd.DataFrame, specimen: Specimen | None, outdir: str, seconds: float) -> str:
    """Per-point derivatives along a sweep (a :func:`rodnlp.sensitivity_sweep` table):
    ``sensitivity_sweep.csv``, ``sensitivity.png`` and ``report.md``."""
    write_table(os.path.join(outdir, "sensitivity_sweep.csv"), df)
    _plot(df, specimen, os.path.join(outdir, "sensitivity.png"))
    fits = []
    for lo, hi in ((100, 300), (300, 500), (500, 1000)):
        try:
            fits.append(loglog_vogel(df, lo, hi))
        except ValueError:
            continue
    ins = "U" if specimen is not None else "cauchy"
    show = df[["cauchy"] + (["U"] if specimen is not None else []) +
              ["R", "vogel", "cauchy_eq", "torsion_length", f"e_R_{ins}", "rcond"]]
    step = max(1, len(df) // 12)
    lines = [f"rodnlp sensitivity sweep: {len(df)} points in {seconds:.1f} s",
             show.iloc[::step].to_string(index=False, float_format=_FMT)]
    if fits:
        lines += ["", "Vogel exponent over the Table 3 ranges (log-log fit / mean of the exact local one):"]
        lines += [f"  C_Y {f['range']:>9s}: {f['fit']: .4f} / {f.get('mean_local', math.nan): .4f}"
                  f"  ({f['points']} points)" for f in fits]
    n_sing = int(df["singular"].sum())
    if n_sing:
        lines.append(f"{n_sing} point(s) singular (fold or branch point): derivatives withheld")
    if "stable" in df and not df["stable"].astype(bool).all():
        bad = df.loc[~df["stable"].astype(bool), "cauchy"]
        lines.append(f"{len(bad)} point(s) unstable (from C_Y = {bad.iloc[0]:.6g}; column `stable`): "
                     "their derivatives describe equilibria a real rod would leave")
    md = ["# Sensitivity sweep\n", "```\n" + "\n".join(lines) + "\n```\n",
          "![elasticities and Vogel exponent](sensitivity.png)\n"]
    write_text(os.path.join(outdir, "report.md"), "\n".join(md))
    lines.append(f"written {outdir}/sensitivity_sweep.csv, sensitivity.png, report.md")
    return "\n".join(lines)


def _plot(df: pd.DataFrame, specimen: Specimen | None, path: str) -> None:
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    c = df["cauchy"].to_numpy()
    ins = ["U", "L", "EI_y", "EI_x", "GJ", "mass"] if specimen is not None else \
        ["cauchy", "lam", "eta", "weight", "psi0"]
    for x in ins:
        col = f"e_R_{x}"
        if col in df and np.any(np.isfinite(df[col])) and np.nanmax(np.abs(df[col])) > 0:
            a.semilogx(c, df[col], label=x)
    a.set_xlabel("Cauchy number $C_Y$")
    a.set_ylabel("elasticity of \u211b, d ln R / d ln input")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    b.semilogx(c, df["vogel"], "o-", ms=3, label="exact local $\\vartheta$")
    b.axhline(-2 / 3, color="k", ls=":", lw=1, label="-2/3")
    b.set_xlabel("Cauchy number $C_Y$")
    b.set_ylabel("Vogel exponent $\\vartheta = 2\\,d\\ln R/d\\ln C_Y$")
    b.grid(True, which="both", alpha=0.3)
    b.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------
# Files and printed summaries of the other commands (the CLI only parses and prints)
# ---------------------------------------------------------------------------
def _num(v) -> str:
    return f"{v:.6g}"


def solve_text(eq: Equilibrium, specimen: Specimen | None = None) -> str:
    """The printed summary of one equilibrium (:meth:`Equilibrium.summary`; the SI line of
    ``specimen`` too when the scene is not already that specimen's)."""
    text = eq.summary()
    if specimen is not None and eq.scene.specimen is None:
        text += "\n" + dimensional_line(eq, specimen)
    return text


def write_profile(eq: Equilibrium, path: str) -> str:
    """Write the profile along s (:meth:`Equilibrium.profile`) to a CSV; returns a line to print."""
    write_table(path, eq.profile(), table_meta(scene=eq.scene, specimen=eq.scene.specimen))
    return f"profile written to {path} (metadata in {os.path.basename(path)}.meta.json)"


def sweep_text(df: pd.DataFrame, seconds: float, out: str | None = None) -> str:
    """About ten rows of a sweep, its size, time and largest error estimate."""
    dim = "U" in df
    cols = ["U", "drag_N", "torque_Nm", "x_tip_mm", "y_tip_mm", "z_tip_mm"] if dim else []
    show = df[["cauchy", "R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist"] + cols +
              [c for c in ("stable", "branch", "omega_1") if c in df]]
    step = max(1, len(df) // 10)
    rows = list(range(0, len(df), step)) + ([len(df) - 1] if (len(df) - 1) % step else [])
    lines = [show.iloc[rows].to_string(index=False, float_format=lambda v: _num(0.0 if v == 0 else v))]
    if len(rows) < len(df):
        lines.append(f"({len(rows)} of {len(df)} rows shown, every {step}th and the last"
                     + (f"; all {len(df)} in {out})" if out else "; --table FILE writes them all)"))
    err = df.filter(like="err_").to_numpy()
    est = f", largest estimated error {np.nanmax(err):.1e}" if err.size else ""
    lines.append(f"{len(df)} points in {seconds:.2f} s (model {df['model'][0]}{est})")
    if out:
        from ..output import TABLE_FORMATS, diagnostics_path, is_regular_target
        if not is_regular_target(out):
            where = "written through, whole; no diagnostics or metadata beside it"
        elif os.path.splitext(out)[1].lower() in TABLE_FORMATS:
            where = f"diagnostics in {os.path.basename(diagnostics_path(out))}, metadata inside the file"
        else:
            where = (f"diagnostics in {os.path.basename(diagnostics_path(out))}, metadata in "
                     f"{os.path.basename(out)}.meta.json")
        lines.append(f"table written to {out} ({where})")
    return "\n".join(lines)


def write_sweep_plot(df: pd.DataFrame, path: str, title: str) -> str:
    from .. import plot
    _save(plot.sweep(df, title=title), path)
    return f"figure written to {path}"


def _save(axes, path: str, dpi: int = 120) -> str:
    """Save the figure of ``axes`` (one Axes or an array) and close it."""
    import matplotlib.pyplot as plt
    fig = np.ravel(axes)[0].figure
    save_figure(fig, path, dpi=dpi)
    plt.close(fig)
    return path


def design_report(res, outdir: str, seconds: float) -> str:
    """Write design.json, equilibria.csv, constraints.csv and bounds.csv; return the summary."""
    import dataclasses
    os.makedirs(outdir, exist_ok=True)
    write_table(os.path.join(outdir, "equilibria.csv"), res.table, table_meta(design=res.design))
    write_table(os.path.join(outdir, "constraints.csv"), res.constraints)
    write_table(os.path.join(outdir, "bounds.csv"), res.bounds)
    stats = {k: (str(v) if k == "status" else v) for k, v in dataclasses.asdict(res.stats).items()}
    write_json(os.path.join(outdir, "design.json"), {"design": res.design, "objective": res.objective, "stats": stats})
    return (res.summary() + f"\ndone in {seconds:.1f} s; written design.json, equilibria.csv, "
            f"constraints.csv, bounds.csv to {outdir}")


def branch_report(diagram, outdir: str, specimen: Specimen | None, title: str, seconds: float, scene=None) -> str:
    """Write branches.csv, special_points.csv and bifurcation.png of a bifurcation diagram."""
    from .. import plot
    os.makedirs(outdir, exist_ok=True)
    br, sp = diagram.table, diagram.special_table
    if specimen is not None:
        br["U"] = [specimen.speed(c) for c in br.cauchy]
        sp["U"] = [specimen.speed(c) for c in sp.cauchy]
    meta = table_meta(scene=scene, specimen=specimen)
    write_table(os.path.join(outdir, "branches.csv"), br, meta)
    write_table(os.path.join(outdir, "special_points.csv"), sp, meta)
    tab = br.copy()
    tab.attrs["special"] = sp
    _save(plot.branch(tab, specimen=specimen, title=title), os.path.join(outdir, "bifurcation.png"))
    lines = [sp.to_string(index=False, float_format=lambda v: f"{v:.8g}") if len(sp) else "no branch point"]
    for k, g in br.groupby("branch"):
        last = g.iloc[-1]
        lines.append(f"branch {k}: {len(g)} points, ends at C_Y = {last.cauchy:.6g}: R = {last.R:.6g}, "
                     f"y_tip = {last.y_tip:.6g}")
    lines.append(f"done in {seconds:.1f} s; written branches.csv, special_points.csv, "
                 f"bifurcation.png to {outdir}")
    return "\n".join(lines)


def critical_report(m: pd.DataFrame, outdir: str, cauchy_max: float, seconds: float) -> str:
    """Write critical.csv and critical.png of a critical map."""
    from .. import plot
    os.makedirs(outdir, exist_ok=True)
    write_table(os.path.join(outdir, "critical.csv"), m, table_meta(cauchy_max=cauchy_max))
    _save(plot.critical(m, cauchy_max), os.path.join(outdir, "critical.png"))
    table = m.pivot(index="eta", columns="lam", values="cauchy_crit").to_string(float_format=_num)
    return (table + f"\ndone in {seconds:.1f} s; NaN = no branch point below C_Y = {cauchy_max:g}; "
            f"written critical.csv, critical.png to {outdir}")


def collect_report(df: pd.DataFrame, folder: str, out: str | None) -> str:
    """Write the joined table of a study folder (default ``folder/study.csv``)."""
    from ..output import is_regular_target, special_path
    path = check_table_target(out or os.path.join(folder, "study.csv"), "--table", twins=("meta", "special"))
    real, own = os.path.realpath(path), os.path.realpath(folder)
    if real in {os.path.join(own, f) for f in ("manifest.json", "done.jsonl", ".lock")} or \
            os.path.dirname(real) in {os.path.join(own, "parts"), os.path.join(own, "failed")}:
        raise InputError(f"`--table` {path!r} is one of the study folder's own files; give another name "
                         "(the default is DIR/study.csv).", argument="--table")
    meta = table_meta(study=os.path.abspath(folder))
    write_table(path, df, meta)
    special = df.attrs.get("special")
    fdir = os.path.join(folder, "failed")
    nf = len([f for f in os.listdir(fdir) if f.endswith(".json")]) if os.path.isdir(fdir) else 0
    joined = df['task'].nunique() if len(df) else 0
    lines = [f"{joined} of {df.attrs.get('tasks', joined)} tasks, {len(df)} rows joined into {path}"
             + (f"; {nf} failed task(s) in {folder}/failed/" if nf else "")]
    if special is not None and len(special) and is_regular_target(path):
        write_table(special_path(path), special, meta)
        kinds = ", ".join(f"{n} {k}" for k, n in special.kind.value_counts().items())
        lines.append(f"{len(special)} special points ({kinds}) in {special_path(path)}")
    for tid, why in df.attrs.get("left_out", []):
        lines.append(f"  left out task {tid}: {why} (run the study again to repair it)")
    return "\n".join(lines)


def modes_report(m, outdir: str | None, specimen: Specimen | None, title: str) -> str:
    """The printed table of a :class:`rodnlp.Modes`; with ``outdir`` also modes.csv (the
    table), shapes.csv (every mode's shape on 101 points), modes.png (every shape in 3-D) and,
    with plotly installed, modes.html (an interactive view)."""
    st, d = m.stability, m.dynamics
    hz = "frequency_hz" in m.table
    cols = ["mode"] + (["frequency_hz"] if hz else []) + ["omega", "growth", "damping_ratio", "kind",
                                                          "share_bx", "share_by", "share_t"]
    ma = "the small-damping limit" if d.mass_number is None else f"{d.mass_number:.4g}"
    br = m.eq.branch
    lines = [f"rodnlp modes at C_Y = {m.eq.scene.cauchy:.6g} ({title})"]
    if br is not None:
        lines.append(f"  on the side {br.side:+d} branch past the branch point at C_Y = {br.branch_point:.6g}")
    lines += [f"  dynamics: j = ({d.j_x:.3g}, {d.j_y:.3g}, {d.j_z:.3g}) mu L^2, mass number M_a = {ma}",
              "  omega and growth in units 1/T, T = sqrt(mu L^4 / (EI)_y)" + (
                  f" = {specimen.time_unit:.4g} s; frequency_hz = omega / (2 pi T)" if specimen is not None else ""),
              "  share_*: the mode's elastic energy in bending about e_x, about e_y, and in torsion",
              f"  {st.verdict}", "", _table_text(m.table[cols])]
    if outdir is None:
        return "\n".join(lines + ["", "(give --out DIR to write the table, the shapes and the figures)"])
    from .. import plot
    os.makedirs(outdir, exist_ok=True)
    meta = table_meta(scene=m.eq.scene, specimen=specimen, dynamics=d, verdict=st.verdict)
    write_table(os.path.join(outdir, "modes.csv"), m.table, meta)
    shapes = pd.concat([m.mode_shape(k).assign(mode=k) for k in m.table["mode"]], ignore_index=True)
    write_table(os.path.join(outdir, "shapes.csv"), shapes, meta)
    _save(plot.modes(m, title=title), os.path.join(outdir, "modes.png"), dpi=100)
    written = ["modes.csv", "shapes.csv", "modes.png"]
    try:
        plot.shapes_html(m, os.path.join(outdir, "modes.html"))
        written.append("modes.html")
    except InputError:          # plotly is optional
        pass
    return "\n".join(lines + ["", f"written {', '.join(written)} to {outdir}"])


def simulation_report(sim, outdir: str, specimen: Specimen | None, seconds: float) -> str:
    """Write simulation.csv (the time series, with its metadata) and simulation.png; return the summary."""
    from .. import plot
    os.makedirs(outdir, exist_ok=True)
    tab = sim.table
    write_table(os.path.join(outdir, "simulation.csv"), tab,
                table_meta(scene=sim.eq.scene, specimen=specimen, dynamics=sim.dynamics,
                           sigma=[sim.sigma.real, sim.sigma.imag]))
    _save(plot.simulation(sim), os.path.join(outdir, "simulation.png"))
    last = tab.iloc[-1]
    unit = f" (T = {specimen.time_unit:.4g} s)" if specimen is not None else ""
    lines = [f"rodnlp simulate: {len(tab)} steps to t = {last.t:.6g} T{unit} in {seconds:.1f} s",
             f"  started along sigma = {sim.sigma.real:.6g} {'+' if sim.sigma.imag >= 0 else '-'} "
             f"{abs(sim.sigma.imag):.6g}i ({sim.dynamics.label})",
             f"  tip excursion at the end: ({last.x_tip - sim.eq.x_tip:+.3e}, {last.y_tip - sim.eq.y_tip:+.3e}, "
             f"{last.z_tip - sim.eq.z_tip:+.3e}) L; drag R {last.R:.6g} (equilibrium {sim.eq.R:.6g})",
             f"  frame orthonormal to {tab.orthonormality.max():.1e} at every step",
             f"written simulation.csv, simulation.png to {outdir}"]
    return "\n".join(lines)


def cycles_report(cyc, outdir: str, seconds: float) -> str:
    """Write cycles.csv, branch.csv (the continuation from the onset), bifurcation.png and
    drag.png; return the summary with the table."""
    from .. import plot
    os.makedirs(outdir, exist_ok=True)
    h, tab, spec = cyc.hopf, cyc.table, cyc.specimen
    meta = table_meta(specimen=spec, dynamics=cyc.dynamics, hopf=dict(h), folds=list(cyc.folds))
    write_table(os.path.join(outdir, "cycles.csv"), tab, meta)
    write_table(os.path.join(outdir, "branch.csv"), cyc.branch, meta)
    _save(plot.cycles(cyc, "bifurcation"), os.path.join(outdir, "bifurcation.png"))
    _save(plot.cycles(cyc, "drag"), os.path.join(outdir, "drag.png"))
    at = f" (U = {h['U']:.5g} m/s)" if "U" in h else ""
    n = len(tab)
    lines = [f"rodnlp flutter: {n} cycle{'' if n == 1 else 's'} in {seconds:.1f} s ({cyc.dynamics.label})",
             f"  {h['kind']} flutter onset at C_Y = {h['cauchy']:.7g}{at}, period {h['period']:.5g} T"
             + (f" = {h['period'] * spec.time_unit:.4g} s" if spec is not None else "")]
    for f in cyc.folds:
        lines.append(f"  fold of cycles at C_Y = {f['cauchy']:.6g} (amplitude A = {f['A']:.4g} L)")
    missing = [c for c in cyc.requested if not len(tab) or not np.isclose(tab.cauchy, c, rtol=1e-12).any()]
    if missing:
        why = (" (below a supercritical onset the equilibrium is stable: no cycle)"
               if h["kind"] == "supercritical" and all(c <= h["cauchy"] for c in missing) else "")
        lines.append(f"  {len(missing)} of the {len(cyc.requested)} requested values have no cycle on the family "
                     f"from the onset: C_Y = {', '.join(f'{c:.5g}' for c in missing)}{why}")
    if len(tab):
        cols = [c for c in ("cauchy", "U", "period", "amplitude_x_tip", "amplitude_z_tip", "mean_R", "static_R",
                            "rms_R", "stable") if c in tab]
        lines.append(_table_text(tab[cols]))
        gain = (tab.mean_R / tab.static_R - 1).abs().max()
        lines.append(f"  the mean drag in flutter differs from the static drag by at most {100 * gain:.3g} %")
    else:
        lines.append("  no cycle at the requested values (the family from the onset does not reach them)")
    lines.append(f"written cycles.csv, branch.csv, bifurcation.png, drag.png to {outdir}")
    return "\n".join(lines)


def _table_text(df: pd.DataFrame) -> str:
    """A table as text, numbers to 4 significant digits, no negative zeros."""
    return df.to_string(index=False, float_format=lambda v: _FMT(0.0 if v == 0 else v))


def _provenance(res, data_path: str | None) -> dict:
    """Where a calibrated specimen came from: the data (file and SHA-256), what was fitted, when,
    by which rodnlp, from which specimen."""
    import datetime
    import hashlib
    from ..version import VERSION
    out = {"calibrated_from": res.initial.name, "fitted": list(res.estimates.parameter),
           "measurements": len(res.residuals), "rodnlp_version": VERSION,
           "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    if data_path is not None and os.path.isfile(data_path):
        with open(data_path, "rb") as fh:
            out.update(data=os.path.abspath(data_path), data_sha256=hashlib.sha256(fh.read()).hexdigest())
    return out


def calibration_report(res, outdir: str, data_path: str | None = None) -> str:
    """Write estimates.csv, residuals.csv, curves.csv, calibration.png/.svg, report.md and the
    calibrated specimen (specimen.json, readable with --specimen-file); return the summary."""
    from .. import plot
    from .specimen_file import write_specimen
    os.makedirs(outdir, exist_ok=True)
    write_table(os.path.join(outdir, "estimates.csv"), res.estimates)
    write_table(os.path.join(outdir, "residuals.csv"), res.residuals)
    write_table(os.path.join(outdir, "curves.csv"), res.curves)
    axes = plot.calibration(res)
    save_figure(axes[0].figure, os.path.join(outdir, "calibration.svg"))
    _save(axes, os.path.join(outdir, "calibration.png"), dpi=130)
    write_specimen(res.specimen, os.path.join(outdir, "specimen.json"), _provenance(res, data_path))
    worst = res.residuals.reindex(res.residuals.normalised.abs().sort_values(ascending=False).index).head(5)
    md = ["# Calibration report\n", f"Specimen {res.initial.name}, {len(res.residuals)} measurements at psi0 = "
          f"{', '.join(f'{a:g}' for a in sorted(set(res.residuals.psi0)))} deg.\n",
          f"- method: {res.method}",
          f"- chi^2 = {res.chi2:.6g} on {res.dof} degrees of freedom (chi^2 / dof = {res.reduced_chi2:.4g})",
          f"- singular values of the scaled Jacobian: {', '.join(f'{s:.4g}' for s in res.singular_values)}",
          f"- {res.stats.evaluations} model evaluations, {res.stats.jacobians} exact Jacobians, "
          f"{res.stats.cpu_s:.1f} s CPU\n",
          "## Estimates\n", _markdown(res.estimates, index=False),
          "\n## What the data cannot tell\n",
          "\n".join(f"- {s}" for s in res.identifiability) or "The data determine every fitted parameter.",
          "\n## Correlations (of the logarithms)\n", _markdown(res.correlation),
          "\n## Largest normalised residuals\n", _markdown(worst, index=False),
          "\n![model against data](calibration.png)\n",
          "The calibrated specimen is in `specimen.json` (`--specimen-file specimen.json` in any command)."]
    write_text(os.path.join(outdir, "report.md"), "\n".join(md) + "\n")
    return (res.summary() + f"\nwritten estimates.csv, residuals.csv, curves.csv, calibration.png/.svg, report.md, "
            f"specimen.json to {outdir}")
