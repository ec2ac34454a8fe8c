"""Inverse design: choose the stiffness ratios (and optionally psi0, k_s) that minimise drag.

The simultaneous approach: one NLP whose unknowns are the design variables *and* the
collocation unknowns of every operating point.  Each operating point contributes a copy
of the collocation equations G(w_i, p_i(design)) = 0 (equality constraints); the user's
constraints on outputs and design variables are inequalities; the objective is R (or
the drag of a specimen) at one point, the mean over the points, or the worst point via
an epigraph variable t >= f_i.  IPOPT solves it, warm-started from forward solves at
the initial design, from several starts.

Design variables live on a scaled axis: lam and psi0 as they are, eta and root_stiffness
by their logarithm (they span decades).
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from ...lazy import pandas as pd

from ...model import equations as M
from ...numerics.collocation import OUTPUTS, Discretisation, Transcription, param_vector, transcription
from ...numerics.point import check_disc, corrector_method, solve_from, solve_verified, to_variant
from ...errors import InputError, SolveError, SolverStatus, StabilityWarning, Stage
from .expressions import Constraint, compile_expression, names_used, parse_constraint
from ...limits import MAX_STARTS
from ...numerics.newton import FastFunction, condensed_newton
from ...model.scene import Dynamics, Scene, Segments, Specimen
from ...model.scene import specimen as get_specimen
from ..forward import finish, solve
from ..stability import lowest_mode, mass_action, stability_at

__all__ = ["design", "DesignResult", "DESIGN_VARIABLES", "DESIGN_METHODS", "check_vary", "check_weights", "check_starts",
           "check_design_tol", "check_design_method", "operating_scenes", "parse_objective", "STABLE_OMEGA"]

DESIGN_VARIABLES = ("lam", "eta", "psi0", "root_stiffness")
MAX_RETRACKS = 5
"""Solves of one start with a stability constraint: the first, then re-tracking the mode that
is lowest (or unstable) at the previous optimum."""
STABLE_OMEGA = 1e-2
"""The constraint ``"stable"`` is ``omega_1 >= STABLE_OMEGA`` on the tracked lowest mode (a
margin that keeps the NLP off the singular point itself), plus the verification."""
_LOG_VARS = ("eta", "root_stiffness")
_OBJECTIVE_OUTPUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "drag")


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------
@dataclass
class DesignResult:
    """The optimal design and what it does.

    Attributes
    ----------
    design : dict
        Optimal values of the design variables.
    objective : float
        Optimal objective value.
    equilibria : list of Equilibrium
        The verified equilibrium at every operating point (with error estimates).
    constraints : DataFrame
        One row per constraint and operating point: value, bound, slack, active, and
        ``multiplier`` = d(objective*)/d(bound) (how much the optimum changes per unit
        shift of the bound; relaxing an active bound lowers the objective by |multiplier|).
    bounds : DataFrame
        Design-variable bounds, whether active, and their multipliers.
    stats : dict
        The optimiser's status and iterations (IPOPT, or SLSQP for ``method="reduced"``),
        ``method``, CPU time, number of starts, objective of every start.
    """

    design: dict
    objective: float
    equilibria: list
    constraints: pd.DataFrame
    bounds: pd.DataFrame
    stats: dict = field(default_factory=dict)

    def summary(self) -> str:
        d = ", ".join(f"{k} = {v:.6g}" for k, v in self.design.items())
        lines = [f"optimal design: {d}", f"objective = {self.objective:.10g}  "
                 f"({self.stats['status']}, {self.stats['iterations']} "
                 f"{'SLSQP' if self.stats.get('method') == 'reduced' else 'IPOPT'} iterations, "
                 f"best of {self.stats['starts']} starts, {self.stats['cpu_s']:.2f} s CPU)"]
        for i, eq in enumerate(self.equilibria):
            lines.append(f"  point {i}: C_Y = {eq.scene.cauchy:g}: R = {eq.R:.6g}, tip = "
                         f"({eq.x_tip:.4g}, {eq.y_tip:.4g}, {eq.z_tip:.4g}), root twist = "
                         f"{eq.root_twist:.4g}")
        act = self.constraints[self.constraints["active"]]
        for r in act.itertuples():
            at = f" at point {int(r.point)}" if r.point is not None and r.point == r.point else ""
            lines.append(f"  active: {r.constraint}{at}  (d objective / d bound = {r.multiplier:.4g})")
        for r in self.bounds[self.bounds["active"]].itertuples():
            lines.append(f"  at its {r.side} bound: {r.variable} = {r.bound:g}  (d objective / d bound"
                         f" = {r.multiplier:.4g})")
        return "\n".join(lines)


# ---------------------------------------------------------------------------
# The design NLP
# ---------------------------------------------------------------------------
def check_vary(vary) -> dict[str, tuple[float, float]]:
    if not isinstance(vary, dict) or not vary:
        raise InputError("`vary` must be a non-empty dict {name: (lower, upper)} of design "
                         f"variables among {', '.join(DESIGN_VARIABLES)}.", argument='vary')
    out = {}
    for k, b in vary.items():
        if _base(k) not in DESIGN_VARIABLES:
            raise InputError(f"`vary`: unknown design variable {k!r}; choose among "
                             f"{', '.join(DESIGN_VARIABLES)}.", argument='vary')
        try:
            if isinstance(b, (str, bytes)) or len(b) != 2 or any(isinstance(x, (bool, str, bytes)) for x in b):
                raise TypeError
            lo, hi = (float(b[0]), float(b[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"`vary[{k!r}]` must be a pair (lower, upper) of numbers, got {b!r}.",
                             argument='vary') from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"`vary[{k!r}]` must have finite lower < upper, got {b!r}.", argument='vary')
        # the bounds must be valid scene values
        try:
            Scene(**{_base(k): lo}), Scene(**{_base(k): hi})
        except InputError as e:
            raise InputError(f"`vary[{k!r}]`: {e}", argument="vary") from None
        out[k] = (lo, hi)
    return out


def _base(k: str) -> str:
    """The scene field of a design variable: ``lam[2]`` (segment 2 of a graded rod) -> lam."""
    return k.split("[", 1)[0]


def _scale(k: str, v):
    log = _base(k) in _LOG_VARS
    return ca.log(v) if log and not isinstance(v, float) else (math.log(v) if log else v)


def _unscale(k: str, x):
    if _base(k) in _LOG_VARS:
        return ca.exp(x) if not isinstance(x, float) else math.exp(x)
    return x


def design(scene: Scene, vary: dict, *, operating_points: list[dict] | None = None,
           objective: str = "R", constraints: list[str] | tuple = (),
           specimen: Specimen | None = None, disc: Discretisation | None = None,
           starts: int = 3, weights: list[float] | None = None, tol: float = 1e-10,
           seed: int = 0, dynamics: Dynamics | None = None, method: str = "auto") -> DesignResult:
    """Minimise drag over the design variables, the equilibria being equality constraints.

    Parameters
    ----------
    scene : Scene
        The base scene; its values of the varied fields are the first start.
    vary : dict
        ``{name: (lower, upper)}`` for names among lam, eta, psi0, root_stiffness.
    operating_points : list of dict, optional
        Overrides of the base scene per operating point (e.g. ``[{"cauchy": 30}, {"cauchy":
        100}]``); default: the base scene alone.  With a specimen, ``{"U": 20}`` is allowed.
    objective : str
        ``"R"`` / ``"mean R"`` (weighted mean over the points), ``"max R"`` (the worst
        point, via an epigraph variable); any output name instead of R (x_tip, ...), or
        ``drag`` for a specimen (N).
    constraints : list of str
        Like ``"z_tip >= 0.5"``, ``"abs(root_twist) <= 2"``, ``"z_tip[1] >= 0.6"`` (only
        at point 1), or on design variables ``"1/lam - 1 <= 3"`` (a fibre budget, Eq. 33).
        Output constraints without an index hold at every operating point.  The language
        is :mod:`rodnlp.expressions`.  Stability: ``"stable"``, or a margin on the lowest
        circular frequency of the undamped dynamics ``"omega_1 >= 2"`` (units
        sqrt((EI)_y / (mu L^4))); the lowest mode's eigenpair is then tracked as unknowns of the
        NLP (J x + omega^2 M x = 0), so the constraint keeps the design away from divergence
        (omega_1 -> 0 at a branch point); after the solve the tracked mode is checked to be
        still the lowest (else it is re-tracked from the optimum), and every equilibrium's
        stability, flutter included, is verified by :func:`rodnlp.stability`.
    specimen : Specimen or str, optional
        Makes ``drag`` and ``U`` available; lam and eta then vary (EI_x) and GJ at fixed (EI)_y.
        A built-in specimen can be given by name ("R3").
    disc : Discretisation, optional
    starts : int
        Number of starts (the base design, then deterministic quasi-random ones), at most
        ``rodnlp.limits.MAX_STARTS``.
    weights : list of float, optional
        Weights of the mean objective (default equal).
    tol : float
        IPOPT tolerance.
    dynamics : Dynamics, optional
        Inertia and damping of the stability constraint and check (default: the specimen's,
        or ``Dynamics()``).
    method : {"auto", "reduced", "simultaneous"}
        ``"simultaneous"``: one IPOPT NLP over the design and every point's collocation
        unknowns.  ``"reduced"``: SLSQP over the design variables alone, each point's
        equilibrium solved by warm condensed Newton at every design and differentiated
        exactly (implicit function theorem); no stability constraints.  ``"auto"`` (default):
        reduced without a stability constraint, simultaneous with one (the README's
        "Design: which method" table has the measurements behind the choice).

    Returns
    -------
    DesignResult
        Each equilibrium's ``stats`` carry ``stable`` and ``stability``; a design whose
        equilibria are unstable gives a StabilityWarning.

    Raises
    ------
    InputError
        Bad arguments (named).
    SolveError
        Every start failed or ended infeasible; the message gives IPOPT's status and the
        constraint that could not be met.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.",
                         argument="scene")
    vary = check_vary(_segment_vary(vary, scene))
    disc = check_disc(disc).with_breaks(scene.breaks)
    starts = check_starts(starts)
    tol = check_design_tol(tol)
    if isinstance(specimen, str):
        specimen = get_specimen(specimen)
    if specimen is not None and not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen or a built-in name, got "
                         f"{type(specimen).__name__}.", argument="specimen")
    if dynamics is not None and not isinstance(dynamics, Dynamics):
        raise InputError(f"`dynamics` must be a rodnlp.Dynamics, got {type(dynamics).__name__}.",
                         argument="dynamics")
    ops = operating_scenes(scene, operating_points, specimen)
    if any(sc.breaks != scene.breaks for sc in ops):
        raise InputError("every operating point of a graded rod must keep the scene's breaks "
                         f"{list(scene.breaks)}.", argument="operating_points")
    wts = check_weights(weights, len(ops))
    kind, out_name = parse_objective(objective, specimen)
    cons = [Constraint("stable", "omega_1", ">=", STABLE_OMEGA) if isinstance(c, str) and c.strip() == "stable"
            else parse_constraint(c) for c in _monotone(_constraint_list(constraints), scene)]
    stab = any("omega_1" in names_used(c.lhs)[0] for c in cons)
    method = check_design_method(method, stab)
    dyn = (dynamics or (specimen.dynamics() if specimen is not None else Dynamics())) if stab else None
    names = tuple(vary)
    tr = transcription(_design_variant(ops, vary, positions=stab), disc)
    shapes = tuple((c.lhs, c.sense) for c in cons)
    if method == "reduced":
        red = _reduced_problem(tr, len(ops), names, shapes, kind, out_name, specimen is not None,
                               _lengths(scene))
        nlp = red.layout
    else:
        nlp = _design_nlp(tr, len(ops), names, shapes, kind, out_name, specimen is not None, tol, dyn,
                          _lengths(scene))
    lbg, ubg = nlp.bounds(cons)
    lbx, ubx = np.full(nlp.n_x, -np.inf), np.full(nlp.n_x, np.inf)
    for i, k in enumerate(names):
        lbx[i], ubx[i] = _scale(k, vary[k][0]), _scale(k, vary[k][1])

    t0 = time.process_time()
    results = []
    for x0d in _starts(scene, vary, names, starts, seed):
        try:
            x0, xref = _initial_point(tr, ops, names, x0d, disc, dyn)
        except SolveError:
            continue
        for _ in range(MAX_RETRACKS if stab else 1):
            if kind == "max":
                x0 = np.concatenate([x0, [0.0]])
            P = _parameters(ops, specimen, wts, xref)
            if method == "reduced":
                try:
                    status, iters, sol = _solve_reduced(red, tr, ops, names, vary, kind, x0, P,
                                                        lbx, ubx, lbg, ubg, tol)
                except SolveError:
                    break
                results.append((status, iters, sol, xref, None))
                break
            sol = nlp.solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            status = SolverStatus.parse(nlp.solver.stats()["return_status"])
            verified = None
            if stab and status.ok:
                xs = sol["x"].full().ravel()
                verified = _verified_stable(tr, ops, names, xs, dyn, vary)
            results.append((status, int(nlp.solver.stats()["iter_count"]), sol, xref, verified))
            if not (stab and status.ok):
                break
            # the tracked eigenpair must still be the lowest mode at the optimum (divergence
            # first): if another mode came lower, or the optimum is not verified stable, track
            # that one from the optimum and solve again
            nxt = _lowest_modes(tr, ops, names, xs, dyn, vary)
            tracked = _tracked(tr, xs, names, len(ops))
            if verified and all(abs(a - b) <= 1e-6 * max(1.0, abs(b)) for a, b in zip(nxt[0], tracked)):
                break
            x0, xref = _retracked(tr, xs, names, len(ops), nxt), nxt[1]
    cpu = time.process_time() - t0
    tags = nlp.labels(cons)
    ok = [r for r in results if r[0].ok]
    if not ok:
        raise SolveError(_infeasible_message(results, tags, lbg, ubg), stage=Stage.IPOPT, scene=scene,
                         details={"statuses": [str(r[0]) for r in results]})
    if stab and any(r[4] for r in ok):     # with a stability constraint: a verified stable optimum
        ok = [r for r in ok if r[4]]
    status, iters, sol, _, _ = min(ok, key=lambda r: float(r[2]["f"]))
    x = sol["x"].full().ravel()
    dsol = _design_values(x, names, vary)
    eqs = _verified_equilibria(tr, ops, dsol, x, len(names), dyn if stab else
                               (dynamics or (specimen.dynamics() if specimen is not None else Dynamics())))
    cdf = _constraint_table(sol, tags, cons, nlp)
    bdf = _bound_table(sol, x, names, vary, dsol)
    stats = {"status": status, "iterations": iters, "cpu_s": cpu, "starts": len(results),
             "method": method,
             "start_objectives": [float(r[2]["f"]) if r[0].ok else math.nan for r in results],
             "verified_stable": [r[4] for r in results] if stab else None,
             "variant": tr.variant.name}
    res = DesignResult(dsol, float(sol["f"]), eqs, cdf, bdf, stats)
    unstable = [i for i, e in enumerate(eqs) if not e.stats.get("stable", True)]
    if unstable:
        warnings.warn(f"the optimal design's equilibria at operating point(s) {unstable} are unstable "
                      f"({', '.join(str(eqs[i].stats['stability']) for i in unstable)}); add the "
                      "constraint 'stable' (or 'omega_1 >= margin') to require stability.",
                      StabilityWarning, stacklevel=2)
    return res


