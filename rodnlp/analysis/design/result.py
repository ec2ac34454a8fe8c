"""What a design returns: the optimum, its equilibria, the tables of constraints and bounds with
their multipliers, and the statistics of the starts."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import SolverStatus
from ...lazy import pandas as pd
from .expressions import Constraint
from .points import StartResult
from .problem import Rows
from .spec import LOG_VARS, base_name, scale

__all__ = ["DesignResult", "DesignStats", "constraint_table", "bound_table", "infeasible_message"]


@dataclass(frozen=True)
class DesignStats:
    """How a design was solved."""

    status: SolverStatus
    """How the optimiser ended at the best start."""
    iterations: int
    """Its iterations there (IPOPT, or SLSQP for the reduced method)."""
    method: str
    """``"simultaneous"`` or ``"reduced"``."""
    cpu_s: float
    starts: int
    """Solves made (starts, and re-tracks of a stability-constrained design)."""
    start_objectives: tuple
    """The objective each solve ended with (NaN where it failed)."""
    verified_stable: tuple | None
    """With a stability constraint: whether each solve's optimum was verified stable."""
    variant: str
    """The model variant every point was solved on."""
    failed: tuple = ()
    """The advice of every start that failed before its optimiser could run."""

    @property
    def optimiser(self) -> str:
        return "SLSQP" if self.method == "reduced" else "IPOPT"


@dataclass(frozen=True)
class DesignResult:
    """The optimal design and what it does.

    Attributes
    ----------
    design : dict
        Optimal values of the design variables.
    objective : float
        Optimal objective value.
    equilibria : tuple of Equilibrium
        The verified equilibrium at every operating point (with error estimates and stability).
    constraints : DataFrame
        One row per constraint and operating point: value, bound, slack, active, and
        ``multiplier`` = d(objective*)/d(bound) (how much the optimum changes per unit
        shift of the bound; relaxing an active bound lowers the objective by |multiplier|).
    bounds : DataFrame
        Design-variable bounds, whether active, and their multipliers.
    stats : DesignStats
    flat : tuple of str
        Design variables that change no equilibrium of the optimum (exact derivatives zero):
        the optimum is not unique along them, any value within their bounds is as good (eta of
        a segment whose lam is 1: no fibre, no twist).
    """

    design: dict
    objective: float
    equilibria: tuple
    constraints: pd.DataFrame
    bounds: pd.DataFrame
    stats: DesignStats
    flat: tuple = ()

    @property
    def table(self) -> pd.DataFrame:
        """The equilibria at the optimum, one row per operating point (as sweep rows)."""
        return pd.DataFrame([dict(eq.row(), point=i) for i, eq in enumerate(self.equilibria)])

    def _repr_html_(self) -> str:
        import html
        return f"<pre>{html.escape(self.summary())}</pre>"

    def summary(self) -> str:
        """A readable multi-line summary."""
        st = self.stats
        d = ", ".join(f"{k} = {v:.6g}" for k, v in self.design.items())
        lines = [f"optimal design: {d}", f"objective = {self.objective:.10g}  "
                 f"({st.status}, {st.iterations} {st.optimiser} iterations, "
                 f"best of {st.starts} starts, {st.cpu_s:.2f} s CPU)"]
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
        for k in self.flat:
            b = self.bounds[self.bounds["variable"] == k]["bound"]
            lines.append(f"  not unique: {k} changes no equilibrium here (every derivative is zero); any value in "
                         f"[{b.min():g}, {b.max():g}] is as good as {self.design[k]:.6g}")
        return "\n".join(lines)


def constraint_table(sol: StartResult, tags: list, cons: list[Constraint], rows: Rows) -> pd.DataFrame:
    """One row per user constraint and point: value, bound, slack, active, multiplier."""
    out = []
    for j, tag in enumerate(tags):
        if tag is None:
            continue
        text, i = tag
        c = cons[rows.rows[j]]
        value, mult = sol.g[j], -sol.lam_g[j]
        b = c.bound * abs(c.bound) if rows.squared[j] else c.bound
        active = ((b - value) if c.sense == "<=" else (value - b)) < 1e-7
        if rows.squared[j]:           # omega_1 >= b was posed as omega_1^2 >= b^2
            value = math.sqrt(max(value, 0.0))
            mult *= 2.0 * max(value, 1e-300)
        slack = (c.bound - value) if c.sense == "<=" else (value - c.bound)
        out.append(dict(constraint=text, point=i, value=value, bound=c.bound, slack=slack,
                        active=bool(active), multiplier=mult))
    return pd.DataFrame(out, columns=["constraint", "point", "value", "bound", "slack", "active", "multiplier"])


def bound_table(sol: StartResult, names, vary, dsol) -> pd.DataFrame:
    """One row per design variable and side: bound, active, multiplier (per unit of the bound)."""
    out = []
    for i, k in enumerate(names):
        lo, hi = vary[k]
        v = dsol[k]
        # chain rule from the scaled axis: d f*/d bound = -lam_x / (d bound_scaled / d bound)
        dscale = (1.0 / v) if base_name(k) in LOG_VARS else 1.0
        for side, b in (("lower", lo), ("upper", hi)):
            active = abs(scale(k, b) - sol.x[i]) < 1e-7
            mult = -sol.lam_x[i] * dscale if active else 0.0
            out.append(dict(variable=k, side=side, bound=b, active=bool(active), multiplier=mult))
    return pd.DataFrame(out)


def infeasible_message(results: list[StartResult], tags: list, lbg: np.ndarray, ubg: np.ndarray) -> str:
    """Why no start gave an optimum: each start's status and most violated constraint, or the
    advice of the starts that failed before their optimiser ran."""
    ran = [r for r in results if r.g.size]
    failed = [r.advice for r in results if not r.g.size]
    if not ran:
        why = "; ".join(dict.fromkeys(failed)) or "no start was made"
        return (f"no start of the design could even be solved forward ({why}); check the bounds of "
                "`vary` and the operating points.")
    parts = []
    for r in ran:
        nonfinite = [tag for j, tag in enumerate(tags) if tag is not None and not np.isfinite(r.g[j])]
        if "Invalid_Number" in str(r.status) or nonfinite:
            what = (f"constraint {nonfinite[0][0]!r}" if nonfinite else "a constraint or the objective")
            parts.append(f"{r.status}: {what} evaluated to NaN or infinity; write it so that it stays finite "
                         "over the bounds of `vary`")
            continue
        worst, wv = None, 0.0
        for j, tag in enumerate(tags):
            if tag is None:
                continue
            viol = max(lbg[j] - r.g[j], r.g[j] - ubg[j], 0.0)
            if viol > wv:
                worst, wv = tag, viol
        where = (f"; most violated: {worst[0]!r}" + (f" at point {worst[1]}" if worst[1] is not None
                                                     else "") + f" (by {wv:.3g})") if worst else ""
        parts.append(f"{r.status}{where}" + (f" ({r.advice})" if r.advice else ""))
    more = f" Starts that failed before their optimiser ran: {'; '.join(dict.fromkeys(failed))}." if failed else ""
    return ("the design problem has no feasible solution or the optimiser (IPOPT, or SLSQP for "
            "method='reduced') failed at every start: " + "; ".join(parts) +
            ". Loosen that constraint, widen the bounds of `vary`, or add starts." + more)
