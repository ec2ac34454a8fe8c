"""An independent solver of the same rod problem with ``scipy.integrate.solve_bvp``.

It is written from the mechanics, not from :mod:`rodnlp.model`, in a different form, so
that comparing the two checks the equations as well as the discretisation:

* the balance laws as vectors in the **fixed** frame, ``n' + f = 0`` and
  ``m' + r' x n = 0`` (n, m the internal force and moment; the model integrates their
  material-frame components, Eqs. 24-29);
* the rotation of the section as a **unit quaternion** q (the model carries direction
  cosines), with ``q' = q (0, kappa) / 2``, kappa = (kappa_x, kappa_y, tau) the material
  curvatures, obtained from the constitutive law ``m = sum_i B_i kappa_i d_i``,
  B = ((EI)_x, (EI)_y, GJ) / (EI)_y = (1/lam, 1, 1/eta) (docs/model.md);
* the Taylor drag ``f = C_Y |n(e_X)| n(e_X)``, ``n(a) = a - (a . d_3) d_3`` with the
  printed ``|n(e_X)| = sin(theta) = sqrt(1 - c31^2)`` (Eq. 24), and the weight ``W e_Z``;
* root frame ``R_Y(alpha_s) R_Z(psi0)`` as a quaternion product, spring ``k_s alpha_s =
  m(0) . e_Y`` (Eq. 3), free end ``n(1) = m(1) = 0``.

State (15 rows): ``n (3), m (3), q (4), r (3), R_int (1)`` and, for a spring root, the
parameter alpha_s.  This is the Python counterpart of the paper's MATLAB ``bvp4c``
(4th-order collocation with residual control), used for cross-checks in the tests and as
the peer in the benchmarks; it needs scipy (a dependency of rodnlp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SolveError, Stage
from ..model.scene import Scene
from ..numerics.cache import ThreadCache
from ..numerics.newton import FastFunction

__all__ = ["BVPResult", "solve_bvp_scene", "sweep_bvp", "sweep_bvp_graded"]


def _rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (3, 3, m) of quaternions q = (w, x, y, z), shape (4, m); their
    columns are the directors d_1 = e_x, d_2 = e_y, d_3 = e_z in the fixed frame."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def _root_quaternion(alpha: float, psi: float) -> np.ndarray:
    """q of R_Y(alpha) R_Z(psi)."""
    qy = np.array([math.cos(alpha / 2), 0.0, math.sin(alpha / 2), 0.0])
    qz = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
    return _quat_mul(qy, qz)


def _curvatures(m: np.ndarray, Rm: np.ndarray, scene: Scene) -> np.ndarray:
    """Material curvatures (kappa_x, kappa_y, tau) from the fixed-frame moment: m . d_i / B_i."""
    B = np.array([1.0 / scene.lam, 1.0, 1.0 / scene.eta])
    return np.einsum("im,ijm->jm", m, Rm) / B[:, None]


def _rhs(s, y, scene: Scene):
    n, m, q, = y[0:3], y[3:6], y[6:10]
    Rm = _rotation(q)
    d3 = Rm[:, 2]
    kap = _curvatures(m, Rm, scene)
    eX = np.array([1.0, 0.0, 0.0])[:, None]
    c31 = d3[0]
    normal = eX - c31 * d3
    sin_t = np.sqrt(np.maximum(1.0 - c31 ** 2, 0.0))
    f = scene.cauchy * sin_t * normal
    f[2] += scene.weight
    dn = -f
    dm = -np.cross(d3, n, axis=0)
    dq = 0.5 * _quat_mul(q, np.vstack([np.zeros_like(kap[0]), kap]))
    return np.vstack([dn, dm, dq, d3, sin_t ** 3])


_BUILT = ThreadCache("reference solver", maxsize=64)
"""The reference solver's exact Jacobians (one per mesh size; they hold evaluation buffers)."""


