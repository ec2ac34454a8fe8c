"""Parameter studies at scale: a TOML study file, one sweep per task, run on Dask.

Study file::

    [study]
    name = "r3_angles"

    [grid]                       # either specimens ...
    specimens = ["R1", "R3"]
    psi0 = [0, 30, 60, 85]
    # ... or dimensionless lists: lam = [...], eta = [...], weight = [...], root_stiffness = [...]

    [sweep]                      # C_Y (or, with specimens, speed U in m/s)
    cauchy = [0.1, 1000]
    points = 20
    spacing = "log"              # or "linear"

    [output]                     # optional: columns to keep (default all)
    columns = ["R", "x_tip", "y_tip", "z_tip", "root_torque"]

    [discretisation]             # optional
    degree = 5
    intervals = 24

Each task (one grid point) is one continuation sweep, run in one worker process; tasks
run in parallel on a Dask cluster (a local one by default).  Each finished task is written
atomically to ``parts/task_NNNN.csv`` (temporary file, then rename); a failed one to
``failed/task_NNNN.json`` with its error; ``manifest.json`` lists the tasks, which are done
and which failed (rewritten atomically after each).  Running again on the same folder skips the
finished tasks (resume); ``collect`` joins the parts.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .collocation import Discretisation
from .config import read_toml
from .errors import InputError, RodnlpError
from .scene import SPECIMENS, Scene, specimen

__all__ = ["Study", "load_study", "run_study", "collect", "run_task"]

_TABLES = {"study", "grid", "sweep", "output", "discretisation"}
_DIMLESS = ("lam", "eta", "weight", "root_stiffness")


@dataclass(frozen=True)
class Study:
    """A parsed study: its tasks (one sweep each) and settings."""

    name: str
    tasks: tuple
    """Tuples of (task_id, dict of scene fields or {'specimen', 'psi0'})."""
    kind: str
    """'cauchy' or 'speed'."""
    points: tuple
    columns: tuple | None
    disc: dict = field(default_factory=dict)
    source: str = ""


def _bad(path: str, key: str, msg: str) -> InputError:
    return InputError(f"{path}: `{key}`: {msg}", argument=key)


def _numbers(path, key, v, *, nonempty=True) -> list[float]:
    if not isinstance(v, list) or (nonempty and not v):
        raise _bad(path, key, f"expected a non-empty list of numbers, got {v!r}.")
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise _bad(path, key, f"expected numbers, got {v!r}.")
    if not all(math.isfinite(x) for x in v):
        raise _bad(path, key, "values must be finite.")
    return [float(x) for x in v]


def load_study(path: str) -> Study:
    """Read and check a study file; every task's scene is validated before anything runs."""
    text, cfg = read_toml(path, "study")
    unknown = set(cfg) - _TABLES
    if unknown:
        raise _bad(path, sorted(unknown)[0], f"unknown table; expected {sorted(_TABLES)}.")
    for t in ("grid", "sweep"):
        if not isinstance(cfg.get(t), dict):
            raise _bad(path, t, f"a [{t}] table is required.")
    name = cfg.get("study", {}).get("name", os.path.splitext(os.path.basename(path))[0])
    if not isinstance(name, str) or not re.fullmatch(r"[\w.-]+", name):
        raise _bad(path, "study.name", f"expected a simple name (letters, digits, _ . -), got {name!r}.")
    grid = dict(cfg["grid"])
    allowed = {"specimens", "psi0", *_DIMLESS}
    bad = set(grid) - allowed
    if bad:
        raise _bad(path, f"grid.{sorted(bad)[0]}", f"unknown key; expected {sorted(allowed)}.")
    psi = _numbers(path, "grid.psi0", grid.get("psi0", [0.0]))
    tasks = []
    sw = cfg["sweep"]
    bad = set(sw) - {"cauchy", "speed", "points", "spacing"}
    if bad:
        raise _bad(path, f"sweep.{sorted(bad)[0]}", "unknown key; expected cauchy or speed, points, spacing.")
    if ("cauchy" in sw) == ("speed" in sw):
        raise _bad(path, "sweep", "give exactly one of cauchy = [lo, hi] and speed = [lo, hi].")
    kind = "cauchy" if "cauchy" in sw else "speed"
    rng = _numbers(path, f"sweep.{kind}", sw[kind])
    if len(rng) != 2 or not (0 <= rng[0] < rng[1]):
        raise _bad(path, f"sweep.{kind}", f"expected [lo, hi] with 0 <= lo < hi, got {sw[kind]!r}.")
    n = sw.get("points", 20)
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise _bad(path, "sweep.points", f"expected a whole number >= 2, got {n!r}.")
    spacing = sw.get("spacing", "log" if kind == "cauchy" else "linear")
    if spacing not in ("log", "linear"):
        raise _bad(path, "sweep.spacing", f"expected 'log' or 'linear', got {spacing!r}.")
    if spacing == "log" and rng[0] <= 0:
        raise _bad(path, f"sweep.{kind}", "log spacing needs lo > 0.")
    pts = np.geomspace(*rng, n) if spacing == "log" else np.linspace(*rng, n)
    if "specimens" in grid:
        sp = grid["specimens"]
        if not isinstance(sp, list) or not sp or not all(isinstance(x, str) for x in sp):
            raise _bad(path, "grid.specimens", f"expected a non-empty list of names, got {sp!r}.")
        for x in sp:
            if x.strip().upper() not in SPECIMENS:
                raise _bad(path, "grid.specimens", f"unknown specimen {x!r}; built-in: "
                           f"{', '.join(sorted(SPECIMENS))}.")
        if set(grid) & set(_DIMLESS):
            raise _bad(path, "grid", "give either specimens or lam/eta/weight lists, not both.")
        for name_, p in itertools.product(sp, psi):
            specimen(name_).scene(cauchy=1.0, psi0=p) if _valid_psi(path, p) else None
            tasks.append({"specimen": name_.strip().upper(), "psi0": p})
    else:
        if kind == "speed":
            raise _bad(path, "sweep.speed", "a speed sweep needs grid.specimens.")
        lists = {k: _numbers(path, f"grid.{k}", grid[k]) for k in _DIMLESS if k in grid}
        keys = list(lists) + ["psi0"]
        for combo in itertools.product(*(lists[k] for k in lists), psi):
            fields = dict(zip(keys, combo))
            try:
                Scene(cauchy=1.0, **fields)
            except InputError as e:
                raise _bad(path, f"grid.{e.argument or 'grid'}", str(e)) from None
            tasks.append(fields)
    if kind == "speed" and "specimens" not in grid:
        raise _bad(path, "sweep.speed", "a speed sweep needs grid.specimens.")
    cols = cfg.get("output", {}).get("columns")
    if cols is not None and not (isinstance(cols, list) and all(isinstance(c, str) for c in cols)):
        raise _bad(path, "output.columns", "expected a list of column names.")
    disc = cfg.get("discretisation", {})
    try:
        Discretisation(**disc)
    except TypeError as e:
        raise _bad(path, "discretisation", str(e)) from None
    except InputError as e:
        raise _bad(path, "discretisation", str(e)) from None
    ids = tuple((f"{i:04d}", t) for i, t in enumerate(tasks))
    return Study(name, ids, kind, tuple(float(x) for x in pts), tuple(cols) if cols else None,
                 dict(disc), text)


