"""What every column of rodnlp's tables is: its unit, its role and a line of description.

Roles: ``input`` (the scene or the flow speed), ``output`` (the physics computed), ``stability``
(the verdict of each row), ``diagnostic`` (how the row was solved: error estimates, iterations,
residuals, CPU time).  Files written by rodnlp keep the diagnostics apart from the physics and
record these units in their metadata (:func:`rodnlp.output.write_table`).
"""

from __future__ import annotations

import re

__all__ = ["COLUMNS", "describe", "role", "ROLES"]

ROLES = ("input", "output", "stability", "diagnostic")

_L = "L (the rod's length)"
_M = "(EI)_y/L"
COLUMNS: dict[str, tuple[str, str, str]] = {
    # inputs
    "cauchy": ("1", "input", "Cauchy number C_Y = rho C_D d L^3 U^2 / (2 (EI)_y)"),
    "lam": ("1", "input", "lambda = (EI)_y / (EI)_x, in (0, 1]"),
    "eta": ("1", "input", "eta = (EI)_y / GJ"),
    "weight": ("1", "input", "weight number W = m g L^2 / (EI)_y"),
    "psi0": ("deg", "input", "angle of the section's e_x to the flow at the root"),
    "root_stiffness": ("1", "input", "root spring k_s L / (EI)_y (inf: a clamp)"),
    "U": ("m/s", "input", "flow speed"),
    "speed": ("m/s", "input", "flow speed"),
    # outputs
    "R": ("1", "output", "reconfiguration number: drag / drag of the rigid rod"),
    "x_tip": (_L, "output", "tip position along the flow X"),
    "y_tip": (_L, "output", "tip position across the flow Y"),
    "z_tip": (_L, "output", "tip position along the rod's root axis Z"),
    "root_torque": (_M, "output", "internal moment about Z at the root"),
    "root_twist": ("1", "output", "twist rate at the root, tau(0) L"),
    "alpha_s": ("rad", "output", "rotation of the root on its spring"),
    "drag_N": ("N", "output", "drag force"),
    "torque_Nm": ("N m", "output", "root torque about Z"),
    "x_tip_mm": ("mm", "output", "tip position along the flow X"),
    "y_tip_mm": ("mm", "output", "tip position across the flow Y"),
    "z_tip_mm": ("mm", "output", "tip position along Z"),
    "omega_1": ("sqrt((EI)_y/(mu L^4))", "output", "lowest angular frequency of the linearised dynamics"),
    "f1_hz": ("Hz", "output", "lowest frequency"),
    "vogel": ("1", "output", "local Vogel exponent 2 d ln R / d ln C_Y"),
    "zeta": ("1", "output", "coupling parameter eta (1 - lam) / lam"),
    "cauchy_eq": ("1", "output", "equivalent Cauchy number C_Y (EI)_y / (EI)_eq"),
    "torsion_length": ("1", "output", "torsion length psi0 / (eta |root_torque|)"),
    # profile along s
    "s": (_L, "input", "arclength from the root"),
    "x": (_L, "output", "centreline X"), "y": (_L, "output", "centreline Y"), "z": (_L, "output", "centreline Z"),
    "N_x": ("(EI)_y/L^2", "output", "internal force on e_x"), "N_y": ("(EI)_y/L^2", "output", "internal force on e_y"),
    "T": ("(EI)_y/L^2", "output", "tension (internal force on e_z)"),
    "kappa_x": ("1/L", "output", "curvature about e_x"), "kappa_y": ("1/L", "output", "curvature about e_y"),
    "tau": ("1/L", "output", "twist rate"), "sin_theta": ("1", "output", "sine of the angle of e_z to the flow"),
    "M_Z": (_M, "output", "internal moment about the fixed Z axis"),
    # modes
    "mode": ("1", "output", "mode number (1 = the lowest |sigma|)"),
    "sigma_re": ("1/T", "output", "real part of the eigenvalue (T = sqrt(mu L^4/(EI)_y))"),
    "sigma_im": ("1/T", "output", "imaginary part of the eigenvalue"),
    "omega": ("1/T", "output", "angular frequency |Im sigma|"),
    "frequency_hz": ("Hz", "output", "frequency"),
    "damping_ratio": ("1", "output", "-Re sigma / |sigma|"),
    "share_bx": ("1", "output", "share of elastic energy in bending about e_x"),
    "share_by": ("1", "output", "share of elastic energy in bending about e_y"),
    "share_t": ("1", "output", "share of elastic energy in torsion"),
    "ux": (_L, "output", "mode shape: displacement X (scaled to max 1)"),
    "uy": (_L, "output", "mode shape: displacement Y"), "uz": (_L, "output", "mode shape: displacement Z"),
    "theta_x": ("rad", "output", "mode shape: rotation about X"), "theta_y": ("rad", "output", "rotation about Y"),
    "theta_z": ("rad", "output", "rotation about Z"),
    # stability of each row
    "stable": ("1", "stability", "the verdict of the linearised dynamics (True: kept)"),
    "unstable": ("1", "stability", "the mode grows"),
    "n_unstable": ("1", "stability", "number of unstable modes"),
    "growth": ("1/T", "stability", "largest growth rate Re sigma"),
    "stability_checked": ("1", "stability", "the eigenvalues were computed at this row"),
    "dynamics": ("", "stability", "the dynamics that gave the verdict"),
    "branch": ("", "stability", "the branch the row is on (connected, side +1, side -1)"),
    "kind": ("", "output", "kind of mode or of special point"),
    # diagnostics
    "model": ("", "diagnostic", "model variant solved (planar, 3-D, ...)"),
    "degree": ("1", "diagnostic", "collocation degree"),
    "intervals": ("1", "diagnostic", "mesh intervals"),
    "method": ("", "diagnostic", "solver"),
    "iterations": ("1", "diagnostic", "Newton (or IPOPT) iterations"),
    "residual": ("1", "diagnostic", "collocation residual (relative)"),
    "orthonormality": ("1", "diagnostic", "largest deviation of the material frame from orthonormal"),
    "cpu_s": ("s", "diagnostic", "CPU time of the row"),
    "rcond": ("1", "diagnostic", "reciprocal condition estimate of the Jacobian"),
    "singular": ("1", "diagnostic", "rcond below the singular threshold: derivatives withheld"),
    "step": ("", "diagnostic", "continuation step that reached the row"),
    "test_function": ("1", "diagnostic", "sign of det J"),
    "row": ("1", "diagnostic", "row of the physics table"),
}
"""name -> (unit, role, description)."""

_SEGMENT = re.compile(r"^(lam|eta|EI_x|GJ)\[(\d+)\]$")


def describe(name: str) -> tuple[str, str, str]:
    """(unit, role, description) of a column; ``err_R`` is R's error estimate, ``lam[1]``
    the second segment's lambda, ``break[0]`` a graded rod's first break."""
    if name in COLUMNS:
        return COLUMNS[name]
    if name.startswith("err_") and name[4:] in COLUMNS:
        unit = COLUMNS[name[4:]][0]
        return unit, "diagnostic", f"estimated error of {name[4:]} (a degree d + 1 solve on the same mesh)"
    m = _SEGMENT.match(name)
    if m:
        unit, role, desc = COLUMNS.get(m.group(1), ("N m^2", "input", m.group(1)))
        return unit, role, f"{desc}, segment {m.group(2)} (root first)"
    if re.match(r"^break\[\d+\]$", name):
        return _L, "input", "a graded rod's break between segments, arclength from the root"
    if name.startswith("e_R_"):
        return "1", "output", f"elasticity d ln R / d ln {name[4:]}"
    return "", "output", ""


def role(name: str) -> str:
    return describe(name)[1]
