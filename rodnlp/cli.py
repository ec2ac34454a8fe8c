"""The ``rodnlp`` command: argument parsing and printing only; it calls the public API."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
import warnings

import numpy as np

from . import __version__

from .io import report
from .io.specimen_file import read_specimen
from .numerics.collocation import Discretisation
from .numerics.point import METHODS
from .limits import MAX_GRID, MAX_POINTS
from .errors import AccuracyWarning, ContinuationWarning, InputError, RodnlpError, SolveError, StabilityWarning
from .model.scene import SPECIMENS, Scene, graded_fields, specimen
from .analysis.forward import solve, sweep
from .analysis.sensitivity import sensitivities, sensitivity_sweep

EXAMPLES = """examples:
  rodnlp solve --lam 0.21 --eta 1.2 --weight 3.716 --psi0 45 --cauchy 30
  rodnlp modes --specimen R3 --speed 20 --psi0 45
  rodnlp sweep --lam 0.21 --eta 1.2 --weight 3.716 --psi0 45 --cauchy 0.1 1000 --points 80 --table r3.csv
  rodnlp sweep --specimen R3 --psi0 45 --speed 5 65 --points 61 --table r3_dim.parquet --plot r3.png
  rodnlp sweep --specimen R3 --psi0 45 --speed 5 65 --out out/r3/     (a folder: sweep.csv, sweep.png)

--out is always a folder; a single table is --table FILE (.csv, .parquet or .nc), a figure --plot FILE.
"""


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Examples kept as written, and every option's default in its help line (unless the line
    says it already)."""

    def _get_help_string(self, action):
        h = action.help or ""
        d = action.default
        if "default" in h or d is None or d is False or d is argparse.SUPPRESS or not action.option_strings:
            return h
        shown = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in d) if isinstance(d, (list, tuple)) \
            else (f"{d:g}" if isinstance(d, float) else str(d))
        return f"{h} (default {shown})"


SENS_EXAMPLES = """examples:
  rodnlp sensitivity --specimen R3 --speed 20 --psi0 45 --out out/sens/
  rodnlp sensitivity --lam 0.21 --eta 1.2 --psi0 45 --cauchy 0.1 1000 --points 60 --out out/sens_sweep/
"""


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if math.isnan(v):
        raise argparse.ArgumentTypeError("NaN is not allowed")
    mantissa = text.strip().lower().split("e")[0]
    if v == 0.0 and any(d in mantissa for d in "123456789"):
        raise argparse.ArgumentTypeError(f"{text!r} is too small for a floating-point number (it would be 0)")
    return v


def _floats(text: str) -> float | tuple:
    """One number, or a comma-separated list (one value per segment of a graded rod)."""
    parts = text.split(",")
    vals = tuple(_float(t.strip()) for t in parts)
    return vals[0] if len(vals) == 1 else vals


def _breaks(text: str) -> tuple:
    vals = _floats(text)
    return vals if isinstance(vals, tuple) else (vals,)


