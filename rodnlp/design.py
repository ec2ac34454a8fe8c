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
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from . import model as M
from .collocation import OUTPUTS, Discretisation, Transcription, param_vector, transcription
from .core import check_disc, finish, solve_from, solve_verified, to_variant
from .errors import InputError, SolveError, SolverStatus, Stage
from .expressions import Constraint, compile_expression, names_used, parse_constraint
from .scene import Scene, Specimen
from .solvers import solve

__all__ = ["design", "DesignResult", "DESIGN_VARIABLES"]

DESIGN_VARIABLES = ("lam", "eta", "psi0", "root_stiffness")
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
        IPOPT status, iterations, CPU time, number of starts, objective of every start.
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
                 f"({self.stats['status']}, {self.stats['iterations']} IPOPT iterations, "
                 f"best of {self.stats['starts']} starts, {self.stats['cpu_s']:.2f} s CPU)"]
        for i, eq in enumerate(self.equilibria):
            lines.append(f"  point {i}: C_Y = {eq.scene.cauchy:g}: R = {eq.R:.6g}, tip = "
                         f"({eq.x_tip:.4g}, {eq.y_tip:.4g}, {eq.z_tip:.4g}), root twist = "
                         f"{eq.root_twist:.4g}")
        act = self.constraints[self.constraints["active"]]
        for r in act.itertuples():
            lines.append(f"  active: {r.constraint} at point {r.point}  (d objective / d bound = "
                         f"{r.multiplier:.4g})")
        for r in self.bounds[self.bounds["active"]].itertuples():
            lines.append(f"  at its {r.side} bound: {r.variable} = {r.bound:g}  (d objective / d bound"
                         f" = {r.multiplier:.4g})")
        return "\n".join(lines)


