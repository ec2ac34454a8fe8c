"""The symbols of a design problem, shared by the simultaneous NLP and the reduced method.

x = [design (scaled), w_0 .. w_{K-1} (the collocation unknowns of every operating point),
(eigenpairs of the tracked modes), (t, the epigraph of a max objective)];
p = [p_0 .. p_{K-1} (each point's NLP parameters), drag factors, weights, (the references
that normalise the tracked eigenvectors)].  Each point contributes a copy of the collocation
equations G(w_i, p_i(design)) = 0; the user's constraints are inequalities (their rows are
kept in :class:`Rows`), the objective is R (or the drag of a specimen) at one point, the mean
over the points, or the worst point through t >= f_i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import InputError
from ...model import equations as M
from ...model.layout import LOCAL_PARAMS, parse_segment
from ...numerics.collocation import OUTPUTS
from ...numerics.problem import Problem
from .expressions import Constraint, compile_expression, names_used
from .spec import OBJECTIVE_OUTPUTS, DesignSpec, base_name, unscale

__all__ = ["Rows", "Symbols", "design_problem", "design_variant", "parameters", "tip_reference"]


@dataclass(frozen=True)
class Rows:
    """Which row of the constraint vector g is what (shared by both methods)."""

    rows: tuple
    """Per row: the index of its user constraint, or None (equilibria, eigenpairs, epigraph)."""
    points: tuple
    """Per row: the operating point a user constraint holds at (None otherwise)."""
    equality: tuple
    """Per row: True for the collocation (and eigenpair) equations; the rest are inequalities."""
    squared: tuple
    """Per row: True where ``omega_1 >= b`` is posed as omega_1^2 >= b^2."""

    def bounds(self, cons: list[Constraint]) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg for the constraints' bounds (bounds are runtime inputs of a built problem)."""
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
class Symbols:
    """The symbols of one design problem."""

    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    design: ca.SX
    equilibria: list    # G_i(w_i, p_i(design)) per point
    rows: Rows


def design_variant(spec: DesignSpec) -> M.Variant:
    """One model variant for every point and every design: the largest any of them needs (the
    3-D model with weight and positions when stability is constrained: the dynamics need it)."""
    ops, vary = spec.ops, {base_name(k) for k in spec.vary}
    spring = ("root_stiffness" in vary) or any(not s.rigid_root for s in ops)
    if spec.stab:
        return M.Variant(spatial=True, weight=True, spring=spring, positions=True)
    return M.Variant(spatial=any((not s.planar) for s in ops) or "psi0" in vary or
                     ("lam" in vary and any(s.psi0 != 0 for s in ops)),
                     weight=any(s.weight > 0 for s in ops), spring=spring)


def parameters(pb: Problem, spec: DesignSpec, xref=None) -> np.ndarray:
    """The NLP parameters: every point's parameter vector, its drag factor, the weights (and the
    references that normalise the tracked eigenvectors)."""
    P = []
    for sc in spec.ops:
        P += list(pb.params(sc))
    sp = spec.specimen
    P += [sp.drag_scale * sp.speed(sc.cauchy) ** 2 if sp is not None else 0.0 for sc in spec.ops]
    P += list(spec.weights)
    out = np.array(P, float)
    return out if xref is None else np.concatenate([out] + [tip_reference(pb, v) for v in xref])


def tip_reference(pb: Problem, v: np.ndarray) -> np.ndarray:
    """The normalising reference of a tracked eigenvector: its tip-node entries, scaled so that
    ref . v_tip = 1."""
    t = v[pb.tr.tip]
    return t / np.dot(t, t)


def _point_params(pb: Problem, pi, dvals: dict):
    """A point's parameter vector with the design variables put in (stored forms: psi0 in
    radians, the root spring as its compliance; a graded rod's lam[0] / eta[0] also as the
    root segment's local copy)."""
    pl = pb.layout.params
    entries = [pi[j] for j in range(pl.size)]
    for k, v in dvals.items():
        stored = v * (math.pi / 180.0) if k == "psi0" else (1.0 / v if k == "root_stiffness" else v)
        entries[pl.index(k)] = stored
        base, seg = parse_segment(k)
        if pl.graded and seg == 0:
            entries[LOCAL_PARAMS.index(base)] = stored
    return ca.vertcat(*entries)


class _Builder:
    """Collects the rows of g with their bookkeeping."""

    def __init__(self) -> None:
        self.g, self.rows, self.points, self.equality, self.squared = [], [], [], [], []

    def add(self, expr, row, point, eq, sq=False, count=1) -> None:
        self.g.append(expr)
        self.rows.extend([row] * count)
        self.points.extend([point] * count)
        self.equality.extend([eq] * count)
        self.squared.extend([sq] * count)

    def done(self) -> Rows:
        return Rows(tuple(self.rows), tuple(self.points), tuple(self.equality), tuple(self.squared))


