"""Study files: the TOML description of a parameter study (one sweep per grid point).

Study file::

    [study]
    name = "r3_angles"

    [grid]                       # either specimens ...
    specimens = ["R1", "R3"]
    psi0 = [0, 30, 60, 85]
    # ... or dimensionless lists: lam = [...], eta = [...], weight = [...], root_stiffness = [...]
    # graded rods: breaks = [0.5] and lam = [[0.2, 1.0], [0.3, 0.6]] (a profile per task)

    [sweep]                      # C_Y (or, with specimens, speed U in m/s)
    cauchy = [0.1, 1000]
    points = 20
    spacing = "log"              # or "linear"
    snap_time = 10               # optional: T simulated past a fold (0: a fold fails the task)

    [output]                     # optional: columns to keep (default all)
    columns = ["R", "x_tip", "y_tip", "z_tip", "root_torque"]

    [discretisation]             # optional
    degree = 5
    intervals = 24

Every task's scene is validated when the file is read, before anything runs; errors name
the file, the line and the key.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..limits import MAX_POINTS, MAX_TASKS
from ..model.scene import SPECIMENS, Scene, graded_fields, specimen
from ..numerics.collocation import Discretisation
from .toml_file import read_toml, toml_error

__all__ = ["Study", "load_study", "task_scene", "KNOWN_COLUMNS"]

_TABLES = {"study", "grid", "sweep", "output", "discretisation"}
_DIMLESS = ("lam", "eta", "weight", "root_stiffness")
KNOWN_COLUMNS = (
    "cauchy", "lam", "eta", "weight", "psi0", "root_stiffness", "R", "x_tip", "y_tip", "z_tip",
    "root_torque", "root_twist", "alpha_s", "err_R", "err_x_tip", "err_y_tip", "err_z_tip",
    "err_root_torque", "err_root_twist", "err_alpha_s", "model", "degree", "intervals", "method",
    "iterations", "residual", "orthonormality", "cpu_s", "stable", "n_unstable", "growth",
    "stability_checked", "dynamics", "branch", "specimen", "U",
    "drag_N", "torque_Nm", "x_tip_mm", "y_tip_mm", "z_tip_mm")
"""The columns a study can keep (``[output] columns``): those of a sweep's rows."""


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
    snap_time: float | None = None
    """[sweep] snap_time: how long the rod is simulated past a fold (None: the default)."""


# ---------------------------------------------------------------------------
# Reading a study file
# ---------------------------------------------------------------------------
def _bad(path: str, text: str, key: str, msg: str) -> InputError:
    table, _, k = key.partition(".")
    return toml_error(path, text, table, k or None, msg) if k else toml_error(path, text, None, table, msg)


def _numbers(path, text, key, v, *, nonempty=True) -> list[float]:
    if not isinstance(v, list) or (nonempty and not v):
        raise _bad(path, text, key, f"expected a non-empty list of numbers, got {v!r}.")
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise _bad(path, text, key, f"expected numbers, got {v!r}.")
    if not all(math.isfinite(x) for x in v):
        raise _bad(path, text, key, "values must be finite.")
    if len(set(v)) != len(v):
        dup = sorted({x for x in v if v.count(x) > 1})
        raise _bad(path, text, key, f"repeated value(s) {dup}: each would make identical tasks.")
    return [float(x) for x in v]


def _profiles(path, text, key, v, breaks) -> list:
    """A grid list of lam or eta: numbers (uniform rods) and, with grid.breaks, lists of one
    value per segment (graded rods)."""
    if not isinstance(v, list) or not v:
        raise _bad(path, text, key, f"expected a non-empty list, got {v!r}.")
    out = []
    for x in v:
        if isinstance(x, list):
            if breaks is None:
                raise _bad(path, text, key, "a profile (a list per segment) needs grid.breaks.")
            if len(x) != len(breaks) + 1:
                raise _bad(path, text, key, f"profile {x!r} has {len(x)} value(s); grid.breaks makes "
                           f"{len(breaks) + 1} segments.")
            if not all(isinstance(y, (int, float)) and not isinstance(y, bool) and math.isfinite(y)
                       for y in x):
                raise _bad(path, text, key, f"profile {x!r}: expected finite numbers.")
            out.append([float(y) for y in x])
        else:
            out.append(_numbers(path, text, key, [x])[0])
    if len({json.dumps(x) for x in out}) != len(out):
        raise _bad(path, text, key, "repeated values: each would make identical tasks.")
    return out


