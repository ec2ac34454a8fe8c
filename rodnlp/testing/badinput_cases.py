"""The cases of the bad-input campaign (:mod:`rodnlp.testing.badinput`): built from lists of bad
values and templates, deterministic for a seed."""

from __future__ import annotations

import itertools
import random

from dataclasses import dataclass

__all__ = ["Case", "cases", "BAD_REALS", "TEMPLATES"]


@dataclass(frozen=True)
class Case:
    id: str
    kind: str
    """'api' (Python source run with rodnlp, np, design imported) or 'cli' (arguments)."""
    body: object
    expect: str
    """'refuse', 'accept' or 'either'."""
    group: str
    setup: tuple = ()
    """Files to create in the sandbox first: (name, text) pairs (:func:`~.badinput.make_sandbox`)."""
    env: tuple = ()
    """Environment variables of a command line: (name, value) pairs."""
    must: str = ""
    """A Python expression over ``result`` (an API case's), ``folder`` and ``os`` that must be true
    after the case ran; else the case ends as ``fails_as``."""
    fails_as: str = ""


# ---------------------------------------------------------------------------
# The cases
# ---------------------------------------------------------------------------
BAD_REALS = ["float('nan')", "float('inf')", "-float('inf')", "'10'", "True", "np.bool_(True)",
             "np.complex128(5+3j)", "10**400", "None", "[1.0]", "{'a': 1}", "b'1'", "np.array([1.0, 2.0])",
             "'nan'", "()"]
FIELDS = {"cauchy": (["-1", "1e8", "-1e-300"], "5.0"), "lam": (["0", "1.5", "-0.1", "1e-400"], "0.3"),
          "eta": (["0", "-1", "2e6"], "2.0"), "weight": (["-1", "2e4"], "1.0"),
          "psi0": (["-1", "91", "360"], "45.0"), "root_stiffness": (["0", "-1", "1e-9"], "10.0")}
SC = "rodnlp.Scene(cauchy=5.0, lam=0.3, eta=2.0, psi0=45.0)"
GR = "rodnlp.Scene(cauchy=5.0, lam=rodnlp.Segments([0.5], [0.2, 0.4]), eta=2.0, psi0=45.0)"


def _api(group: str, body: str, expect: str, setup: tuple = (), **more) -> dict:
    return dict(kind="api", body=body, expect=expect, group=group, setup=setup, **more)


def _cli(group: str, argv: list, expect: str, setup: tuple = (), **more) -> dict:
    return dict(kind="cli", body=tuple(argv), expect=expect, group=group, setup=setup, **more)


def _scene_cases() -> list:
    out = []
    for f, (ranges, ok) in FIELDS.items():
        for v in BAD_REALS + ranges:
            if f == "root_stiffness" and v == "float('inf')":
                continue                                   # inf is the rigid clamp
            out.append(_api("scene", f"result = rodnlp.Scene({f}={v})", "refuse"))
        for t in ("np.float32", "np.int64", "np.float64"):
            val = ok if t != "np.int64" else str(int(float(ok)))
            if f == "lam" and t == "np.int64":
                val = "1"
            out.append(_api("scene", f"result = rodnlp.Scene({f}={t}({val}))", "accept"))
    for bad in ("[0.5], [0.2]", "[0.5, 0.4], [0.1, 0.2, 0.3]", "[1.5], [0.2, 0.3]", "['a'], [0.2, 0.3]",
                "[0.5], ['0.2', '0.3']", "[0.5], [True, 0.3]", "[0.5], [0.2, float('nan')]", "'0.5', [0.2, 0.3]",
                "[0.5], [0.2, 0.3, 0.4]", "[], []", "[0.5], [0.0, 0.3]"):
        out.append(_api("scene", f"result = rodnlp.Scene(lam=rodnlp.Segments({bad}))", "refuse"))
    for name in ("'foo'", "'lam[5]'", "'lam[x]'", "3", "'Cauchy'"):
        out.append(_api("scene", f"result = {GR}.with_value({name}, 0.5)", "refuse"))
    out.append(_api("scene", f"result = {GR}.with_value('lam[1]', 0.5)", "accept"))
    out.append(_api("scene", f"result = {SC}.replace(cauchi=1.0)", "refuse"))
    for f, v in (("L", "0"), ("d", "-1"), ("EI_y", "'x'"), ("rho", "float('nan')"), ("C_D", "True"),
                 ("g", "-9.81"), ("mass", "-1"), ("root_stiffness", "0"), ("lam", "2"), ("eta", "0"),
                 ("name", "''"), ("name", "3")):
        out.append(_api("specimen", f"d = rodnlp.specimen('R3').to_dict(); d[{f!r}] = {v}; "
                        "result = rodnlp.Specimen.from_dict(d)", "refuse"))
    out.append(_api("specimen", "d = rodnlp.specimen('R3').to_dict(); d['g'] = 0.0; "
                    "result = rodnlp.Specimen.from_dict(d)", "accept"))
    for name in ("'R9'", "''", "3", "None", "'r3'", "' R3 '"):
        expect = "accept" if name in ("'r3'", "' R3 '") else "refuse"
        out.append(_api("specimen", f"result = rodnlp.specimen({name})", expect))
    for kw in ("j_x=-1", "j_y=float('nan')", "j_z='a'", "mass_number=-1", "mass_number=True", "j_x=1e400"):
        out.append(_api("dynamics", f"result = rodnlp.Dynamics({kw})", "refuse"))
    for kw in ("0, 24", "10, 24", "5, 0", "5, 4001", "5.5, 24", "True, 24", "5, 24, 0.5", "5, 24, 5.0",
               "5, 24, float('nan')", "5, 24, '3'", "'5', 24", "5, 24, 3.0, (1.5,)", "5, 24, 3.0, (0.5, 0.3)"):
        out.append(_api("disc", f"result = rodnlp.Discretisation({kw})", "refuse"))
    for kw in ("9, 12", "np.int64(5), 24", "5, np.int32(24)", "1, 1", "5, 24, np.float32(2.0)"):
        out.append(_api("disc", f"result = rodnlp.Discretisation({kw})", "accept"))
    return out


