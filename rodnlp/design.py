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

import ast
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from . import model as M
from .collocation import OUTPUTS, Discretisation, param_vector, transcription
from .errors import InputError, SolveError
from .scene import Scene, Specimen
from .solvers import _check_disc, finish, solve

__all__ = ["design", "DesignResult", "DESIGN_VARIABLES"]

DESIGN_VARIABLES = ("lam", "eta", "psi0", "root_stiffness")
_LOG_VARS = ("eta", "root_stiffness")
_OBJECTIVE_OUTPUTS = ("R", "x_tip", "y_tip", "z_tip", "root_torque", "root_twist", "drag")


# ---------------------------------------------------------------------------
# A small, safe expression language for objectives and constraints
# ---------------------------------------------------------------------------
_BINOPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
           ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
           ast.Pow: lambda a, b: a ** b}
_FUNCS = {"abs": ca.fabs, "sqrt": ca.sqrt, "log": ca.log, "exp": ca.exp}


def _compile(text: str, names: set[str], what: str):
    """Parse ``text`` into a function env -> casadi expression, allowing the given names,
    numbers, + - * / **, abs/sqrt/log/exp and name[i] (an operating point's value)."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise InputError(f"{what} {text!r} is not a valid expression.") from None

    def build(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            v = float(node.value)
            return lambda env, i: v
        if isinstance(node, ast.Name):
            if node.id not in names:
                raise InputError(f"{what} {text!r}: unknown name {node.id!r}; known: "
                                 f"{', '.join(sorted(names))}.")
            return lambda env, i, n=node.id: env(n, i)
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
            idx = node.slice
            if not (isinstance(idx, ast.Constant) and isinstance(idx.value, int)):
                raise InputError(f"{what} {text!r}: an index must be a whole number.")
            inner = build(node.value)
            return lambda env, i, k=idx.value, f=inner: f(env, k)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            a, b, op = build(node.left), build(node.right), _BINOPS[type(node.op)]
            return lambda env, i: op(a(env, i), b(env, i))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            a = build(node.operand)
            s = -1.0 if isinstance(node.op, ast.USub) else 1.0
            return lambda env, i: s * a(env, i)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in _FUNCS and len(node.args) == 1 and not node.keywords:
            a, fn = build(node.args[0]), _FUNCS[node.func.id]
            return lambda env, i: fn(a(env, i))
        raise InputError(f"{what} {text!r}: only numbers, names, + - * / **, and "
                         "abs/sqrt/log/exp are allowed.")

    return build(tree.body)


def _uses_outputs(text: str) -> tuple[bool, set[int]]:
    tree = ast.parse(text.strip(), mode="eval")
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    idx = {n.slice.value for n in ast.walk(tree)
           if isinstance(n, ast.Subscript) and isinstance(n.slice, ast.Constant)}
    return bool(used & set(_OBJECTIVE_OUTPUTS)), idx


@dataclass
class _Constraint:
    text: str
    lhs: str
    sense: str      # "<=" or ">="
    bound: float


def _parse_constraint(text: str) -> _Constraint:
    if not isinstance(text, str):
        raise InputError(f"each constraint must be a string like 'z_tip >= 0.5', got {text!r}.")
    for sense in ("<=", ">="):
        if sense in text:
            lhs, rhs = text.split(sense, 1)
            try:
                bound = float(rhs)
            except ValueError:
                raise InputError(f"constraint {text!r}: the right-hand side must be a number.") from None
            if not math.isfinite(bound):
                raise InputError(f"constraint {text!r}: the bound must be finite.")
            return _Constraint(text.strip(), lhs.strip(), sense, bound)
    raise InputError(f"constraint {text!r} must contain '<=' or '>=' (e.g. 'z_tip >= 0.5').")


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
                         f"variables among {', '.join(DESIGN_VARIABLES)}.")
    out = {}
    for k, b in vary.items():
        if k not in DESIGN_VARIABLES:
            raise InputError(f"`vary`: unknown design variable {k!r}; choose among "
                             f"{', '.join(DESIGN_VARIABLES)}.")
        try:
            lo, hi = (float(b[0]), float(b[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"`vary[{k!r}]` must be a pair (lower, upper), got {b!r}.") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"`vary[{k!r}]` must have finite lower < upper, got {b!r}.")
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
        Output constraints without an index hold at every operating point.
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
        raise InputError(f"`scene` must be a rodnlp.Scene, got {type(scene).__name__}.")
    vary = _check_vary(vary)
    disc = _check_disc(disc)
    if not isinstance(starts, int) or starts < 1:
        raise InputError(f"`starts` must be a whole number >= 1, got {starts!r}.")
    ops = _operating_scenes(scene, operating_points, specimen)
    K = len(ops)
    if weights is None:
        weights = [1.0 / K] * K
    if len(weights) != K or any((not math.isfinite(w)) or w < 0 for w in weights) or sum(weights) <= 0:
        raise InputError(f"`weights` must be {K} non-negative numbers, got {weights!r}.")
    wts = [w / sum(weights) for w in weights]
    kind, out_name = _parse_objective(objective, specimen)
    cons = [_parse_constraint(c) for c in constraints]

    # one model variant for every point and every design: the largest any of them needs
    variant = M.Variant(
        spatial=any((not s.planar) for s in ops) or "psi0" in vary or
        ("lam" in vary and any(s.psi0 != 0 for s in ops)),
        weight=any(s.weight > 0 for s in ops),
        spring=("root_stiffness" in vary) or any(not s.rigid_root for s in ops))
    tr = transcription(variant, disc)

    names = list(vary)
    key = (variant, disc, K, tuple(names), tuple((c.lhs, c.sense) for c in cons), kind, out_name,
           specimen is not None, tol)
    nlp = _NLP_CACHE.get(key)
    if nlp is None:
        nlp = _build_nlp(tr, K, names, cons, kind, out_name, specimen is not None, tol)
        if len(_NLP_CACHE) >= 16:
            _NLP_CACHE.pop(next(iter(_NLP_CACHE)))
        _NLP_CACHE[key] = nlp
    solver, tags, xs_n = nlp["solver"], nlp["tags"], nlp["n_x"]
    lbg, ubg = [], []
    for tag, sense_row in zip(tags, nlp["rows"]):
        if sense_row is None:            # equality (collocation) or epigraph rows
            lbg.append(0.0)
            ubg.append(0.0 if tag == "eq" else ca.inf)
            continue
        c = cons[sense_row]
        lbg.append(-ca.inf if c.sense == "<=" else c.bound)
        ubg.append(c.bound if c.sense == "<=" else ca.inf)
    # the cached NLP may have been built for other bounds: label rows with today's texts
    tags = [(cons[r].text, t[1]) if r is not None else None for t, r in zip(tags, nlp["rows"])]
    # parameters: the six scene parameters of each point, its drag factor, the weights
    P = []
    for sc in ops:
        P += list(param_vector(sc))
    P += [specimen.drag_scale * specimen.speed(sc.cauchy) ** 2 if specimen is not None else 0.0
          for sc in ops]
    P += wts
    P = np.array(P, float)

    lbx = np.full(xs_n, -np.inf)
    ubx = np.full(xs_n, np.inf)
    for i, k in enumerate(names):
        lo, hi = vary[k]
        lbx[i], ubx[i] = _scale(k, lo), _scale(k, hi)

    t0 = time.process_time()
    results = []
    for x0d in _starts(scene, vary, names, starts, seed):
        try:
            x0 = _initial_point(tr, ops, names, x0d, disc)
        except SolveError:
            continue
        if kind == "max":
            x0 = np.concatenate([x0, [0.0]])
        sol = solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=np.array(lbg, float), ubg=np.array(ubg, float))
        st = solver.stats()
        results.append((st, sol))
    cpu = time.process_time() - t0
    ok = [(st, sol) for st, sol in results
          if st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
    if not ok:
        raise SolveError(_infeasible_message(results, tags, lbg, ubg), stage="ipopt",
                         scene=scene, details={"statuses": [st["return_status"] for st, _ in results]})
    st, sol = min(ok, key=lambda r: float(r[1]["f"]))
    x = sol["x"].full().ravel()
    # IPOPT may step a hair outside a bound (bound_relax_factor); the design is clipped back
    dsol = {k: min(max(float(_unscale(k, float(x[i]))), vary[k][0]), vary[k][1])
            for i, k in enumerate(names)}
    # equilibria at the optimum, verified and with error estimates
    eqs = []
    for i, sc in enumerate(ops):
        sci = sc.replace(**dsol)
        wi = x[len(names) + i * tr.n_w: len(names) + (i + 1) * tr.n_w]
        from .solvers import solve_verified
        tri, wv, stats = solve_verified(tr, sci, wi, "auto")
        eqs.append(finish(tri, sci, wv, stats, method="auto", error_estimate=True, tol=None))
    gv = sol["g"].full().ravel()
    lam_g = sol["lam_g"].full().ravel()
    rows = []
    for j, tag in enumerate(tags):
        if tag is None:
            continue
        text, i = tag
        c = cons[nlp["rows"][j]]
        slack = (c.bound - gv[j]) if c.sense == "<=" else (gv[j] - c.bound)
        rows.append(dict(constraint=text, point=i, value=gv[j], bound=c.bound, slack=slack,
                         active=bool(slack < 1e-7), multiplier=-lam_g[j]))
    cdf = pd.DataFrame(rows, columns=["constraint", "point", "value", "bound", "slack", "active",
                                      "multiplier"])
    lam_x = sol["lam_x"].full().ravel()
    brows = []
    for i, k in enumerate(names):
        lo, hi = vary[k]
        v = dsol[k]
        # chain rule from the scaled axis: d f*/d bound = -lam_x / (d bound_scaled / d bound)
        dscale = (1.0 / v) if k in _LOG_VARS else 1.0
        for side, b in (("lower", lo), ("upper", hi)):
            active = abs(_scale(k, b) - x[i]) < 1e-7
            mult = -lam_x[i] * dscale if active else 0.0
            brows.append(dict(variable=k, side=side, bound=b, active=bool(active), multiplier=mult))
    stats = {"status": st["return_status"], "iterations": int(st["iter_count"]),
             "cpu_s": cpu, "starts": len(results),
             "start_objectives": [float(s["f"]) if r["return_status"] in
                                  ("Solve_Succeeded", "Solved_To_Acceptable_Level") else math.nan
                                  for r, s in results],
             "variant": variant.name}
    return DesignResult(dsol, float(sol["f"]), eqs, cdf, pd.DataFrame(brows), stats)


_NLP_CACHE: dict = {}
"""Built design NLPs by structure (model, mesh, points, variables, constraint shapes,
objective): bounds, scene values and weights are runtime inputs, so a Pareto study or
a repeated design reuses the built solver."""


def _build_nlp(tr, K, names, cons, kind, out_name, has_specimen, tol) -> dict:
    """The simultaneous NLP: x = [design, w_0..w_{K-1}(, t)], p = [p_0..p_{K-1}, drag, weights]."""
    npar = len(M.PARAMS)
    xd = ca.SX.sym("design", len(names))
    Pp = ca.SX.sym("p", K * npar + 2 * K)
    dvals = {k: _unscale(k, xd[i]) for i, k in enumerate(names)}
    W = [ca.SX.sym(f"w{i}", tr.n_w) for i in range(K)]
    g, tags, rows = [], [], []
    outs = []
    for i in range(K):
        pi = Pp[i * npar:(i + 1) * npar]
        p = ca.vertcat(*[_param_entry(j, pi, dvals) for j in range(npar)])
        g.append(tr.G(W[i], p))
        tags += ["eq"] * tr.n_w
        rows += [None] * tr.n_w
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
            raise InputError(f"operating point index {i} out of range (there are {K}).")
        if name not in outs[i]:
            raise InputError(f"{name!r} is not available (drag needs a specimen).")
        return outs[i][name]

    for ci, c in enumerate(cons):
        f = _compile(c.lhs, allowed, "constraint")
        uses, idx = _uses_outputs(c.lhs)
        for i in (sorted(idx) if idx else (range(K) if uses else [None])):
            g.append(f(env, i))
            tags.append((c.text, i))
            rows.append(ci)
    fi = [outs[i][out_name] for i in range(K)]
    wts = Pp[K * npar + K:]
    if kind == "max":
        t = ca.SX.sym("t")
        obj = t
        for i in range(K):
            g.append(t - fi[i])
            tags.append("epi")
            rows.append(None)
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
    return {"solver": solver, "tags": tags, "rows": rows, "n_x": int(xs.numel())}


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
        raise InputError("`operating_points` must be a non-empty list of dicts.")
    out = []
    for i, op in enumerate(operating_points):
        if not isinstance(op, dict):
            raise InputError(f"`operating_points[{i}]` must be a dict, got {op!r}.")
        op = dict(op)
        if "U" in op:
            if specimen is None:
                raise InputError(f"`operating_points[{i}]`: 'U' needs a specimen.")
            op["cauchy"] = specimen.cauchy(op.pop("U"))
        bad = set(op) - set(scene.as_dict())
        if bad:
            raise InputError(f"`operating_points[{i}]`: unknown field(s) {sorted(bad)}.")
        out.append(scene.replace(**op))
    return out


def _parse_objective(text: str, specimen):
    if not isinstance(text, str):
        raise InputError(f"`objective` must be a string like 'mean R', got {text!r}.")
    parts = text.split()
    kind, name = ("mean", parts[0]) if len(parts) == 1 else (parts[0], parts[1]) if len(parts) == 2 \
        else (None, None)
    if kind not in ("mean", "max") or name not in _OBJECTIVE_OUTPUTS:
        raise InputError(f"`objective` must be '<output>', 'mean <output>' or 'max <output>' with "
                         f"an output among {', '.join(_OBJECTIVE_OUTPUTS)}, got {text!r}.")
    if name == "drag" and specimen is None:
        raise InputError("`objective` 'drag' needs a `specimen` (use R for a dimensionless scene).")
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
    from .solvers import solve_w, to_variant
    parts = [np.array([_scale(k, float(v)) for k, v in zip(names, x0d)])]
    dv = dict(zip(names, x0d))
    for sc in ops:
        sci = sc.replace(**dv)
        eq = solve(sci, disc=disc, error_estimate=False, tol=None)
        if eq.variant == tr.variant:
            w = eq.w
        else:  # the design may need a larger model than this scene alone
            w, _ = solve_w(tr, sci, to_variant(eq.transcription, eq.w, tr), "auto")
        parts.append(np.asarray(w))
    return np.concatenate(parts)


def _infeasible_message(results, tags, lbg, ubg) -> str:
    if not results:
        return ("no start of the design could even be solved forward; check the bounds of "
                "`vary` and the operating points.")
    parts = []
    for st, sol in results:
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
        parts.append(f"{st['return_status']}{where}")
    return ("the design problem has no feasible solution or IPOPT failed at every start: "
            + "; ".join(parts) + ". Loosen that constraint, widen the bounds of `vary`, or add starts.")
