"""Exact sensitivities of the outputs by the implicit-function theorem.

At a verified solution w of G(w, p) = 0 the derivatives of the outputs y(w, p) are

    dy/dp = y_p - y_w J^{-1} G_p,     J = G_w,

computed with one condensed factorisation of J (:meth:`rodnlp.numerics.newton.CondensedNewton.solve_linear`)
and six back-substitutions, one per parameter.  The derivatives are taken on the 3-D
model with weight terms, whatever model the solution was found with, so that directions
a reduced model cannot move in (psi0 and lam out of the plane, W from zero) are exact
too; a planar or weightless solution is first lifted to it (one or two Newton steps).

Also: the local Vogel exponent theta = 2 d ln R / d ln C_Y, the equivalent quantities
of Sec. 3.2 (zeta, (EI)_eq with beta = 1/2, C_Y*, the torsion length), the chain rule
to a specimen's physical inputs, and a condition estimate that flags singular points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ..numerics.blas import blas_limited
from ..lazy import pandas as pd
from ..limits import SINGULAR_RCOND

from ..errors import InputError
from ..model.layout import ParamLayout
from ..model.scene import Scene, Segments, Specimen
from ..numerics.collocation import OUTPUTS
from ..numerics.point import lift
from ..options import Options, check_options
from ..results import Equilibrium
from .forward import sweep

__all__ = ["sensitivities", "sensitivity_sweep", "Sensitivity", "equivalent", "torsion_length",
           "loglog_vogel", "scene_inputs", "input_values", "SCENE_INPUTS", "SPECIMEN_INPUTS", "SINGULAR_RCOND"]

SCENE_INPUTS = ("cauchy", "lam", "eta", "weight", "psi0", "root_stiffness")
"""Dimensionless inputs (psi0 in degrees, root_stiffness = k_s L/(EI)_y)."""
SPECIMEN_INPUTS = ("U", "L", "d", "EI_y", "EI_x", "GJ", "mass", "rho", "C_D", "psi0")
"""Physical inputs of a specimen (SI; psi0 in degrees); a spring root adds root_stiffness (k_s,
N m/rad), a graded specimen has EI_x[i] and GJ[i] per segment."""
SI_OUTPUTS = {"drag_N": "R", "torque_Nm": "root_torque", "x_tip_mm": "x_tip",
              "y_tip_mm": "y_tip", "z_tip_mm": "z_tip"}

# d ln(scene parameter) / d ln(physical input), rows SCENE_INPUTS[:4] + root_stiffness
_DLN = {
    "cauchy": {"U": 2, "L": 3, "d": 1, "EI_y": -1, "rho": 1, "C_D": 1},
    "lam": {"EI_y": 1, "EI_x": -1},
    "eta": {"EI_y": 1, "GJ": -1},
    "weight": {"mass": 1, "L": 2, "EI_y": -1},
    "root_stiffness": {"L": 1, "EI_y": -1},
}
# explicit d ln(SI output) / d ln(physical input) of the conversions: drag = R rho C_D d L U^2 / 2,
# torque = t EI_y / L, tips = tip L 1e3
_EXPLICIT = {"drag_N": {"rho": 1, "C_D": 1, "d": 1, "L": 1, "U": 2},
             "torque_Nm": {"EI_y": 1, "L": -1},
             "x_tip_mm": {"L": 1}, "y_tip_mm": {"L": 1}, "z_tip_mm": {"L": 1}}


def scene_inputs(scene: Scene) -> tuple[list[str], list[int]]:
    """The dimensionless inputs of a scene's sensitivities and their places in the NLP
    parameter vector (:attr:`rodnlp.model.layout.ParamLayout.inputs`): :data:`SCENE_INPUTS`,
    or for a graded rod (S segments cut by all its breaks) cauchy, lam[0]..lam[S-1],
    eta[0]..eta[S-1], weight, psi0, root_stiffness."""
    pl = ParamLayout(len(scene.breaks) + 1)
    return list(pl.inputs), list(pl.input_columns)


def input_values(scene: Scene) -> dict:
    """The value of every input named by :func:`scene_inputs`."""
    out = {k: v for k, v in scene.as_dict().items() if not isinstance(v, Segments)}
    if scene.breaks:
        for name in ("lam", "eta"):
            for i, v in enumerate(scene.segment_values(name)):
                out[f"{name}[{i}]"] = v
    return out


def equivalent(scene: Scene) -> dict:
    """Equivalent quantities of Sec. 3.2 for a scene (no solve needed).

    zeta = eta (1 - lam) / lam (Eq. 35); EI_eq / (EI)_y = 1 + (1/lam - 1) sin^2 psi0 /
    (1 + zeta^(1/2)) (Eq. 36, beta = 1/2); C_Y* = C_Y (EI)_y / (EI)_eq (Eq. 41).
    """
    if scene.breaks:        # no single equivalent rigidity for a graded rod
        return {"zeta": math.nan, "EI_eq_ratio": math.nan, "cauchy_eq": math.nan}
    lam, eta = scene.lam, scene.eta
    zeta = eta * (1.0 - lam) / lam
    s2 = math.sin(math.radians(scene.psi0)) ** 2
    ratio = 1.0 + (1.0 / lam - 1.0) * s2 / (1.0 + math.sqrt(zeta))
    return {"zeta": zeta, "EI_eq_ratio": ratio, "cauchy_eq": scene.cauchy / ratio}


def torsion_length(scene: Scene, root_torque: float) -> float:
    """Torsion length l = GJ psi0 / (M_z L) (Eq. 42) = psi0 / (eta |root_torque|); inf if no torque."""
    t = abs(root_torque)
    psi = math.radians(scene.psi0)
    eta = scene.segment_values("eta")[0]          # GJ at the root for a graded rod
    return psi / (eta * t) if t > 0 else math.inf


@dataclass(frozen=True, eq=False)
class Sensitivity:
    """Derivatives of every output with respect to every input at one equilibrium.

    Attributes
    ----------
    eq : Equilibrium
    jacobian : DataFrame
        d(output)/d(input), outputs as rows (OUTPUTS), inputs as columns (SCENE_INPUTS);
        NaN at a singular point.
    rcond : float
        Reciprocal condition estimate (1-norm) of the condensed collocation Jacobian.
    singular : bool
        rcond < SINGULAR_RCOND: a fold or branch point; the derivatives are withheld.
    vogel : float
        The exact local Vogel exponent 2 d ln R / d ln C_Y (NaN at a singular point).
    values : dict
        Output values (dimensionless; SI ones too for a specimen).
    specimen : Specimen or None
    log_derivatives : DataFrame or None
        For a specimen: d(output) / d ln(physical input), SI outputs included.
    inputs_physical : dict
        For a specimen: the physical inputs' values.
    unstable : bool or None
        True when the equilibrium is known to be unstable (a statically unstable branch:
        its derivatives describe an equilibrium a real rod would leave).
    """

    eq: Equilibrium
    jacobian: pd.DataFrame
    rcond: float
    singular: bool
    vogel: float
    values: dict
    specimen: Specimen | None = None
    log_derivatives: pd.DataFrame | None = field(default=None, repr=False)
    inputs_physical: dict = field(default_factory=dict)
    unstable: bool | None = None

    @property
    def physical(self) -> pd.DataFrame | None:
        """For a specimen: d(output) / d(physical input), outputs as rows."""
        if self.log_derivatives is None:
            return None
        phys = self.inputs_physical
        return pd.DataFrame({x: self.log_derivatives[x] / phys[x] if phys[x] != 0 else math.nan
                             for x in self.log_derivatives.columns})

    # -- reading it ---------------------------------------------------------
    def ranked(self, output: str = "R") -> pd.DataFrame:
        """The inputs of ``output`` ranked by |elasticity|, inputs that act only through C_Y as
        one row, units of every derivative (:func:`rodnlp.analysis.ranking.ranked`)."""
        from .ranking import ranked
        return ranked(self, output)

    def __repr__(self) -> str:
        sc = self.eq.scene
        state = "singular: derivatives withheld" if self.singular else f"Vogel exponent {self.vogel:.4g}"
        return (f"Sensitivity({self.jacobian.shape[0]} outputs x {self.jacobian.shape[1]} inputs at C_Y = "
                f"{sc.cauchy:.6g}, psi0 = {sc.psi0:g}; {state}; rcond {self.rcond:.1e}; .report(), .table, "
                ".jacobian)")

    def _repr_html_(self) -> str:
        from ..htmlrepr import card
        sc = self.eq.scene
        rows = [("C_Y", sc.cauchy), ("psi0 (deg)", sc.psi0), ("Vogel exponent", self.vogel), ("rcond", self.rcond)]
        note = "singular (a fold or branch point): the derivatives are withheld" if self.singular else ""
        t = self.table
        if "elasticity" in t and len(t):
            t = t.reindex(t.elasticity.abs().sort_values(ascending=False).index)
        return card("rodnlp Sensitivity" + (f" of {self.specimen.name}" if self.specimen else ""), rows, note, t,
                    max_rows=10)

    def report(self, top: int = 4) -> str:
        """Each output with the ``top`` inputs that move it most (signed elasticities)."""
        from .ranking import report_text
        return report_text(self, top)

    def plot(self, output: str = "R", ax=None):
        """A tornado chart of ``output``'s elasticities (:func:`rodnlp.plot.sensitivity`)."""
        from .. import plot
        return plot.sensitivity(self, output, ax=ax)

    # -- tables -------------------------------------------------------------
    @property
    def table(self) -> pd.DataFrame:
        """Tidy table: one row per (output, input) with value, derivative and elasticity.

        Elasticity = d ln(output) / d ln(input) (NaN where the output or input is zero,
        or the input is infinite).  For a specimen the inputs are the physical ones and
        the SI outputs are included; otherwise the dimensionless scene inputs.
        """
        rows = []
        skip = {"alpha_s"} if self.eq.scene.rigid_root else set()
        if self.specimen is None:
            sc = input_values(self.eq.scene)
            for out in (o for o in OUTPUTS if o not in skip):
                v = self.values[out]
                for x in self.jacobian.columns:
                    d = float(self.jacobian.at[out, x])
                    xv = sc[x]
                    el = d * xv / v if (v != 0 and xv != 0 and math.isfinite(xv)) else math.nan
                    rows.append(dict(output=out, input=x, value=v, input_value=xv,
                                     derivative=d, elasticity=el))
        else:
            dl = self.log_derivatives
            for out in (o for o in dl.index if o not in skip):
                v = self.values[out]
                for x in dl.columns:
                    xv = self.inputs_physical[x]
                    g = float(dl.at[out, x])
                    d = g / xv if xv != 0 else math.nan
                    el = g / v if v != 0 and xv != 0 else math.nan
                    rows.append(dict(output=out, input=x, value=v, input_value=xv,
                                     derivative=d, elasticity=el))
        df = pd.DataFrame(rows)
        df.attrs.update(rcond=self.rcond, singular=self.singular, vogel=self.vogel,
                        unstable=self.unstable)
        return df