def _solve_cases() -> list:
    out = []
    bad = {"method": ["'x'", "1", "None", "True"], "tol": ["0", "-1", "1.0", "'x'", "True", "float('nan')"],
           "error_estimate": ["'no'", "1", "None", "'False'"], "check_stability": ["'no'", "0.0"],
           "full_model": ["'yes'", "2"], "positions": ["'yes'"], "side": ["0", "2", "'1'", "True", "1.5"],
           "follow": ["'up'", "1", "None"], "disc": ["'x'", "5", "(5, 24)"], "guess": ["'x'", "1", "np.zeros(3)"],
           "dynamics": ["'x'", "1"], "options": ["'x'", "{'tol': 1}"]}
    for k, vals in bad.items():
        for v in vals:
            out.append(_api("solve", f"result = rodnlp.solve({SC}, {k}={v})", "refuse"))
    good = {"method": ["'newton'", "'rootfinder'", "'ipopt'"], "tol": ["np.float32(1e-8)", "None", "1e-6"],
            "error_estimate": ["np.bool_(False)"], "side": ["-1", "np.int64(1)"], "follow": ["'connected'"],
            "disc": ["rodnlp.Discretisation(9, 12)", "rodnlp.Discretisation(3, 10)"]}
    for k, vals in good.items():
        for v in vals:
            out.append(_api("solve", f"result = rodnlp.solve({SC}, {k}={v})", "accept"))
    for sc in ("'x'", "None", "1", "{'cauchy': 5}", "rodnlp.specimen('R3')"):
        out.append(_api("solve", f"result = rodnlp.solve({sc})", "refuse"))
    out.append(_api("solve", f"result = rodnlp.solve({SC}, disc=rodnlp.Discretisation(breaks=(0.3,)))", "refuse"))
    out.append(_api("solve", f"result = rodnlp.solve({GR})", "accept"))
    out.append(_api("solve", "result = rodnlp.solve(rodnlp.Scene(cauchy=0.0, psi0=45))", "accept"))
    out.append(_api("solve", "result = rodnlp.solve(rodnlp.Scene(cauchy=1e7, lam=0.3, eta=2, psi0=45))", "either"))
    return out