def task_scene(fields: dict, cauchy: float | None = None) -> Scene:
    """The scene of a task's fields (a graded rod's profiles and breaks as Segments)."""
    f = dict(fields)
    breaks = f.pop("breaks", None)
    if not any(isinstance(f.get(k), list) for k in ("lam", "eta")):
        breaks = None                        # a uniform task of a graded grid
    f = graded_fields(f, breaks)
    if cauchy is not None:
        f["cauchy"] = cauchy
    return Scene(**f)


def _table(path, text, cfg, name: str, required: bool = False) -> dict:
    t = cfg.get(name, {} if not required else None)
    if not isinstance(t, dict):
        raise _bad(path, text, name, f"a [{name}] table is required." if t is None else
                   f"must be a table ([{name}] followed by keys), got {t!r}.")
    return t


def _sweep_points(path, text, sw) -> tuple[str, list, np.ndarray]:
    """(kind, [lo, hi], points) of the [sweep] table."""
    bad = set(sw) - {"cauchy", "speed", "points", "spacing", "snap_time"}
    if bad:
        raise _bad(path, text, f"sweep.{sorted(bad)[0]}",
                   "unknown key; expected cauchy or speed, points, spacing, snap_time.")
    if ("cauchy" in sw) == ("speed" in sw):
        raise _bad(path, text, "sweep", "give exactly one of cauchy = [lo, hi] and speed = [lo, hi].")
    kind = "cauchy" if "cauchy" in sw else "speed"
    rng = _numbers(path, text, f"sweep.{kind}", sw[kind])
    if len(rng) != 2 or not (0 <= rng[0] < rng[1]):
        raise _bad(path, text, f"sweep.{kind}", f"expected [lo, hi] with 0 <= lo < hi, got {sw[kind]!r}.")
    n = sw.get("points", 20)
    if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_POINTS:
        raise _bad(path, text, "sweep.points", f"expected a whole number in [2, {MAX_POINTS}], got {n!r}.")
    spacing = sw.get("spacing", "log" if kind == "cauchy" else "linear")
    if spacing not in ("log", "linear"):
        raise _bad(path, text, "sweep.spacing", f"expected 'log' or 'linear', got {spacing!r}.")
    if spacing == "log" and rng[0] <= 0:
        raise _bad(path, text, f"sweep.{kind}", "log spacing needs lo > 0.")
    return kind, rng, np.geomspace(*rng, n) if spacing == "log" else np.linspace(*rng, n)


def _specimen_tasks(path, text, grid, psi, kind, rng) -> list:
    """The tasks of a grid of specimens and angles."""
    sp = grid["specimens"]
    if not isinstance(sp, list) or not sp or not all(isinstance(x, str) for x in sp):
        raise _bad(path, text, "grid.specimens", f"expected a non-empty list of names, got {sp!r}.")
    for x in sp:
        if x.strip().upper() not in SPECIMENS:
            raise _bad(path, text, "grid.specimens", f"unknown specimen {x!r}; built-in: "
                       f"{', '.join(sorted(SPECIMENS))}.")
    if len({x.strip().upper() for x in sp}) != len(sp):
        raise _bad(path, text, "grid.specimens", f"repeated specimen in {sp!r}.")
    if set(grid) & {*_DIMLESS, "breaks"}:
        raise _bad(path, text, "grid", "give either specimens or lam/eta/weight lists, not both.")
    tasks = []
    for name_, p in itertools.product(sp, psi):
        try:
            spc = specimen(name_)
            spc.scene(cauchy=1.0, psi0=p)
            top = spc.cauchy(rng[1]) if kind == "speed" else rng[1]
            Scene(cauchy=top)
        except InputError as e:
            key = "grid.psi0" if e.argument == "psi0" else f"sweep.{kind}"
            raise _bad(path, text, key, str(e)) from None
        tasks.append({"specimen": name_.strip().upper(), "psi0": p})
    return tasks


