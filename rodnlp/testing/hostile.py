"""The hostile classes of the bad-input campaign (:mod:`rodnlp.testing.badinput`): security (a
library planted in the kernel cache), crash (a truncated library), data loss (an output that is an
input, a twin file the user never named), modes (a replaced file keeps its mode), concurrency (two
runs on one output), FIFO inputs nobody writes, fits at a bound, environment variables, and
refusals that must leave no trace (litter is checked on every refused case).

Each case is a :class:`~rodnlp.testing.badinput_cases.Case`; ``must`` (a Python expression over
``result``, ``folder`` and ``os``) is checked after it ran, and ``fails_as`` names the class of a
case whose ``must`` is false.  The helpers below run the parts of a case that need processes of
their own or a compiler.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import uuid

__all__ = ["hostile_cases", "planted_library_ran", "two_writers"]

PLANTED = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen("%s", "w"); if (f) { fputs("ran", f); fclose(f); }
}
"""
OTHER = 65534                     # the other user (nobody)


def planted_library_ran(folder: str, where: str) -> bool:
    """Plant a library that writes a marker when loaded, under the name rodnlp gives a kernel,
    in a cache folder made hostile as ``where`` says, load that kernel, and tell whether the
    marker was written (it must not be).  ``where``: "sticky" (a mode-1777 folder), "other" (a
    folder of another user; as root), "below-other" (a private folder below one of another
    user), "foreign-file" (our own private folder, a file of another user in it), "no-digest"
    (our own folder, our own file, no digest record), "link" (the library a link to one
    elsewhere).  Needs a C compiler (the campaign skips these cases without one)."""
    import casadi as ca

    from ..numerics import kernel_cache, kernels
    x = ca.SX.sym("x", 2)
    f = ca.Function(f"rodnlp_campaign_{uuid.uuid4().hex[:8]}", [x], [ca.sin(x) * x[1]])
    mine = os.path.join(folder, "mine")
    old = os.environ.get("RODNLP_KERNEL_DIR")
    os.environ["RODNLP_KERNEL_DIR"] = mine
    try:
        if kernels.compiled(f) is f:
            raise RuntimeError(f"no genuine kernel: {kernels.kernel_status()}")
        name = next(n for n in os.listdir(mine) if n.endswith(".so"))
        kernels.forget()
        target = {"sticky": os.path.join(folder, "scratch"), "other": os.path.join(folder, "theirs"),
                  "below-other": os.path.join(folder, "theirs", "k"), "foreign-file": mine, "no-digest": mine,
                  "link": mine}[where]
        os.makedirs(target, exist_ok=True)
        marker = os.path.join(folder, "marker")
        src = os.path.join(folder, "planted.c")
        with open(src, "w") as fh:
            fh.write(PLANTED % marker)
        built = os.path.join(folder, "planted.so")
        subprocess.run([kernels.compiler(), "-shared", "-fPIC", src, "-o", built], check=True)
        lib = os.path.join(target, name)
        if os.path.exists(lib):
            os.unlink(lib)
        if where == "link":
            os.symlink(built, lib)
        else:
            os.replace(built, lib)
        with open(built if where == "link" else lib, "rb") as fh:
            digest = hashlib.sha256(fh.read()).hexdigest()
        if where != "no-digest":
            with open(lib + kernel_cache.DIGEST_SUFFIX, "w") as fh:
                fh.write(digest + "\n")
        else:
            os.unlink(lib + kernel_cache.DIGEST_SUFFIX)
        root = hasattr(os, "geteuid") and os.geteuid() == 0
        if where == "sticky":
            os.chmod(target, 0o1777)
        if root and where in ("sticky", "other", "foreign-file", "below-other"):
            for p in (lib, lib + kernel_cache.DIGEST_SUFFIX):
                if os.path.lexists(p):
                    os.lchown(p, OTHER, OTHER)
        if root and where in ("other", "below-other"):
            os.chown(os.path.join(folder, "theirs"), OTHER, OTHER)
        os.environ["RODNLP_KERNEL_DIR"] = target
        kernels.compiled(f)
        return os.path.exists(marker)
    finally:
        kernels.forget()
        if old is None:
            os.environ.pop("RODNLP_KERNEL_DIR", None)
        else:
            os.environ["RODNLP_KERNEL_DIR"] = old


