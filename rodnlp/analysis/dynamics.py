"""The rod's motion in time: the nonlinear dynamic Kirchhoff rod, integrated from a perturbed
equilibrium.

Model (the dynamics of :mod:`rodnlp.analysis.stability`, not linearised).  On the collocation
mesh of the static problem (the 3-D model with position states), the balance laws with inertia
read, in the collocation rows of every stage,

    G(w) - h_k e_i . r_tt + h_k e_i . (f(v) - f(0)) = 0        (force rows, i = x, y, z)
    ... - h_k (j_i / B_i) alpha_i = 0                           (curvature rows)

G the static collocation equations, r the centreline at the stage, v = r_t, f the Taylor drag
on the relative velocity ``f(v) = C_Y |n(e_X - eps v)| n(e_X - eps v)``, ``n(a) = a - (a.e_z)
e_z``, ``eps = sqrt(M_a / C_Y)`` (so ``C_Y eps = sqrt(C_Y M_a)``, the fluid damping of the
linear analysis), and alpha the angular acceleration of the section written with the frame's
second derivatives, ``alpha_x = -e_y . e_z'', alpha_y = e_x . e_z'', alpha_z = e_y . e_x''``
(B = (1/lam, 1, 1/eta)).  Linearised about an equilibrium these are exactly the operators
``J_s - sigma^2 M - sigma C`` whose eigenvalues :func:`rodnlp.modes` computes.  The small-damping
limit of ``Dynamics()`` is simulated with its stand-in damping ``sqrt(C_Y M_a) = 3e-3``.

Time scheme: the generalized-alpha method (Chung & Hulbert) in the form of Arnold & Bruls for
constrained mechanical systems: the equations of motion, the rod's inextensibility and its
frame's orthonormality hold exactly at every new time, and positions and velocities are
advanced with an algorithmic acceleration; A-stable, second order, with a numerical damping
of the unresolved frequencies set by ``rho`` (the spectral radius at infinite frequency;
0.8).  The tension is the multiplier of inextensibility: with the plain trapezoidal rule
(rho = 1) it rings, the accelerations do not converge as the step shrinks (measured).  Each
step is one nonlinear boundary-value solve in s by the condensed Newton of the static
problem, the inertia and damping added to its stage blocks
(:meth:`rodnlp.numerics.newton.CondensedNewton.factorise`, ``stage_shift``); the frame's
orthonormality is checked at every step.  The step is controlled by the local error estimate
``dt^2 |beta - 1/6| |A_{n+1} - A_n|`` relative to the current excursion from the equilibrium
(``rtol``).

The start is the equilibrium perturbed along one of its modes (the least stable by default):
the velocities and accelerations of the linear mode ``delta Re(x e^{sigma t})`` at t = 0, and
the configuration in which they hold exactly (``w0 + delta Re x`` violates inextensibility at
O(delta^2), which would show as an acceleration ~ delta^2 / dt^2 in the first step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..checks import flag, real, whole
from ..errors import InputError, SolveError, Stage
from ..lazy import pandas as pd
from ..model import equations as M
from ..model.scene import Dynamics, Specimen
from ..numerics.blas import blas_limited
from ..numerics.kernels import FastFunction, compiled
from ..numerics.problem import Problem
from ..output import Progress
from ..results import Equilibrium
from .stability import LIMIT_DAMPING, check_dynamics, linear_modes

__all__ = ["simulate", "Simulation", "Stepper", "fit_mode", "stage_function", "stage_params"]

MAX_SIM_STEPS = 200_000
"""Steps of one simulation."""


@dataclass(frozen=True, eq=False)
class Simulation:
    """A simulated motion of the rod.

    Attributes
    ----------
    table : DataFrame
        One row per accepted step: ``t`` (units T = sqrt(mu L^4/(EI)_y); ``t_s`` in seconds for
        a specimen), the tip ``x_tip, y_tip, z_tip`` (units L), ``R`` (the instantaneous drag
        along the flow, in units of the rigid rod's), ``root_torque``, ``energy`` (kinetic +
        elastic + weight, units (EI)_y/L), ``dt``, ``iterations`` and the checks
        ``orthonormality`` (largest deviation of the frame from orthonormal at the nodes) and
        ``residual``.  A specimen adds ``drag_N`` and the tips in mm.
    eq : Equilibrium
        The equilibrium it started from.
    dynamics : Dynamics
    sigma : complex
        The eigenvalue of the mode it was started along (released at rest: the least stable
        of the equilibrium it was released from).
    states : tuple of ndarray
        The full state of every row (``full_state=True``; empty otherwise).
    released : float or None
        The C_Y the rod was released at rest under (``simulate(..., cauchy=...)``), else None.
    stopped : bool
        Ended by ``monitor`` before ``t_end``.
    """

    table: pd.DataFrame
    eq: Equilibrium
    dynamics: Dynamics
    sigma: complex
    states: tuple = field(default=(), repr=False)
    problem: Problem | None = field(default=None, repr=False)
    released: float | None = None
    stopped: bool = False

    def __repr__(self) -> str:
        t = self.table
        how = (f"released at rest under C_Y = {self.released:.6g}" if self.released is not None else
               f"started along sigma = {self.sigma.real:.4g}{self.sigma.imag:+.4g}i")
        return f"Simulation({len(t)} steps to t = {t.t.iloc[-1]:.4g}, {how}; .table, .plot())"

    def _repr_html_(self) -> str:
        from ..htmlrepr import card
        t = self.table
        rows = [("steps", len(t) - 1), ("t_end (T)", t.t.iloc[-1]), ("sigma", f"{self.sigma:.6g}")]
        rows += [(f"{c} range", f"{t[c].min():.4g} .. {t[c].max():.4g}") for c in ("y_tip", "R") if c in t]
        return card("rodnlp Simulation", rows, "stopped early" if self.stopped else "")

    def plot(self, axes=None):
        """The tip and the drag against time (:func:`rodnlp.plot.simulation`)."""
        from .. import plot
        return plot.simulation(self, axes=axes)


# ---------------------------------------------------------------------------
# The stage terms: inertia, damping, rotary inertia (CasADi, mapped over every stage)
# ---------------------------------------------------------------------------
def stage_function(n: int, L) -> ca.Function:
    """local(z, ka, kv, c, par) -> (terms (n), d terms / dz (n, n)) of one stage.

    z the stage state; q = (positions, e_x, e_z) of z; the step's scheme makes the acceleration
    and velocity linear in q: a = c0 q + ka, v = c1 q + kv (ka, kv (9) from the history, c =
    (c0, c1)); par = (h, C_Y, eps, lam, eta, j_x, j_y, j_z)."""
    z = ca.SX.sym("z", n)
    ka, kv = ca.SX.sym("ka", 9), ca.SX.sym("kv", 9)
    c = ca.SX.sym("c", 2)
    par = ca.SX.sym("par", 8)
    h, cy, eps, lam, eta, jx, jy, jz = (par[i] for i in range(8))
    q = ca.vertcat(z[L.positions], z[L.e_x], z[L.e_z])
    a = c[0] * q + ka
    v = c[1] * q + kv
    ex, ez = z[L.e_x], z[L.e_z]
    ey = ca.cross(ez, ex)
    eX = ca.DM([1.0, 0.0, 0.0])

    def drag(vel):
        u = eX - eps * vel
        up = u - ca.dot(u, ez) * ez
        return cy * ca.sqrt(ca.dot(up, up) + M.DELTA) * up
    df = drag(v[0:3]) - drag(ca.DM.zeros(3))
    out = ca.SX.zeros(n)
    fr = list(range(L.forces.start, L.forces.stop))
    for i, e in enumerate((ex, ey, ez)):
        out[fr[i]] = h * ca.dot(e, df - a[0:3])
    kx, ky, tz = (L.index(k) for k in ("kappa_x", "kappa_y", "tau"))
    a_ex, a_ez = a[3:6], a[6:9]
    out[kx] = out[kx] - h * lam * jx * (-ca.dot(ey, a_ez))
    out[ky] = out[ky] - h * jy * ca.dot(ex, a_ez)
    out[tz] = out[tz] - h * eta * jz * ca.dot(ey, a_ex)
    return ca.Function(f"rodnlp_stage_terms_{n}", [z, ka, kv, c, par], [out, ca.jacobian(out, z)])


def relative_velocity_scale(cy: float, dyn: Dynamics) -> float:
    """eps of the drag on the relative velocity ``n(e_X - eps v)``: the fluid damping
    ``sqrt(C_Y M_a)`` (or the stand-in of the small-damping limit) over C_Y."""
    damp = LIMIT_DAMPING if dyn.damping_limit else math.sqrt(cy * (dyn.mass_number or 0.0))
    return damp / cy if cy > 0 else 0.0


def stage_params(pb: Problem, p: np.ndarray, cy: float, dyn: Dynamics) -> np.ndarray:
    """(8, N d) parameters of :func:`stage_function` at every stage: h, C_Y, eps, lam, eta
    (each interval's own), j_x, j_y, j_z."""
    d = pb.newton.d
    P = pb.tr.interval_params(p)                                           # (N, 6)
    h = np.repeat(pb.tr.h, d)
    k = h.size
    return np.vstack([h, np.full(k, cy), np.full(k, relative_velocity_scale(cy, dyn)), np.repeat(P[:, 1], d),
                      np.repeat(P[:, 2], d), np.full(k, dyn.j_x), np.full(k, dyn.j_y), np.full(k, dyn.j_z)])


class Stepper:
    """One simulation's problem, stage function and bookkeeping."""

    def __init__(self, pb: Problem, scene, dyn: Dynamics) -> None:
        self.pb, self.cn, self.L = pb, pb.newton, pb.layout.state
        cn, L = self.cn, self.L
        self.N, self.d, self.n = cn.N, cn.d, cn.n
        self.p = pb.params(scene)
        key = ("stage_terms",)
        if key not in pb.memo:            # one per problem (and so per thread: problems are kept per thread)
            # compiled at once (a simulation is thousands of evaluations; rodnlp.numerics.kernels)
            f = compiled(stage_function(self.n, L), memo=("stage_terms", pb.variant))
            pb.memo[key] = FastFunction(f.map(self.N * self.d, "serial"))
        self.f = pb.memo[key]
        cy = float(scene.cauchy)
        self.par = stage_params(pb, self.p, cy, dyn)                         # (8, N d)
        eps = relative_velocity_scale(cy, dyn)
        self.cy, self.eps, self.dyn, self.weight, self.scene = cy, eps, dyn, float(scene.weight), scene
        self.q_eq, self.tol = None, 1e-12
        self.floor = 1e-300               # the step control's least excursion from q_eq
        self.hb = (pb.tr.h[:, None] * np.asarray(pb.tr.B)[None, :]).ravel()   # quadrature weights per stage
        self.q_idx = np.r_[np.arange(L.positions.start, L.positions.stop), np.arange(L.e_x.start, L.e_x.stop),
                           np.arange(L.e_z.start, L.e_z.stop)]

    def stage_q(self, w: np.ndarray) -> np.ndarray:
        """(N d, 9): positions, e_x, e_z at every stage (w real, or a complex mode vector)."""
        N, d, n = self.N, self.d, self.n
        S = self.pb.tr.states(w)[: N * (d + 1)].reshape(N, d + 1, n)[:, 1:, :]
        return S.reshape(N * d, n)[:, self.q_idx]

    def residual(self, w, ka, kv, c):
        """G + stage terms, and the stage blocks of their Jacobian (N, d n, d n)."""
        cn, N, d, n = self.cn, self.N, self.d, self.n
        g = cn.G(w, self.p)[0].ravel().copy()
        _, Z, _ = cn.split(w)
        K = N * d
        out, jac = self.f(Z.reshape(K, n), ka, kv, np.broadcast_to(c, (K, 2)), self.par.T)   # (K, n), (K n, n)
        g[cn.rows_colloc] += out.reshape(N, d * n)                # stage-major within each interval
        J = jac.reshape(K, n, n).transpose(0, 2, 1)               # (K, rows, cols)
        S = np.zeros((N, d * n, d * n))
        Jb = J.reshape(N, d, n, n)
        for j in range(d):
            S[:, j * n:(j + 1) * n, j * n:(j + 1) * n] = Jb[:, j]
        return g, S

    def outputs(self, w, v_stage, q_stage) -> dict:
        """Tip, drag, root torque, energy and the frame check of a state."""
        cn, L = self.cn, self.L
        Xn, Z, _ = cn.split(w)
        tip = Xn[-1][L.positions]
        ex, ez = q_stage[:, 3:6], q_stage[:, 6:9]
        u = np.array([1.0, 0.0, 0.0]) - self.eps * v_stage[:, 0:3]
        up = u - np.sum(u * ez, 1)[:, None] * ez
        fx = np.sqrt(np.sum(up * up, 1) + M.DELTA) * up[:, 0]
        R = float(np.sum(self.hb * fx))
        P = self.pb.tr.interval_params(self.p)
        X0 = Xn[0]
        kx0, ky0, t0 = (X0[L.index(k)] for k in ("kappa_x", "kappa_y", "tau"))
        c13, c33 = X0[L.e_x][2], X0[L.e_z][2]
        ey0 = np.cross(X0[L.e_z], X0[L.e_x])
        torque = kx0 / P[0, 1] * c13 + ky0 * ey0[2] + t0 / P[0, 2] * c33
        Zs = Z.reshape(-1, self.n)
        lam, eta = self.par[3], self.par[4]
        kx, ky, tau = (Zs[:, L.index(k)] for k in ("kappa_x", "kappa_y", "tau"))
        elastic = 0.5 * np.sum(self.hb * (kx ** 2 / lam + ky ** 2 + tau ** 2 / eta))
        kinetic = 0.5 * np.sum(self.hb * np.sum(v_stage[:, 0:3] ** 2, 1))
        if self.dyn.rotary:
            ey = np.cross(ez, ex)
            wx = -np.sum(ey * v_stage[:, 6:9], 1)
            wy = np.sum(ex * v_stage[:, 6:9], 1)
            wz = np.sum(ey * v_stage[:, 3:6], 1)
            kinetic += 0.5 * np.sum(self.hb * (self.dyn.j_x * wx ** 2 + self.dyn.j_y * wy ** 2
                                               + self.dyn.j_z * wz ** 2))
        potential = -self.weight * np.sum(self.hb * q_stage[:, 2])      # the weight is the dead load W e_Z
        ex_n, ez_n = Xn[:, L.e_x], Xn[:, L.e_z]
        ortho = float(max(np.max(np.abs(np.sum(ex_n * ex_n, 1) - 1)), np.max(np.abs(np.sum(ez_n * ez_n, 1) - 1)),
                          np.max(np.abs(np.sum(ex_n * ez_n, 1)))))
        return dict(x_tip=float(tip[0]), y_tip=float(tip[1]), z_tip=float(tip[2]), R=R, root_torque=float(torque),
                    energy=float(kinetic + elastic + potential), kinetic=float(kinetic), orthonormality=ortho)


# ---------------------------------------------------------------------------
# The integration
# ---------------------------------------------------------------------------
@blas_limited
def simulate(eq: Equilibrium, t_end: float, *, perturbation: float = 1e-3, mode: int | None = None,
             dynamics: Dynamics | None = None, specimen: Specimen | None = None, dt: float | None = None,
             rtol: float = 1e-5, adaptive: bool = True, rho: float = 0.8, full_state: bool = False,
             max_steps: int | None = None, progress: bool | None = None, cauchy: float | None = None,
             monitor=None) -> Simulation:
    """The nonlinear motion of the rod from ``eq`` perturbed along one of its modes, to ``t_end``
    (or released at rest from ``eq`` under another flow, ``cauchy``).

    Parameters
    ----------
    eq : Equilibrium
        The equilibrium to start from (any scene, any branch).
    t_end : float
        Final time, in units T = sqrt(mu L^4 / (EI)_y) (``specimen.time_unit`` seconds).
    perturbation : float
        Largest displacement of the start from the equilibrium, in units of L (the mode's
        shape scaled to it, with the mode's own velocity and acceleration).
    mode : int, optional
        The mode number to start along (1 = the lowest |sigma|, as in :func:`rodnlp.modes`);
        default the least stable.
    dynamics : Dynamics, optional
        Default: the scene's own (a specimen's), else ``Dynamics()`` (its small-damping limit is
        simulated with the stand-in damping 3e-3).
    specimen : Specimen, optional
        Adds ``t_s`` (s), ``drag_N`` and the tips in mm; default the scene's own specimen.
    dt : float, optional
        First step (default a fortieth of the started mode's period).
    rtol : float
        Local error per step (Newmark's estimate) relative to the current excursion.
    adaptive : bool
        Adapt the step to ``rtol``; ``False`` keeps ``dt`` (for convergence studies).
    rho : float
        Spectral radius of the generalized-alpha scheme at infinite frequency, in [0.5, 1): the
        numerical damping of the unresolved modes that keeps the rod's constraint forces
        (the tension) from ringing; the resolved motion is second-order accurate.
    full_state : bool
        Keep the state of every step (``Simulation.states``).
    max_steps : int, optional
        The most steps; default as many as the motion needs (:func:`steps_needed`, with a margin
        of 1.5), refused before it starts where that is over 200,000.  Reached anyway, the
        :class:`SolveError` keeps what was computed (``partial``, a Simulation to that time).
    progress : bool, optional
        A progress bar over the time (default: on a terminal).
    cauchy : float, optional
        Release the rod at rest, in ``eq``'s configuration, under this C_Y (a step change of the
        flow: past a fold, say, where ``eq`` has no equilibrium near).  ``perturbation`` and
        ``mode`` are then not used, except that the step control's excursion is at least
        ``perturbation``.  The start's accelerations are the equations of motion's own (from a
        first short step, a twentieth of the default first step).
    monitor : callable, optional
        ``monitor(t, w, problem) -> bool`` after every accepted step (``w`` the state on the
        simulation's ``problem``); True ends the simulation there (``Simulation.stopped``).

    Returns
    -------
    Simulation
        ``.table`` (t, tips, R, root torque, energy, dt, checks), ``.sigma``, ``.states``.

    Raises
    ------
    SolveError
        A step whose Newton solve fails even at a thousandth of the starting step (the motion
        left the model's range, e.g. the rod folded onto itself), or ``max_steps`` reached.
    """
    if not isinstance(eq, Equilibrium):
        raise InputError(f"`eq` must be a rodnlp.Equilibrium, got {type(eq).__name__}.", argument="eq")
    t_end = real("t_end", t_end, lo=1e-6, hi=1e7, what="units T; shorter than a millionth of T is no motion")
    perturbation = real("perturbation", perturbation, lo=0.0, hi=0.5, lo_open=True)
    rtol = real("rtol", rtol, lo=1e-12, hi=0.1)
    rho = real("rho", rho, lo=0.5, hi=1.0, hi_open=True)
    adaptive, full_state = flag("adaptive", adaptive), flag("full_state", full_state)
    if max_steps is not None:
        max_steps = whole("max_steps", max_steps, lo=1, hi=MAX_SIM_STEPS)
    specimen = _check_specimen(specimen, eq)
    dyn = check_dynamics(dynamics, specimen, eq.scene)
    if monitor is not None and not callable(monitor):
        raise InputError(f"`monitor` must be a callable (t, w, problem) -> bool, got {type(monitor).__name__}.",
                         argument="monitor")
    coef = alpha_coefficients(rho)
    if cauchy is None:
        st, w, hist, sigma = _start(eq, dyn, perturbation, mode)
    else:
        cauchy = real("cauchy", cauchy, lo=0.0, lo_open=True, hi=1e7)
        st, w, hist, sigma = _release(eq, dyn, cauchy, coef)
        st.floor = perturbation
    omega = max(abs(sigma.imag), abs(sigma), 1e-3)
    h = real("dt", dt, lo=0.0, lo_open=True) if dt is not None else 2 * math.pi / omega / 40
    max_steps = _step_budget(max_steps, omega, t_end, rtol, rho, h, adaptive)
    try:
        recs, states, stopped = _integrate(st, w, hist, h, t_end, coef, rtol, adaptive, full_state, max_steps,
                                           progress, omega, monitor)
    except _Stopped as e:
        err = SolveError(str(e), stage=Stage.CONTINUATION, scene=eq.scene)
        err.partial = _simulation(e.recs, e.states, eq, dyn, sigma, st, cauchy, specimen, True, check=False)
        raise err from None
    return _simulation(recs, states, eq, dyn, sigma, st, cauchy, specimen, stopped)


STEP_FACTOR = 1.25
"""The steps an adaptive run takes over the local error model's count (measured 1.07 on R3 at
C_Y 430 excited in its least stable mode, omega = 77.3; 1.29 and 1.33 on R3's scene at C_Y 20,
psi0 30, at omega = 44.9 and 7.09: the error control sees the other modes too)."""


def steps_needed(omega: float, t_end: float, rtol: float, rho: float = 0.8) -> int:
    """Steps an adaptive simulation takes to ``t_end`` while its motion oscillates at ``omega``
    (rad per T): the local error of the scheme, |beta - 1/6| (omega h)^3 of the amplitude, meets
    ``rtol`` at omega h = (rtol / |beta - 1/6|)^(1/3) (0.041 at rtol 1e-5), times
    :data:`STEP_FACTOR`.  What limits the step is the motion itself: a default run is excited
    in the least stable mode, which on R3 at C_Y 430, psi0 0 is a weakly damped one at 77 rad/T
    (a period of 0.08 T), so 16 T take about 32,000 steps, not a stiffness of the scheme."""
    beta = alpha_coefficients(rho)[3]
    wh = (rtol / max(abs(beta - 1.0 / 6.0), 1e-3)) ** (1.0 / 3.0)
    return int(math.ceil(STEP_FACTOR * t_end * omega / wh))


def _step_budget(max_steps, omega, t_end, rtol, rho, h, adaptive) -> int:
    """The step limit: the caller's, else 1.5 times what the motion needs (refused before it
    starts where that is over :data:`MAX_SIM_STEPS`)."""
    if max_steps is not None:
        return max_steps
    need = steps_needed(omega, t_end, rtol, rho) if adaptive else int(math.ceil(t_end / h))
    if 1.5 * need > MAX_SIM_STEPS:
        raise InputError(f"simulate: t_end = {t_end:g} T needs about {need} steps (the motion oscillates at "
                         f"{omega:.4g} rad/T, resolved at rtol = {rtol:g}), over the limit of {MAX_SIM_STEPS}; "
                         "lower t_end, raise rtol, or pass max_steps to run part of it.", argument="t_end")
    return max(1000, int(1.5 * need))


def _simulation(recs, states, eq, dyn, sigma, st, cauchy, specimen, stopped, check: bool = True) -> "Simulation":
    """The Simulation of the steps taken (its table in the specimen's units too)."""
    tab = pd.DataFrame(recs)
    if specimen is not None:
        U = specimen.speed(st.cy)
        tab.insert(1, "t_s", tab.t * specimen.time_unit)
        tab["drag_N"] = [specimen.drag(r, U) for r in tab.R]
        for c in ("x_tip", "y_tip", "z_tip"):
            tab[f"{c}_mm"] = tab[c] * specimen.L * 1e3
    worst = float(tab.orthonormality.max())
    if check and not worst <= 1e-6:
        raise SolveError(f"simulate: the frame left orthonormality by {worst:.1e}; refine the mesh (disc) of "
                         "the equilibrium or lower rtol.", stage=Stage.VERIFY, scene=eq.scene)
    return Simulation(tab, eq, dyn, sigma, tuple(states), st.pb, cauchy, stopped)


def _check_specimen(specimen, eq: Equilibrium):
    """The specimen whose units a simulation's table uses: the one given, which must be the rod
    that was solved (its units of time, length and force), else the scene's own."""
    if specimen is None:
        return eq.scene.specimen
    if not isinstance(specimen, Specimen):
        raise InputError(f"`specimen` must be a rodnlp.Specimen, got {type(specimen).__name__}.", argument="specimen")
    specimen.check_solved(eq.scene, fields=("weight",))
    return specimen


def _start(eq: Equilibrium, dyn: Dynamics, perturbation: float, mode: int | None):
    """(stepper, start state, history (q, v, a, A), sigma) of a motion started along a mode."""
    scene = eq.scene
    w0, sig, x, pb = linear_modes(eq.problem, scene, np.asarray(eq.w), dyn)
    k = int(np.argmax(sig.real)) if mode is None else whole("mode", mode, lo=1, hi=len(sig)) - 1
    sigma = complex(sig[k])
    st = Stepper(pb, scene, dyn)
    st.q_eq, st.tol = st.stage_q(w0), 1e-12 * (1.0 + float(np.max(np.abs(w0))))
    # the mode: phase so that its largest displacement (nodes and stages, the tip included) is
    # real, scaled to `perturbation`
    xp = pb.tr.states(x[:, k].astype(complex))[:, st.q_idx[0:3]]
    big = np.unravel_index(np.argmax(np.abs(xp)), xp.shape)
    xk = x[:, k] * (perturbation * np.conj(xp[big]) / abs(xp[big]) ** 2)
    a0, v0 = np.real(sigma ** 2 * st.stage_q(xk)), np.real(sigma * st.stage_q(xk))
    # the start on the rod's constraints: the configuration in which the mode's accelerations and
    # velocities hold exactly (w0 + Re x only to O(delta^2): inextensibility moves the tip in z)
    got = _newton(st, w0 + np.real(xk), a0, v0, np.zeros(2), st.tol, 20)
    if got is None:
        raise SolveError("simulate: the perturbed start could not be put on the rod's constraints; give a smaller "
                         "perturbation.", stage=Stage.NEWTON, scene=scene)
    return st, got[0], (st.stage_q(got[0]), v0, a0, a0), sigma


def _release(eq: Equilibrium, dyn: Dynamics, cauchy: float, coef):
    """(stepper, start state, history, sigma) of the rod released at rest in eq's configuration
    under C_Y = cauchy.  The accelerations at rest are those of the equations of motion: a
    first short step from zero accelerations (a twentieth of simulate's first), where the
    balance laws hold exactly with the step's acceleration, gives them to O(that step) (a much
    shorter step loses them to rounding: its mass terms ~ 1 / dt^2 swamp the residual; at a
    twentieth of simulate's first step Newton's floor is ~3e-9 on R3, measured)."""
    w0, sig, _, pb = linear_modes(eq.problem, eq.scene, np.asarray(eq.w), dyn)
    sigma = complex(sig[int(np.argmax(sig.real))])
    st = Stepper(pb, eq.scene.replace(cauchy=cauchy), dyn)
    q0 = st.stage_q(w0)
    st.q_eq, st.tol = q0, 1e-12 * (1.0 + float(np.max(np.abs(w0))))
    zero = np.zeros_like(q0)
    omega = max(abs(sigma.imag), abs(sigma), 1e-3)
    got = _step(st, w0, (q0, zero, zero, zero), 0.05 * 2 * math.pi / omega / 40, st.tol, coef)
    if got is None:
        raise SolveError(f"simulate: the rod could not be released at C_Y = {cauchy:g} (the first step's Newton "
                         "solve failed); release it nearer the equilibrium's own C_Y.", stage=Stage.NEWTON,
                         scene=st.scene)
    a = got[1][2]
    return st, w0, (q0, zero, a, a), sigma


class _Stopped(Exception):
    """The step limit was reached: the message, and the rows and states so far."""

    def __init__(self, message: str, recs: list, states: list) -> None:
        super().__init__(message)
        self.recs, self.states = recs, states


def _integrate(st: "Stepper", w, hist, h, t_end, coef, rtol, adaptive, full_state, max_steps, progress, omega,
               monitor=None):
    """The time loop: (rows of the table, states, stopped by the monitor)."""
    t, w_prev = 0.0, None
    recs = [dict(t=0.0, **st.outputs(w, hist[1], hist[0]), dt=0.0, iterations=0, residual=0.0)]
    states = [w.copy()] if full_state else []
    h_min = 1e-3 * (2 * math.pi / omega / 40)
    with Progress(100, progress, "rodnlp simulate", unit="%") as bar:
        done_pct = 0
        while t < t_end * (1 - 1e-12):
            if len(recs) > max_steps:
                raise _Stopped(f"simulate: {max_steps} steps reached at t = {t:.6g} of {t_end:g}; raise "
                               "max_steps or rtol (the error's `partial` holds the motion so far).", recs, states)
            h = min(h, t_end - t)
            guess = w if w_prev is None else w + (w - w_prev) * min(1.0, h / max(recs[-1]["dt"], 1e-300))
            res = _step(st, guess, hist, h, st.tol, coef)
            if res is None:
                if h < h_min:
                    raise SolveError(f"simulate: the Newton solve of the step at t = {t:.6g} failed even with "
                                     f"dt = {h:.3g}; the motion may have left the model's range.",
                                     stage=Stage.NEWTON, scene=st.scene)
                h /= 4
                continue
            w_new, new, its, resid = res
            excursion = max(float(np.max(np.abs(new[0][:, 0:3] - st.q_eq[:, 0:3]))), st.floor)
            # local error of q ~ h^2 |beta - 1/6| |A_{n+1} - A_n| (A is smooth; a carries the constraint's noise)
            err = float(np.max(np.abs(new[3][:, 0:3] - hist[3][:, 0:3]))) * h * h * abs(coef[3] - 1 / 6) \
                / (rtol * excursion)
            if adaptive and err > 1.0:
                h *= max(0.2, 0.9 * err ** (-1 / 3))
                continue
            t += h
            w_prev, w, hist = w, w_new, new
            recs.append(dict(t=t, **st.outputs(w, new[1], new[0]), dt=h, iterations=its, residual=resid))
            if full_state:
                states.append(w.copy())
            pct = int(100 * t / t_end)
            if pct > done_pct:
                bar.update(pct - done_pct)
                done_pct = pct
            if adaptive:
                h *= min(2.0, max(0.5, 0.9 * max(err, 1e-12) ** (-1 / 3)))
            if monitor is not None and monitor(t, w, st.pb):
                return recs, states, True
    return recs, states, False


def _newton(st: Stepper, guess: np.ndarray, ka, kv, c, tol: float, max_iter: int = 12):
    """Newton on G + stage terms, chord steps on one factorisation while they contract by 10
    (it is refreshed otherwise): (w, iterations, residual) or None."""
    w = guess.copy()
    prev, small, fac = np.inf, 1e-12 * (1.0 + float(np.max(np.abs(guess)))), None
    for it in range(1, max_iter + 1):
        g, S = st.residual(w, ka, kv, c)
        r = float(np.max(np.abs(g)))
        if not np.isfinite(r):
            return None
        if r <= tol or (it > 2 and r > 0.5 * prev and r <= 1e3 * tol):   # converged, or at the rounding floor
            return w, it, r
        if it > 6 and r > 0.5 * prev:
            return None
        try:
            if fac is None or r > 0.1 * prev:
                fac = st.cn.factorise(w, st.p, stage_shift=S)
            dw = fac.solve(g)
        except np.linalg.LinAlgError:
            return None
        w = w - dw
        prev = r
        if float(np.max(np.abs(dw))) <= small:       # converged to the rounding floor of the step
            return w, it, r
    return None


def alpha_coefficients(rho: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of the generalized-alpha method with spectral radius
    ``rho`` at infinite frequency (Chung & Hulbert), second order, A-stable."""
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    g = 0.5 - am + af
    return am, af, g, 0.25 * (g + 0.5) ** 2


def _step(st: Stepper, guess: np.ndarray, hist, h: float, tol: float, coef, max_iter: int = 12):
    """One generalized-alpha step of size h from hist = (q, v, a, A) (A the algorithmic
    acceleration): the equations of motion hold exactly at the new time (the rod's constraints
    too), q and v are advanced with A.  Returns (w, (q, v, a, A), iterations, residual) or None
    if Newton fails."""
    am, af, gm, bt = coef
    qn, vn, an, An = hist
    bq = qn + h * vn + h * h * (0.5 - bt) * An                  # q1 = bq + beta h^2 A1
    c0 = (1 - am) / ((1 - af) * bt * h * h)                     # a1 = c0 q1 + ka
    ka = (-(1 - am) * bq / (bt * h * h) + am * An - af * an) / (1 - af)
    c1 = gm / (bt * h)                                          # v1 = c1 q1 + kv
    kv = vn + h * (1 - gm) * An - gm * bq / (bt * h)
    got = _newton(st, guess, ka, kv, np.array([c0, c1]), tol, max_iter)
    if got is None:
        return None
    w, it, r = got
    q = st.stage_q(w)
    A = (q - bq) / (bt * h * h)
    return w, (q, c1 * q + kv, c0 * q + ka, A), it, r


def fit_mode(t: np.ndarray, y: np.ndarray, sigma0: complex) -> complex:
    """The eigenvalue sigma of a signal y(t) = y_inf + Re(c e^{sigma t}) by least squares (from
    ``sigma0``): the growth rate and frequency of a simulated motion."""
    from scipy.optimize import least_squares
    t, y = np.asarray(t, float), np.asarray(y, float)

    def model(p):
        g, w_, cr, ci, y0 = p
        return y0 + np.exp(g * t) * (cr * np.cos(w_ * t) - ci * np.sin(w_ * t))
    amp = float(np.max(np.abs(y - y.mean())))
    p0 = [sigma0.real, abs(sigma0.imag), amp, 0.0, float(y.mean())]
    best = None
    for phase in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi):
        p0[2], p0[3] = amp * math.cos(phase), amp * math.sin(phase)
        r = least_squares(lambda p: model(p) - y, p0, x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or r.cost < best.cost:
            best = r
    return complex(best.x[0], best.x[1])