def _constraint_list(constraints) -> list:
    if isinstance(constraints, str):
        raise InputError("`constraints` must be a list of strings like ['z_tip >= 0.5'], got the "
                         f"single string {constraints!r}; wrap it in a list.", argument="constraints")
    try:
        return list(constraints)
    except TypeError:
        raise InputError(f"`constraints` must be a list of strings, got {constraints!r}.",
                         argument="constraints") from None


DESIGN_METHODS = ("auto", "reduced", "simultaneous")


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
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or not 1 <= starts <= MAX_STARTS:
        raise InputError(f"`starts` must be a whole number in [1, {MAX_STARTS}], got {starts!r}.",
                         argument="starts")
    return int(starts)


def check_design_tol(tol) -> float:
    """IPOPT's tolerance ``tol`` in [1e-14, 0.01], else an InputError."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (1e-14 <= tol <= 1e-2):
        raise InputError(f"`tol` must be a number in [1e-14, 0.01] (IPOPT's tolerance), got {tol!r}.",
                         argument="tol")
    return float(tol)


def check_weights(weights, K: int) -> list[float]:
    if weights is None:
        return [1.0 / K] * K
    try:
        ws = [float(w) for w in weights]
    except (TypeError, ValueError):
        ws = []
    if len(ws) != K or any((not math.isfinite(w)) or w < 0 for w in ws) or sum(ws) <= 0:
        raise InputError(f"`weights` must be a list of {K} non-negative number(s), one per operating "
                         f"point, got {weights!r}.", argument="weights")
    return [w / sum(ws) for w in ws]


def _design_variant(ops: list[Scene], vary: dict, positions: bool = False) -> M.Variant:
    """One model variant for every point and every design: the largest any of them needs (the
    3-D model with weight and positions when stability is constrained: the dynamics need it)."""
    vary = {_base(k) for k in vary}
    if positions:
        return M.Variant(spatial=True, weight=True, spring=("root_stiffness" in vary) or
                         any(not s.rigid_root for s in ops), positions=True)
    return M.Variant(
        spatial=any((not s.planar) for s in ops) or "psi0" in vary or
        ("lam" in vary and any(s.psi0 != 0 for s in ops)),
        weight=any(s.weight > 0 for s in ops),
        spring=("root_stiffness" in vary) or any(not s.rigid_root for s in ops))


def _parameters(ops: list[Scene], specimen, wts, xref=None) -> np.ndarray:
    """The NLP parameters: the six scene parameters of each point, its drag factor, the weights
    (and the reference eigenvectors that normalise the tracked modes)."""
    P = []
    for sc in ops:
        P += list(param_vector(sc))
    P += [specimen.drag_scale * specimen.speed(sc.cauchy) ** 2 if specimen is not None else 0.0
          for sc in ops]
    P += list(wts)
    out = np.array(P, float)
    return out if xref is None else np.concatenate([out] + [_tip_reference(v) for v in xref])


def _tip_reference(v: np.ndarray) -> np.ndarray:
    """The normalising reference of a tracked eigenvector: its tip-node entries, scaled so that
    ref . v_tip = 1."""
    n = 15
    off = 1 if v.size % n else 0
    t = v[v.size - off - n: v.size - off]
    return t / np.dot(t, t)


def _verified_equilibria(tr: Transcription, ops, dsol, x, nd: int, dyn: Dynamics) -> list:
    """The equilibria at the optimum, re-verified, with error estimates and their stability."""
    eqs = []
    for i, sc in enumerate(ops):
        sci = _with_design(sc, dsol)
        wi = x[nd + i * tr.n_w: nd + (i + 1) * tr.n_w]
        tri, wv, stats = solve_verified(tr, sci, wi, "auto")
        eq = finish(tri, sci, wv, stats, method="auto", error_estimate=True, tol=None)
        st = stability_at(eq.transcription, sci, np.asarray(eq.w), dyn)
        eqs.append(eq.replace(stats=dict(eq.stats, stable=st.stable, stability=st.kind,
                                         growth=st.growth, omega_1=st.omega_1)))
    return eqs


def _verified_stable(tr: Transcription, ops, names, x, dyn, vary) -> bool:
    """Are the equilibria of an NLP solution stable (eigenvalue solves with ``dyn``)?"""
    nd = len(names)
    dv = _design_values(x, names, vary)
    for i, sc in enumerate(ops):
        wi = x[nd + i * tr.n_w: nd + (i + 1) * tr.n_w]
        try:
            if not stability_at(tr, _with_design(sc, dv), wi, dyn).stable:
                return False
        except SolveError:
            return False
    return True


def _tracked(tr: Transcription, x, names, K: int) -> list[float]:
    """omega^2 of the tracked modes in an NLP vector."""
    off = len(names) + 2 * K * tr.n_w
    return [float(v) for v in x[off: off + K]]


def _design_values(x, names, vary=None) -> dict:
    """The design variables in an NLP vector, clipped into their bounds (IPOPT may step a hair
    outside them: bound_relax_factor)."""
    out = {}
    for i, k in enumerate(names):
        v = float(_unscale(k, float(x[i])))
        if vary is not None:
            v = min(max(v, vary[k][0]), vary[k][1])
        elif k == "lam":
            v = min(v, 1.0)
        out[k] = v
    return out


def _lowest_modes(tr: Transcription, ops, names, x, dyn, vary=None):
    """(omega^2 list, eigenvector list) of the lowest modes at the design in the NLP vector x."""
    nd = len(names)
    dv = _design_values(x, names, vary)
    om2s, vecs = [], []
    for i, sc in enumerate(ops):
        wi = x[nd + i * tr.n_w: nd + (i + 1) * tr.n_w]
        om2, v = lowest_mode(tr, _with_design(sc, dv), wi, dyn)
        om2s.append(om2)
        vecs.append(v)
    return om2s, vecs


def _retracked(tr: Transcription, x, names, K: int, modes) -> np.ndarray:
    """The NLP vector x with the tracked eigenpairs replaced by the given ones."""
    om2s, vecs = modes
    nd = len(names)
    return np.concatenate([x[: nd + K * tr.n_w]] + list(vecs) + [np.array(om2s)])


def _constraint_table(sol, tags, cons, nlp: "DesignNLP") -> pd.DataFrame:
    gv = sol["g"].full().ravel()
    lam_g = sol["lam_g"].full().ravel()
    out = []
    for j, tag in enumerate(tags):
        if tag is None:
            continue
        text, i = tag
        c = cons[nlp.rows[j]]
        value, mult = gv[j], -lam_g[j]
        b = c.bound * abs(c.bound) if nlp.squared[j] else c.bound
        active = ((b - value) if c.sense == "<=" else (value - b)) < 1e-7
        if nlp.squared[j]:           # omega_1 >= b was posed as omega_1^2 >= b^2
            value = math.sqrt(max(value, 0.0))
            mult *= 2.0 * max(value, 1e-300)
        slack = (c.bound - value) if c.sense == "<=" else (value - c.bound)
        out.append(dict(constraint=text, point=i, value=value, bound=c.bound, slack=slack,
                        active=bool(active), multiplier=mult))
    return pd.DataFrame(out, columns=["constraint", "point", "value", "bound", "slack", "active",
                                      "multiplier"])


def _bound_table(sol, x, names, vary, dsol) -> pd.DataFrame:
    lam_x = sol["lam_x"].full().ravel()
    out = []
    for i, k in enumerate(names):
        lo, hi = vary[k]
        v = dsol[k]
        # chain rule from the scaled axis: d f*/d bound = -lam_x / (d bound_scaled / d bound)
        dscale = (1.0 / v) if _base(k) in _LOG_VARS else 1.0
        for side, b in (("lower", lo), ("upper", hi)):
            active = abs(_scale(k, b) - x[i]) < 1e-7
            mult = -lam_x[i] * dscale if active else 0.0
            out.append(dict(variable=k, side=side, bound=b, active=bool(active), multiplier=mult))
    return pd.DataFrame(out)


@dataclass(frozen=True)
class DesignNLP:
    """A built design NLP: x = [design, w_0..w_{K-1}(, t)], p = [p_0..p_{K-1}, drag, weights].

    Bounds, scene values and weights are runtime inputs, so one built NLP serves a Pareto
    study or a repeated design (the builder :func:`_design_nlp` is cached by structure).
    """

    solver: ca.Function
    rows: tuple
    """Per constraint row: the index of its user constraint, or None (equilibria, epigraph)."""
    points: tuple
    """Per constraint row: the operating point a user constraint holds at (None otherwise)."""
    equality: tuple
    """Per constraint row: True for the collocation equations (the rest are inequalities)."""
    squared: tuple
    """Per constraint row: True where ``omega_1 >= b`` is posed as omega_1^2 >= b^2."""
    n_x: int

    def bounds(self, cons: list[Constraint]) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg for today's constraint bounds."""
        lbg, ubg = [], []
        for r, eq, sq in zip(self.rows, self.equality, self.squared):
            if r is None:            # collocation rows (== 0) or epigraph rows (>= 0)
                lbg.append(0.0)
                ubg.append(0.0 if eq else ca.inf)
                continue
            c = cons[r]
            b = c.bound * abs(c.bound) if sq else c.bound
            lbg.append(-ca.inf if c.sense == "<=" else b)
            ubg.append(b if c.sense == "<=" else ca.inf)
        return np.array(lbg, float), np.array(ubg, float)

    def labels(self, cons: list[Constraint]) -> list:
        """Per row: (constraint text, point) for user constraints, None otherwise."""
        return [(cons[r].text, i) if r is not None else None for r, i in zip(self.rows, self.points)]