def _jacobian_function(spatial_dim: int = 14):
    """CasADi Function (y, (C_Y, W, lam, eta)) -> d rhs / d y, the same equations as _rhs
    written once more in CasADi's symbols: the exact Jacobian solve_bvp can be given."""
    import casadi as ca
    y = ca.SX.sym("y", spatial_dim)
    c, wgt, lam, eta = (ca.SX.sym(k) for k in ("c", "w", "lam", "eta"))
    n, m, q = y[0:3], y[3:6], y[6:10]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    Rm = ca.vertcat(
        ca.horzcat(1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
        ca.horzcat(2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
        ca.horzcat(2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)))
    d3 = Rm[:, 2]
    kap = ca.vertcat(ca.dot(m, Rm[:, 0]) * lam, ca.dot(m, Rm[:, 1]), ca.dot(m, Rm[:, 2]) * eta)
    c31 = d3[0]
    sin_t = ca.sqrt(ca.fmax(1.0 - c31 ** 2, 0.0))
    f = c * sin_t * (ca.DM([1.0, 0.0, 0.0]) - c31 * d3) + ca.vertcat(0, 0, wgt)
    k0 = ca.vertcat(0, kap)
    dq = 0.5 * ca.vertcat(qw * k0[0] - qx * k0[1] - qy * k0[2] - qz * k0[3],
                          qw * k0[1] + qx * k0[0] + qy * k0[3] - qz * k0[2],
                          qw * k0[2] - qx * k0[3] + qy * k0[0] + qz * k0[1],
                          qw * k0[3] + qx * k0[2] - qy * k0[1] + qz * k0[0])
    rhs = ca.vertcat(-f, -ca.cross(d3, n), dq, d3, sin_t ** 3)
    return ca.Function("bvp_jac", [y, ca.vertcat(c, wgt, lam, eta)], [ca.jacobian(rhs, y)])


def _mapped_jacobian(m: int):
    """The exact Jacobian mapped over m nodes, with numpy buffers (DM .full() cost more)."""
    base = _BUILT.get("jacobian", _jacobian_function)
    return _BUILT.get(m, lambda: FastFunction(base.map(m)))


def _fun_jac(s, y, scene: Scene):
    """Exact d rhs / d y at every node, shape (14, 14, m), as solve_bvp's fun_jac wants."""
    m = y.shape[1]
    par = np.array([scene.cauchy, scene.weight, scene.lam, scene.eta])
    J = _mapped_jacobian(m)(y.T, np.broadcast_to(par, (m, 4)))[0]
    # FastFunction gives the transpose of CasADi's [J_0 | J_1 | ...]: (14 m, 14), row k 14 + j
    # holding column j of J_k
    return J.reshape(m, 14, 14).transpose(2, 1, 0).copy()


def _bc(ya, yb, p, scene: Scene):
    a = p[0] if p.size else 0.0
    q0 = _root_quaternion(a, math.radians(scene.psi0))
    res = [*(ya[6:10] - q0), *ya[10:14], *yb[0:6]]
    if p.size:
        res.append(scene.root_stiffness * a - ya[4])          # k_s alpha = m(0) . e_Y (Eq. 3)
    return np.array(res)


@dataclass
class BVPResult:
    """Outputs of one solve_bvp solution (dimensionless, docs/model.md) and its mesh size."""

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
    y = np.zeros((14, s.size))
    y[2] = scene.weight * (1 - s)                 # n = W (1 - s) e_Z: tension from the weight
    y[6:10] = _root_quaternion(0.0, math.radians(scene.psi0))[:, None]
    y[12], y[13] = s, s
    return y


def solve_bvp_scene(scene: Scene, guess: BVPResult | None = None, *, tol: float = 1e-8,
                    max_nodes: int = 100_000, exact_jacobian: bool = False) -> BVPResult:
    """Solve one scene with scipy's solve_bvp, from ``guess`` or the straight rod.

    ``exact_jacobian`` gives solve_bvp the exact vectorised d rhs / d y (CasADi's AD of the
    same equations, :func:`_jacobian_function`) instead of its finite differences."""
    from scipy.integrate import solve_bvp
    spring = not scene.rigid_root
    if guess is None:
        s = np.linspace(0.0, 1.0, 21)
        y0, p0 = _straight(scene, s), np.array([0.0]) if spring else None
    else:
        s, y0 = guess.sol.x, guess.sol.y
        p0 = np.array([guess.alpha_s]) if spring else None
    jac = None
    if exact_jacobian:
        def jac(x, y, *p):
            J = _fun_jac(x, y, scene)
            return (J, np.zeros((14, 1, y.shape[1]))) if spring else J
    sol = solve_bvp(lambda x, y, *p: _rhs(x, y, scene),
                    (lambda ya, yb, p: _bc(ya, yb, p, scene)) if spring
                    else (lambda ya, yb: _bc(ya, yb, np.array([]), scene)),
                    s, y0, p=p0, tol=tol, max_nodes=max_nodes, fun_jac=jac)
    if sol.status != 0:
        raise SolveError(f"solve_bvp failed at C_Y = {scene.cauchy:g}: {sol.message}",
                         stage=Stage.REFERENCE, scene=scene)
    y0, y1 = sol.y[:, 0], sol.y[:, -1]
    a = float(sol.p[0]) if spring else 0.0
    R0 = _rotation(y0[6:10, None])
    tau0 = _curvatures(y0[3:6, None], R0, scene)[2, 0]
    return BVPResult(R=float(y1[13]), x_tip=float(y1[10]), y_tip=float(y1[11]), z_tip=float(y1[12]),
                     root_torque=float(y0[5]), root_twist=float(tau0), alpha_s=a,
                     nodes=int(sol.x.size), sol=sol)


def sweep_bvp(scene: Scene, cauchy, *, tol: float = 1e-8,
              exact_jacobian: bool = False) -> list[BVPResult]:
    """Natural continuation in C_Y with solve_bvp, each point warm-started from the last."""
    out: list[BVPResult] = []
    prev = None
    for c in cauchy:
        prev = solve_bvp_scene(scene.replace(cauchy=float(c)), prev, tol=tol,
                               exact_jacobian=exact_jacobian)
        out.append(prev)
    return out


def sweep_bvp_graded(scene: Scene, cauchy, *, tol: float = 1e-8) -> list[BVPResult]:
    """A graded rod (``Segments`` lam / eta) by multi-domain solve_bvp, each point warm-started
    from the last (the first from the straight rod).

    Each segment [a_i, b_i] is mapped to t in [0, 1] (s = a_i + (b_i - a_i) t) with its own
    constant stiffnesses, and the segments are stacked into one system of 14 S states.
    Junction conditions: all 14 states continuous, y_i(1) = y_{i+1}(0).  In this fixed-frame
    form the states are the force n, the *moment* m, the quaternion, the position and the
    drag integral, all continuous across a break (the curvatures m . d_i / B_i jump), so
    the conditions are the mechanics written out; rodnlp writes the same jump as a scaling
    of its curvature states.  Rigid root only.
    """
    from scipy.integrate import solve_bvp
    if not scene.rigid_root:
        raise ValueError("sweep_bvp_graded: rigid root only")
    edges = (0.0,) + scene.breaks + (1.0,)
    S = len(edges) - 1
    lam, eta = scene.segment_values("lam"), scene.segment_values("eta")
    out: list[BVPResult] = []
    sol = None
    for c in cauchy:
        segs = [scene.replace(cauchy=float(c), lam=lam[i], eta=eta[i]) for i in range(S)]

        def fun(t, Y):
            return np.vstack([(edges[i + 1] - edges[i]) * _rhs(None, Y[14 * i:14 * (i + 1)], segs[i])
                              for i in range(S)])

        def bc(Ya, Yb):
            q0 = _root_quaternion(0.0, math.radians(scene.psi0))
            res = [*(Ya[6:10] - q0), *Ya[10:14]]
            for i in range(S - 1):
                res += list(Yb[14 * i:14 * (i + 1)] - Ya[14 * (i + 1):14 * (i + 2)])
            res += list(Yb[14 * (S - 1):14 * (S - 1) + 6])
            return np.array(res)

        if sol is None:
            t = np.linspace(0.0, 1.0, 21)
            Y0 = np.vstack([_straight(segs[i], edges[i] + (edges[i + 1] - edges[i]) * t)
                            for i in range(S)])
        else:
            t, Y0 = sol.x, sol.y
        sol = solve_bvp(fun, bc, t, Y0, tol=tol, max_nodes=100_000)
        if sol.status != 0:
            raise SolveError(f"multi-domain solve_bvp failed at C_Y = {c:g}: {sol.message}",
                             stage=Stage.REFERENCE, scene=scene)
        y0, y1 = sol.y[:14, 0], sol.y[14 * (S - 1):, -1]
        R0 = _rotation(y0[6:10, None])
        tau0 = _curvatures(y0[3:6, None], R0, segs[0])[2, 0]
        out.append(BVPResult(R=float(y1[13]), x_tip=float(y1[10]), y_tip=float(y1[11]),
                             z_tip=float(y1[12]), root_torque=float(y0[5]), root_twist=float(tau0),
                             alpha_s=0.0, nodes=int(sol.x.size), sol=sol))
    return out