# ---------------------------------------------------------------------------
# The design NLP
# ---------------------------------------------------------------------------
def _check_vary(vary) -> dict[str, tuple[float, float]]:
    if not isinstance(vary, dict) or not vary:
        raise InputError("`vary` must be a non-empty dict {name: (lower, upper)} of design "
                         f"variables among {', '.join(DESIGN_VARIABLES)}.", argument='vary')
    out = {}
    for k, b in vary.items():
        if k not in DESIGN_VARIABLES:
            raise InputError(f"`vary`: unknown design variable {k!r}; choose among "
                             f"{', '.join(DESIGN_VARIABLES)}.", argument='vary')
        try:
            lo, hi = (float(b[0]), float(b[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"`vary[{k!r}]` must be a pair (lower, upper), got {b!r}.", argument='vary') from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"`vary[{k!r}]` must have finite lower < upper, got {b!r}.", argument='vary')
        # the bounds must be valid scene values
        Scene(**{k: lo}), Scene(**{k: hi})
        out[k] = (lo, hi)
    return out


def _scale(k: str, v):
    return ca.log(v) if k in _LOG_VARS and not isinstance(v, float) else (math.log(v) if k in _LOG_VARS else v)


def _unscale(k: str, x):
    if k in _LOG_VARS:
        return ca.exp(x) if not isinstance(x, float) else math.exp(x)
    return x


def design(scene: Scene, vary: dict, *, operating_points: list[dict] | None = None,
           objective: str = "R", constraints: list[str] | tuple = (),
           specimen: Specimen | None = None, disc: Discretisation | None = None,
           starts: int = 3, weights: list[float] | None = None, tol: float = 1e-10,
           seed: int = 0) -> DesignResult:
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
        is :mod:`rodnlp.expressions`.
    specimen : Specimen, optional
        Makes ``drag`` and ``U`` available; lam and eta then vary (EI_x) and GJ at fixed (EI)_y.
    disc : Discretisation, optional
    starts : int
        Number of starts (the base design, then deterministic quasi-random ones).
    weights : list of float, optional
        Weights of the mean objective (default equal).
    tol : float
        IPOPT tolerance.

    Returns
    -------
    DesignResult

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
    vary = _check_vary(vary)
    disc = check_disc(disc)
    if not isinstance(starts, int) or starts < 1:
        raise InputError(f"`starts` must be a whole number >= 1, got {starts!r}.", argument="starts")
    ops = _operating_scenes(scene, operating_points, specimen)
    wts = _weights(weights, len(ops))
    kind, out_name = _parse_objective(objective, specimen)
    cons = [parse_constraint(c) for c in constraints]
    names = tuple(vary)
    tr = transcription(_design_variant(ops, vary), disc)
    nlp = _design_nlp(tr, len(ops), names, tuple((c.lhs, c.sense) for c in cons), kind, out_name,
                      specimen is not None, tol)
    lbg, ubg = nlp.bounds(cons)
    P = _parameters(ops, specimen, wts)
    lbx, ubx = np.full(nlp.n_x, -np.inf), np.full(nlp.n_x, np.inf)
    for i, k in enumerate(names):
        lbx[i], ubx[i] = _scale(k, vary[k][0]), _scale(k, vary[k][1])

    t0 = time.process_time()
    results = []
    for x0d in _starts(scene, vary, names, starts, seed):
        try:
            x0 = _initial_point(tr, ops, names, x0d, disc)
        except SolveError:
            continue
        if kind == "max":
            x0 = np.concatenate([x0, [0.0]])
        sol = nlp.solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        results.append((SolverStatus.parse(nlp.solver.stats()["return_status"]),
                        int(nlp.solver.stats()["iter_count"]), sol))
    cpu = time.process_time() - t0
    tags = nlp.labels(cons)
    ok = [r for r in results if r[0].ok]
    if not ok:
        raise SolveError(_infeasible_message(results, tags, lbg, ubg), stage=Stage.IPOPT, scene=scene,
                         details={"statuses": [str(st) for st, _, _ in results]})
    status, iters, sol = min(ok, key=lambda r: float(r[2]["f"]))
    x = sol["x"].full().ravel()
    # IPOPT may step a hair outside a bound (bound_relax_factor); the design is clipped back
    dsol = {k: min(max(float(_unscale(k, float(x[i]))), vary[k][0]), vary[k][1])
            for i, k in enumerate(names)}
    eqs = _verified_equilibria(tr, ops, dsol, x, len(names))
    cdf = _constraint_table(sol, tags, cons, nlp.rows)
    bdf = _bound_table(sol, x, names, vary, dsol)
    stats = {"status": status, "iterations": iters, "cpu_s": cpu, "starts": len(results),
             "start_objectives": [float(s["f"]) if st.ok else math.nan for st, _, s in results],
             "variant": tr.variant.name}
    return DesignResult(dsol, float(sol["f"]), eqs, cdf, bdf, stats)


def _weights(weights, K: int) -> list[float]:
    if weights is None:
        return [1.0 / K] * K
    try:
        ws = [float(w) for w in weights]
    except (TypeError, ValueError):
        ws = []
    if len(ws) != K or any((not math.isfinite(w)) or w < 0 for w in ws) or sum(ws) <= 0:
        raise InputError(f"`weights` must be {K} non-negative numbers, got {weights!r}.",
                         argument="weights")
    return [w / sum(ws) for w in ws]


def _design_variant(ops: list[Scene], vary: dict) -> M.Variant:
    """One model variant for every point and every design: the largest any of them needs."""
    return M.Variant(
        spatial=any((not s.planar) for s in ops) or "psi0" in vary or
        ("lam" in vary and any(s.psi0 != 0 for s in ops)),
        weight=any(s.weight > 0 for s in ops),
        spring=("root_stiffness" in vary) or any(not s.rigid_root for s in ops))


def _parameters(ops: list[Scene], specimen, wts) -> np.ndarray:
    """The NLP parameters: the six scene parameters of each point, its drag factor, the weights."""
    P = []
    for sc in ops:
        P += list(param_vector(sc))
    P += [specimen.drag_scale * specimen.speed(sc.cauchy) ** 2 if specimen is not None else 0.0
          for sc in ops]
    P += list(wts)
    return np.array(P, float)


def _verified_equilibria(tr: Transcription, ops, dsol, x, nd: int) -> list:
    """The equilibria at the optimum, re-verified and with error estimates."""
    eqs = []
    for i, sc in enumerate(ops):
        sci = sc.replace(**dsol)
        wi = x[nd + i * tr.n_w: nd + (i + 1) * tr.n_w]
        tri, wv, stats = solve_verified(tr, sci, wi, "auto")
        eqs.append(finish(tri, sci, wv, stats, method="auto", error_estimate=True, tol=None))
    return eqs


def _constraint_table(sol, tags, cons, rows) -> pd.DataFrame:
    gv = sol["g"].full().ravel()
    lam_g = sol["lam_g"].full().ravel()
    out = []
    for j, tag in enumerate(tags):
        if tag is None:
            continue
        text, i = tag
        c = cons[rows[j]]
        slack = (c.bound - gv[j]) if c.sense == "<=" else (gv[j] - c.bound)
        out.append(dict(constraint=text, point=i, value=gv[j], bound=c.bound, slack=slack,
                        active=bool(slack < 1e-7), multiplier=-lam_g[j]))
    return pd.DataFrame(out, columns=["constraint", "point", "value", "bound", "slack", "active",
                                      "multiplier"])


def _bound_table(sol, x, names, vary, dsol) -> pd.DataFrame:
    lam_x = sol["lam_x"].full().ravel()
    out = []
    for i, k in enumerate(names):
        lo, hi = vary[k]
        v = dsol[k]
        # chain rule from the scaled axis: d f*/d bound = -lam_x / (d bound_scaled / d bound)
        dscale = (1.0 / v) if k in _LOG_VARS else 1.0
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
    n_x: int

    def bounds(self, cons: list[Constraint]) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg for today's constraint bounds."""
        lbg, ubg = [], []
        for r, eq in zip(self.rows, self.equality):
            if r is None:            # collocation rows (== 0) or epigraph rows (>= 0)
                lbg.append(0.0)
                ubg.append(0.0 if eq else ca.inf)
                continue
            c = cons[r]
            lbg.append(-ca.inf if c.sense == "<=" else c.bound)
            ubg.append(c.bound if c.sense == "<=" else ca.inf)
        return np.array(lbg, float), np.array(ubg, float)

    def labels(self, cons: list[Constraint]) -> list:
        """Per row: (constraint text, point) for user constraints, None otherwise."""
        return [(cons[r].text, i) if r is not None else None for r, i in zip(self.rows, self.points)]


@functools.lru_cache(maxsize=16)
def _design_nlp(tr, K, names, shapes, kind, out_name, has_specimen, tol) -> DesignNLP:
    """Build the simultaneous NLP (cached: see :class:`DesignNLP`)."""
    npar = len(M.PARAMS)
    xd = ca.SX.sym("design", len(names))
    Pp = ca.SX.sym("p", K * npar + 2 * K)
    dvals = {k: _unscale(k, xd[i]) for i, k in enumerate(names)}
    W = [ca.SX.sym(f"w{i}", tr.n_w) for i in range(K)]
    g, rows, points, equality = [], [], [], []
    outs = []
    for i in range(K):
        pi = Pp[i * npar:(i + 1) * npar]
        p = ca.vertcat(*[_param_entry(j, pi, dvals) for j in range(npar)])
        g.append(tr.G(W[i], p))
        rows += [None] * tr.n_w
        points += [None] * tr.n_w
        equality += [True] * tr.n_w
        y = tr.outputs(W[i], p)
        o = {k: y[j] for j, k in enumerate(OUTPUTS)}
        if has_specimen:
            o["drag"] = o["R"] * Pp[K * npar + i]
        outs.append(o)
    allowed = set(names) | (set(_OBJECTIVE_OUTPUTS) if has_specimen else set(OUTPUTS))

    def env(name, i):
        if name in dvals:
            return dvals[name]
        if not 0 <= i < K:
            raise InputError(f"operating point index {i} out of range (there are {K}).",
                             argument="constraints")
        if name not in outs[i]:
            raise InputError(f"{name!r} is not available (drag needs a specimen).",
                             argument="constraints")
        return outs[i][name]

    for ci, (lhs, _) in enumerate(shapes):
        f = compile_expression(lhs, allowed, "constraint")
        used, idx = names_used(lhs)
        uses_outputs = bool(used & set(_OBJECTIVE_OUTPUTS))
        for i in (sorted(idx) if idx else (range(K) if uses_outputs else [None])):
            g.append(f(env, i))
            rows.append(ci)
            points.append(i)
            equality.append(False)
    fi = [outs[i][out_name] for i in range(K)]
    wts = Pp[K * npar + K:]
    if kind == "max":
        t = ca.SX.sym("t")
        obj = t
        for i in range(K):
            g.append(t - fi[i])
            rows.append(None)
            points.append(None)
            equality.append(False)
        xs = ca.vertcat(xd, *W, t)
    else:
        obj = sum(wts[i] * fi[i] for i in range(K))
        xs = ca.vertcat(xd, *W)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 500,
            "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0,
            # AMF ordering: 1.5x faster than MUMPS's automatic choice on these KKT systems,
            # whose design columns couple every collocation block (studies/bench_design.py)
            "ipopt.mumps_pivot_order": 2, "error_on_fail": False}
    solver = ca.nlpsol("design", "ipopt", {"x": xs, "p": Pp, "f": obj, "g": ca.vertcat(*g)}, opts)
    return DesignNLP(solver, tuple(rows), tuple(points), tuple(equality), int(xs.numel()))