@dataclass(frozen=True)
class _Problem:
    """The symbols of one design problem, shared by the simultaneous NLP and the reduced one."""

    x: ca.SX            # [design, w_0..w_{K-1}(, eigenpairs)(, t)]
    p: ca.SX            # [p_0..p_{K-1}, drag factors, weights(, references)]
    f: ca.SX
    g: ca.SX
    design: ca.SX
    equilibria: list    # G_i(w_i, p_i(design)) per point
    rows: tuple
    points: tuple
    equality: tuple
    squared: tuple


def _design_problem(tr, K, names, shapes, kind, out_name, has_specimen, dyn=None,
                    lengths=(1.0,)) -> _Problem:
    """Objective and constraints of a design.  With ``dyn`` (a stability constraint) each point
    also carries the eigenpair (x_i, omega_i^2) of its tracked mode:
    J(w_i) x_i + omega_i^2 M(w_i) x_i = 0, normalised at the tip node: x_ref,i . x_i,tip = 1."""
    npar = tr.n_p
    stab = dyn is not None
    xd = ca.SX.sym("design", len(names))
    n = tr.variant.n_state
    tip = slice(tr.n_w - n - (1 if tr.variant.spring else 0), tr.n_w - (1 if tr.variant.spring else 0))
    Pp = ca.SX.sym("p", K * npar + 2 * K + (K * n if stab else 0))
    dvals = {k: _unscale(k, xd[i]) for i, k in enumerate(names)}
    W = [ca.SX.sym(f"w{i}", tr.n_w) for i in range(K)]
    X = [ca.SX.sym(f"x{i}", tr.n_w) for i in range(K)] if stab else []
    Om2 = ca.SX.sym("omega2", K) if stab else None
    g, rows, points, equality, squared = [], [], [], [], []

    def add(expr, row, point, eq, sq=False, count=1):
        g.append(expr)
        rows.extend([row] * count)
        points.extend([point] * count)
        equality.extend([eq] * count)
        squared.extend([sq] * count)

    outs, eqs = [], []
    if stab:
        Mx = mass_action(tr, dyn)
        xs = ca.SX.sym("xs", tr.n_w)
        jt = ca.Function("jtimes", [tr.w_sym, tr.p_sym, xs], [ca.jtimes(tr.g_sym, tr.w_sym, xs)])
    for i in range(K):
        pi = Pp[i * npar:(i + 1) * npar]
        p = ca.vertcat(*[_param_entry(j, pi, dvals, tr.segments) for j in range(npar)])
        Gi = tr.G(W[i], p)
        eqs.append(Gi)
        add(Gi, None, None, True, count=tr.n_w)
        if stab:
            # normalised on the tip node only: a dense normalising row would couple every
            # unknown of the eigenvector in the KKT matrix (30x slower factorisations)
            xref = Pp[K * npar + 2 * K + i * n: K * npar + 2 * K + (i + 1) * n]
            add(jt(W[i], p, X[i]) + Om2[i] * Mx(W[i], X[i], p), None, None, True, count=tr.n_w)
            add(ca.dot(xref, X[i][tip]) - 1.0, None, None, True)
        y = tr.outputs(W[i], p)
        o = {k: y[j] for j, k in enumerate(OUTPUTS)}
        if has_specimen:
            o["drag"] = o["R"] * Pp[K * npar + i]
        if stab:
            o["omega_1"] = ca.sqrt(ca.fmax(Om2[i], 1e-12))
        outs.append(o)
    allowed = {_base(k) for k in names} | (set(_OBJECTIVE_OUTPUTS) if has_specimen else set(OUTPUTS)) | \
        ({"omega_1"} if stab else set()) | {"fibre"}
    S = tr.segments

    def seg_lam(s_, pi):
        return dvals.get(f"lam[{s_}]", dvals.get("lam", pi[M.PARAMS.index("lam")] if S == 1
                                                  else pi[len(M.PARAMS) + s_]))

    def env(name, i):
        if name in dvals:
            return dvals[name]
        if i is not None and f"{name}[{i}]" in dvals:
            return dvals[f"{name}[{i}]"]
        if name == "fibre":          # fibre rigidity integral: sum over segments of L_s (1/lam_s - 1)
            return sum(L * (1.0 / seg_lam(s_, Pp[:npar]) - 1.0) for s_, L in enumerate(lengths))
        if name in ("lam", "eta") and S > 1:
            raise InputError(f"{name!r} of a graded rod needs a segment index, e.g. {name}[0].",
                             argument="constraints")
        if not 0 <= i < K:
            raise InputError(f"operating point index {i} out of range (there are {K}).",
                             argument="constraints")
        if name not in outs[i]:
            raise InputError(f"{name!r} is not available (drag needs a specimen).",
                             argument="constraints")
        return outs[i][name]

    for ci, (lhs, _) in enumerate(shapes):
        used, idx = names_used(lhs)
        uses_outputs = bool(used & (set(_OBJECTIVE_OUTPUTS) | {"omega_1"}))
        simple = lhs.strip() == "omega_1" or (lhs.strip().startswith("omega_1[") and used == {"omega_1"})
        f = compile_expression(lhs, allowed, "constraint")
        # an index on an output names the operating point, on lam / eta the segment
        for i in ((sorted(idx) if idx else range(K)) if uses_outputs else [None]):
            add(Om2[i] if simple else f(env, i), ci, i, False, sq=simple)
    fi = [outs[i][out_name] for i in range(K)]
    wts = Pp[K * npar + K: K * npar + 2 * K]
    extra = X + ([Om2] if stab else [])
    if kind == "max":
        t = ca.SX.sym("t")
        obj = t
        for i in range(K):
            add(t - fi[i], None, None, False)
        xs_all = ca.vertcat(xd, *W, *extra, t)
    else:
        obj = sum(wts[i] * fi[i] for i in range(K))
        xs_all = ca.vertcat(xd, *W, *extra)
    return _Problem(xs_all, Pp, obj, ca.vertcat(*g), xd, eqs, tuple(rows), tuple(points),
                    tuple(equality), tuple(squared))