def _posint(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {v}")
    return v


def _scene_args(p: argparse.ArgumentParser, nvals) -> None:
    g = p.add_argument_group("scene (dimensionless) or specimen (SI)")
    g.add_argument("--specimen", metavar="NAME",
                   help=f"built-in specimen ({', '.join(SPECIMENS)}); sets lam, eta, weight")
    g.add_argument("--specimen-file", metavar="JSON",
                   help="a specimen from a file (as rodnlp calibrate writes), instead of --specimen")
    g.add_argument("--lam", type=_floats, help="lambda = (EI)_y/(EI)_x in (0, 1], dimensionless (default 1); "
                   "a graded rod: one value per segment, root first, e.g. 0.2,1.0 with --breaks 0.5")
    g.add_argument("--eta", type=_floats, help="eta = (EI)_y/GJ > 0, dimensionless (default 1); per segment "
                   "like --lam")
    g.add_argument("--breaks", type=_breaks, metavar="S1,S2,..",
                   help="a graded rod: where the segments of --lam / --eta meet, in units of L, in (0, 1)")
    g.add_argument("--weight", type=_float, help="weight number W = m g L^2/(EI)_y >= 0, dimensionless (default 0)")
    g.add_argument("--psi0", type=_float, default=0.0, help="angle of the section's e_x to the flow, in degrees "
                   "[0, 90] (default 0)")
    g.add_argument("--root-stiffness", type=_float, default=math.inf,
                   help="root spring k_s L/(EI)_y, dimensionless (default inf: a rigid clamp)")
    meta = {1: None, 2: ("LO", "HI"), "+": "VALUE"}[nvals]
    rng = {1: "", 2: " range", "+": ": one value, or LO HI for a sweep"}[nvals]
    g.add_argument("--cauchy", type=_float, nargs=nvals, metavar=meta, help="Cauchy number C_Y, dimensionless" + rng)
    g.add_argument("--speed", type=_float, nargs=nvals, metavar=meta,
                   help="flow speed U in m/s (with --specimen)" + rng)
    d = p.add_argument_group("numerics")
    d.add_argument("--degree", type=_posint, default=Discretisation.degree, help="collocation degree d "
                   "(Gauss-Legendre, order 2d)")
    d.add_argument("--intervals", type=_posint, default=Discretisation.intervals, help="mesh intervals (doubled "
                   "until the error estimate meets 1e-8)")
    d.add_argument("--grading", type=_float, default=Discretisation.grading, help="mesh grading >= 1: the ratio "
                   "of the last interval to the first (finer at the root)")
    d.add_argument("--method", choices=METHODS, default="auto", help="solver of the collocation system")
    d.add_argument("--no-error-estimate", action="store_true",
                   help="skip the degree d+1 solve that estimates the error")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rodnlp", epilog=EXAMPLES,
                                 formatter_class=_Formatter,
                                 description="Equilibria of an anisotropic rod bending and twisting in a flow.")
    ap.add_argument("--version", action="version", version=f"rodnlp {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    ps = sub.add_parser("solve", help="one equilibrium, printed as a summary",
                        formatter_class=_Formatter, epilog=EXAMPLES)
    _scene_args(ps, 1)
    ps.add_argument("--profile", metavar="FILE", help="also write the profile along s to this table (.csv, "
                    ".parquet or .nc, with its metadata)")
    pw = sub.add_parser("sweep", help="continuation in C_Y or U: a table and a figure",
                        formatter_class=_Formatter, epilog=EXAMPLES)
    _scene_args(pw, 2)
    pw.add_argument("--points", type=_posint, default=40, help="number of points")
    pw.add_argument("--spacing", choices=("log", "linear"),
                    help="point spacing (default: log for --cauchy, linear for --speed)")
    pw.add_argument("--table", metavar="FILE", help="the table, written row by row as points are solved "
                    "(.csv, .parquet or .nc by the suffix; diagnostics in FILE's .diagnostics twin, "
                    "metadata in FILE.meta.json)")
    pw.add_argument("--plot", metavar="FILE", help="figure: drag and tip positions (.png, .pdf, .svg)")
    pw.add_argument("--out", metavar="DIR", help="a folder for sweep.csv and sweep.png (instead of --table, --plot)")
    _progress(pw)
    pw.add_argument("--omega-1", action="store_true",
                    help="eigenvalue solve at every point: add the lowest frequency omega_1")
    pw.add_argument("--side", type=int, choices=(1, -1), default=1,
                    help="branch taken past a pitchfork (+1: tip to y > 0)")
    pm = sub.add_parser("modes", help="modes of vibration and stability of one equilibrium",
                        formatter_class=_Formatter,
                        epilog="examples:\n  rodnlp modes --specimen R3 --speed 20 --psi0 45\n"
                               "  rodnlp modes --lam 0.21 --eta 1.2 --weight 3.716 --psi0 90 --cauchy 40 --out out/m/")
    _scene_args(pm, 1)
    pm.add_argument("--n", type=_posint, default=6, help="number of modes")
    pm.add_argument("--side", type=int, choices=(1, -1), default=1,
                    help="branch taken past a pitchfork (+1: tip to y > 0)")
    pm.add_argument("--rotary-inertia", type=_float, nargs=3, metavar=("JX", "JY", "JZ"),
                    help="section inertia per length in units of mu L^2 (default: 0 for a scene, a solid circle "
                         "for a specimen)")
    pm.add_argument("--mass-number", type=_float,
                    help="M_a = rho C_D d L / (2 mu), dimensionless (default: the small-damping limit for a "
                         "scene, the specimen's own; 0 is undamped)")
    pm.add_argument("--out", metavar="DIR", help="folder for modes.csv, shapes.csv, modes.png and modes.html "
                    "(without it the table is only printed)")
    pz = sub.add_parser("sensitivity", help="exact derivatives and elasticities of every output",
                        formatter_class=_Formatter, epilog=SENS_EXAMPLES)
    _scene_args(pz, "+")
    pz.add_argument("--points", type=_posint, default=40, help="points of a sweep")
    pz.add_argument("--spacing", choices=("log", "linear"),
                    help="point spacing of a sweep (default: log for --cauchy, linear for --speed)")
    pz.add_argument("--out", metavar="DIR", required=True, help="folder for the CSVs, report.md and the charts")
    _progress(pz)
    _more_parsers(sub)
    _know_parsers(sub)
    return ap


