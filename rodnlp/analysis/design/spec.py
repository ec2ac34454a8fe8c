"""A design problem, checked: design variables and bounds, operating points, objective,
constraints, weights, starts and method; and the bookkeeping every method shares (the scaled
axis of the design variables, the scenes at a design, the starts).

Design variables live on a scaled axis: lam and psi0 as they are, eta and root_stiffness
by their logarithm (they span decades).  A graded rod's lam and eta are one design variable
per segment (``lam[i]``, ``eta[i]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...checks import real, reals, show, whole
from ...errors import InputError
from ...limits import MAX_OPERATING_POINTS, MAX_STARTS
from ...model.layout import parse_segment
from ...model.scene import Dynamics, Scene, Segments, Specimen
from ...model.scene import specimen as get_specimen
from .expressions import Constraint, compile_expression, names_used, parse_constraint

__all__ = ["DESIGN_VARIABLES", "DESIGN_METHODS", "OBJECTIVE_OUTPUTS", "STABLE_OMEGA", "DesignSpec", "specify",
           "check_vary", "check_weights", "check_starts", "check_design_tol", "check_design_method",
           "operating_scenes", "parse_objective", "base_name", "scale", "unscale", "design_values", "with_design",
           "starts", "LOG_VARS", "constraint_names", "check_constraints"]

DESIGN_VARIABLES = ("lam", "eta", "psi0", "root_stiffness")
DESIGN_METHODS = ("auto", "reduced", "simultaneous")
OBJECTIVE_OUTPUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "drag")
STABLE_OMEGA = 1e-2
"""The constraint ``"stable"`` is ``omega_1 >= STABLE_OMEGA`` on the tracked lowest mode (a
margin that keeps the NLP off the singular point itself), plus the verification."""
LOG_VARS = ("eta", "root_stiffness")
_MONOTONE = ("increasing", "decreasing")


def base_name(k: str) -> str:
    """The scene field of a design variable: ``lam[2]`` (segment 2 of a graded rod) -> lam."""
    return k.split("[", 1)[0]


def scale(k: str, v):
    """A design variable's value on the scaled axis (log for eta, root_stiffness)."""
    log = base_name(k) in LOG_VARS
    return ca.log(v) if log and not isinstance(v, float) else (math.log(v) if log else v)


def unscale(k: str, x):
    """Inverse of :func:`scale` (numbers or CasADi symbols)."""
    if base_name(k) in LOG_VARS:
        return ca.exp(x) if not isinstance(x, float) else math.exp(x)
    return x


def check_vary(vary) -> dict[str, tuple[float, float]]:
    """``vary`` as {name: (lo, hi)} with valid scene values for bounds, else an InputError."""
    if not isinstance(vary, dict) or not vary:
        raise InputError("`vary` must be a non-empty dict {name: (lower, upper)} of design "
                         f"variables among {', '.join(DESIGN_VARIABLES)}.", argument='vary')
    out = {}
    for k, b in vary.items():
        if not isinstance(k, str) or ("[" in k and parse_segment(k)[1] is None):
            raise InputError(f"`vary`: {k!r} is not a design variable; write a name among "
                             f"{', '.join(DESIGN_VARIABLES)}, or lam[i] / eta[i] for segment i of a graded rod.",
                             argument="vary")
        if base_name(k) not in DESIGN_VARIABLES:
            raise InputError(f"`vary`: unknown design variable {k!r}; choose among "
                             f"{', '.join(DESIGN_VARIABLES)}.", argument='vary')
        try:
            lo, hi = reals(f"vary[{k!r}]", b, n=2)
        except InputError:
            raise InputError(f"`vary[{k!r}]` must be a pair (lower, upper) of numbers, got {show(b)}.",
                             argument='vary') from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"`vary[{k!r}]` must have finite lower < upper, got {b!r}.", argument='vary')
        try:                                       # the bounds must be valid scene values
            Scene(**{base_name(k): lo}), Scene(**{base_name(k): hi})
        except InputError as e:
            raise InputError(f"`vary[{k!r}]`: {e}", argument="vary") from None
        out[k] = (lo, hi)
    return out