@functools.lru_cache(maxsize=16)
def _design_nlp(tr, K, names, shapes, kind, out_name, has_specimen, tol, dyn=None,
                lengths=(1.0,)) -> DesignNLP:
    """Build the simultaneous NLP (cached: see :class:`DesignNLP`)."""
    pr = _design_problem(tr, K, names, shapes, kind, out_name, has_specimen, dyn, lengths)
    stab = dyn is not None
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 500,
            "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0,
            # AMF ordering: 1.5x faster than MUMPS's automatic choice on these KKT systems,
            # whose design columns couple every collocation block (studies/bench_design.py);
            # with the tracked eigenpairs METIS is 4x faster than AMF (25 s -> 6 s a design)
            "ipopt.mumps_pivot_order": 5 if stab else 2, "error_on_fail": False}
    solver = ca.nlpsol("design", "ipopt", {"x": pr.x, "p": pr.p, "f": pr.f, "g": pr.g}, opts)
    return DesignNLP(solver, pr.rows, pr.points, pr.equality, pr.squared, int(pr.x.numel()))


@dataclass(frozen=True)
class _Reduced:
    """The reduced-space form of a design problem: the design variables (and the epigraph t)
    are the only unknowns; the equilibria are solved at every design and differentiated."""

    fun: FastFunction
    """(x, p) -> f, the inequality rows of g, df/dx, dg/dx and dG_i/d design per point."""
    ineq: np.ndarray
    """Rows of the full g that are inequalities (the rest are the collocation equations)."""
    layout: DesignNLP
    """Row bookkeeping shared with the simultaneous NLP (its ``solver`` is None)."""