def _know_parsers(sub) -> None:
    """Every (sub)command's namespace carries its own parser (``command_parser``)."""
    for p in sub.choices.values():
        if p.get_default("command_parser") is None:      # study run / collect set their own
            p.set_defaults(command_parser=p)


def _progress(p) -> None:
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")


def _more_parsers(sub) -> None:
    """The parsers of design, branch, critical, study, reproduce and calibrate."""
    pd_ = sub.add_parser("design", help="optimal stiffness ratios (lam, eta, ...) from a TOML file",
                         formatter_class=_Formatter,
                         epilog="example:\n  rodnlp design --config design.toml --out out/design/\n\n"
                                "the file format is documented in rodnlp/io/design_file.py and docs/guide/design.md")
    pd_.add_argument("--config", metavar="TOML", required=True, help="the design problem")
    pd_.add_argument("--out", metavar="DIR", required=True, help="folder for the result files")
    _progress(pd_)
    pb = sub.add_parser("branch", help="branch points on the C_Y branch and the branches leaving the first",
                        formatter_class=_Formatter,
                        epilog="example:\n  rodnlp branch --specimen R3 --psi0 90 --cauchy 0.1 1000 --out out/r3_90/")
    _scene_args(pb, 2)
    pb.add_argument("--points", type=_posint, default=80, help="points on the primary branch")
    pb.add_argument("--out", metavar="DIR", required=True, help="folder for branches.csv, special_points.csv and "
                    "bifurcation.png")
    _progress(pb)
    pc = sub.add_parser("critical", help="critical Cauchy number of the first branch point over (lam, eta)",
                        formatter_class=_Formatter,
                        epilog="example:\n  rodnlp critical --psi0 90 --lam 0.05 0.5 --eta 0.5 10 --out out/map/\n"
                               "  rodnlp critical --specimen R3 --psi0 90 --lam 0.05 0.5 --eta 0.5 10 --out out/map/")
    pc.add_argument("--psi0", type=_float, required=True, help="angle of the section's e_x to the flow, in degrees "
                    "(the pitchfork is at 90)")
    w = pc.add_mutually_exclusive_group()
    w.add_argument("--weight", type=_float, default=0.0, help="weight number W = m g L^2/(EI)_y, dimensionless")
    w.add_argument("--specimen", metavar="NAME", help=f"take W from a built-in specimen ({', '.join(SPECIMENS)})")
    pc.add_argument("--lam", type=_float, nargs=2, metavar=("LO", "HI"), required=True,
                    help="range of lambda = (EI)_y/(EI)_x in (0, 1], log-spaced")
    pc.add_argument("--eta", type=_float, nargs=2, metavar=("LO", "HI"), required=True,
                    help="range of eta = (EI)_y/GJ, log-spaced")
    pc.add_argument("--points", type=_posint, nargs=2, default=(4, 8), metavar=("NLAM", "NETA"),
                    help="grid size")
    pc.add_argument("--cauchy-max", type=_float, default=1000.0, help="search up to this C_Y (dimensionless)")
    pc.add_argument("--out", metavar="DIR", required=True, help="folder for critical.csv and critical.png")
    _progress(pc)
    pst = sub.add_parser("study", help="parameter studies: many sweeps in parallel on Dask, resumable",
                         formatter_class=_Formatter)
    ssub = pst.add_subparsers(dest="study_command", required=True)
    prun = ssub.add_parser("run", help="run (or resume) a study file", formatter_class=_Formatter)
    prun.add_argument("file", metavar="STUDY.toml")
    prun.add_argument("--out", metavar="DIR", required=True, help="results folder (resumed if it exists)")
    prun.add_argument("--scheduler", metavar="ADDRESS", help="existing Dask scheduler, e.g. tcp://host:8786")
    prun.add_argument("--workers", type=_posint, help="local worker processes (default: CPUs)")
    _progress(prun)
    pcol = ssub.add_parser("collect", help="join the finished parts of a results folder", formatter_class=_Formatter)
    pcol.add_argument("folder", metavar="DIR", help="the results folder of `rodnlp study run`")
    pcol.add_argument("--table", metavar="FILE", help="write the joined table here, .csv, .parquet or .nc "
                      "(default DIR/study.csv)")
    pcol.add_argument("--out", dest="table_out", help=argparse.SUPPRESS)     # the old spelling of --table
    for p in (prun, pcol):
        p.set_defaults(command_parser=p)
    pr = sub.add_parser("reproduce", help="regenerate the paper's model figures and Table 3",
                        formatter_class=_Formatter)
    pr.add_argument("--out", metavar="DIR", default="report", help="output folder")
    pr.add_argument("--data", metavar="CSV", help="measured points to overlay (format in rodnlp/paper/reproduce.py)")
    pr.add_argument("--quick", action="store_true",
                    help="about a third of the points per curve (to check a data file fast)")
    pk = sub.add_parser("calibrate", help="a specimen's rigidities and C_D fitted to measurements",
                        formatter_class=_Formatter,
                        epilog="example:\n  rodnlp calibrate --specimen R3 --data measured.csv --fit EI_x,GJ,C_D "
                               "--out out/cal/\n\nthe data format: columns psi0 (deg), U (m/s), quantity "
                               "(drag_N, x_tip_mm, y_tip_mm, z_tip_mm, torque_Nm), value, std (optional)")
    g = pk.add_mutually_exclusive_group(required=True)
    g.add_argument("--specimen", metavar="NAME", help=f"built-in specimen to start from ({', '.join(SPECIMENS)})")
    g.add_argument("--specimen-file", metavar="JSON", help="a specimen file (as rodnlp calibrate writes)")
    pk.add_argument("--data", metavar="CSV", required=True, help="the measurements, one per row")
    pk.add_argument("--fit", default="EI_x,GJ,C_D", help="parameters to fit, comma-separated (default "
                    "EI_x,GJ,C_D; also EI_y, root_stiffness, EI_x[i], GJ[i])")
    pk.add_argument("--bounds", metavar="NAME=LO:HI", nargs="+", default=(),
                    help="bounds of fitted parameters (default a factor 100 either side of the start)")
    pk.add_argument("--level", type=_float, default=0.95, help="confidence level of the intervals")
    pk.add_argument("--loss", default="linear", help="linear (least squares, default) or a robust loss: "
                    "soft_l1, huber, cauchy, arctan")
    pk.add_argument("--profile", action="store_true", help="also profile-likelihood intervals")
    pk.add_argument("--out", metavar="DIR", required=True, help="folder for estimates.csv, residuals.csv, "
                    "calibration.png/.svg, report.md, specimen.json")
    _progress(pk)