def _segment_vary(vary, scene: Scene):
    """`vary` with lam / eta of a graded rod split into one design variable per segment
    (``lam[0]`` ...): one pair bounds every segment, a list of pairs one each."""
    if not scene.breaks or not isinstance(vary, dict):
        return vary
    S = len(scene.breaks) + 1
    out = {}
    for k, b in vary.items():
        if k in ("lam", "eta"):
            per = isinstance(b, (list, tuple)) and len(b) == S and all(isinstance(x, (list, tuple)) for x in b)
            for i in range(S):
                out[f"{k}[{i}]"] = b[i] if per else b
        else:
            out[k] = b
    return out


def _monotone(constraints: list, scene: Scene) -> list:
    """``"lam increasing"`` (toward the tip) and the like, written out pairwise per segment."""
    out = []
    S = len(scene.breaks) + 1
    for c in constraints:
        parts = c.split() if isinstance(c, str) else []
        if len(parts) == 2 and parts[0] in ("lam", "eta") and parts[1] in _MONOTONE:
            if S == 1:
                raise InputError(f"constraint {c!r} needs a graded rod (Segments {parts[0]}).",
                                 argument="constraints")
            sign = ">=" if parts[1] == "increasing" else "<="
            out += [f"{parts[0]}[{i + 1}] - {parts[0]}[{i}] {sign} 0" for i in range(S - 1)]
        else:
            out.append(c)
    return out


def _constraint_list(constraints) -> list:
    if isinstance(constraints, str):
        raise InputError("`constraints` must be a list of strings like ['z_tip >= 0.5'], got the "
                         f"single string {constraints!r}; wrap it in a list.", argument="constraints")
    try:
        return list(constraints)
    except TypeError:
        raise InputError(f"`constraints` must be a list of strings, got {constraints!r}.",
                         argument="constraints") from None


def constraint_names(vary_names, with_specimen: bool, stab: bool) -> set[str]:
    """The names a constraint may use: the design variables, the outputs (drag with a specimen),
    omega_1 with a stability constraint, and fibre."""
    from ...numerics.collocation import OUTPUTS
    return ({base_name(k) for k in vary_names} | (set(OBJECTIVE_OUTPUTS) if with_specimen else set(OUTPUTS))
            | ({"omega_1"} if stab else set()) | {"fibre"})


def check_constraints(cons, vary_names, with_specimen: bool) -> None:
    """Compile every constraint's left side against :func:`constraint_names` now, so that an
    unknown name or a constant expression is an error before anything is built."""
    stab = any("omega_1" in names_used(c.lhs)[0] for c in cons)
    allowed = constraint_names(vary_names, with_specimen, stab)
    for c in cons:
        if c.lhs.strip() != "omega_1":
            compile_expression(c.lhs, allowed, "constraint")


def check_design_method(method, stab: bool) -> str:
    """The method a design runs with (``auto`` resolved; ``stab``: the problem has a
    stability constraint), else an InputError."""
    if method not in DESIGN_METHODS:
        raise InputError(f"`method` must be one of {', '.join(map(repr, DESIGN_METHODS))}, got "
                         f"{method!r}.", argument="method")
    if method == "reduced" and stab:
        raise InputError("`method` 'reduced' cannot take a stability constraint ('stable' or "
                         "omega_1): the tracked eigenpair needs the simultaneous NLP; use "
                         "method='simultaneous' or 'auto'.", argument="method")
    if method == "auto":
        return "simultaneous" if stab else "reduced"
    return method


def check_starts(starts) -> int:
    """``starts`` as an int in [1, MAX_STARTS], else an InputError."""
    return whole("starts", starts, lo=1, hi=MAX_STARTS)


def check_design_tol(tol) -> float:
    """IPOPT's tolerance ``tol`` in [1e-14, 0.01], else an InputError."""
    return real("tol", tol, lo=1e-14, hi=1e-2, what="IPOPT's tolerance")