def _chain_rule(eq: Equilibrium, jac: np.ndarray, sp: Specimen) -> tuple[pd.DataFrame, dict, dict]:
    """d(output)/d ln(physical input) for the dimensionless and SI outputs, by the chain rule
    through the scene parameters: d y / d ln x = sum_q (dy/dq) q (d ln q / d ln x).  For a
    graded specimen the rigidities EI_x and GJ of every segment are inputs of their own
    (``EI_x[i]``, ``GJ[i]``: d ln lam_i / d ln EI_x[i] = -1, only that segment)."""
    sc = eq.scene
    U = sp.speed(sc.cauchy)
    names, _ = scene_inputs(sc)
    S = len(sc.breaks) + 1
    seg = (lambda base: [f"{base}[{i}]" for i in range(S)]) if S > 1 else (lambda base: [base])
    spring = not sc.rigid_root
    inputs = ["U", "L", "d", "EI_y", *seg("EI_x"), *seg("GJ"), "mass", "rho", "C_D", "psi0"] + \
        (["root_stiffness"] if spring else [])
    EI_x, GJ = sp.EI_x, sp.GJ
    phys = {"U": U, "L": sp.L, "d": sp.d, "EI_y": sp.EI_y, "mass": sp.mass, "rho": sp.rho,
            "C_D": sp.C_D, "psi0": sc.psi0}
    if spring:
        phys["root_stiffness"] = sp.root_stiffness          # k_s, N m/rad
    for base, v in (("EI_x", EI_x), ("GJ", GJ)):
        vals = sc.segment_values("lam" if base == "EI_x" else "eta")
        for i, k in enumerate(seg(base)):
            phys[k] = sp.EI_y / vals[i] if S > 1 else v
    dln = {"cauchy": _DLN["cauchy"], "weight": _DLN["weight"],
           "root_stiffness": dict(_DLN["root_stiffness"], root_stiffness=1)}   # k_s L / EI_y
    for i in range(S):
        lam_q, eta_q = (f"lam[{i}]", f"eta[{i}]") if S > 1 else ("lam", "eta")
        dln[lam_q] = {"EI_y": 1, seg("EI_x")[i]: -1}
        dln[eta_q] = {"EI_y": 1, seg("GJ")[i]: -1}
    qs = [q for q in names if q in dln and not (q == "root_stiffness" and sc.rigid_root)]
    values_in = input_values(sc)
    D = np.array([[dln[q].get(x, 0.0) for x in inputs] for q in qs])              # (nq, n_in)
    qv = np.array([values_in[q] for q in qs])
    cols = [names.index(q) for q in qs]
    dl = (jac[:, cols] * qv[None, :]) @ D                                         # (7, n_in)
    dl[:, inputs.index("psi0")] = jac[:, names.index("psi0")] * sc.psi0
    values = dict(eq.values)
    factor = {"drag_N": sp.drag_scale * U ** 2, "torque_Nm": sp.EI_y / sp.L,
              "x_tip_mm": sp.L * 1e3, "y_tip_mm": sp.L * 1e3, "z_tip_mm": sp.L * 1e3}
    rows = {o: dl[i] for i, o in enumerate(OUTPUTS)}
    for si, base in SI_OUTPUTS.items():
        val = values[base] * factor[si]
        values[si] = val
        expl = np.array([_EXPLICIT[si].get(x, 0.0) for x in inputs])
        rows[si] = factor[si] * rows[base] + val * expl
    return pd.DataFrame(rows, index=inputs).T, values, phys


