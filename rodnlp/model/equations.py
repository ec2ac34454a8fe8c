"""The rod's equations as CasADi expressions, in the variants a scene can need.

Dimensionless Kirchhoff equations (paper Eqs. 24-29, moments as in Eqs. 16-18),
frame equations for e_x and e_z (Eqs. 45 and 47, e_y = e_z x e_x), Taylor drag and
own weight.  Lengths are in units of L, forces in (EI)_y/L^2, moments in (EI)_y/L.

Variants (:class:`Variant`) keep only what a scene needs:

* ``spatial``   full 3-D model, 12 states ``Nx Ny T kx ky tau c11 c12 c13 c31 c32 c33``;
  otherwise the planar elastica, 4 states ``Nx T ky phi`` with e_z = (sin phi, 0, cos phi),
  exact when psi0 = 0 or lam = 1 (no twist, y = 0);
* ``weight``    the W terms are present (dropped when W = 0);
* ``spring``    the root is the spring of Eq. 3 and alpha_s is an unknown;
* ``positions`` the centreline (x, y, z) is carried as states.  Positions do not feed
  back into the equations (uniform flow and weight), so by default they are computed
  after the solve by the same Gauss quadrature of e_z that collocation would apply.

The drag uses sin(theta) = |e_z x e_X| = sqrt(c32^2 + c33^2 + DELTA) instead of
sqrt(1 - c31^2): both are equal on the orthonormal frame, but this form has a bounded
derivative where the rod aligns with the flow (a Newton-type solver needs such a guard) and is
never the square root of a negative number.  DELTA = 1e-30 changes sin(theta) by at
most 1e-15.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import casadi as ca
import numpy as np

from .layout import LOCAL_PARAMS, StateLayout

__all__ = ["Variant", "SPATIAL_STATES", "PLANAR_STATES", "variant_for", "physical", "sin_theta", "rhs",
           "root_bc", "root_alpha_residual", "moment_about", "tip_bc", "straight_state", "DELTA"]

SPATIAL_STATES = ("N_x", "N_y", "T", "kappa_x", "kappa_y", "tau",
                  "c11", "c12", "c13", "c31", "c32", "c33")
PLANAR_STATES = ("N_x", "T", "kappa_y", "phi")
POSITION_STATES = ("x", "y", "z")
DELTA = 1e-30


@dataclass(frozen=True)
class Variant:
    """Which terms and unknowns the model carries (see module docstring)."""

    spatial: bool = True
    """Full 3-D model with twist; False: planar elastica in the X-Z plane."""
    weight: bool = True
    """Keep the own-weight terms."""
    spring: bool = False
    """Spring root: alpha_s is an unknown with alpha_s = compliance * M_Y(0)."""
    positions: bool = False
    """Carry the centreline position as states instead of computing it by quadrature."""

    @property
    def name(self) -> str:
        """Short readable label, e.g. ``spatial+weight+clamp``."""
        parts = ["spatial" if self.spatial else "planar",
                 "weight" if self.weight else "noweight",
                 "spring" if self.spring else "clamp"]
        if self.positions:
            parts.append("positions")
        return "+".join(parts)

    @property
    def core_states(self) -> tuple[str, ...]:
        return SPATIAL_STATES if self.spatial else PLANAR_STATES

    @property
    def states(self) -> tuple[str, ...]:
        """Names of the differential states, in the order they sit in the NLP."""
        pos = (POSITION_STATES if self.spatial else ("x", "z")) if self.positions else ()
        return self.core_states + pos

    @property
    def n_state(self) -> int:
        return len(self.states)

    @property
    def layout(self) -> StateLayout:
        """Where each state sits (:class:`rodnlp.model.layout.StateLayout`)."""
        return StateLayout(self.states)


def variant_for(scene, *, full: bool = False, positions: bool = False) -> Variant:
    """The smallest variant that is exact for ``scene`` (or the full one if ``full``)."""
    if full:
        return Variant(spatial=True, weight=True, spring=not scene.rigid_root, positions=True)
    return Variant(spatial=not scene.planar, weight=scene.weight != 0.0,
                   spring=not scene.rigid_root, positions=positions)


# ---------------------------------------------------------------------------
# Expansion of a state to the full set of physical quantities
# ---------------------------------------------------------------------------
def physical(variant: Variant, x):
    """Dict of the 12 physical quantities plus e_y for a state vector ``x`` (SX/MX/DM).

    Keys: N_x N_y T kappa_x kappa_y tau c11 c12 c13 c21 c22 c23 c31 c32 c33.
    Works on symbolic and numeric column vectors.
    """
    q = {}
    if variant.spatial:
        for i, name in enumerate(SPATIAL_STATES):
            q[name] = x[i]
        q["c21"] = q["c32"] * q["c13"] - q["c33"] * q["c12"]
        q["c22"] = q["c33"] * q["c11"] - q["c31"] * q["c13"]
        q["c23"] = q["c31"] * q["c12"] - q["c32"] * q["c11"]
    else:
        phi = x[3]
        zero = 0 * phi
        symbolic = isinstance(phi, (ca.SX, ca.MX, ca.DM))
        cos, sin = (ca.cos, ca.sin) if symbolic else (np.cos, np.sin)
        q.update(N_x=x[0], N_y=zero, T=x[1], kappa_x=zero, kappa_y=x[2], tau=zero,
                 c11=cos(phi), c12=zero, c13=-sin(phi),
                 c21=zero, c22=zero + 1, c23=zero,
                 c31=sin(phi), c32=zero, c33=cos(phi))
    return q


def sin_theta(q):
    """sin(theta) = |e_z x e_X|, guarded (see module docstring)."""
    return ca.sqrt(q["c32"] ** 2 + q["c33"] ** 2 + DELTA)


def _local(p) -> dict:
    """The local parameters of one interval by name (:data:`rodnlp.model.layout.LOCAL_PARAMS`)."""
    return {k: p[i] for i, k in enumerate(LOCAL_PARAMS)}


def rhs(variant: Variant, x, p):
    """Right-hand side dx/ds of the variant's ODE; ``p`` the local parameters of the interval
    (:data:`rodnlp.model.layout.LOCAL_PARAMS`)."""
    lp = _local(p)
    cy, lam, eta, w = lp["cauchy"], lp["lam"], lp["eta"], lp["weight"]
    q = physical(variant, x)
    st = sin_theta(q)
    Nx, Ny, T = q["N_x"], q["N_y"], q["T"]
    kx, ky, tau = q["kappa_x"], q["kappa_y"], q["tau"]
    c11, c12, c13 = q["c11"], q["c12"], q["c13"]
    c21, c22, c23 = q["c21"], q["c22"], q["c23"]
    c31, c32, c33 = q["c31"], q["c32"], q["c33"]
    wx = w * c13 if variant.weight else 0
    wy = w * c23 if variant.weight else 0
    wz = w * c33 if variant.weight else 0
    if variant.spatial:
        out = [
            Ny * tau - T * ky - cy * st * c11 - wx,                   # Eq. 24
            T * kx - Nx * tau - cy * st * c21 - wy,                   # Eq. 25
            Nx * ky - Ny * kx - wz,                                   # Eq. 26
            (lam - lam / eta) * ky * tau + lam * Ny,                  # Eq. 27
            (1 / eta - 1 / lam) * kx * tau - Nx,                      # Eq. 28
            (eta / lam - eta) * kx * ky,                              # Eq. 29
            tau * c21 - ky * c31, tau * c22 - ky * c32, tau * c23 - ky * c33,   # Eq. 45
            ky * c11 - kx * c21, ky * c12 - kx * c22, ky * c13 - kx * c23,      # Eq. 47
        ]
        if variant.positions:
            out += [c31, c32, c33]
    else:
        out = [
            -T * ky - cy * st * c11 - wx,
            Nx * ky - wz,
            -Nx,
            ky,
        ]
        if variant.positions:
            out += [c31, c33]
    return ca.vertcat(*out)


def root_alpha_residual(variant: Variant, x0, alpha, p):
    """Spring root (Eq. 3) written with the compliance: alpha - compliance * M_Y(0)."""
    return alpha - _local(p)["compliance"] * moment_about(variant, x0, p, axis=1)


def moment_about(variant: Variant, x, p, axis: int):
    """Internal moment M . e_axis (fixed axis 0=X, 1=Y, 2=Z), units (EI)_y/L.

    M = (EI)_x kappa_x e_x + (EI)_y kappa_y e_y + GJ tau e_z (docs/model.md), so in units of
    (EI)_y: M = (kappa_x / lam) e_x + kappa_y e_y + (tau / eta) e_z.
    """
    q = physical(variant, x)
    lp = _local(p)
    lam, eta = lp["lam"], lp["eta"]
    col = axis + 1
    return (q["kappa_x"] / lam * q[f"c1{col}"] + q["kappa_y"] * q[f"c2{col}"]
            + q["tau"] / eta * q[f"c3{col}"])


def root_bc(variant: Variant, x0, alpha, p):
    """Root conditions: the frame R_Y(alpha) R_Z(psi0) (docs/model.md), positions zero."""
    psi = _local(p)["psi0_rad"]
    L = variant.layout
    ca_, sa = ca.cos(alpha), ca.sin(alpha)
    if variant.spatial:
        c = {k: x0[L.index(k)] for k in ("c11", "c12", "c13", "c31", "c32", "c33")}
        res = [c["c11"] - ca_ * ca.cos(psi), c["c12"] - ca.sin(psi), c["c13"] + sa * ca.cos(psi),
               c["c31"] - sa, c["c32"], c["c33"] - ca_]
    else:
        res = [x0[L.index("phi")] - alpha]
    if L.positions is not None:
        res += [x0[i] for i in range(L.positions.start, L.positions.stop)]
    return ca.vertcat(*res)


def tip_bc(variant: Variant, x1):
    """Free end: forces and curvatures vanish at s = 1."""
    return ca.vertcat(*[x1[i] for i in range(variant.layout.free_end)])


def straight_state(variant: Variant, s: float, p) -> list[float]:
    """State of the straight, unloaded-by-flow rod (tension from the weight only).

    The initial guess of a cold solve.  ``p`` numeric local parameters (root segment).
    """
    lp = _local(p)
    w = float(lp["weight"]) if variant.weight else 0.0
    psi = float(lp["psi0_rad"])
    T = w * (1.0 - s)
    if variant.spatial:
        x = [0.0, 0.0, T, 0.0, 0.0, 0.0, math.cos(psi), math.sin(psi), 0.0, 0.0, 0.0, 1.0]
        pos = [0.0, 0.0, s]
    else:
        x = [0.0, T, 0.0, 0.0]
        pos = [0.0, s]
    return x + (pos if variant.positions else [])