def _target(args: argparse.Namespace, ap: argparse.ArgumentParser):
    """(specimen or None, base scene kwargs) from the scene arguments."""
    if args.specimen is not None and getattr(args, "specimen_file", None) is not None:
        ap.error("give --specimen or --specimen-file, not both")
    if args.specimen is not None or getattr(args, "specimen_file", None) is not None:
        clash = [n for n in ("lam", "eta", "weight", "breaks") if getattr(args, n, None) is not None]
        if clash:
            ap.error(f"a specimen sets {', '.join(clash)}; do not also give --{clash[0]}")
        if args.root_stiffness != math.inf:
            ap.error("--root-stiffness is dimensionless; not available with --specimen")
        if args.cauchy is None and args.speed is None:
            ap.error("with --specimen give --speed (m/s) or --cauchy")
        if args.cauchy is not None and args.speed is not None:
            ap.error("give only one of --speed and --cauchy")
        return specimen(args.specimen) if args.specimen is not None else read_specimen(args.specimen_file)
    if args.speed is not None:
        ap.error("--speed needs --specimen (a real rod); for a dimensionless scene give --cauchy")
    if args.cauchy is None:
        ap.error("the argument --cauchy is required (or --specimen with --speed)")
    return None


def _scene_kwargs(args: argparse.Namespace) -> dict:
    out = {"lam": 1.0 if args.lam is None else args.lam, "eta": 1.0 if args.eta is None else args.eta,
           "weight": 0.0 if args.weight is None else args.weight, "psi0": args.psi0,
           "root_stiffness": args.root_stiffness}
    return graded_fields(out, getattr(args, "breaks", None), spell=lambda k: f"--{k}")


