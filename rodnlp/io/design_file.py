"""Design problems from TOML files (``rodnlp design --config design.toml``).

Example::

    [scene]                 # the base scene (or a [specimen] table: name, U, psi0)
    cauchy = 100.0
    weight = 3.716
    psi0 = 45.0
    # a graded rod: lam = [0.21, 0.6] and breaks = [0.4] (one value per segment, root
    # first); each segment's value is then a design variable lam[i] with the [vary] bounds

    [vary]                  # design variables and their bounds
    lam = [0.05, 1.0]
    eta = [0.2, 20.0]

    [[operating_points]]    # optional; default: the base scene
    cauchy = 30.0
    [[operating_points]]
    cauchy = 100.0

    [design]
    objective = "mean R"
    constraints = ["z_tip >= 0.5", "abs(root_twist) <= 2"]
    starts = 3
    method = "auto"         # or "reduced", "simultaneous"

    [discretisation]        # optional
    degree = 5
    intervals = 24

Errors name the file, the line and the key.
"""

from __future__ import annotations

from ..numerics.collocation import Discretisation
from ..analysis.design.spec import (check_design_method, check_design_tol, check_starts, check_vary, check_weights,
                     check_constraints, operating_scenes, parse_objective)
from ..errors import InputError
from ..limits import MAX_OPERATING_POINTS
from ..analysis.design.expressions import parse_constraint
from ..model.scene import Scene, graded_fields, specimen
from .toml_file import at, line_after, nth_header, read_toml, toml_error

__all__ = ["load_design_config"]

_TABLES = {"scene", "specimen", "vary", "operating_points", "design", "discretisation"}
_DESIGN_KEYS = {"objective", "constraints", "starts", "weights", "tol", "method"}


def _scene_table(path: str, text: str, cfg: dict):
    """(scene, specimen or None) from the [scene] or [specimen] table."""
    if "specimen" in cfg:
        t = cfg["specimen"]
        if not isinstance(t, dict) or "name" not in t:
            raise toml_error(path, text, "specimen", "name", "give the specimen's name, e.g. name = \"R3\".")
        bad = set(t) - {"name", "U", "psi0"}
        if bad:
            raise toml_error(path, text, "specimen", sorted(bad)[0], "unknown key; expected name, U, psi0.")
        try:
            spec = specimen(t["name"])
            if "U" not in t:
                raise InputError("give the design flow speed U (m/s).", argument="U")
            scene = spec.scene(U=t["U"], psi0=t.get("psi0", 0.0))
        except InputError as e:
            key = e.argument if e.argument in ("U", "psi0") else "name"
            raise toml_error(path, text, "specimen", key, str(e)) from None
        if "scene" in cfg:
            raise toml_error(path, text, "scene", None, "give either [scene] or [specimen], not both.")
        return scene, spec
    t = cfg.get("scene")
    if not isinstance(t, dict):
        raise toml_error(path, text, None, "scene", "a [scene] (or [specimen]) table is required.")
    bad = set(t) - set(Scene().as_dict()) - {"breaks"}
    if bad:
        raise toml_error(path, text, "scene", sorted(bad)[0], f"unknown key; expected one of "
                         f"{sorted(Scene().as_dict())} or breaks.")
    try:
        fields = dict(t)
        return Scene(**graded_fields(fields, fields.pop("breaks", None))), None
    except InputError as e:
        key = e.argument if e.argument in t else ("breaks" if "breaks" in t else None)
        raise toml_error(path, text, "scene", key, str(e)) from None


