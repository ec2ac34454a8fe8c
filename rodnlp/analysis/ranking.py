"""Reading a sensitivity: inputs ranked by elasticity for each output, the inputs that act
only through C_Y grouped, units on every derivative (``Sensitivity.ranked`` / ``.report``)."""

from __future__ import annotations

import numpy as np

from ..lazy import pandas as pd
from ..limits import SINGULAR_RCOND

__all__ = ["ranked", "groups", "unit_of", "derivative_unit", "report_text", "where", "state_lines",
           "INPUT_UNITS", "OUTPUT_UNITS"]

INPUT_UNITS = {"U": "m/s", "L": "m", "d": "m", "EI_y": "N m^2", "EI_x": "N m^2", "GJ": "N m^2", "mass": "kg",
               "rho": "kg/m^3", "C_D": "1", "psi0": "deg", "root_stiffness": "N m/rad",
               "cauchy": "1", "lam": "1", "eta": "1", "weight": "1"}
"""Units of the inputs: a specimen's physical ones (SI, psi0 in degrees) and a scene's
dimensionless ones (psi0 in degrees, root_stiffness k_s L/(EI)_y dimensionless)."""
OUTPUT_UNITS = {"R": "1", "x_tip": "L", "y_tip": "L", "z_tip": "L", "root_torque": "(EI)_y/L", "root_twist": "1",
                "alpha_s": "rad", "drag_N": "N", "torque_Nm": "N m", "x_tip_mm": "mm", "y_tip_mm": "mm",
                "z_tip_mm": "mm"}
"""Units of the outputs (L the rod's length, (EI)_y/L the unit of moments)."""
_SCENE_ROOT_STIFFNESS = "1"


def unit_of(name: str, specimen: bool) -> str:
    """The unit of an input or output (``EI_x[1]`` is ``EI_x``'s)."""
    base = name.split("[")[0]
    if base == "root_stiffness" and not specimen:
        return _SCENE_ROOT_STIFFNESS
    return OUTPUT_UNITS.get(base) or INPUT_UNITS.get(base, "1")


def derivative_unit(output: str, inp: str, specimen: bool) -> str:
    """The unit of d output / d input: ``"N/(m/s)"``, ``"mm/(N m^2)"``, ``"1/deg"``."""
    uo, ui = unit_of(output, False), unit_of(inp, specimen)
    if ui == "1":
        return uo
    ui = f"({ui})" if " " in ui or "/" in ui else ui
    return f"{uo}/{ui}"


def groups(s) -> list[list[str]]:
    """Inputs whose elasticities are equal for every output (to 1e-10 relative): they act
    only through one combination, C_Y for a specimen's d, rho and C_D.  Lists of two or
    more names, in the table's order."""
    tab = s.table
    el = tab.pivot(index="output", columns="input", values="elasticity")
    names = list(dict.fromkeys(tab["input"]))
    out, seen = [], set()
    for i, a in enumerate(names):
        if a in seen:
            continue
        same = [a]
        for b in names[i + 1:]:
            if b in seen:
                continue
            x, y = el[a].to_numpy(float), el[b].to_numpy(float)
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.any() and np.all(np.abs(x[ok] - y[ok]) <= 1e-10 * np.maximum(1, np.abs(x[ok]))) \
                    and np.array_equal(np.isfinite(x), np.isfinite(y)) and np.any(np.abs(x[ok]) > 0):
                same.append(b)
        if len(same) > 1:
            out.append(same)
            seen.update(same)
    return out