def _point(args, ap):
    """(specimen or None, scene) of a one-point command (solve, modes)."""
    spec = _target(args, ap)
    if spec is None:
        return None, Scene(cauchy=args.cauchy[0], **_scene_kwargs(args))
    return spec, (spec.scene(U=args.speed[0], psi0=args.psi0) if args.speed is not None
                  else spec.scene(cauchy=args.cauchy[0], psi0=args.psi0))


def _cmd_solve(args, ap) -> int:
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec, sc = _point(args, ap)
    if args.profile is not None:
        report.check_table_target(args.profile, "--profile")
    eq = solve(sc, disc=disc, method=args.method, error_estimate=not args.no_error_estimate)
    print(report.solve_text(eq, spec))
    if args.profile is not None:
        print(report.write_profile(eq, args.profile))
    return 0


def _sweep_points(args, ap) -> np.ndarray:
    lo, hi = args.speed if args.speed is not None else args.cauchy
    name = "--speed" if args.speed is not None else "--cauchy"
    spacing = args.spacing or ("linear" if args.speed is not None else "log")
    if spacing == "log" and (lo <= 0 or hi <= 0):
        ap.error("log spacing needs a range above 0; use --spacing linear to start at 0")
    if lo == hi:
        ap.error(f"{name} LO HI needs two different values (for one point use `rodnlp solve`)")
    if args.points < 2:
        ap.error(f"a range {name} LO HI needs --points >= 2 (1 would drop HI)")
    if args.points > MAX_POINTS:
        ap.error(f"--points must be at most {MAX_POINTS}, got {args.points}")
    return np.geomspace(lo, hi, args.points) if spacing == "log" else np.linspace(lo, hi, args.points)