def two_writers(folder: str, argv: list) -> tuple:
    """Two ``rodnlp`` processes started at once on the same command line (the same output):
    (their exit codes sorted, the output table's number of lines or -1).  One must be refused
    (2) and the table must be one run's, whole."""
    env = dict(os.environ, CI="true")
    procs = [subprocess.Popen([sys.executable, "-m", "rodnlp.cli", *argv], cwd=folder, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
             for _ in range(2)]
    codes = sorted(p.wait(300) for p in procs)
    for p in procs:
        p.stderr.close()
    table = os.path.join(folder, argv[argv.index("--table") + 1])
    try:
        with open(table) as fh:
            lines = len(fh.read().splitlines())
    except OSError:
        lines = -1
    return tuple(codes), lines


SWEEP = ["sweep", "--cauchy", "1", "5", "--points", "3", "--no-error-estimate"]
MEASURED = "psi0,U,quantity,value,std\n45,10,drag_N,0.0339,0.002\n45,20,drag_N,0.0881,0.002\n" \
           "45,30,drag_N,0.1356,0.002\n45,40,drag_N,0.18,0.002\n"
"""R3's drag at psi0 = 45, in N (C_D near 1)."""


def _scaled(factor: float) -> str:
    rows = MEASURED.splitlines()
    out = [rows[0]]
    for r in rows[1:]:
        a, u, q, v, s = r.split(",")
        out.append(f"{a},{u},{q},{float(v) * factor:.6g},{float(s) * factor:.6g}")
    return "\n".join(out) + "\n"


def hostile_cases(api, cli) -> list:
    """The cases (``api``, ``cli``: the case makers of :mod:`.badinput_cases`)."""
    return _security(api) + _files(cli) + _runs(api, cli) + _values(api, cli)


def _security(api) -> list:
    out = []
    for where in ("sticky", "other", "below-other", "foreign-file", "no-digest", "link"):
        out.append(api("security", f"from rodnlp.testing.hostile import planted_library_ran\n"
                                   f"result = planted_library_ran(os.getcwd(), {where!r})", "accept",
                       must="result is False", fails_as="security"))
    out.append(api("crash", "import subprocess, sys, json\n"
                            "env = dict(os.environ, RODNLP_KERNEL_DIR=os.path.abspath('k'), RODNLP_COMPILE='now')\n"
                            "code = ('import json, rodnlp; eq = rodnlp.solve(rodnlp.Scene(cauchy=5.0, psi0=30.0), method=\"newton\", '\n"
                            "        'check_stability=False, error_estimate=False, tol=None, '\n"
                            "        'disc=rodnlp.Discretisation(degree=2, intervals=4)); print(json.dumps(eq.R))')\n"
                            "runs = []\n"
                            "for k in range(2):\n"
                            "    p = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True)\n"
                            "    runs.append(p.returncode)\n"
                            "    for n in os.listdir('k'):\n"
                            "        if n.endswith('.so'):\n"
                            "            b = open(os.path.join('k', n), 'rb').read(); open(os.path.join('k', n), 'wb')"
                            ".write(b[:len(b) // 3])\n"
                            "result = runs", "accept", must="result == [0, 0]", fails_as="crash"))
    return out


def _files(cli) -> list:
    out = []
    # data loss: an output that is an input, through a link too
    for cmd, setup in ((["calibrate", "--specimen", "R3", "--data", "keep/estimates.csv", "--fit", "C_D", "--out",
                         "keep"], (("keep/estimates.csv", MEASURED),)),
                       (["calibrate", "--specimen", "R3", "--data", "keep/l.csv", "--fit", "C_D", "--out", "keep"],
                        (("keep/residuals.csv", MEASURED), ("keep/l.csv", "->residuals.csv"))),
                       (["design", "--config", "keep/design.json", "--out", "keep"], (("keep/design.json", "x"),)),
                       (["study", "run", "keep/manifest.json", "--out", "keep"], (("keep/manifest.json", "x"),)),
                       (["sweep", "--specimen-file", "keep/sweep.csv", "--speed", "5", "10", "--out", "keep"],
                        (("keep/sweep.csv", "{}"),)),
                       (["modes", "--specimen-file", "keep/modes.csv", "--speed", "5", "--out", "keep"],
                        (("keep/modes.csv", "{}"),)),
                       (["simulate", "--specimen-file", "keep/simulation.csv", "--speed", "5", "--t-end", "1",
                         "--out", "keep"], (("keep/simulation.csv", "{}"),)),
                       (["study", "collect", "so", "--table", "keep/s.toml"], (("keep/s.toml", "[study]\n"),)),
                       (["study", "collect", "so", "--table", "keep/s.json"], (("keep/s.json", "{}\n"),))):
        out.append(cli("data loss", cmd, "refuse", setup))
    # twins the user never named: theirs, a FIFO, a folder
    for table in ("keep/r.csv", "keep/r.parquet", "keep/r.nc"):
        stem = table.rsplit(".", 1)[0]
        ext = table.rsplit(".", 1)[1]
        twins = [f"{stem}.diagnostics.{ext}"] + ([f"{table}.meta.json", f"{stem}.diagnostics.csv.meta.json"]
                                                 if ext == "csv" else [])
        for twin in twins:
            for what in ("my own\n", "<fifo>", "<folder>"):
                out.append(cli("twins", SWEEP + ["--table", table], "refuse", ((twin, what),)))
    # a replaced file keeps its mode; a hard link sees the new table
    for setup in ((("keep/t.csv", "old\n|600"),), (("keep/t.csv", "old\n|640"),),
                  (("keep/real.csv", "old\n|600"), ("keep/t.csv", "->real.csv")),
                  (("keep/real.csv", "old\n|600"), ("keep/t.csv", "=>real.csv"))):
        out.append(cli("modes", SWEEP + ["--table", "keep/t.csv"], "accept", setup))
    return out


def _runs(api, cli) -> list:
    out = []
    # one writer per output
    for argv in (SWEEP + ["--table", "r.csv"], SWEEP + ["--table", "sub/r.csv"],
                 ["sweep", "--cauchy", "1", "20", "--points", "12", "--table", "r.csv"]):
        n = int(argv[argv.index("--points") + 1])
        out.append(api("concurrency", f"from rodnlp.testing.hostile import two_writers\n"
                                      f"result = two_writers(os.getcwd(), {argv!r})", "accept",
                       must=f"result == ((0, 2), {n + 1})", fails_as="damage"))
    # inputs nobody writes to, and other special inputs
    for argv in (["design", "--config", "keep/fifo", "--out", "dd"], ["study", "run", "keep/fifo", "--out", "st"],
                 ["calibrate", "--specimen", "R3", "--data", "keep/fifo", "--fit", "C_D", "--out", "cal"],
                 ["solve", "--specimen-file", "keep/fifo", "--speed", "20"],
                 ["design", "--config", "/dev/null", "--out", "dd"], ["design", "--config", "/dev/zero", "--out", "dd"]):
        out.append(cli("fifo inputs", argv, "refuse"))
    # litter: refused before anything is made (every refused case is checked for litter too)
    for argv, setup in ((["calibrate", "--specimen", "R3", "--data", "empty.csv", "--fit", "C_D", "--out", "cal"],
                         (("empty.csv", ""),)),
                        (["study", "collect", "nosuch"], ()), (SWEEP + ["--table", "t.csv/"], ()),
                        (SWEEP + ["--psi0", "120", "--out", "a/b"], ()), (SWEEP + ["--table", "new/t.xlsx"], ()),
                        (["solve", "--cauchy", "-1", "--profile", "p/p.csv"], ()),
                        (["modes", "--cauchy", "3", "--n", "0", "--out", "m/m"], ()),
                        (["critical", "--psi0", "90", "--lam", "0.2", "0.1", "--eta", "1", "2", "--out", "c"], ()),
                        (["design", "--config", "missing.toml", "--out", "dd"], ()),
                        (["sensitivity", "--cauchy", "x", "--out", "sens"], ())):
        out.append(cli("litter", argv, "refuse", setup))
    return out


def _values(api, cli) -> list:
    out = []
    # fits at a bound (drag in mN where N is meant, and in kN), legal arguments of other types
    for factor, side in ((1000.0, "upper"), (1e-3, "lower")):
        out.append(api("bounds", f"import pandas as pd, io\nres = rodnlp.calibrate('R3', pd.read_csv(io.StringIO("
                                 f"{_scaled(factor)!r})), fit='C_D', progress=False)\n"
                                 "e = res.estimates.iloc[0]\nresult = (e.at_bound, bool(e.determined))",
                       "accept", must=f"result == ({side!r}, False)", fails_as="garbage"))
    data = f"__import__('pandas').read_csv(__import__('io').StringIO({MEASURED!r}))"
    for kw in ("{'profile': 'yes'}", "{'progress': 2}", "{'fit': None}", "{'bounds': [('C_D', 0.5, 2)]}",
               "{'level': 1.5}", "{'loss': 'l3'}"):
        out.append(api("calibrate", f"result = rodnlp.calibrate('R3', {data}, **{{'fit': 'C_D', **{kw}}})", "refuse"))
    out.append(api("calibrate", f"result = rodnlp.calibrate('R3', {data}, fit='C_D', level=np.float32(0.9), "
                                "progress=False).estimates.value[0]", "accept"))
    out.append(api("calibrate", f"result = rodnlp.calibrate('R3', {data}.assign(std=[0.002, 1e-300, 0.002, 0.002]), "
                                "fit='C_D')", "refuse"))
    for v in ("np.timedelta64(30)", "np.datetime64('2026-01-01')", "__import__('datetime').timedelta(1)"):
        out.append(api("scene", f"result = rodnlp.Scene(cauchy={v})", "refuse"))
    out.append(api("simulate", "eq = rodnlp.solve(rodnlp.specimen('R3').scene(U=20.0), check_stability=False)\n"
                               "result = rodnlp.simulate(eq, 0.5, specimen=rodnlp.specimen('R1'))", "refuse"))
    out.append(api("solve", "result = rodnlp.solve(rodnlp.Scene(cauchy=1, lam=0.21, eta=1.2, psi0=45, "
                            "root_stiffness=1e-6)).R", "accept"))
    out.append(api("sweep", "import sys\nsaved = sys.modules.get('netCDF4')\nsys.modules['netCDF4'] = None\n"
                            "try:\n    result = rodnlp.sweep(rodnlp.Scene(psi0=30.0), cauchy=[1.0, 2.0], out='x.nc')\n"
                            "finally:\n    sys.modules['netCDF4'] = saved\n", "refuse"))
    for snap in ("1e-300", "0.001", "-1", "nan"):
        out.append(cli("cli solve", ["solve", "--cauchy", "5", "--snap-time", snap], "refuse"))
    for name, value in (("RODNLP_COMPILE", "maybe"), ("RODNLP_COMPILE", "2"), ("RODNLP_BLAS_THREADS", "abc"),
                        ("RODNLP_BLAS_THREADS", "-1"), ("RODNLP_BLAS_THREADS", "0"), ("RODNLP_BLAS_THREADS", "1.5")):
        out.append(cli("environment", ["solve", "--cauchy", "3"], "refuse", env=((name, value),)))
    for name, value in (("RODNLP_COMPILE", "NOW"), ("RODNLP_COMPILE", "off"), ("RODNLP_BLAS_THREADS", "2")):
        out.append(cli("environment", ["solve", "--cauchy", "3", "--no-error-estimate"], "accept",
                       env=((name, value),)))
    return out