def _param_entry(j: int, p, dvals: dict):
    name = M.PARAMS[j]
    if name == "psi0_rad" and "psi0" in dvals:
        return dvals["psi0"] * (math.pi / 180.0)
    if name == "compliance" and "root_stiffness" in dvals:
        return 1.0 / dvals["root_stiffness"]
    if name in dvals:
        return dvals[name]
    return p[j]


def _operating_scenes(scene: Scene, operating_points, specimen) -> list[Scene]:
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


def _parse_objective(text: str, specimen):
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
        v = min(max(getattr(scene, k), lo), hi)
        base.append(v)
    yield base
    rng = np.random.default_rng(seed)
    for j in range(1, n):
        u = (rng.random(len(names)) + j * 0.618033988749895) % 1.0
        yield [math.exp(math.log(vary[k][0]) + u[i] * (math.log(vary[k][1]) - math.log(vary[k][0])))
               if k in _LOG_VARS else vary[k][0] + u[i] * (vary[k][1] - vary[k][0])
               for i, k in enumerate(names)]


def _initial_point(tr, ops, names, x0d, disc):
    """Forward solves at the start design, on the design's model: the NLP's warm start."""
    parts = [np.array([_scale(k, float(v)) for k, v in zip(names, x0d)])]
    dv = dict(zip(names, x0d))
    for sc in ops:
        sci = sc.replace(**dv)
        eq = solve(sci, disc=disc, error_estimate=False, tol=None)
        if eq.variant == tr.variant:
            w = eq.w
        else:  # the design may need a larger model than this scene alone
            w, _ = solve_from(tr, sci, to_variant(eq.transcription, eq.w, tr), "auto")
        parts.append(np.asarray(w))
    return np.concatenate(parts)


def _infeasible_message(results, tags, lbg, ubg) -> str:
    if not results:
        return ("no start of the design could even be solved forward; check the bounds of "
                "`vary` and the operating points.")
    parts = []
    for st, _, sol in results:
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
    return ("the design problem has no feasible solution or IPOPT failed at every start: "
            + "; ".join(parts) + ". Loosen that constraint, widen the bounds of `vary`, or add starts.")