def _cmd_sensitivity(args, ap) -> int:
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec = _target(args, ap)
    vals = args.speed if args.speed is not None else args.cauchy
    if len(vals) > 2:
        ap.error("give one value (a point) or two, LO HI (a sweep)")
    if len(vals) == 2:
        _sweep_points(args, ap)
    report.check_folder_target(args.out, "--out")
    common = dict(disc=disc, method=args.method, error_estimate=not args.no_error_estimate)
    if len(vals) == 1:
        if spec is not None:
            sc = (spec.scene(U=vals[0], psi0=args.psi0) if args.speed is not None
                  else spec.scene(cauchy=vals[0], psi0=args.psi0))
        else:
            sc = Scene(cauchy=vals[0], **_scene_kwargs(args))
        print(report.sensitivity_report(sensitivities(solve(sc, **common), spec), args.out))
    else:
        pts = _sweep_points(args, ap)
        t0 = time.perf_counter()
        rows = os.path.join(args.out, "sweep.csv")          # written row by row while it runs
        kind = "speed" if args.speed is not None else "cauchy"
        if spec is not None:
            df = sensitivity_sweep(spec, **{kind: pts}, psi0=args.psi0, out=rows, progress=args.progress, **common)
        else:
            df = sensitivity_sweep(Scene(**_scene_kwargs(args)).replace(psi0=args.psi0), pts, out=rows,
                                   progress=args.progress, **common)
        print(report.sensitivity_sweep_report(df, spec, args.out, time.perf_counter() - t0))
    return 0


def _cmd_branch(args, ap) -> int:
    from .analysis.bifurcation import bifurcation_diagram
    spec = _target(args, ap)
    if args.speed is not None:
        lo, hi = (spec.cauchy(u) for u in args.speed)
    else:
        lo, hi = args.cauchy
    if not 0 < lo < hi:
        ap.error("the range must be increasing and above 0")
    if args.points > MAX_POINTS:
        ap.error(f"--points must be at most {MAX_POINTS}, got {args.points}")
    report.check_folder_target(args.out, "--out")
    sc = spec.scene(cauchy=lo, psi0=args.psi0) if spec is not None else Scene(cauchy=lo, **_scene_kwargs(args))
    disc = Discretisation(args.degree, args.intervals, args.grading)
    t0 = time.perf_counter()
    diagram = bifurcation_diagram(sc, lo, hi, args.points, disc=disc, progress=args.progress)
    title = (f"{spec.name}, " if spec else "") + f"psi0 = {args.psi0:g} deg"
    print(report.branch_report(diagram, args.out, spec, title, time.perf_counter() - t0, scene=sc))
    return 0


def _cmd_critical(args, ap) -> int:
    from .analysis.bifurcation import critical_map
    for name in ("lam", "eta"):
        lo, hi = getattr(args, name)
        if not 0 < lo < hi:
            ap.error(f"--{name} needs 0 < LO < HI")
    weight = specimen(args.specimen).weight if args.specimen is not None else args.weight
    Scene(lam=args.lam[0], eta=args.eta[0], weight=weight, psi0=args.psi0)   # validates
    Scene(lam=args.lam[1], eta=args.eta[1])
    if args.points[0] * args.points[1] > MAX_GRID:
        ap.error(f"--points NLAM NETA: the grid must have at most {MAX_GRID} cells, got "
                 f"{args.points[0] * args.points[1]}")
    report.check_folder_target(args.out, "--out")
    lams = np.geomspace(args.lam[0], args.lam[1], args.points[0])
    etas = np.geomspace(args.eta[0], args.eta[1], args.points[1])
    t0 = time.perf_counter()
    m = critical_map(lams, etas, psi0=args.psi0, weight=weight, cauchy_max=args.cauchy_max, progress=args.progress)
    print(report.critical_report(m, args.out, args.cauchy_max, time.perf_counter() - t0))
    return 0