def design_problem(pb: Problem, spec: DesignSpec) -> Symbols:
    """Objective and constraints of a design.  With a stability constraint each point also
    carries the eigenpair (x_i, omega_i^2) of its tracked mode:
    J(w_i) x_i + omega_i^2 M(w_i) x_i = 0, normalised at the tip node: x_ref,i . x_i,tip = 1."""
    tr, K, names, stab = pb.tr, len(spec.ops), spec.names, spec.stab
    npar, n = tr.n_p, tr.variant.n_state
    xd = ca.SX.sym("design", len(names))
    Pp = ca.SX.sym("p", K * npar + 2 * K + (K * n if stab else 0))
    dvals = {k: unscale(k, xd[i]) for i, k in enumerate(names)}
    W = [ca.SX.sym(f"w{i}", tr.n_w) for i in range(K)]
    X = [ca.SX.sym(f"x{i}", tr.n_w) for i in range(K)] if stab else []
    Om2 = ca.SX.sym("omega2", K) if stab else None
    b = _Builder()
    outs, eqs = [], []
    if stab:
        Mx = pb.mass_action(spec.dynamics)
        xs = ca.SX.sym("xs", tr.n_w)
        jt = ca.Function("jtimes", [tr.w_sym, tr.p_sym, xs], [ca.jtimes(tr.g_sym, tr.w_sym, xs)])
    for i in range(K):
        p = _point_params(pb, Pp[i * npar:(i + 1) * npar], dvals)
        Gi = tr.G(W[i], p)
        eqs.append(Gi)
        b.add(Gi, None, None, True, count=tr.n_w)
        if stab:
            # normalised on the tip node only: a dense normalising row would couple every
            # unknown of the eigenvector in the KKT matrix (30x slower factorisations)
            xref = Pp[K * npar + 2 * K + i * n: K * npar + 2 * K + (i + 1) * n]
            b.add(jt(W[i], p, X[i]) + Om2[i] * Mx(W[i], X[i], p), None, None, True, count=tr.n_w)
            b.add(ca.dot(xref, X[i][tr.tip]) - 1.0, None, None, True)
        y = tr.outputs(W[i], p)
        o = {k: y[j] for j, k in enumerate(OUTPUTS)}
        if spec.specimen is not None:
            o["drag"] = o["R"] * Pp[K * npar + i]
        if stab:
            o["omega_1"] = ca.sqrt(ca.fmax(Om2[i], 1e-12))
        outs.append(o)
    env = _environment(pb, spec, dvals, outs, Pp[:npar])
    allowed = {base_name(k) for k in names} | (set(OBJECTIVE_OUTPUTS) if spec.specimen is not None
                                                else set(OUTPUTS)) | ({"omega_1"} if stab else set()) | {"fibre"}
    for ci, (lhs, _) in enumerate(spec.shapes):
        used, idx = names_used(lhs)
        uses_outputs = bool(used & (set(OBJECTIVE_OUTPUTS) | {"omega_1"}))
        simple = lhs.strip() == "omega_1" or (lhs.strip().startswith("omega_1[") and used == {"omega_1"})
        f = compile_expression(lhs, allowed, "constraint")
        # an index on an output names the operating point, on lam / eta the segment
        for i in ((sorted(idx) if idx else range(K)) if uses_outputs else [None]):
            b.add(Om2[i] if simple else f(env, i), ci, i, False, sq=simple)
    fi = [outs[i][spec.out_name] for i in range(K)]
    wts = Pp[K * npar + K: K * npar + 2 * K]
    extra = X + ([Om2] if stab else [])
    if spec.kind == "max":
        t = ca.SX.sym("t")
        obj = t
        for i in range(K):
            b.add(t - fi[i], None, None, False)
        xs_all = ca.vertcat(xd, *W, *extra, t)
    else:
        obj = sum(wts[i] * fi[i] for i in range(K))
        xs_all = ca.vertcat(xd, *W, *extra)
    return Symbols(xs_all, Pp, obj, ca.vertcat(*b.g), xd, eqs, b.done())


def _environment(pb: Problem, spec: DesignSpec, dvals: dict, outs: list, p0):
    """The names a constraint may use, as symbols: design variables, each point's outputs,
    ``fibre`` = sum over segments of L_s (1/lam_s - 1) (the fibre rigidity integral)."""
    pl, K = pb.layout.params, len(outs)

    def seg_lam(s_: int):
        return dvals.get(f"lam[{s_}]", dvals.get("lam", pl.local(p0, s_)[1]))

    def env(name, i):
        if name in dvals:
            return dvals[name]
        if i is not None and f"{name}[{i}]" in dvals:
            return dvals[f"{name}[{i}]"]
        if name == "fibre":
            return sum(L * (1.0 / seg_lam(s_) - 1.0) for s_, L in enumerate(spec.lengths))
        if name in ("lam", "eta") and pl.graded:
            raise InputError(f"{name!r} of a graded rod needs a segment index, e.g. {name}[0].",
                             argument="constraints")
        if not 0 <= i < K:
            raise InputError(f"operating point index {i} out of range (there are {K}).",
                             argument="constraints")
        if name not in outs[i]:
            raise InputError(f"{name!r} is not available (drag needs a specimen).", argument="constraints")
        return outs[i][name]

    return env