def _vary_table(path: str, text: str, cfg: dict) -> dict:
    vary = cfg.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise toml_error(path, text, None, "vary", "a [vary] table with at least one design variable "
                         "is required, e.g. lam = [0.05, 1.0].")
    for k, v in vary.items():
        if not (isinstance(v, list) and len(v) == 2 and
                all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
            raise toml_error(path, text, "vary", k, f"expected [lower, upper] (two numbers), got {v!r}.")
        at(path, text, "vary", k, lambda k=k, v=v: check_vary({k: tuple(v)}))
    return {k: tuple(v) for k, v in vary.items()}


def _operating_points(path: str, text: str, cfg: dict, scene, spec):
    ops = cfg.get("operating_points")
    if ops is None:
        return None
    if not isinstance(ops, list) or not all(isinstance(o, dict) for o in ops):
        raise toml_error(path, text, None, "operating_points", "use [[operating_points]] tables.")
    if len(ops) > MAX_OPERATING_POINTS:
        raise InputError(f"{path}, line {nth_header(text, 'operating_points', MAX_OPERATING_POINTS)}: "
                         f"{len(ops)} [[operating_points]]; a design has at most {MAX_OPERATING_POINTS}.",
                         argument="operating_points")
    for i, o in enumerate(ops):
        line = nth_header(text, "operating_points", i)
        for key in o:
            try:
                operating_scenes(scene, [{key: o[key]}], spec)
            except InputError as e:
                kl = line_after(text, line, key)
                raise InputError(f"{path}, line {kl or line}: `operating_points[{i}].{key}`: {e}",
                                 argument=f"operating_points.{key}") from None
    return ops


def _design_table(path: str, text: str, cfg: dict, spec, n_points: int, vary: dict) -> dict:
    d = cfg.get("design", {})
    if not isinstance(d, dict):
        raise toml_error(path, text, None, "design", "must be a table.")
    bad = set(d) - _DESIGN_KEYS
    if bad:
        raise toml_error(path, text, "design", sorted(bad)[0], f"unknown key; expected {sorted(_DESIGN_KEYS)}.")
    if "constraints" in d and not (isinstance(d["constraints"], list) and
                                   all(isinstance(c, str) for c in d["constraints"])):
        raise toml_error(path, text, "design", "constraints", "expected a list of strings like \"z_tip >= 0.5\".")
    if "objective" in d and not isinstance(d["objective"], str):
        raise toml_error(path, text, "design", "objective", "expected a string like \"mean R\".")
    if "starts" in d:
        at(path, text, "design", "starts", lambda: check_starts(d["starts"]))
    if "tol" in d:
        at(path, text, "design", "tol", lambda: check_design_tol(d["tol"]))
    if "method" in d:
        stab = any(isinstance(c, str) and ("omega_1" in c or c.strip() == "stable")
                   for c in d.get("constraints", []))
        at(path, text, "design", "method", lambda: check_design_method(d["method"], stab))
    if "objective" in d:
        at(path, text, "design", "objective", lambda: parse_objective(d["objective"], spec))
    for c in d.get("constraints", []):
        words = c.split()
        grading = len(words) == 2 and words[0] in ("lam", "eta") and words[1] in ("increasing", "decreasing")
        if c.strip() != "stable" and not grading:
            at(path, text, "design", "constraints",
               lambda c=c: check_constraints([parse_constraint(c)], vary, spec is not None))
    if "weights" in d:
        at(path, text, "design", "weights", lambda: check_weights(d["weights"], n_points))
    out = dict(d)
    if "constraints" in out:
        out["constraints"] = list(out["constraints"])
    return out


def _discretisation_table(path: str, text: str, cfg: dict):
    disc = cfg.get("discretisation")
    if disc is None:
        return None
    if not isinstance(disc, dict):
        raise toml_error(path, text, None, "discretisation", "must be a table.")
    try:
        return Discretisation(**disc)
    except TypeError as e:
        raise toml_error(path, text, "discretisation", None, str(e)) from None
    except InputError as e:
        raise toml_error(path, text, "discretisation", e.argument, str(e)) from None


def load_design_config(path: str) -> dict:
    """Read a design TOML file into the keyword arguments of :func:`rodnlp.design` (and
    ``_text``, the file's text); errors name the file, the line and the key."""
    text, cfg = read_toml(path, "design")
    unknown = set(cfg) - _TABLES
    if unknown:
        k = sorted(unknown)[0]
        raise toml_error(path, text, None, k, f"unknown table or key; expected one of {sorted(_TABLES)}.")
    scene, spec = _scene_table(path, text, cfg)
    out: dict = {"scene": scene, "specimen": spec, "vary": _vary_table(path, text, cfg)}
    ops = _operating_points(path, text, cfg, scene, spec)
    if ops is not None:
        out["operating_points"] = ops
    out.update(_design_table(path, text, cfg, spec, len(ops) if ops is not None else 1, out["vary"]))
    disc = _discretisation_table(path, text, cfg)
    if disc is not None:
        out["disc"] = disc
    out["_text"] = text
    return out