def _sweep_cases() -> list:
    out = []
    for pts in ("[]", "'abc'", "[1, 'a']", "[float('nan'), 1]", "[-1, 1]", "[1, float('inf')]",
                "np.ones(100001)", "[[1, 2]]", "{'a': 1}", "5", "None", "[True, False]", "[1, 1e8]"):
        out.append(_api("sweep", f"result = rodnlp.sweep({SC}, cauchy={pts})", "refuse"))
    for pts in ("[1.0]", "[0, 5, 10]", "[10, 5, 0]", "np.linspace(0, 10, 4)", "[1, 1, 2]", "np.geomspace(0.1, 10, 3)",
                "[5, 1, 10]"):
        out.append(_api("sweep", f"result = rodnlp.sweep({SC}, cauchy={pts})", "either"))
    for extra in ("speed=[1, 2]", "cauchy=[1, 2], speed=[1, 2]", "", "cauchy=[1, 2], psi0=30"):
        out.append(_api("sweep", f"result = rodnlp.sweep({SC}, {extra})", "refuse"))
    sp = "rodnlp.specimen('R3')"
    for extra in ("speed=[-1, 5]", "speed='5'", "speed=[5, 10], psi0=100", "speed=[5, 10], psi0='a'",
                  "speed=[1e6, 2e6]", "cauchy=[1, 2], speed=[1, 2]"):
        out.append(_api("sweep", f"result = rodnlp.sweep({sp}, {extra})", "refuse"))
    for extra in ("speed=[0, 30]", "speed=[5, 10], psi0=45", "cauchy=[1, 2], psi0=45"):
        out.append(_api("sweep", f"result = rodnlp.sweep({sp}, {extra})", "accept"))
    for k, v in (("out", "123"), ("out", "''"), ("out", "'-'"), ("out", "'.'"), ("out", "'x.xlsx'"),
                 ("out", "'x.png'"), ("out", "'/proc/x.csv'"), ("out", "'keep/notes.txt/x.csv'"),
                 ("progress", "'yes'"), ("callback", "5"), ("stability", "'yes'"), ("omega_1", "'x'"),
                 ("error_estimate", "'no'"), ("side", "0"), ("tol", "0"), ("method", "'x'"), ("disc", "3")):
        out.append(_api("sweep", f"result = rodnlp.sweep({SC}, cauchy=[1, 2], {k}={v})", "refuse"))
    for v in ("'sub/dir/x.csv'", "'keep/fifo'", "'keep/link.csv'", "'/dev/null'", "'sub/x.parquet'"):
        out.append(_api("sweep", f"result = rodnlp.sweep({SC}, cauchy=[1, 2], out={v})", "accept"))
    for k, v in (("param", "'x'"), ("param", "'lam[3]'"), ("values", "[]"), ("values", "'ab'"),
                 ("values", "[0.1, float('nan')]"), ("values", "[0.5, 2.0]")):
        args = dict(param="'lam'", values="[0.3, 0.4]")
        args[k] = v
        out.append(_api("continue", f"result = rodnlp.continue_in({SC}, {args['param']}, {args['values']})",
                        "refuse"))
    out.append(_api("continue", f"result = rodnlp.continue_in({SC}, 'lam', [0.3, 0.4])", "accept"))
    out.append(_api("continue", f"result = rodnlp.continue_in({SC}, 'root_stiffness', [1, 2])", "refuse"))
    return out


def _path_cases() -> list:
    out = []
    arc = {"max_steps": ["0", "-5", "2.5", "True", "10**9"], "ds": ["float('nan')", "0", "-0.1", "'a'", "1.0"],
           "ds_max": ["0", "-1", "100", "float('inf')"], "ds_first": ["0", "-1", "'a'"],
           "stability": ["'no'"], "disc": ["'x'"], "start_w": ["'x'"]}
    for k, vals in arc.items():
        for v in vals:
            out.append(_api("arclength", f"result = rodnlp.arclength({SC}, 'cauchy', 0.1, 10, {k}={v})", "refuse"))
    for args in ("'height', 0.1, 10", "'cauchy', -1, 10", "'cauchy', 0.1, -5", "'cauchy', 5, 5",
                 "'cauchy', 'a', 10", "'lam', 0.3, 2.0", "'psi0', 10, 100", "'cauchy', float('nan'), 10"):
        out.append(_api("arclength", f"result = rodnlp.arclength({SC}, {args})", "refuse"))
    out.append(_api("arclength", "result = rodnlp.arclength('x', 'cauchy', 0.1, 10)", "refuse"))
    out.append(_api("arclength", f"result = rodnlp.arclength({SC}, 'cauchy', 0.1, 10, stability=False)", "accept"))
    for args in ("'x', [1, 2]", f"{SC}, [1]", f"{SC}, [2, 1, 3]", f"{SC}, [0, 1]", f"{SC}, 'ab'",
                 f"{SC}, [1, float('nan')]", f"{SC}, [1, 2], stability='x'"):
        out.append(_api("branch", f"result = rodnlp.branch_points({args})", "refuse"))
    for kw in ("points=2.5", "points=1", "points=10**9", "lo=0", "lo=-1", "hi=0.01", "lo='a'", "stability='x'"):
        out.append(_api("branch", f"result = rodnlp.bifurcation_diagram({SC}, {kw})", "refuse"))
    for kw in ("cauchy_max=0", "cauchy_max=-5", "cauchy_max='a'", "psi0=100", "weight=-1", "cauchy_max=1e9"):
        out.append(_api("critical", f"result = rodnlp.critical_map([0.1], [1.0], {kw})", "refuse"))
    for args in ("[0], [1.0]", "[1.5], [1.0]", "[0.1], [0]", "'ab', [1.0]", "np.linspace(0.1, 1, 101), np.ones(100)",
                 "[0.1], [float('nan')]"):
        out.append(_api("critical", f"result = rodnlp.critical_map({args})", "refuse"))
    return out