@functools.lru_cache(maxsize=16)
def _reduced_problem(tr, K, names, shapes, kind, out_name, has_specimen, lengths=(1.0,)) -> _Reduced:
    pr = _design_problem(tr, K, names, shapes, kind, out_name, has_specimen, None, lengths)
    ineq = [j for j, e in enumerate(pr.equality) if not e]
    gi = pr.g[ineq] if ineq else ca.SX(0, 1)
    outs = [pr.f, gi, ca.jacobian(pr.f, pr.x), ca.jacobian(gi, pr.x)] + \
        [ca.jacobian(G, pr.design) for G in pr.equilibria]
    fun = FastFunction(ca.Function("reduced_design", [pr.x, pr.p], outs))
    layout = DesignNLP(None, pr.rows, pr.points, pr.equality, pr.squared, int(pr.x.numel()))
    return _Reduced(fun, np.array(ineq, int), layout)


_SLSQP_STATUS = {0: SolverStatus.SUCCESS, 4: SolverStatus.INFEASIBLE,
                 8: SolverStatus.LINE_SEARCH_FAILED, 9: SolverStatus.MAX_ITERATIONS}


def _solve_reduced(red: _Reduced, tr: Transcription, ops, names, vary, kind, x0, P, lbx, ubx,
                   lbg, ubg, tol):
    """The reduced-space design from the full start x0: SLSQP over the design variables (and t
    for a max objective); at each new design every operating point is solved by warm condensed
    Newton from the last design's state (the step halved up to 4 times if a solve fails), and
    the gradients are exact: d/d design = partial + dF/dw_i dw_i/d design, dw_i/d design =
    -J_i^{-1} dG_i/d design from one condensed factorisation per point.  Returns (status,
    iterations, sol) with sol in the simultaneous NLP's form (x, f, g, lam_g, lam_x; the
    multipliers from the KKT conditions on the active set, least squares)."""
    from scipy.optimize import minimize
    nd, K, nw = len(names), len(ops), tr.n_w
    cn = condensed_newton(tr)
    method = corrector_method(tr, "auto")
    ws = [np.array(x0[nd + i * nw: nd + (i + 1) * nw]) for i in range(K)]
    last = [np.array(x0[:nd])]
    cache: dict = {}
    lo_g, hi_g = lbg[red.ineq], ubg[red.ineq]

    def equilibria(xd):
        base = last[0]
        for n in (1, 2, 4, 8, 16):
            cur = list(ws)
            try:
                for s in range(1, n + 1):
                    dv = _design_values(base + (xd - base) * s / n, names, vary)
                    cur = [solve_from(tr, _with_design(sc, dv), w, method)[0] for sc, w in zip(ops, cur)]
            except SolveError:
                continue
            ws[:], last[0] = cur, np.array(xd)
            return
        raise SolveError("the reduced-space design could not solve the equilibria at the design "
                         f"{_design_values(xd, names, vary)} even in 16 steps from the last one; "
                         "try method='simultaneous'.", stage=Stage.NEWTON)

    def evaluate(z):
        key = z.tobytes()
        if key not in cache:
            xd = z[:nd]
            equilibria(xd)
            xs = np.concatenate([xd, *ws, z[nd:]])
            out = red.fun(xs, P)
            f, g = float(out[0].ravel()[0]), out[1].ravel().copy()
            df, dg = out[2].ravel().copy(), out[3].T.reshape(g.size, xs.size).copy()
            jf, jg = np.zeros(z.size), np.zeros((g.size, z.size))
            jf[:nd], jg[:, :nd] = df[:nd], dg[:, :nd]
            if z.size > nd:                               # the epigraph variable t
                jf[nd:], jg[:, nd:] = df[-1:], dg[:, -1:]
            dv = _design_values(xd, names, vary)
            for i, sc in enumerate(ops):
                Gd = out[4 + i].T.reshape(nw, nd)
                dW = cn.solve_linear(ws[i], param_vector(_with_design(sc, dv)), -Gd).x
                sl = slice(nd + i * nw, nd + (i + 1) * nw)
                jf[:nd] += df[sl] @ dW
                jg[:, :nd] += dg[:, sl] @ dW
            cache.clear()
            cache[key] = (f, g, jf, jg, xs)
        return cache[key]

    fin_lo, fin_hi = np.isfinite(lo_g), np.isfinite(hi_g)
    cons = [{"type": "ineq",
             "fun": lambda z: np.concatenate([evaluate(z)[1][fin_lo] - lo_g[fin_lo],
                                              hi_g[fin_hi] - evaluate(z)[1][fin_hi]]),
             "jac": lambda z: np.vstack([evaluate(z)[3][fin_lo], -evaluate(z)[3][fin_hi]])}]
    z0 = np.array(x0[:nd], float)
    bounds = list(zip(lbx[:nd], ubx[:nd]))
    if kind == "max":                 # t starts at the worst point, feasible
        z1 = np.concatenate([z0, [0.0]])
        epi = [j for j, r in enumerate(red.ineq) if red.layout.rows[r] is None]
        z0 = np.concatenate([z0, [max(-evaluate(z1)[1][epi])]])
        bounds.append((None, None))
    res = minimize(lambda z: evaluate(z)[0], z0, jac=lambda z: evaluate(z)[2], bounds=bounds,
                   constraints=cons if (fin_lo.any() or fin_hi.any()) else (), method="SLSQP",
                   options={"ftol": min(1e-12, tol * 1e-2), "maxiter": 300})
    z = np.clip(res.x, [b[0] if b[0] is not None else -np.inf for b in bounds],
                [b[1] if b[1] is not None else np.inf for b in bounds])
    f, g, jf, jg, xs = evaluate(z)
    status = _SLSQP_STATUS.get(int(res.status), SolverStatus.OTHER)
    viol = max([0.0] + list(lo_g[fin_lo] - g[fin_lo]) + list(g[fin_hi] - hi_g[fin_hi]))
    if viol > 1e-8:
        status = SolverStatus.INFEASIBLE
    # multipliers (IPOPT's convention: grad f + J^T lam_g + lam_x = 0) on the active set
    act = (fin_lo & (g - lo_g < 1e-7)) | (fin_hi & (hi_g - g < 1e-7))
    lbz, ubz = np.array([b[0] if b[0] is not None else -np.inf for b in bounds]), \
        np.array([b[1] if b[1] is not None else np.inf for b in bounds])
    bact = (z - lbz < 1e-7) | (ubz - z < 1e-7)
    A = np.hstack([jg[act].T, np.eye(z.size)[:, bact]])
    lam = np.linalg.lstsq(A, -jf, rcond=None)[0] if A.size else np.zeros(0)
    g_full, lam_g = np.zeros(len(red.layout.rows)), np.zeros(len(red.layout.rows))
    g_full[red.ineq] = g
    lam_g[red.ineq[act]] = lam[: int(act.sum())]
    lam_x = np.zeros(xs.size)
    idx = np.flatnonzero(bact)
    lam_x[np.where(idx < nd, idx, xs.size - 1)] = lam[int(act.sum()):]
    sol = {"x": ca.DM(xs), "f": ca.DM(f), "g": ca.DM(g_full), "lam_g": ca.DM(lam_g),
           "lam_x": ca.DM(lam_x)}
    return status, int(res.nit), sol