@blas_limited
def sensitivities(eq: Equilibrium, specimen: Specimen | None = None, *,
                  options: Options | None = None) -> Sensitivity:
    """Exact derivatives of every output of ``eq`` with respect to every input.

    Parameters
    ----------
    eq : Equilibrium
        A solution from :func:`rodnlp.solve` or a sweep.
    specimen : Specimen, optional
        Chain-rule the derivatives to the specimen's physical inputs (U, L, d, EI_y, EI_x,
        GJ, mass, rho, C_D, psi0) and add the SI outputs (drag_N, torque_Nm, *_tip_mm).
        Default: the specimen whose scene ``eq`` solved (``specimen.scene(...)``), if any, so a
        specimen's equilibrium gets its SI report without passing the specimen again.
    options : Options, optional
        Of the Newton step that lifts a reduced model's solution to the 3-D one.

    Returns
    -------
    Sensitivity
        ``.jacobian`` (outputs x inputs), ``.table`` (tidy: output, input, value, input_value,
        derivative, elasticity; ``attrs`` rcond, singular, vogel, unstable), ``.vogel``, ...

    Notes
    -----
    psi0 derivatives are per degree; root_stiffness is k_s L/(EI)_y (its derivative is 0
    for a rigid clamp, the limit k_s -> inf).  A point whose condensed Jacobian has a
    reciprocal condition estimate below ``SINGULAR_RCOND`` is marked singular (a fold or
    branch point), and its derivatives are NaN instead of large meaningless numbers.

    Examples
    --------
    >>> import rodnlp
    >>> eq = rodnlp.solve(rodnlp.Scene(cauchy=0.001))
    >>> s = rodnlp.sensitivities(eq)
    >>> round(s.jacobian.loc["x_tip", "cauchy"], 6)   # 1/8 at small load
    0.125
    """
    if not isinstance(eq, Equilibrium):
        raise InputError(f"`eq` must be a rodnlp.Equilibrium, got {type(eq).__name__}.",
                         argument="eq")
    if specimen is not None and not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen, got {type(specimen).__name__}.",
                         argument="specimen")
    if specimen is not None:
        specimen.check_solved(eq.scene)
    else:
        specimen = eq.scene.specimen
    pb, w = lift(eq, options=check_options(options))
    p = pb.params(eq.scene)
    Gp, yw, yp = (a.T.copy() for a in pb.derivatives(w, p))      # (n_w, n_p), (7, n_w), (7, n_p)
    sol = pb.newton.solve_linear(w, p, -Gp, rcond=True)
    jac = yp + yw @ sol.x                                       # (7, n_p) wrt the NLP parameters
    pl = pb.layout.params
    names, cols = list(pl.inputs), list(pl.input_columns)
    jac = jac[:, cols] * np.array([pl.factor(k, p) for k in names])   # per degree, per k_s
    singular = bool(sol.rcond < SINGULAR_RCOND)
    if singular:
        jac[:, :] = math.nan
    vogel = 2.0 * eq.scene.cauchy / eq.R * jac[0, 0] if eq.R > 0 else math.nan
    unstable = None if eq.stable is None else not eq.stable
    if specimen is not None:
        dl, values, phys = _chain_rule(eq, jac, specimen)
    else:
        dl, values, phys = None, dict(eq.values), {}
    return Sensitivity(eq, pd.DataFrame(jac, index=list(OUTPUTS), columns=names),
                       float(sol.rcond), singular, vogel, values, specimen, dl, phys, unstable)