def _eq_cases() -> list:
    out = []
    eq = "eq = rodnlp.solve(rodnlp.specimen('R3').scene(U=20.0, psi0=45.0)); "
    for call in ("rodnlp.sensitivities(eq, rodnlp.specimen('R1'))", "rodnlp.modes(eq, specimen=rodnlp.specimen('R1'))",
                 "rodnlp.stability(eq, specimen=rodnlp.specimen('R1'))", "rodnlp.sensitivities('x')",
                 "rodnlp.sensitivities(eq, 'R3x')", "rodnlp.modes(eq, n=0)", "rodnlp.modes(eq, n=2.5)",
                 "rodnlp.modes(eq, n=201)", "rodnlp.modes(eq, n=True)", "rodnlp.modes('x')",
                 "rodnlp.modes(eq, dynamics='x')", "eq.profile(-0.1)", "eq.profile(1.5)", "eq.profile([0.5, 2])",
                 "eq.profile('a')", "eq.profile(1)", "eq.profile(10**9)", "eq.profile(float('nan'))",
                 "rodnlp.modes(eq, n=1).mode_shape(1, [1.5])", "rodnlp.modes(eq, n=1).mode_shape(5)",
                 "rodnlp.modes(eq, n=1).mode_shape(0.5)", "rodnlp.modes(eq, n=1).mode_shape(1, 1)"):
        out.append(_api("equilibrium", eq + f"result = {call}", "refuse"))
    for call in ("rodnlp.sensitivities(eq, rodnlp.specimen('R3'))", "rodnlp.modes(eq, n=3, specimen=rodnlp.specimen('R3'))",
                 "eq.profile(0.5)", "eq.profile(5)", "eq.profile([0, 1])", "rodnlp.modes(eq, n=1).mode_shape(1, 0.5)",
                 "rodnlp.stability(eq)"):
        out.append(_api("equilibrium", eq + f"result = {call}", "accept"))
    for call in ("rodnlp.simulate(eq, 0)", "rodnlp.simulate(eq, float('nan'))", "rodnlp.simulate(eq, 'x')",
                 "rodnlp.simulate(eq, 1, perturbation=0)", "rodnlp.simulate(eq, 1, perturbation=1)",
                 "rodnlp.simulate(eq, 1, mode=0)", "rodnlp.simulate(eq, 1, mode=2.5)", "rodnlp.simulate(eq, 1, rho=2)",
                 "rodnlp.simulate(eq, 1, dt=-1)", "rodnlp.simulate(eq, 1, rtol=0.5)", "rodnlp.simulate(eq, 1, max_steps=0)",
                 "rodnlp.simulate(eq, 1, adaptive='no')", "rodnlp.simulate(eq, 1, specimen='R3')",
                 "rodnlp.simulate(eq, 1, dynamics='x')", "rodnlp.simulate('x', 1)"):
        out.append(_api("equilibrium", eq + f"result = {call}", "refuse"))
    out.append(_api("equilibrium", eq + "result = rodnlp.simulate(eq, 0.01, perturbation=1e-4)", "accept"))
    return out


def _design_cases() -> list:
    out = []
    d = "from rodnlp.analysis.design import design; "
    vary = ("{}", "'lam'", "{'lam': (1, 0)}", "{'lam': (0, 1)}", "{'foo': (0, 1)}", "{'lam': 'ab'}",
            "{'lam': (0.1, float('nan'))}", "{'lam[0]': (0.1, 1)}", "{'eta': (0.1, 2e6)}", "{1: (0, 1)}",
            "{'lam': (0.1, 0.5, 0.9)}", "{'lam': (True, 1)}", "{'cauchy': (1, 10)}", "[('lam', (0.1, 1))]")
    for v in vary:
        out.append(_api("design", d + f"result = design({SC}, {v})", "refuse"))
    for v in ("{'lam[x]': (0.1, 1)}", "{'lam[5]': (0.1, 1)}", "{'lam': [(0.1, 1)]}"):
        out.append(_api("design", d + f"result = design({GR}, {v})", "refuse"))
    cons = ("'z_tip >= 0.5'", "['z_tip >> 0.5']", "['foo >= 1']", "['z_tip >= nan']", "['0/0 >= 1']",
            "['z_tip >= 1e400']", "['1/(lam - lam) >= 1']", "['exp(1000*lam) <= 1e300']", "['__import__(\"os\") >= 1']", "['z_tip' * 1000 + ' >= 1']",
            "['(' * 100 + 'z_tip' + ')' * 100 + ' >= 1']", "['z_tip ** 100 >= 1']", "['lam increasing']",
            "[5]", "['z_tip >= ']", "['z_tip == 0.5 >= 1']", "['x_tip[0] >= 1']", "['1 >= 2']")
    for c in cons:
        out.append(_api("design", d + f"result = design({SC}, {{'lam': (0.1, 1)}}, constraints={c})", "refuse"))
    kw = {"objective": ["'foo'", "'drag'", "5", "'mean'", "'mean R x'"],
          "weights": ["'11'", "[1]", "[-1, 1]", "[float('nan'), 1]", "[0, 0]", "{'a': 1}"],
          "starts": ["0", "1.5", "True", "1001", "'2'"], "tol": ["0", "'x'", "1"], "method": ["'x'", "1"],
          "operating_points": ["'x'", "[]", "[1]", "[{'foo': 1}]", "[{'U': 10}]", "[{'lam': 0.3}]",
                               "[{'cauchy': -1}]"],
          "specimen": ["3", "'R9'"], "dynamics": ["'x'"]}
    two = "operating_points=[{'cauchy': 5.0}, {'cauchy': 10.0}], "
    for k, vals in kw.items():
        for v in vals:
            ops = two if k == "weights" else ""
            out.append(_api("design", d + f"result = design({SC}, {{'lam': (0.1, 1)}}, {ops}{k}={v})", "refuse"))
    out.append(_api("design", d + f"result = design({SC}, {{'lam': (0.1, 1)}}, {two}weights=[1e308, 1e308])",
                    "accept"))
    out.append(_api("design", d + f"result = design({SC}, {{'lam': (0.1, 1)}}, constraints=['z_tip >= 0.5'])",
                    "accept"))
    return out