def _param_entry(j: int, p, dvals: dict, segments: int = 1):
    n6 = len(M.PARAMS)
    if j >= n6:                      # a graded rod: lam_0..lam_{S-1}, eta_0..eta_{S-1}
        s_ = j - n6
        key = f"lam[{s_}]" if s_ < segments else f"eta[{s_ - segments}]"
        return dvals.get(key, p[j])
    if segments > 1 and M.PARAMS[j] in ("lam", "eta"):
        return dvals.get(f"{M.PARAMS[j]}[0]", p[j])          # the root's value
    name = M.PARAMS[j]
    if name == "psi0_rad" and "psi0" in dvals:
        return dvals["psi0"] * (math.pi / 180.0)
    if name == "compliance" and "root_stiffness" in dvals:
        return 1.0 / dvals["root_stiffness"]
    if name in dvals:
        return dvals[name]
    return p[j]


def _field(scene: Scene, k: str) -> float:
    """A scene's value of the design variable k (``lam[i]``: segment i of a graded rod)."""
    if "[" in k:
        return scene.segment_values(_base(k))[int(k[len(_base(k)) + 1:-1])]
    return getattr(scene, k)


def _with_design(sc: Scene, dv: dict) -> Scene:
    """The scene with the design values dv (segment values gathered into Segments)."""
    plain = {k: v for k, v in dv.items() if "[" not in k}
    for name in ("lam", "eta"):
        seg = {int(k[len(name) + 1:-1]): v for k, v in dv.items() if k.startswith(name + "[")}
        if seg:
            vals = [seg.get(i, v) for i, v in enumerate(sc.segment_values(name))]
            plain[name] = Segments(sc.breaks, vals)
    return sc.replace(**plain)