def _scene_tasks(path, text, grid, psi, kind, rng) -> list:
    """The tasks of a grid of dimensionless lists (and graded profiles) and angles."""
    if kind == "speed":
        raise _bad(path, text, "sweep.speed", "a speed sweep needs grid.specimens.")
    breaks = None
    if "breaks" in grid:
        breaks = _numbers(path, text, "grid.breaks", grid["breaks"])
    lists = {k: (_profiles(path, text, f"grid.{k}", grid[k], breaks) if k in ("lam", "eta")
                 else _numbers(path, text, f"grid.{k}", grid[k])) for k in _DIMLESS if k in grid}
    if breaks is not None and not any(isinstance(v, list) for k in ("lam", "eta") for v in lists.get(k, [])):
        raise _bad(path, text, "grid.breaks", "breaks need lam or eta profiles: lists of "
                   f"{len(breaks) + 1} values each (one per segment).")
    keys = list(lists) + ["psi0"]
    try:
        Scene(cauchy=rng[1])
    except InputError as e:
        raise _bad(path, text, f"sweep.{kind}", str(e)) from None
    count = math.prod(len(v) for v in lists.values()) * len(psi)
    if count > MAX_TASKS:
        raise _bad(path, text, "grid", f"{count} tasks; a study has at most {MAX_TASKS}.")
    tasks = []
    for combo in itertools.product(*(lists[k] for k in lists), psi):
        fields = dict(zip(keys, combo))
        if breaks is not None:
            fields["breaks"] = breaks
        try:
            task_scene(fields, cauchy=1.0)
        except InputError as e:
            raise _bad(path, text, f"grid.{e.argument or 'grid'}", str(e)) from None
        tasks.append(fields)
    return tasks


def _columns(path, text, outt):
    cols = outt.get("columns")
    bad = set(outt) - {"columns"}
    if bad:
        raise _bad(path, text, f"output.{sorted(bad)[0]}", "unknown key; expected columns.")
    if cols is not None:
        if not (isinstance(cols, list) and cols and all(isinstance(c, str) for c in cols)):
            raise _bad(path, text, "output.columns", "expected a non-empty list of column names.")
        unknown_cols = [c for c in cols if c not in KNOWN_COLUMNS]
        if unknown_cols:
            raise _bad(path, text, "output.columns", f"unknown column(s) {unknown_cols}; known: "
                       f"{', '.join(KNOWN_COLUMNS)}.")
    return tuple(cols) if cols else None


def _discretisation(path, text, cfg) -> dict:
    disc = _table(path, text, cfg, "discretisation")
    try:
        Discretisation(**disc)
    except TypeError as e:
        raise _bad(path, text, "discretisation", str(e)) from None
    except InputError as e:
        raise _bad(path, text, f"discretisation.{e.argument}" if e.argument else "discretisation",
                   str(e)) from None
    return dict(disc)


def load_study(path: str) -> Study:
    """Read and check a study file; every task's scene is validated before anything runs.

    Errors name the file, the line and the key.  Limits: at most ``MAX_TASKS`` tasks and
    ``MAX_POINTS`` points per sweep (:mod:`rodnlp.limits`); repeated grid values and unknown
    output columns are refused.
    """
    text, cfg = read_toml(path, "study")
    unknown = set(cfg) - _TABLES
    if unknown:
        raise _bad(path, text, sorted(unknown)[0], f"unknown table; expected {sorted(_TABLES)}.")
    grid, sw = _table(path, text, cfg, "grid", True), _table(path, text, cfg, "sweep", True)
    st, outt = _table(path, text, cfg, "study"), _table(path, text, cfg, "output")
    name = st.get("name", os.path.splitext(os.path.basename(path))[0])
    if not isinstance(name, str) or not re.fullmatch(r"[\w.-]+", name):
        raise _bad(path, text, "study.name", f"expected a simple name (letters, digits, _ . -), got {name!r}.")
    allowed = {"specimens", "psi0", "breaks", *_DIMLESS}
    bad = set(grid) - allowed
    if bad:
        raise _bad(path, text, f"grid.{sorted(bad)[0]}", f"unknown key; expected {sorted(allowed)}.")
    psi = _numbers(path, text, "grid.psi0", grid.get("psi0", [0.0]))
    kind, rng, pts = _sweep_points(path, text, sw)
    tasks = (_specimen_tasks if "specimens" in grid else _scene_tasks)(path, text, grid, psi, kind, rng)
    if len(tasks) > MAX_TASKS:
        raise _bad(path, text, "grid", f"{len(tasks)} tasks; a study has at most {MAX_TASKS}.")
    cols = _columns(path, text, outt)
    disc = _discretisation(path, text, cfg)
    width = max(4, len(str(len(tasks) - 1)))
    ids = tuple((f"{i:0{width}d}", t) for i, t in enumerate(tasks))
    snap = sw.get("snap_time")
    if snap is not None and (isinstance(snap, bool) or not isinstance(snap, (int, float)) or not 0 <= snap <= 1e4):
        raise _bad(path, text, "sweep.snap_time", f"expected a number of time units in [0, 1e4] (0: refuse at a "
                   f"fold without simulating), got {snap!r}.")
    return Study(name, ids, kind, tuple(float(x) for x in pts), cols, disc, text,
                 None if snap is None else float(snap))


