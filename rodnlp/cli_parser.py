"""The ``rodnlp`` command's argument parser: every subcommand, its options, their defaults and
units (the commands themselves are in :mod:`rodnlp.cli`)."""

from __future__ import annotations

import argparse
import math

from .numerics.collocation import Discretisation
from .options import ContinuationOptions
from .numerics.point import METHODS
from .model.scene import SPECIMENS
from .version import VERSION as __version__

__all__ = ["parser"]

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


def _snap_arg(p) -> None:
    p.add_argument("--snap-time", type=_float, default=ContinuationOptions.snap_time, metavar="T",
                   help="past a fold of the branch, how long the rod's snap is simulated to find where it comes "
                   "to rest (units T; 0 refuses at the fold)")


def _sub(sub, name: str, help: str, **kw) -> argparse.ArgumentParser:
    """A subcommand whose help page opens with what it does (its one-line help as a sentence)."""
    kw.setdefault("description", help[0].upper() + help[1:] + ("" if help.endswith(".") else "."))
    return sub.add_parser(name, help=help, **kw)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rodnlp", epilog=EXAMPLES,
                                 formatter_class=_Formatter,
                                 description="Equilibria of an anisotropic rod bending and twisting in a flow.")
    ap.add_argument("--version", action="version", version=f"rodnlp {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    ps = _sub(sub, "solve", help="one equilibrium, printed as a summary",
                        formatter_class=_Formatter, epilog=EXAMPLES)
    _scene_args(ps, 1)
    ps.add_argument("--profile", metavar="FILE", help="also write the profile along s to this table (.csv, "
                    ".parquet or .nc, with its metadata)")
    _snap_arg(ps)
    pw = _sub(sub, "sweep", help="continuation in C_Y or U: a table and a figure",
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
    _snap_arg(pw)
    pm = _sub(sub, "modes", help="modes of vibration and stability of one equilibrium",
                        formatter_class=_Formatter,
                        epilog="examples:\n  rodnlp modes --specimen R3 --speed 20 --psi0 45\n"
                               "  rodnlp modes --lam 0.21 --eta 1.2 --weight 3.716 --psi0 90 --cauchy 40 --out out/m/")
    _scene_args(pm, 1)
    pm.add_argument("--n", type=_posint, default=6, help="number of modes")
    pm.add_argument("--side", type=int, choices=(1, -1), default=1,
                    help="branch taken past a pitchfork (+1: tip to y > 0)")
    _dynamics_args(pm)
    pm.add_argument("--out", metavar="DIR", help="folder for modes.csv, shapes.csv, modes.png and modes.html "
                    "(without it the table is only printed)")
    psim = _sub(sub, "simulate", help="the nonlinear motion in time from an equilibrium perturbed along a mode",
                          formatter_class=_Formatter,
                          epilog="examples:\n  rodnlp simulate --specimen R3 --psi0 0 --cauchy 490 --t-end 1 --out out/sim/\n"
                                 "  rodnlp simulate --lam 0.5 --psi0 30 --cauchy 30 --t-end 5 --mass-number 0.03 "
                                 "--out out/sim30/")
    _scene_args(psim, 1)
    psim.add_argument("--t-end", type=_float, required=True, help="final time in units of T = sqrt(mu L^4/(EI)_y) "
                      "(for a specimen T is printed, in s)")
    psim.add_argument("--perturbation", type=_float, default=1e-3, help="largest displacement of the start from "
                      "the equilibrium, in units of L")
    psim.add_argument("--mode", type=_posint, help="mode number to start along (1 = the lowest; default the least "
                      "stable)")
    psim.add_argument("--rtol", type=_float, default=1e-4, help="local error per step, relative to the excursion")
    psim.add_argument("--side", type=int, choices=(1, -1), default=1,
                      help="branch taken past a pitchfork (+1: tip to y > 0)")
    _dynamics_args(psim)
    psim.add_argument("--out", metavar="DIR", required=True, help="folder for simulation.csv and simulation.png")
    _progress(psim)
    pf = _sub(sub, "flutter", help="limit cycles past a flutter onset: amplitude, period, mean drag, "
                        "stability", formatter_class=_Formatter,
                        epilog="examples:\n  rodnlp flutter --specimen R3 --psi0 0 --cauchy 470 700 --points 12 "
                               "--out out/flutter/\n  rodnlp flutter --specimen R3 --psi0 85 --speed 57 65 --out out/f85/")
    _scene_args(pf, 2)
    pf.add_argument("--points", type=_posint, default=12, help="cycles, equally spaced in the range")
    pf.add_argument("--harmonics", type=_posint, help="harmonics in time of the Fourier collocation (default: from "
                    "5, raised while the cycle's error estimate in time exceeds 1e-5)")
    pf.add_argument("--no-floquet", action="store_true", help="skip the Floquet exponents (the `stable` column)")
    pf.add_argument("--side", type=int, choices=(1, -1), default=1,
                    help="branch taken past a pitchfork (+1: tip to y > 0)")
    _dynamics_args(pf)
    pf.add_argument("--out", metavar="DIR", required=True, help="folder for cycles.csv, branch.csv, "
                    "bifurcation.png and drag.png")
    _progress(pf)
    pz = _sub(sub, "sensitivity", help="exact derivatives and elasticities of every output",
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


def _dynamics_args(p) -> None:
    p.add_argument("--rotary-inertia", type=_float, nargs=3, metavar=("JX", "JY", "JZ"),
                   help="section inertia per length in units of mu L^2 (default: 0 for a scene, a solid circle "
                        "for a specimen)")
    p.add_argument("--mass-number", type=_float,
                   help="M_a = rho C_D d L / (2 mu), dimensionless (default: the small-damping limit for a "
                        "scene, the specimen's own; 0 is undamped)")


def _progress(p) -> None:
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")


def _vogel_parser(sub) -> None:
    """The parser of vogel."""
    pv = _sub(sub, "vogel", help="the Vogel exponent of a sweep's table over a range of C_Y",
                        description="The Vogel exponent theta = 2 d ln R / d ln C_Y (drag ~ U^(2 + theta)) of a "
                                    "sweep's table, fitted over a range with its interval, and the range of the "
                                    "local exponent.",
                        formatter_class=_Formatter,
                        epilog="example:\n  rodnlp vogel r3.csv --above 100")
    pv.add_argument("vogel_table", metavar="TABLE", help="a sweep's table (.csv, .parquet or .nc; columns cauchy and R)")
    pv.add_argument("--above", type=_float, help="the lowest C_Y of the range (default: the table's)")
    pv.add_argument("--below", type=_float, help="the highest C_Y of the range (default: the table's)")
    pv.add_argument("--level", type=_float, default=0.95, help="confidence level of the interval (default 0.95)")


def _more_parsers(sub) -> None:
    """The parsers of design, branch, critical, study, reproduce, calibrate and vogel."""
    _vogel_parser(sub)
    pd_ = _sub(sub, "design", help="optimal stiffness ratios (lam, eta, ...) from a TOML file",
                         formatter_class=_Formatter,
                         epilog="example:\n  rodnlp design --config design.toml --out out/design/\n\n"
                                "the file format is documented in rodnlp/io/design_file.py and docs/guide/design.md")
    pd_.add_argument("--config", metavar="TOML", required=True, help="the design problem")
    pd_.add_argument("--out", metavar="DIR", required=True, help="folder for the result files")
    _progress(pd_)
    pb = _sub(sub, "branch", help="branch points on the C_Y branch and the branches leaving the first",
                        formatter_class=_Formatter,
                        epilog="example:\n  rodnlp branch --specimen R3 --psi0 90 --cauchy 0.1 1000 --out out/r3_90/")
    _scene_args(pb, 2)
    pb.add_argument("--points", type=_posint, default=80, help="points on the primary branch")
    pb.add_argument("--out", metavar="DIR", required=True, help="folder for branches.csv, special_points.csv and "
                    "bifurcation.png")
    _progress(pb)
    pc = _sub(sub, "critical", help="critical Cauchy number of the first branch point over (lam, eta)",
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
    pst = _sub(sub, "study", help="parameter studies: many sweeps in parallel on Dask, resumable",
                         formatter_class=_Formatter)
    ssub = pst.add_subparsers(dest="study_command", required=True)
    prun = _sub(ssub, "run", help="run (or resume) a study file", formatter_class=_Formatter)
    prun.add_argument("file", metavar="STUDY.toml")
    prun.add_argument("--out", metavar="DIR", required=True, help="results folder (resumed if it exists)")
    prun.add_argument("--scheduler", metavar="ADDRESS", help="existing Dask scheduler, e.g. tcp://host:8786")
    prun.add_argument("--workers", type=_posint, help="local worker processes (default: CPUs)")
    _progress(prun)
    pcol = _sub(ssub, "collect", help="join the finished parts of a results folder", formatter_class=_Formatter)
    pcol.add_argument("folder", metavar="DIR", help="the results folder of `rodnlp study run`")
    pcol.add_argument("--table", metavar="FILE", help="write the joined table here, .csv, .parquet or .nc "
                      "(default DIR/study.csv)")
    pcol.add_argument("--out", dest="table_out", help=argparse.SUPPRESS)     # the old spelling of --table
    for p in (prun, pcol):
        p.set_defaults(command_parser=p)
    pr = _sub(sub, "reproduce", help="regenerate the paper's model figures and Table 3",
                        formatter_class=_Formatter)
    pr.add_argument("--out", metavar="DIR", default="report", help="output folder")
    pr.add_argument("--data", metavar="CSV", help="measured points to overlay (format in rodnlp/paper/reproduce.py)")
    pr.add_argument("--quick", action="store_true",
                    help="about a third of the points per curve (to check a data file fast)")
    pk = _sub(sub, "calibrate", help="a specimen's rigidities and C_D fitted to measurements",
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