def check_weights(weights, K: int) -> list[float]:
    """The weights of a mean objective over K points, normalised to sum 1 (default equal)."""
    if weights is None:
        return [1.0 / K] * K
    ws = reals("weights", weights, n=K, lo=0.0, what="one per operating point")
    top = max(ws)
    if top <= 0:
        raise InputError(f"`weights` must not all be zero, got {weights!r}.", argument="weights")
    ws = [w / top for w in ws]                  # scaled first: 1e308 + 1e308 must not overflow
    return [w / sum(ws) for w in ws]


def operating_scenes(scene: Scene, operating_points, specimen, vary=None) -> list[Scene]:
    """The scene of every operating point (overrides of the base scene; ``U`` with a specimen)."""
    if operating_points is None:
        return [scene]
    if not isinstance(operating_points, (list, tuple)) or not operating_points:
        raise InputError("`operating_points` must be a non-empty list of dicts.", argument='operating_points')
    if len(operating_points) > MAX_OPERATING_POINTS:
        raise InputError(f"{len(operating_points)} operating points; a design has at most {MAX_OPERATING_POINTS} "
                         "(each is a copy of the rod in the optimisation).", argument="operating_points")
    out = []
    for i, op in enumerate(operating_points):
        if not isinstance(op, dict):
            raise InputError(f"`operating_points[{i}]` must be a dict, got {op!r}.", argument='operating_points')
        op = dict(op)
        clash = sorted(set(op) & set(vary or ()))
        if clash:
            raise InputError(f"`operating_points[{i}]` sets {clash[0]!r}, which `vary` makes a design "
                             "variable: the design would override it. Drop one of the two.",
                             argument="operating_points")
        if "U" in op:
            if specimen is None:
                raise InputError(f"`operating_points[{i}]`: 'U' needs a specimen.", argument='operating_points')
            op["cauchy"] = specimen.cauchy(op.pop("U"))
        bad = set(op) - set(scene.as_dict())
        if bad:
            raise InputError(f"`operating_points[{i}]`: unknown field(s) {sorted(bad)}.", argument='operating_points')
        out.append(scene.replace(**op))
    return out


def parse_objective(text: str, specimen):
    """("mean" or "max", output) of an objective like ``"mean R"``."""
    if not isinstance(text, str):
        raise InputError(f"`objective` must be a string like 'mean R', got {text!r}.", argument='objective')
    parts = text.split()
    kind, name = ("mean", parts[0]) if len(parts) == 1 else (parts[0], parts[1]) if len(parts) == 2 \
        else (None, None)
    if kind not in ("mean", "max") or name not in OBJECTIVE_OUTPUTS:
        raise InputError(f"`objective` must be '<output>', 'mean <output>' or 'max <output>' with "
                         f"an output among {', '.join(OBJECTIVE_OUTPUTS)}, got {text!r}.", argument='objective')
    if name == "drag" and specimen is None:
        raise InputError("`objective` 'drag' needs a `specimen` (use R for a dimensionless scene).",
                         argument='objective')
    return kind, name