def _valid_psi(path, p) -> bool:
    try:
        Scene(psi0=p)
    except InputError as e:
        raise _bad(path, "grid.psi0", str(e)) from None
    return True


# ---------------------------------------------------------------------------
# One task (runs in a worker process)
# ---------------------------------------------------------------------------
def run_task(task_id: str, fields: dict, kind: str, points: tuple, columns, disc: dict,
             outdir: str) -> dict:
    """Run one sweep and write its part atomically; return a small status record.

    Never raises for a solver failure: the error is written to ``failed/`` and returned.
    """
    from .solvers import sweep
    t0 = time.process_time()
    part = os.path.join(outdir, "parts", f"task_{task_id}.csv")
    failed = os.path.join(outdir, "failed", f"task_{task_id}.json")
    try:
        d = Discretisation(**disc)
        if "specimen" in fields:
            sp = specimen(fields["specimen"])
            df = sweep(sp, **{kind: list(points)}, psi0=fields["psi0"], disc=d, progress=False)
        else:
            df = sweep(Scene(**fields), cauchy=list(points), disc=d, progress=False)
        df.insert(0, "task", task_id)
        df.insert(1, "point", np.arange(len(df)))
        if columns:
            keep = ["task", "point", "cauchy"] + [c for c in ("specimen", "U", "lam", "eta", "weight",
                                                              "psi0", "root_stiffness") if c in df]
            df = df[keep + [c for c in columns if c in df and c not in keep]]
        df["task_cpu_s"] = time.process_time() - t0
        tmp = part + f".tmp{os.getpid()}"
        df.to_csv(tmp, index=False)
        os.replace(tmp, part)          # atomic: a part is either whole or absent
        if os.path.exists(failed):
            os.remove(failed)
        return {"task": task_id, "ok": True, "rows": len(df), "cpu_s": time.process_time() - t0}
    except RodnlpError as e:
        rec = {"task": task_id, "ok": False, "fields": fields, "error": type(e).__name__,
               "message": str(e), "cpu_s": time.process_time() - t0}
        tmp = failed + f".tmp{os.getpid()}"
        with open(tmp, "w") as fh:
            json.dump(rec, fh, indent=1)
        os.replace(tmp, failed)
        return rec