def _lengths(scene: Scene) -> tuple:
    """Segment lengths of a graded rod (1 segment of length 1 if uniform)."""
    edges = (0.0,) + scene.breaks + (1.0,)
    return tuple(b - a for a, b in zip(edges, edges[1:]))


def _segment_vary(vary, scene: Scene):
    """`vary` with lam / eta of a graded rod split into one design variable per segment
    (``lam[0]`` ...): one pair bounds every segment, a list of pairs one each."""
    if not scene.breaks or not isinstance(vary, dict):
        return vary
    S = len(scene.breaks) + 1
    out = {}
    for k, b in vary.items():
        if k in ("lam", "eta"):
            per = isinstance(b, (list, tuple)) and len(b) == S and \
                all(isinstance(x, (list, tuple)) for x in b)
            for i in range(S):
                out[f"{k}[{i}]"] = b[i] if per else b
        else:
            out[k] = b
    return out


_MONOTONE = ("increasing", "decreasing")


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


def operating_scenes(scene: Scene, operating_points, specimen) -> list[Scene]:
    if operating_points is None:
        return [scene]
    if not isinstance(operating_points, (list, tuple)) or not operating_points:
        raise InputError("`operating_points` must be a non-empty list of dicts.", argument='operating_points')
    out = []
    for i, op in enumerate(operating_points):
        if not isinstance(op, dict):
            raise InputError(f"`operating_points[{i}]` must be a dict, got {op!r}.", argument='operating_points')
        op = dict(op)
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
    if not isinstance(text, str):
        raise InputError(f"`objective` must be a string like 'mean R', got {text!r}.", argument='objective')
    parts = text.split()
    kind, name = ("mean", parts[0]) if len(parts) == 1 else (parts[0], parts[1]) if len(parts) == 2 \
        else (None, None)
    if kind not in ("mean", "max") or name not in _OBJECTIVE_OUTPUTS:
        raise InputError(f"`objective` must be '<output>', 'mean <output>' or 'max <output>' with "
                         f"an output among {', '.join(_OBJECTIVE_OUTPUTS)}, got {text!r}.", argument='objective')
    if name == "drag" and specimen is None:
        raise InputError("`objective` 'drag' needs a `specimen` (use R for a dimensionless scene).", argument='objective')
    return kind, name