@dataclass(frozen=True)
class DesignSpec:
    """A checked design problem (:func:`specify`)."""

    scene: Scene
    vary: dict
    names: tuple
    ops: tuple
    weights: tuple
    kind: str
    out_name: str
    constraints: tuple
    stab: bool
    method: str
    specimen: Specimen | None
    dynamics: Dynamics | None
    """Of the stability constraint (None without one)."""
    check_dynamics: Dynamics
    """Of the stability verdicts of the optimum (the constraint's, or the specimen's, or the default)."""
    lengths: tuple
    """Segment lengths of a graded rod (one segment of length 1 if uniform)."""

    @property
    def shapes(self) -> tuple:
        """The constraints' left sides and senses: the structure a built problem depends on."""
        return tuple((c.lhs, c.sense) for c in self.constraints)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the design variables on the scaled axis."""
        lo = np.array([scale(k, self.vary[k][0]) for k in self.names])
        hi = np.array([scale(k, self.vary[k][1]) for k in self.names])
        return lo, hi


def specify(scene, vary, *, operating_points, objective, constraints, specimen, weights, dynamics,
            method) -> DesignSpec:
    """Check every argument of :func:`rodnlp.design` and gather them (InputError naming the bad one)."""
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.", argument="scene")
    vary = check_vary(_segment_vary(vary, scene))
    S = len(scene.breaks) + 1
    for k in vary:
        base, seg = parse_segment(k)
        if seg is not None and (not scene.breaks or seg >= S):
            raise InputError(f"`vary`: {k!r} names segment {seg} of {base}, but the rod has "
                             f"{S} segment(s){' (a uniform rod: vary ' + repr(base) + ')' if S == 1 else ''}.",
                             argument="vary")
    if isinstance(specimen, str):
        specimen = get_specimen(specimen)
    if specimen is not None and not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen or a built-in name, got "
                         f"{type(specimen).__name__}.", argument="specimen")
    if dynamics is not None and not isinstance(dynamics, Dynamics):
        raise InputError(f"`dynamics` must be a rodnlp.Dynamics, got {type(dynamics).__name__}.",
                         argument="dynamics")
    ops = operating_scenes(scene, operating_points, specimen, {base_name(k) for k in vary})
    if any(sc.breaks != scene.breaks for sc in ops):
        raise InputError("every operating point of a graded rod must keep the scene's breaks "
                         f"{list(scene.breaks)}.", argument="operating_points")
    wts = check_weights(weights, len(ops))
    kind, out_name = parse_objective(objective, specimen)
    cons = [Constraint("stable", "omega_1", ">=", STABLE_OMEGA) if isinstance(c, str) and c.strip() == "stable"
            else parse_constraint(c) for c in _monotone(_constraint_list(constraints), scene)]
    stab = any("omega_1" in names_used(c.lhs)[0] for c in cons)
    check_constraints(cons, vary, specimen is not None)
    method = check_design_method(method, stab)
    own = dynamics or scene.dynamics or (specimen.dynamics() if specimen is not None else Dynamics())
    edges = (0.0,) + scene.breaks + (1.0,)
    return DesignSpec(scene, vary, tuple(vary), tuple(ops), tuple(wts), kind, out_name, tuple(cons), stab, method,
                      specimen, own if stab else None, own, tuple(b - a for a, b in zip(edges, edges[1:])))


def field_value(scene: Scene, k: str) -> float:
    """A scene's value of the design variable k (``lam[i]``: segment i of a graded rod)."""
    base, seg = parse_segment(k)
    if seg is not None:
        return scene.segment_values(base)[seg]
    return getattr(scene, k)


def design_values(x, names, vary=None) -> dict:
    """The design variables in an NLP vector, clipped into their bounds (IPOPT may step a hair
    outside them: bound_relax_factor)."""
    out = {}
    for i, k in enumerate(names):
        v = float(unscale(k, float(x[i])))
        if vary is not None:
            v = min(max(v, vary[k][0]), vary[k][1])
        elif k == "lam":
            v = min(v, 1.0)
        out[k] = v
    return out


def with_design(sc: Scene, dv: dict) -> Scene:
    """The scene with the design values dv (segment values gathered into Segments)."""
    plain = {k: v for k, v in dv.items() if "[" not in k}
    for name in ("lam", "eta"):
        seg = {parse_segment(k)[1]: v for k, v in dv.items() if parse_segment(k)[0] == name and "[" in k}
        if seg:
            vals = [seg.get(i, v) for i, v in enumerate(sc.segment_values(name))]
            plain[name] = Segments(sc.breaks, vals)
    return sc.replace(**plain)


def starts(spec: DesignSpec, n: int, seed: int):
    """The base design (clipped into the bounds), then a scrambled lattice of the box."""
    vary, names = spec.vary, spec.names
    yield [min(max(field_value(spec.scene, k), vary[k][0]), vary[k][1]) for k in names]
    rng = np.random.default_rng(seed)
    for j in range(1, n):
        u = (rng.random(len(names)) + j * 0.618033988749895) % 1.0
        yield [math.exp(math.log(vary[k][0]) + u[i] * (math.log(vary[k][1]) - math.log(vary[k][0])))
               if base_name(k) in LOG_VARS else vary[k][0] + u[i] * (vary[k][1] - vary[k][0])
               for i, k in enumerate(names)]