def _cmd_study(args, ap) -> int:
    from .io.study import collect, run_study
    from .io.study_file import load_study
    if args.study_command == "collect":
        table = args.table
        if args.table_out is not None:
            if table is not None:
                ap.error("give --table FILE (--out is the old spelling)")
            print(f"rodnlp: note: the joined table is --table FILE; taking --out {args.table_out} as --table",
                  file=sys.stderr)
            table = args.table_out
        report.check_table_target(table or os.path.join(args.folder, "study.csv"), "--table")
        print(report.collect_report(collect(args.folder), args.folder, table))
        return 0
    study = load_study(args.file)
    print(f"study {study.name}: {len(study.tasks)} sweeps of {len(study.points)} points")
    res = run_study(study, args.out, scheduler=args.scheduler, workers=args.workers,
                    progress=args.progress)
    for note in res["notes"]:
        print(f"  {note}")
    print(f"done: {res['done']} run, {res['skipped']} already finished (skipped), {res['failed']} failed, "
          f"{res['wall_s']:.1f} s wall")
    for tid, msg in res["failures"]:
        print(f"  task {tid} failed: {msg}")
    print(f"results in {args.out}/parts/; join them with: rodnlp study collect {args.out}")
    return 1 if res["failed"] else 0


def _cmd_reproduce(args, ap) -> int:
    from .paper.reproduce import reproduce
    report.check_folder_target(args.out, "--out")
    reproduce(args.out, data=args.data, quick=args.quick)
    return 0


def _cmd_modes(args, ap) -> int:
    from .model.scene import Dynamics
    from .analysis.stability import modes
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec, sc = _point(args, ap)
    dyn = spec.dynamics() if spec is not None else Dynamics()
    if args.rotary_inertia is not None:
        dyn = Dynamics(*args.rotary_inertia, dyn.mass_number)
    if args.mass_number is not None:
        dyn = Dynamics(dyn.j_x, dyn.j_y, dyn.j_z, args.mass_number)
    if args.out is not None:
        report.check_folder_target(args.out, "--out")
    eq = solve(sc, disc=disc, method=args.method, error_estimate=not args.no_error_estimate,
               side=args.side, dynamics=dyn, check_stability=False)
    m = modes(eq, args.n, dynamics=dyn, specimen=spec)
    title = (f"{spec.name} at U = {spec.speed(sc.cauchy):.4g} m/s, " if spec else "") + \
        f"psi0 = {args.psi0:g} deg"
    print(report.modes_report(m, args.out, spec, title))
    return 0


def _cmd_design(args, ap) -> int:
    from .io.design_file import load_design_config
    from .analysis.design.api import design
    cfg = load_design_config(args.config)
    cfg.pop("_text")
    scene = cfg.pop("scene")
    report.check_folder_target(args.out, "--out")
    t0 = time.perf_counter()
    res = design(scene, **cfg, progress=args.progress)
    print(report.design_report(res, args.out, time.perf_counter() - t0))
    return 0


def _cmd_sweep(args, ap) -> int:
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec = _target(args, ap)
    pts = _sweep_points(args, ap)
    table, plot = _sweep_targets(args, ap)
    t0 = time.perf_counter()
    common = dict(disc=disc, method=args.method, error_estimate=not args.no_error_estimate,
                  progress=args.progress, out=table, omega_1=args.omega_1, side=args.side)
    if spec is not None:
        key = "speed" if args.speed is not None else "cauchy"
        df = sweep(spec, psi0=args.psi0, **{key: pts}, **common)
        title = f"{spec.name}, psi0 = {args.psi0:g} deg"
    else:
        df = sweep(Scene(**_scene_kwargs(args)), cauchy=pts, **common)
        sc = Scene(**_scene_kwargs(args))
        title = f"lam = {sc.lam:g}, eta = {sc.eta:g}, W = {sc.weight:g}, psi0 = {args.psi0:g} deg"
    print(report.sweep_text(df, time.perf_counter() - t0, table))
    if plot is not None:
        print(report.write_sweep_plot(df, plot, title))
    return 0


