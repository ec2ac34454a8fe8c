"""An independent solver of the same rod problem with ``scipy.integrate.solve_bvp``.

This is the Python counterpart of the paper's MATLAB ``bvp4c`` (4th-order collocation
with residual control), written from the equations of the paper separately from the
CasADi model, for cross-checks in the tests and as the peer in the benchmarks.  It is
not used by the solver.  It needs scipy (``pip install rodnlp[test]``).

The state is the full 3-D model with the centreline and a quadrature state for R:
``Nx Ny T kx ky tau c11 c12 c13 c31 c32 c33 x y z Rint`` (16 rows).  Unlike the CasADi
model, the drag uses sin(theta) = sqrt(max(1 - c31^2, 0)) exactly as printed (Eq. 24).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError, SolveError
from .scene import Scene

__all__ = ["BVPResult", "solve_bvp_scene", "sweep_bvp"]


def _rhs(s, y, scene: Scene):
    Nx, Ny, T, kx, ky, tau, c11, c12, c13, c31, c32, c33 = y[:12]
    lam, eta, cy, w = scene.lam, scene.eta, scene.cauchy, scene.weight
    c21 = c32 * c13 - c33 * c12
    c22 = c33 * c11 - c31 * c13
    c23 = c31 * c12 - c32 * c11
    st = np.sqrt(np.maximum(1.0 - c31 ** 2, 0.0))
    return np.vstack([
        Ny * tau - T * ky - cy * st * c11 - w * c13,
        T * kx - Nx * tau - cy * st * c21 - w * c23,
        Nx * ky - Ny * kx - w * c33,
        (lam - lam / eta) * ky * tau + lam * Ny,
        (1 / eta - 1 / lam) * kx * tau - Nx,
        (eta / lam - eta) * kx * ky,
        tau * c21 - ky * c31, tau * c22 - ky * c32, tau * c23 - ky * c33,
        ky * c11 - kx * c21, ky * c12 - kx * c22, ky * c13 - kx * c23,
        c31, c32, c33, st ** 3,
    ])


def _bc(ya, yb, p, scene: Scene):
    a = p[0] if p.size else 0.0
    psi = math.radians(scene.psi0)
    res = [ya[6] - math.cos(a) * math.cos(psi), ya[7] - math.sin(psi),
           ya[8] + math.sin(a) * math.cos(psi), ya[9] - math.sin(a), ya[10], ya[11] - math.cos(a),
           ya[12], ya[13], ya[14], ya[15], *yb[:6]]
    if p.size:
        # spring root, Eq. 3: k_s alpha = M_Y(0) = (kx/lam) c12 + ky c22 + (tau/eta) c32
        c22 = ya[11] * ya[6] - ya[9] * ya[8]
        my = ya[3] / scene.lam * ya[7] + ya[4] * c22 + ya[5] / scene.eta * ya[10]
        res.append(scene.root_stiffness * a - my)
    return np.array(res)


@dataclass
class BVPResult:
    """Outputs of one solve_bvp solution (NOTES.md units) and its mesh size."""

    R: float
    x_tip: float
    y_tip: float
    z_tip: float
    root_torque: float
    root_twist: float
    alpha_s: float
    nodes: int
    sol: object

    @property
    def values(self) -> dict:
        return {k: getattr(self, k) for k in ("R", "x_tip", "y_tip", "z_tip", "root_torque",
                                              "root_twist", "alpha_s")}


def _straight(scene: Scene, s: np.ndarray) -> np.ndarray:
    y = np.zeros((16, s.size))
    psi = math.radians(scene.psi0)
    y[2] = scene.weight * (1 - s)
    y[6], y[7], y[11], y[14], y[15] = math.cos(psi), math.sin(psi), 1.0, s, s
    return y


def solve_bvp_scene(scene: Scene, guess: BVPResult | None = None, *, tol: float = 1e-8,
                    max_nodes: int = 100_000) -> BVPResult:
    """Solve one scene with scipy's solve_bvp, from ``guess`` or the straight rod."""
    try:
        from scipy.integrate import solve_bvp
    except ImportError:  # pragma: no cover - scipy is a test dependency
        raise InputError("rodnlp.reference needs scipy: pip install 'rodnlp[test]'") from None
    spring = not scene.rigid_root
    if guess is None:
        s = np.linspace(0.0, 1.0, 21)
        y0, p0 = _straight(scene, s), np.array([0.0]) if spring else None
    else:
        s, y0 = guess.sol.x, guess.sol.y
        p0 = np.array([guess.alpha_s]) if spring else None
    sol = solve_bvp(lambda x, y, *p: _rhs(x, y, scene),
                    (lambda ya, yb, p: _bc(ya, yb, p, scene)) if spring
                    else (lambda ya, yb: _bc(ya, yb, np.array([]), scene)),
                    s, y0, p=p0, tol=tol, max_nodes=max_nodes)
    if sol.status != 0:
        raise SolveError(f"solve_bvp failed at C_Y = {scene.cauchy:g}: {sol.message}",
                         stage="solve_bvp", scene=scene)
    y0, y1 = sol.y[:, 0], sol.y[:, -1]
    a = float(sol.p[0]) if spring else 0.0
    c23 = y0[9] * y0[7] - y0[10] * y0[6]
    mz = y0[3] / scene.lam * y0[8] + y0[4] * c23 + y0[5] / scene.eta * y0[11]
    return BVPResult(R=float(y1[15]), x_tip=float(y1[12]), y_tip=float(y1[13]), z_tip=float(y1[14]),
                     root_torque=float(mz), root_twist=float(y0[5]), alpha_s=a,
                     nodes=int(sol.x.size), sol=sol)


def sweep_bvp(scene: Scene, cauchy, *, tol: float = 1e-8) -> list[BVPResult]:
    """Natural continuation in C_Y with solve_bvp, each point warm-started from the last."""
    out: list[BVPResult] = []
    prev = None
    for c in cauchy:
        prev = solve_bvp_scene(scene.replace(cauchy=float(c)), prev, tol=tol)
        out.append(prev)
    return out