def _calibration_cases() -> list:
    out = []
    base = ("import pandas as pd; df = pd.DataFrame({'psi0': [45.0, 45.0], 'U': [10.0, 20.0], "
            "'quantity': ['drag_N', 'drag_N'], 'value': [0.05, 0.15], 'std': [0.01, 0.01]}); ")
    edits = ("df.loc[0, 'U'] = -1", "df.loc[0, 'psi0'] = 100", "df.loc[0, 'quantity'] = 'lift'",
             "df.loc[0, 'std'] = 0", "df.loc[0, 'std'] = -1", "df.loc[0, 'value'] = float('nan')",
             "df = df.drop(columns='value')", "df['extra'] = 1", "df = df.iloc[:0]", "df.loc[0, 'U'] = float('inf')")
    for e in edits:
        out.append(_api("calibrate", base + e + "; result = rodnlp.calibrate('R3', df, fit=('C_D',))", "refuse"))
    for kw in ("fit=()", "fit=('foo',)", "fit='C_D,foo'", "fit=('C_D', 'C_D')", "fit=('EI_x[0]',)", "level=1.5",
               "level=0", "loss='x'", "bounds={'C_D': (2, 1)}", "bounds={'foo': (1, 2)}"):
        out.append(_api("calibrate", base + f"result = rodnlp.calibrate('R3', df, {kw})", "refuse"))
    for sp in ("'R9'", "3", "None"):
        out.append(_api("calibrate", base + f"result = rodnlp.calibrate({sp}, df, fit=('C_D',))", "refuse"))
    for data in ("'missing.csv'", "'/dev/zero'", "3", "'keep'"):
        out.append(_api("calibrate", f"result = rodnlp.calibrate('R3', {data}, fit=('C_D',))", "refuse"))
    out.append(_api("calibrate", base + "result = rodnlp.calibrate('R3', df, fit=('C_D',))", "accept"))
    return out