def ranked(s, output: str = "R") -> pd.DataFrame:
    """The inputs of one output ranked by |elasticity|, largest first: columns ``label``
    (an input, or a group ``"d, rho, C_D"`` of inputs that act only through C_Y), ``inputs``,
    ``elasticity`` (d ln output / d ln input), ``derivative`` (of each input; for a group,
    of the first), ``unit`` (of the derivative), ``input_value``, ``input_unit``.
    ``attrs["through_cauchy"]`` names the grouped inputs."""
    from ..errors import InputError
    tab = s.table
    outs = list(dict.fromkeys(tab["output"]))
    if output not in outs:
        raise InputError(f"`output` must be one of {', '.join(outs)}, got {output!r}.", argument="output")
    spec = s.specimen is not None
    rows = tab[tab["output"] == output].set_index("input")
    grouped = groups(s)
    first = {g[0]: g for g in grouped}
    member = {x for g in grouped for x in g[1:]}
    out = []
    for x in rows.index:
        if x in member:
            continue
        g = first.get(x, [x])
        r = rows.loc[x]
        out.append(dict(label=", ".join(g), inputs=tuple(g), elasticity=float(r.elasticity),
                        derivative=float(r.derivative), unit=derivative_unit(output, x, spec),
                        input_value=float(r.input_value), input_unit=unit_of(x, spec)))
    df = pd.DataFrame(out)
    key = np.abs(df["elasticity"].to_numpy(float))
    key = np.where(np.isfinite(key), key, -1.0)
    df = df.iloc[np.argsort(-key, kind="stable")].reset_index(drop=True)
    df.attrs["through_cauchy"] = grouped[0] if grouped else []
    df.attrs["groups"] = grouped
    df.attrs["output"] = output
    df.attrs["value"] = float(rows["value"].iloc[0])
    return df


def where(s) -> str:
    sc, sp = s.eq.scene, s.specimen
    if sp is not None:
        return (f"specimen {sp.name} at U = {sp.speed(sc.cauchy):.4g} m/s, psi0 = {sc.psi0:g} deg "
                f"(C_Y = {sc.cauchy:.6g}, W = {sc.weight:.4g})")
    lam = sc.lam if not sc.breaks else sc.segment_values("lam")
    eta = sc.eta if not sc.breaks else sc.segment_values("eta")
    return (f"C_Y = {sc.cauchy:g}, lambda = {lam}, eta = {eta}, W = {sc.weight:g}, psi0 = {sc.psi0:g} deg, "
            f"k_s L/(EI)_y = {sc.root_stiffness:g}")


def state_lines(s) -> list[str]:
    lines = [f"local Vogel exponent theta = 2 d ln R / d ln C_Y = {s.vogel:.6g}",
             f"condition: rcond = {s.rcond:.2e}" + ("  ** SINGULAR (fold or branch point): derivatives withheld **"
                                                    if s.singular else f" (singular below {SINGULAR_RCOND:g})")]
    if s.unstable:
        v = s.eq.stability.verdict if s.eq.stability else "unknown"
        lines.append(f"** UNSTABLE equilibrium ({v}): the derivatives describe a state a real rod would leave **")
    return lines


def report_text(s, top: int = 4) -> str:
    """What matters, in a few lines: for each output its value and unit and the ``top``
    inputs by |elasticity| (signed), the grouped inputs said once."""
    outs = list(dict.fromkeys(s.table["output"]))
    lines = [f"rodnlp sensitivities at {where(s)}"] + [f"  {x}" for x in state_lines(s)]
    g = groups(s)
    for grp in g:
        lines.append(f"  {', '.join(grp)} act only through C_Y: their elasticities are equal for every output, "
                     "shown once")
    lines += ["", f"  inputs ranked by elasticity d ln(output)/d ln(input), the {top} largest "
                  "(+0.5: 1 % more of the input gives 0.5 % more of the output)"]
    w = max(len(o) for o in outs)
    for o in outs:
        r = ranked(s, o)
        val = r.attrs["value"]
        u = unit_of(o, False)
        head = f"  {o:<{w}s} = {val: .5g} {'' if u == '1' else u}".rstrip()
        items = "; ".join(f"{lab} {e:+.3g}" for lab, e in zip(r["label"].head(top), r["elasticity"].head(top))
                          if np.isfinite(e))
        lines.append(f"{head:<{w + 22}s} {items or '(no finite elasticity: the output is zero)'}")
    return "\n".join(lines)