def _sweep_row(s: Sensitivity) -> dict:
    """Per-point columns: derivatives d_<out>_d_<in>, elasticities e_<out>_<in>, vogel,
    equivalent quantities, condition estimate."""
    eq = s.eq
    row = {}
    tab = s.table
    for r in tab.itertuples():
        row[f"d_{r.output}_d_{r.input}"] = r.derivative
        row[f"e_{r.output}_{r.input}"] = r.elasticity
    row.update(equivalent(eq.scene))
    row.update(vogel=s.vogel, torsion_length=torsion_length(eq.scene, eq.root_torque),
               rcond=s.rcond, singular=s.singular)
    return row


@blas_limited
def sensitivity_sweep(target, cauchy=None, *, speed=None, psi0=None, **kwargs) -> pd.DataFrame:
    """A sweep (:func:`rodnlp.sweep`, same arguments) with the sensitivities of every point.

    Adds the columns ``d_<output>_d_<input>`` (derivatives), ``e_<output>_<input>``
    (elasticities), ``vogel`` (the exact local Vogel exponent 2 d ln R / d ln C_Y), ``zeta``,
    ``EI_eq_ratio``, ``cauchy_eq`` (C_Y*, Eq. 41), ``torsion_length`` (Eq. 42), ``rcond``
    and ``singular``.  For a Specimen the inputs are the physical ones.
    """
    spec = target if isinstance(target, Specimen) else None
    extra: list[dict] = []
    user_cb = kwargs.pop("callback", None)

    def cb(eq: Equilibrium) -> None:
        extra.append(_sweep_row(sensitivities(eq, spec)))
        if user_cb is not None:
            user_cb(eq)

    if spec is not None:
        df = sweep(target, cauchy, speed=speed, psi0=psi0, callback=cb, **kwargs)
    else:
        df = sweep(target, cauchy, callback=cb, **kwargs)
    return pd.concat([df, pd.DataFrame(extra)], axis=1)


def loglog_vogel(df: pd.DataFrame, lo: float, hi: float) -> dict:
    """Vogel exponent over lo <= C_Y <= hi: twice the least-squares log-log slope of R
    (as in Table 3), and the average of the exact local exponent over ln C_Y."""
    sel = df[(df["cauchy"] >= lo * (1 - 1e-12)) & (df["cauchy"] <= hi * (1 + 1e-12))]
    if len(sel) < 2:
        raise InputError(f"the sweep has fewer than 2 points in [{lo:g}, {hi:g}].")
    x, y = np.log(sel["cauchy"].to_numpy()), np.log(sel["R"].to_numpy())
    fit = 2.0 * np.polyfit(x, y, 1)[0]
    out = {"range": f"{lo:g}-{hi:g}", "fit": fit, "points": len(sel)}
    if "vogel" in sel:
        v = sel["vogel"].to_numpy()
        out["mean_local"] = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(x)) / (x[-1] - x[0]))
    return out