# -- command lines ---------------------------------------------------------------
def _cli_cases() -> list:
    out = []
    bad_num = ("abc", "nan", "inf", "-1", "1e400", "0x10", "", "1,5", "--", "1e-400")
    for v in bad_num:
        out.append(_cli("cli solve", ["solve", "--cauchy", v], "refuse"))
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", v, "--points", "3"], "refuse"))
    for opt, vals in (("--lam", ("0", "2", "x")), ("--eta", ("0", "-1")), ("--psi0", ("100", "-5", "x")),
                      ("--weight", ("-1", "x")), ("--degree", ("0", "10", "2.5")), ("--intervals", ("0", "x")),
                      ("--grading", ("0.5", "9")), ("--method", ("x",)), ("--specimen", ("R9", "")),
                      ("--speed", ("-5", "x")), ("--root-stiffness", ("0", "-1", "x"))):
        for v in vals:
            args = ["solve", opt, v] + (["--cauchy", "3"] if opt not in ("--speed", "--specimen") else
                                        (["--specimen", "R3"] if opt == "--speed" else ["--speed", "20"]))
            out.append(_cli("cli solve", args, "refuse"))
    for pts in ("0", "1", "1.5", "x", "1000000000", "-3"):
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", "10", "--points", pts], "refuse"))
    for o in ("-", "x.xlsx", "x.png", "/proc/x.csv", "keep/notes.txt/x.csv", ".", "keep"):
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", "10", "--points", "3", "--table", o], "refuse"))
    for o in ("keep/notes.txt", "/proc/x"):
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", "10", "--points", "3", "--out", o], "refuse"))
    for o in ("sub/x.csv", "keep/fifo", "keep/link.csv", "/dev/null", "sub/x.parquet", "sub/x.nc"):
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", "10", "--points", "3", "--no-error-estimate",
                                      "--table", o], "accept"))
    for p in ("x.csv", "x.txt", "/proc/x.png", "keep"):
        out.append(_cli("cli sweep", ["sweep", "--cauchy", "1", "10", "--points", "3", "--plot", p], "refuse"))
    out.append(_cli("cli sweep", ["sweep", "--cauchy", "0", "10", "--spacing", "linear", "--points", "3",
                                  "--no-error-estimate"], "accept"))
    out.append(_cli("cli sweep", ["sweep", "--specimen", "R3", "--speed", "0", "65", "--points", "3",
                                  "--no-error-estimate"], "accept"))
    out.append(_cli("cli sweep", ["sweep", "--cauchy", "0", "10", "--points", "3"], "refuse"))   # log spacing from 0
    out.append(_cli("cli solve", ["solve", "--cauchy", "3", "--degree", "9"], "accept"))
    out.append(_cli("cli solve", ["solve", "--specimen", "r3", "--speed", "20"], "accept"))
    for args in (["critical", "--psi0", "90", "--lam", "0.1", "0.2", "--eta", "1", "2", "--points", "2", "2",
                  "--cauchy-max", v,
                  "--out", "cm"] for v in ("0", "-5", "x", "1e9")):
        out.append(_cli("cli critical", args, "refuse"))
    for args in (["modes", "--cauchy", "3", "--n", v, "--out", "mm"] for v in ("0", "201", "x", "2.5")):
        out.append(_cli("cli modes", args, "refuse"))
    for tail in (["--t-end", "x"], ["--t-end", "-1"], ["--t-end", "1", "--perturbation", "2"],
                 ["--t-end", "1", "--mode", "0"], ["--t-end", "1"]):
        out.append(_cli("cli simulate", ["simulate", "--cauchy", "3", *tail] + (["--out", "ss"] if tail != ["--t-end", "1"]
                                                                               else []), "refuse"))
    for args in (["flutter", "--cauchy", "3", "--out", "ff"], ["flutter", "--cauchy", "3", "4"],
                 ["flutter", "--cauchy", "x", "4", "--out", "ff"], ["flutter", "--cauchy", "5", "4", "--out", "ff"],
                 ["flutter", "--cauchy", "3", "4", "--points", "0", "--out", "ff"],
                 ["flutter", "--cauchy", "3", "4", "--harmonics", "1", "--out", "ff"],
                 ["flutter", "--cauchy", "3", "4", "--out", "ff"]):
        out.append(_cli("cli flutter", args, "refuse"))
    for args in (["branch", "--psi0", "90", "--cauchy", a, b, "--out", "bb"] for a, b in
                 (("0", "10"), ("10", "1"), ("x", "10"), ("1", "1e9"))):
        out.append(_cli("cli branch", args, "refuse"))
    for f in ("missing.toml", "/dev/zero", "keep", "keep/notes.txt"):
        out.append(_cli("cli study", ["study", "run", f, "--out", "st"], "refuse"))
        out.append(_cli("cli design", ["design", "--config", f, "--out", "dd"], "refuse"))
    for f in ("missing", "keep/notes.txt", "/dev/zero"):
        out.append(_cli("cli study", ["study", "collect", f], "refuse"))
    for args in (["calibrate", "--specimen", "R3", "--data", "missing.csv", "--fit", "C_D", "--out", "cal"],
                 ["calibrate", "--specimen", "R3", "--data", "/dev/zero", "--fit", "C_D", "--out", "cal"],
                 ["calibrate", "--specimen", "R3", "--data", "keep/notes.txt", "--fit", "C_D", "--out", "cal"],
                 ["calibrate", "--specimen", "R9", "--data", "keep/data.csv", "--fit", "C_D", "--out", "cal"],
                 ["calibrate", "--specimen", "R3", "--data", "keep/data.csv", "--fit", "foo", "--out", "cal"],
                 ["reproduce", "--data", "missing.csv", "--out", "rep"],
                 ["solve", "--specimen-file", "missing.json", "--speed", "20"],
                 ["solve", "--specimen-file", "keep/notes.txt", "--speed", "20"],
                 ["solve", "--specimen-file", "/dev/zero", "--speed", "20"], ["bogus"], [], ["solve", "--bogus"]):
        out.append(_cli("cli files", args, "refuse"))
    return out