# ---------------------------------------------------------------------------
# The driver
# ---------------------------------------------------------------------------
def _pending(study: Study, outdir: str) -> list:
    done = {f[5:9] for f in os.listdir(os.path.join(outdir, "parts")) if re.fullmatch(r"task_\d{4}\.csv", f)}
    return [(tid, t) for tid, t in study.tasks if tid not in done]


def run_study(study: Study, outdir: str, *, scheduler: str | None = None, workers: int | None = None,
              progress: bool | None = None, client=None) -> dict:
    """Run every unfinished task of ``study`` on Dask, writing results under ``outdir``.

    ``scheduler``: address of an existing Dask scheduler (tcp://host:8786); default a
    LocalCluster of ``workers`` processes (default: the number of CPUs, at most the
    number of tasks), one thread each.  ``client``: an existing dask.distributed Client.
    Returns a summary dict (counts, failures with reasons, wall time).
    """
    from dask.distributed import Client, LocalCluster, as_completed
    os.makedirs(os.path.join(outdir, "parts"), exist_ok=True)
    os.makedirs(os.path.join(outdir, "failed"), exist_ok=True)
    manifest = os.path.join(outdir, "manifest.json")
    if os.path.exists(manifest):
        with open(manifest) as fh:
            old = json.load(fh)
        if old.get("source") != study.source:
            raise InputError(f"{outdir} holds results of a different study file; use another --out.")
    todo = _pending(study, outdir)
    state = {"name": study.name, "tasks": dict(study.tasks), "kind": study.kind,
             "points": study.points, "source": study.source,
             "done": sorted(set(dict(study.tasks)) - {t for t, _ in todo}), "failed": {}}

    def write_manifest() -> None:        # atomically, after every finished task
        with open(manifest + ".tmp", "w") as fh:
            json.dump(state, fh, indent=1)
        os.replace(manifest + ".tmp", manifest)

    write_manifest()
    t0 = time.perf_counter()
    summary = {"tasks": len(study.tasks), "skipped": len(study.tasks) - len(todo), "done": 0,
               "failed": 0, "failures": []}
    if not todo:
        summary["wall_s"] = 0.0
        return summary
    own = None
    if client is None:
        if scheduler:
            client = own = Client(scheduler)
        else:
            n = max(1, min(workers or os.cpu_count() or 1, len(todo)))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=40)
            client = own = Client(cluster)
    show = sys.stderr.isatty() if progress is None else progress
    futures = [client.submit(run_task, tid, t, study.kind, study.points, study.columns, study.disc,
                             os.path.abspath(outdir), key=f"{study.name}-{tid}", pure=False)
               for tid, t in todo]
    try:
        for k, fut in enumerate(as_completed(futures), 1):
            rec = fut.result()
            if rec["ok"]:
                summary["done"] += 1
                state["done"] = sorted(set(state["done"]) | {rec["task"]})
                state["failed"].pop(rec["task"], None)
            else:
                summary["failed"] += 1
                summary["failures"].append((rec["task"], rec["message"][:200]))
                state["failed"][rec["task"]] = rec["message"][:500]
            write_manifest()
            if show:
                el = time.perf_counter() - t0
                eta = el / k * (len(futures) - k)
                print(f"\r  {k}/{len(futures)} tasks ({summary['failed']} failed), "
                      f"{el:.0f} s, ETA {eta:.0f} s", end="", file=sys.stderr, flush=True)
        if show:
            print(file=sys.stderr)
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        raise
    finally:
        if own is not None:
            cluster_ = getattr(own, "cluster", None)
            own.close()
            if cluster_ is not None and scheduler is None:
                cluster_.close()
    summary["wall_s"] = time.perf_counter() - t0
    return summary


def collect(outdir: str) -> pd.DataFrame:
    """All finished parts of a study folder as one table, ordered by task and point."""
    pdir = os.path.join(outdir, "parts")
    if not os.path.isdir(pdir):
        raise InputError(f"{outdir!r} is not a study result folder (no parts/ inside).")
    files = sorted(f for f in os.listdir(pdir) if re.fullmatch(r"task_\d{4}\.csv", f))
    if not files:
        return pd.DataFrame()
    df = pd.concat([pd.read_csv(os.path.join(pdir, f), dtype={"task": str}) for f in files],
                   ignore_index=True)
    return df.sort_values(["task", "point"]).reset_index(drop=True)
