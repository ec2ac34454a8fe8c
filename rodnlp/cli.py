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


from .cli_checks import refuse_repeated, refuse_unknown, run_command
from .cli_parser import parser
from .io import report
from .io.specimen_file import read_specimen
from .numerics.collocation import Discretisation
from .options import ContinuationOptions, Options
from .limits import MAX_GRID, MAX_POINTS
from .errors import AccuracyWarning, ContinuationWarning, InputError, RodnlpError, SolveError, StabilityWarning
from .model.scene import Scene, graded_fields, specimen
from .analysis.forward import solve, sweep
from .analysis.sensitivity import sensitivities, sensitivity_sweep

def _dynamics(args, spec):
    """The dynamics of --rotary-inertia / --mass-number over the scene's own (a specimen's)."""
    from .model.scene import Dynamics
    dyn = spec.dynamics() if spec is not None else Dynamics()
    if args.rotary_inertia is not None:
        dyn = Dynamics(*args.rotary_inertia, dyn.mass_number)
    if args.mass_number is not None:
        dyn = Dynamics(dyn.j_x, dyn.j_y, dyn.j_z, args.mass_number)
    return dyn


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


def _snap_options(args, ap) -> Options:
    try:                                  # the range is ContinuationOptions' own
        return Options(continuation=ContinuationOptions(snap_time=args.snap_time))
    except InputError:
        ap.error(f"--snap-time must be 0 (refuse at a fold) or lie in [0.01, 10000] (time units T), "
                 f"got {args.snap_time:g}")


def _cmd_solve(args, ap) -> int:
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec, sc = _point(args, ap)
    if args.profile is not None:
        report.check_table_target(args.profile, "--profile")
    eq = solve(sc, disc=disc, method=args.method, error_estimate=not args.no_error_estimate,
               options=_snap_options(args, ap))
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


def _cmd_simulate(args, ap) -> int:
    from .analysis.dynamics import simulate
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec, sc = _point(args, ap)
    dyn = _dynamics(args, spec)
    report.check_folder_target(args.out, "--out")
    eq = solve(sc, disc=disc, method=args.method, error_estimate=not args.no_error_estimate, side=args.side,
               dynamics=dyn, check_stability=False)
    t0 = time.perf_counter()
    sim = simulate(eq, args.t_end, perturbation=args.perturbation, mode=args.mode, dynamics=dyn, specimen=spec,
                   rtol=args.rtol, progress=args.progress)
    print(report.simulation_report(sim, args.out, spec, time.perf_counter() - t0))
    return 0


def _cmd_flutter(args, ap) -> int:
    from .analysis.cycles import flutter
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec = _target(args, ap)
    dyn = _dynamics(args, spec)
    report.check_folder_target(args.out, "--out")
    t0 = time.perf_counter()
    rng = dict(speed=tuple(args.speed)) if args.speed is not None else dict(cauchy=tuple(args.cauchy))
    if spec is None:
        target = Scene(cauchy=rng["cauchy"][0], **_scene_kwargs(args))
        cyc = flutter(target, **rng, points=args.points, side=args.side, harmonics=args.harmonics, dynamics=dyn,
                      stability=not args.no_floquet, disc=disc, progress=args.progress)
    else:
        cyc = flutter(spec, **rng, psi0=args.psi0, points=args.points, side=args.side, harmonics=args.harmonics,
                      dynamics=dyn, stability=not args.no_floquet, disc=disc, progress=args.progress)
    print(report.cycles_report(cyc, args.out, time.perf_counter() - t0))
    return 0


def _cmd_modes(args, ap) -> int:
    from .analysis.stability import modes
    disc = Discretisation(args.degree, args.intervals, args.grading)
    spec, sc = _point(args, ap)
    dyn = _dynamics(args, spec)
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
                  progress=args.progress, out=table, omega_1=args.omega_1, side=args.side,
                  options=_snap_options(args, ap))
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
        report.check_table_target(table, "--table", twins=("meta", "diagnostics"))
    if plot is not None:
        report.check_figure_target(plot, "--plot")
        if table is not None and os.path.realpath(table) == os.path.realpath(plot):
            ap.error("--table and --plot name the same file; the figure would replace the table")
    return table, plot


def _cmd_vogel(args, ap) -> int:
    from .analysis.vogel import vogel
    print(vogel(args.vogel_table, above=args.above, below=args.below, level=args.level))
    return 0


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
    print(report.calibration_report(res, args.out, args.data))
    return 0


def _subparser(ap: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The parser of the command being run (``study run`` included), so that an error found
    after parsing prints that command's usage, not the top-level one."""
    return getattr(args, "command_parser", ap)


def main(argv: list[str] | None = None) -> int:
    # the command writes figures to files and never opens a window; the backend is chosen by the
    # environment (read when matplotlib loads), so a command that draws nothing never imports it
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"
    import shlex
    from .output import COMMAND
    ap = parser()
    args, extra = ap.parse_known_args(argv)
    if extra:                             # a typo: said by the command's own parser, with a guess
        refuse_unknown(extra, _subparser(ap, args))
    refuse_repeated(sys.argv[1:] if argv is None else argv, _subparser(ap, args))
    COMMAND.set("rodnlp " + shlex.join(sys.argv[1:] if argv is None else argv))
    try:
        cmds = {"solve": _cmd_solve, "sweep": _cmd_sweep, "sensitivity": _cmd_sensitivity, "modes": _cmd_modes,
                "design": _cmd_design, "reproduce": _cmd_reproduce, "branch": _cmd_branch,
                "critical": _cmd_critical, "study": _cmd_study, "calibrate": _cmd_calibrate,
                "simulate": _cmd_simulate, "flutter": _cmd_flutter, "vogel": _cmd_vogel}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", StabilityWarning)
            warnings.simplefilter("always", AccuracyWarning)
            warnings.simplefilter("always", ContinuationWarning)
            code = run_command(cmds[args.command], args, _subparser(ap, args))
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