# -- input files -------------------------------------------------------------------
STUDY = "[study]\nname = 's'\n[grid]\nlam = [0.3]\npsi0 = [30]\n[sweep]\ncauchy = [0.1, 1]\npoints = 3\n"
STUDY_EDITS = [("lam = [0.3]", "lam = []"), ("lam = [0.3]", "lam = ['a']"), ("lam = [0.3]", "lam = [0]"),
               ("lam = [0.3]", "lam = [0.3, 0.3]"), ("lam = [0.3]", "lam = 0.3"), ("lam = [0.3]", "lam = [nan]"),
               ("lam = [0.3]", "lam = [true]"), ("lam = [0.3]", "lam = [[0.3]]"), ("psi0 = [30]", "psi0 = [100]"),
               ("points = 3", "points = 0"), ("points = 3", "points = 1.5"), ("points = 3", "points = 10000000"),
               ("points = 3", "points = 'x'"), ("cauchy = [0.1, 1]", "cauchy = [1]"),
               ("cauchy = [0.1, 1]", "cauchy = [-1, 1]"), ("cauchy = [0.1, 1]", "cauchy = 'x'"),
               ("[sweep]", "[swep]"), ("[grid]", "[grid]\nfoo = [1]"), ("name = 's'", "name = 3"),
               ("lam = [0.3]", "lam = [0.3\n"), ("[study]", "[study"), ("lam = [0.3]", "specimens = ['R9']"),
               ("lam = [0.3]", "lam = [0.3]\nspecimens = ['R3']"), ("points = 3", "points = 3\npoints = 4"),
               ("lam = [0.3]", "lam = [" + ", ".join(f"0.{i:03d}1" for i in range(1, 400)) + "]\neta = [" +
                ", ".join(f"{1 + i / 1000:.4f}" for i in range(400)) + "]")]
DESIGN = "[scene]\ncauchy = 30.0\npsi0 = 45.0\n[vary]\nlam = [0.05, 1.0]\n[design]\nconstraints = ['z_tip >= 0.3']\n"
DESIGN_EDITS = [("lam = [0.05, 1.0]", "lam = [1.0, 0.05]"), ("lam = [0.05, 1.0]", "lam = 'x'"),
                ("lam = [0.05, 1.0]", "foo = [0, 1]"), ("lam = [0.05, 1.0]", "'lam[x]' = [0.1, 1]"),
                ("lam = [0.05, 1.0]", "'lam[5]' = [0.1, 1]"), ("['z_tip >= 0.3']", "['z_tip >> 0.3']"),
                ("['z_tip >= 0.3']", "['0/0 >= 1']"), ("['z_tip >= 0.3']", "'z_tip >= 0.3'"),
                ("cauchy = 30.0", "cauchy = -1"), ("cauchy = 30.0", "cauchy = 'x'"), ("[scene]", "[scne]"),
                ("[design]", "[design]\nstarts = 0"), ("[design]", "[design]\nweights = '11'"),
                ("[design]", "[design]\nobjective = 'foo'"), ("psi0 = 45.0", "psi0 = 45.0\npsi0 = 46.0"),
                ("[vary]", "[vary"), ("[design]", "[design]\nmethod = 'x'"),
                ("['z_tip >= 0.3']", "['z_tip >= 0.3', 'foo >= 1']"), ("['z_tip >= 0.3']", "['2 >= 1']"),
                ("[design]", "".join(f"[[operating_points]]\ncauchy = {1 + i / 100}\n" for i in range(2000))
                 + "[design]")]


def _file_cases() -> list:
    out = []
    for i, (a, b) in enumerate(STUDY_EDITS):
        text = STUDY.replace(a, b, 1)
        out.append(_cli("study file", ["study", "run", "s.toml", "--out", "st", "--workers", "1"], "refuse",
                        (("s.toml", text),)))
    for prefix in ("\ufeff", "# a comment\n", "\n\n"):
        out.append(_cli("study file", ["study", "run", "s.toml", "--out", "st", "--workers", "1"], "accept",
                        (("s.toml", prefix + STUDY),)))
    for a, b in DESIGN_EDITS:
        out.append(_cli("design file", ["design", "--config", "d.toml", "--out", "dd"], "refuse",
                        (("d.toml", DESIGN.replace(a, b, 1)),)))
    out.append(_cli("design file", ["design", "--config", "d.toml", "--out", "dd"], "accept",
                    (("d.toml", "\ufeff" + DESIGN),)))
    for text in ("{", "[]", '{"specimen": 3}', '{"specimen": {"name": "x"}}', "", "\x00\x01",
                 '{"specimen": {"name": "x", "L": -1}}'):
        out.append(_cli("specimen file", ["solve", "--specimen-file", "sp.json", "--speed", "20"], "refuse",
                        (("sp.json", text),)))
    head = "psi0,U,quantity,value,std\n"
    for rows in ("45,-1,drag_N,0.1,0.01\n", "45,10,lift,0.1,0.01\n", "45,10,drag_N,x,0.01\n",
                 "100,10,drag_N,0.1,0.01\n", "45,10,drag_N,0.1,0\n", "", "45,10\n", "45,10,drag_N,0.1,0.01,9\n"):
        out.append(_cli("data file", ["calibrate", "--specimen", "R3", "--data", "m.csv", "--fit", "C_D",
                                      "--out", "cal"], "refuse", (("m.csv", head + rows),)))
    return out