def _sweep_targets(args, ap) -> tuple[str | None, str | None]:
    """(table file, figure file) of a sweep, checked before any work: --table and --plot, or
    --out DIR for DIR/sweep.csv and DIR/sweep.png.  ``--out FILE.csv`` (the old spelling of
    --table) is taken as --table with a note."""
    table, plot, out = args.table, args.plot, args.out
    if out is not None and os.path.splitext(out)[1].lower() in (".csv", ".parquet", ".nc") \
            and not os.path.isdir(out):
        if table is not None:
            ap.error("give --table FILE for the table (--out is a folder)")
        print(f"rodnlp: note: --out is a folder in every command; taking {out!r} as --table {out}", file=sys.stderr)
        table, out = out, None
    if out is not None:
        if table is not None or plot is not None:
            ap.error("give either --out DIR (sweep.csv and sweep.png in it) or --table / --plot files")
        report.check_folder_target(out, "--out")
        table, plot = os.path.join(out, "sweep.csv"), os.path.join(out, "sweep.png")
    if table is not None:
        report.check_table_target(table, "--table")
    if plot is not None:
        report.check_figure_target(plot, "--plot")
        if table is not None and os.path.realpath(table) == os.path.realpath(plot):
            ap.error("--table and --plot name the same file; the figure would replace the table")
    return table, plot


def _bounds(items, ap) -> dict:
    out = {}
    for item in items:
        name, _, rng = item.partition("=")
        lo, _, hi = rng.partition(":")
        try:
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            ap.error(f"--bounds: expected NAME=LO:HI, got {item!r}")
    return out


def _cmd_calibrate(args, ap) -> int:
    from .analysis.calibration import calibrate, read_measurements
    spec = specimen(args.specimen) if args.specimen is not None else read_specimen(args.specimen_file)
    report.check_folder_target(args.out, "--out")
    data = read_measurements(args.data)
    res = calibrate(spec, data, fit=args.fit, bounds=_bounds(args.bounds, ap), level=args.level, loss=args.loss,
                    profile=args.profile, progress=args.progress)
    print(report.calibration_report(res, args.out))
    return 0


def _subparser(ap: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The parser of the command being run (``study run`` included), so that an error found
    after parsing prints that command's usage, not the top-level one."""
    return getattr(args, "command_parser", ap)


def main(argv: list[str] | None = None) -> int:
    import matplotlib
    matplotlib.use("Agg")            # the command writes figures to files; it never opens a window
    import shlex
    from .output import COMMAND
    ap = _parser()
    args = ap.parse_args(argv)
    COMMAND.set("rodnlp " + shlex.join(sys.argv[1:] if argv is None else argv))
    try:
        cmds = {"solve": _cmd_solve, "sweep": _cmd_sweep, "sensitivity": _cmd_sensitivity, "modes": _cmd_modes,
                "design": _cmd_design, "reproduce": _cmd_reproduce, "branch": _cmd_branch,
                "critical": _cmd_critical, "study": _cmd_study, "calibrate": _cmd_calibrate}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", StabilityWarning)
            warnings.simplefilter("always", AccuracyWarning)
            warnings.simplefilter("always", ContinuationWarning)
            code = cmds[args.command](args, _subparser(ap, args))
        for w in caught:
            if issubclass(w.category, (StabilityWarning, AccuracyWarning, ContinuationWarning)):
                print(f"rodnlp: warning: {w.message}", file=sys.stderr)
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return code
    except InputError as e:
        print(f"rodnlp: error: {e}", file=sys.stderr)
        return 2
    except SolveError as e:
        print(f"rodnlp: solve failed: {e}", file=sys.stderr)
        return 1
    except RodnlpError as e:  # pragma: no cover - every error is one of the above
        print(f"rodnlp: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("rodnlp: interrupted; rows already written to --out are kept", file=sys.stderr)
        return 130
    except BrokenPipeError:                 # `rodnlp ... | head`: the reader left; files are written
        with contextlib.suppress(OSError, ValueError, AttributeError):   # no more writes to the pipe
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