def _starts(scene: Scene, vary, names, n, seed):
    """The base design (clipped into the bounds), then a scrambled lattice of the box."""
    base = []
    for k in names:
        lo, hi = vary[k]
        v = min(max(_field(scene, k), lo), hi)
        base.append(v)
    yield base
    rng = np.random.default_rng(seed)
    for j in range(1, n):
        u = (rng.random(len(names)) + j * 0.618033988749895) % 1.0
        yield [math.exp(math.log(vary[k][0]) + u[i] * (math.log(vary[k][1]) - math.log(vary[k][0])))
               if _base(k) in _LOG_VARS else vary[k][0] + u[i] * (vary[k][1] - vary[k][0])
               for i, k in enumerate(names)]


def _initial_point(tr, ops, names, x0d, disc, dyn=None):
    """Forward solves at the start design, on the design's model: the NLP's warm start (and,
    with a stability constraint, the lowest mode of each point: eigenvectors, omega^2, and the
    eigenvectors again as the normalising references).  Returns (x0, xref or None)."""
    parts = [np.array([_scale(k, float(v)) for k, v in zip(names, x0d)])]
    dv = dict(zip(names, x0d))
    ws = []
    for sc in ops:
        sci = _with_design(sc, dv)
        eq = solve(sci, disc=disc, error_estimate=False, tol=None, check_stability=False)
        if eq.variant == tr.variant:
            w = np.asarray(eq.w)
        else:  # the design may need a larger model than this scene alone
            w, _ = solve_from(tr, sci, to_variant(eq.transcription, eq.w, tr, sci.psi0), "auto")
        ws.append(w)
        parts.append(np.asarray(w))
    if dyn is None:
        return np.concatenate(parts), None
    modes = [lowest_mode(tr, _with_design(sc, dv), w, dyn) for sc, w in zip(ops, ws)]
    vecs = [v for _, v in modes]
    return np.concatenate(parts + vecs + [np.array([om2 for om2, _ in modes])]), vecs


def _infeasible_message(results, tags, lbg, ubg) -> str:
    if not results:
        return ("no start of the design could even be solved forward; check the bounds of "
                "`vary` and the operating points.")
    parts = []
    for st, _, sol, _, _ in results:
        gv = sol["g"].full().ravel()
        worst, wv = None, 0.0
        for j, tag in enumerate(tags):
            if tag is None:
                continue
            viol = max(lbg[j] - gv[j], gv[j] - ubg[j], 0.0)
            if viol > wv:
                worst, wv = tag, viol
        where = (f"; most violated: {worst[0]!r}" + (f" at point {worst[1]}" if worst[1] is not None
                                                     else "") + f" (by {wv:.3g})") if worst else ""
        parts.append(f"{st}{where}")
    return ("the design problem has no feasible solution or the optimiser (IPOPT, or SLSQP for "
            "method='reduced') failed at every start: "
            + "; ".join(parts) + ". Loosen that constraint, widen the bounds of `vary`, or add starts.")