def _folder_cases() -> list:
    out = []
    run = ["study", "run", "s.toml", "--out", "st", "--workers", "1"]
    for name, kind in (("st/parts", "file"), ("st/done.jsonl", "folder"), ("st/.lock", "folder"),
                       ("st/manifest.json", "folder"), ("st/failed", "file")):
        setup = (("s.toml", STUDY), (name + ("/" if kind == "folder" else ""), "x"))
        out.append(_cli("study folder", run, "refuse", setup))
    out.append(_cli("study folder", run, "refuse", (("s.toml", STUDY), ("st/manifest.json", '{"mine": 1}'))))
    out.append(_cli("study folder", run, "accept", (("s.toml", STUDY), ("st/notes.tmp.txt", "mine"))))
    out.append(_cli("study folder", run, "refuse", (("s.toml", STUDY), ("st", "a file"))))
    for o in ("st/done.jsonl", "st/manifest.json", "st/parts/task_0000.csv"):
        out.append(_cli("study folder", ["study", "collect", "st", "--table", o], "refuse",
                        (("st/parts/", ""), ("st/done.jsonl", ""), ("st/manifest.json", "{}"))))
    return out


TEMPLATES = [
    ("solve", f"rodnlp.solve({SC}, tol={{v}})"), ("sweep", f"rodnlp.sweep({SC}, cauchy=[1, {{v}}])"),
    ("sweep", "rodnlp.sweep(rodnlp.specimen('R3'), speed=[5, {v}], psi0=45)"),
    ("sweep", "rodnlp.sweep(rodnlp.specimen('R3'), speed=[5, 10], psi0={v})"),
    ("arclength", f"rodnlp.arclength({SC}, 'cauchy', 0.1, {{v}})"),
    ("arclength", f"rodnlp.arclength({SC}, 'cauchy', {{v}}, 10)"),
    ("continue", f"rodnlp.continue_in({SC}, 'lam', [0.3, {{v}}])"),
    ("design", f"rodnlp.design({SC}, {{{{'lam': (0.1, {{v}})}}}})"),
    ("critical", "rodnlp.critical_map([0.1], [{v}])"), ("branch", f"rodnlp.bifurcation_diagram({SC}, lo={{v}})"),
    ("branch", f"rodnlp.bifurcation_diagram({SC}, hi={{v}})"), ("dynamics", "rodnlp.Dynamics(j_y={v})"),
    ("disc", "rodnlp.Discretisation(grading={v})"), ("disc", "rodnlp.Discretisation(intervals={v})"),
    ("scene", "rodnlp.Segments([0.5], [0.2, {v}])"), ("scene", "rodnlp.Segments([{v}], [0.2, 0.3])"),
    ("options", "rodnlp.NewtonOptions(max_iter={v})"), ("options", "rodnlp.StabilityOptions(growth_tol={v})"),
    ("options", "rodnlp.ContinuationOptions(ramp_factor={v})"), ("specimen", "rodnlp.specimen('R3').scene(U={v})"),
    ("specimen", "rodnlp.specimen('R3').scene(U=10, psi0={v})"),
]


def _template_cases() -> list:
    """Every template with every bad real (all refused)."""
    skip = {("solve", "None"),                          # tol=None is a valid choice: no tolerance
            ("sweep", "None")}                          # psi0=None is the default (0)
    return [_api(g, "result = " + t.format(v=v), "refuse") for g, t in TEMPLATES for v in BAD_REALS
            if (g, v) not in skip]


def cases(seed: int = 2026) -> list[Case]:
    """Every case, in a seeded order (ids are stable: group and index)."""
    from .hostile import hostile_cases
    raw = (_scene_cases() + _solve_cases() + _sweep_cases() + _path_cases() + _eq_cases() + _design_cases()
           + _calibration_cases() + _template_cases() + _cli_cases() + _file_cases() + _folder_cases()
           + hostile_cases(_api, _cli))
    counts = itertools.count()
    out = [Case(id=f"{next(counts):04d}", **c) for c in raw]
    random.Random(seed).shuffle(out)
    return out
