"""Limit cycles of the fluttering rod: continued from the Hopf point, with their amplitude,
period, mean drag and Floquet stability.

Past a flutter onset (a Hopf point of the equilibrium branch, where a complex pair of the
linearised dynamics crosses the imaginary axis) the static equilibrium is unstable and the
rod oscillates.  :func:`flutter` finds the onset C_H on the branch (the sweep's located
stability change), starts the family of periodic orbits on its critical eigenvector and
follows it in its amplitude A (the first-harmonic amplitude of the tip coordinate that moves
most, units L), C_Y free, so that a fold of cycles is passed like any other point; then it
solves the cycle at each requested C_Y.  Each cycle is one Newton solve of the space-time
system of :mod:`rodnlp.analysis.spacetime` (Fourier collocation in time, ``harmonics``
harmonics, on the equilibrium's own mesh in s).

Near the onset A^2 grows linearly in C_Y - C_H: the branch leaves on the unstable side of the
equilibrium (supercritical, the cycles stable) or on the stable side (subcritical, unstable).
Stability is read off the Floquet exponents (Hill's method on the same system: the trivial one
at 0 is the phase; ``stable`` if every other has a negative real part).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..checks import flag, real, whole
from ..errors import InputError, SolveError, Stage, StabilityWarning
from ..lazy import pandas as pd
from ..model.scene import Dynamics, Scene, Specimen
from ..numerics.blas import blas_limited
from ..output import Progress
from ..results import SpecialKind
from .dynamics import Stepper
from .forward import solve, sweep, sweep_target
from .spacetime import SpaceTime, floquet, solve_cycle
from .stability import check_dynamics, linear_modes

__all__ = ["flutter", "Cycles"]

HARMONICS = 5
"""First harmonics in time (M = 11 phases): R3's cycles at psi0 = 0 to 1e-8."""
TIME_TOL = 1e-5
"""The cycle's error estimate in time: its two highest harmonics, relative to the largest first
harmonic, in the tip's coordinates (two: symmetry may silence every other one).  Above it the
harmonics are raised (up to H_MAX).  The estimate is conservative: the error is about the next
harmonics, a factor rho^2 below (rho the spectrum's decay per harmonic: about 0.03 at psi0 = 0,
0.3-0.5 for R3's large cycles at psi0 = 75), so the outputs hold to about 3e-6 or better."""
H_MAX = 30
FLOQUET_HARMONICS = 7
"""Harmonics of the Floquet analysis (at least those of the orbit)."""
A_START = 2e-3
"""First amplitude of the continuation from the Hopf point (units L)."""
A_MAX = 0.3
STABLE_TOL = 1e-6
"""Floquet exponents with a real part below this (times omega) count as decaying."""


@dataclass(frozen=True, eq=False)
class Cycles:
    """Periodic orbits past a flutter onset.

    Attributes
    ----------
    table : DataFrame
        One row per cycle at a requested C_Y: ``cauchy``, ``period`` (units T), ``omega``,
        peak-to-peak tip excursions ``amplitude_x_tip, amplitude_y_tip, amplitude_z_tip``
        (units L), ``mean_R`` and ``rms_R`` (the rms of R about its mean), ``static_R`` (the
        unstable equilibrium's), ``mean_root_torque``, ``rms_root_torque``, the mean tip
        ``x_tip_mean, y_tip_mean, z_tip_mean``, ``floquet_max`` (the largest real part of the non-trivial
        Floquet exponents), ``multiplier_max`` (its |mu|), ``stable``, ``kind``
        (supercritical / subcritical), ``A`` (the continuation amplitude), ``harmonics`` (the
        mesh in time) and ``time_error`` (its error estimate).  A specimen adds ``U``,
        ``period_s``, the amplitudes in mm and the drags in N.
    branch : DataFrame
        The continuation from the Hopf point (its first row the onset, A = 0): the columns of
        ``table`` without the Floquet ones.
    hopf : dict
        The onset: ``cauchy``, ``omega``, ``period``, ``kind`` and ``slope`` (dC_Y / dA^2).
    folds : tuple of dict
        Folds of cycles (``cauchy``, ``A``) met on the branch.
    static : DataFrame
        The equilibrium branch (the sweep) across the range.
    """

    table: pd.DataFrame
    branch: pd.DataFrame
    hopf: dict
    folds: tuple
    static: pd.DataFrame
    dynamics: Dynamics
    specimen: Specimen | None = None
    states: tuple = field(default=(), repr=False)
    requested: tuple = ()
    """The C_Y values asked for (a value the family does not reach has no row)."""

    def __repr__(self) -> str:
        h = self.hopf
        return (f"Cycles({len(self.table)} cycles from a {h['kind']} flutter onset at C_Y = {h['cauchy']:.6g}, "
                f"period {h['period']:.4g} T; .table, .branch, .plot())")

    def _repr_html_(self) -> str:
        from ..htmlrepr import card
        h = self.hopf
        rows = [("onset", h["kind"]), ("onset C_Y", h["cauchy"]), ("period (T)", h["period"]), ("cycles", len(self.table))]
        return card("rodnlp Cycles", rows, "", self.table)

    def plot(self, kind: str = "bifurcation", axes=None):
        """``"bifurcation"``: the static branch with the cycles' tip excursions;
        ``"drag"``: the mean drag in flutter beside the static drag (:mod:`rodnlp.plot`)."""
        from .. import plot
        return plot.cycles(self, kind=kind, axes=axes)


def _onset(target, cs, psi0, side, dynamics, disc):
    """(specimen, base scene, the static branch's table, the flutter onset C_H, the equilibrium
    at it)."""
    spec, pts, base = sweep_target(target, cs, None, psi0)
    kw = dict(psi0=psi0) if spec is not None else {}

    def quiet_sweep(cauchy, **extra):
        with warnings.catch_warnings():          # that the branch flutters is the point here
            warnings.simplefilter("ignore", StabilityWarning)
            return sweep(spec if spec is not None else base, cauchy=cauchy, side=side, disc=disc,
                         dynamics=dynamics, error_estimate=False, progress=False, **kw, **extra)
    lo, hi = float(pts[0]), float(pts[-1])
    rows: list = []
    tab = quiet_sweep(np.unique(np.concatenate([np.geomspace(min(1.0, lo), 0.8 * lo, 10),
                                                np.linspace(0.8 * lo, lo, 6), pts])), callback=rows.append)
    c_h = _pick_onset(tab.attrs.get("special", ()), lo, hi, base)
    # the onset's equilibrium from the sweep's last row below it (on the branch the sweep
    # followed with its stability checks: past a pitchfork, the side branch), by one Newton
    # solve -- not a second sweep (measured: about 3 s less per call, the same cycles to 1e-10)
    below = max((eq for eq in rows if eq.scene.cauchy <= c_h), key=lambda eq: eq.scene.cauchy)
    eq_h = solve(below.scene.replace(cauchy=c_h), guess=below, disc=disc, error_estimate=False,
                 check_stability=False)
    return spec, base, tab, c_h, eq_h


_CHANGES = (SpecialKind.FLUTTER, SpecialKind.DIVERGENCE, SpecialKind.QUASI_STATIC_TORSION,
            SpecialKind.RESTABILISED)


def _pick_onset(special, lo: float, hi: float, base) -> float:
    """The flutter onset whose cycles are those at [lo, hi]: the last change of stability at or
    below lo if it is a flutter (the equilibrium at lo flutters from there), else the first
    flutter inside the range.  (R3 at psi0 = 90 flutters at C_Y 126.8, restabilises at 526.2
    and flutters again at 907.4: the cycles at 910-1000 are the last onset's, not the first's.)"""
    changes = sorted((s for s in special if s.kind in _CHANGES), key=lambda s: s.value)
    below = [s for s in changes if s.value <= lo]
    if below and below[-1].kind == SpecialKind.FLUTTER:
        return float(below[-1].value)
    inside = [s for s in changes if lo < s.value <= hi and s.kind == SpecialKind.FLUTTER]
    if inside:
        return float(inside[0].value)
    why = (f"; it lost stability at {base.where(below[-1].value)} by {below[-1].kind}, which is not flutter"
           if below and below[-1].kind != SpecialKind.RESTABILISED else "")
    raise SolveError(f"no flutter onset on the equilibrium branch for {base.where(lo)} to {base.where(hi)}"
                     f"{why}: nothing flutters there (it is stable, or loses stability otherwise).",
                     stage=Stage.STABILITY, scene=base)


class _Family:
    """The cycles of one onset: the space-time system and the running solution."""

    def __init__(self, eq, dyn: Dynamics, harmonics: int) -> None:
        w0, sig, x, pb = linear_modes(eq.problem, eq.scene, np.asarray(eq.w), dyn)
        osc = np.flatnonzero(np.abs(sig.imag) > 1e-6)
        if osc.size == 0:
            raise SolveError("no oscillating mode at the flutter onset.", stage=Stage.STABILITY, scene=eq.scene)
        k = int(osc[np.argmax(sig[osc].real)])
        s, xk = (sig[k], x[:, k]) if sig[k].imag > 0 else (np.conj(sig[k]), np.conj(x[:, k]))
        self.pb, self.dyn, self.scene, self.w0 = pb, dyn, eq.scene, w0
        self.step = Stepper(pb, eq.scene, dyn)
        self.stm = SpaceTime(pb, dyn, 2 * harmonics + 1, self.step.q_idx)
        self.adaptive = True
        self._pre = None                  # (M, preconditioner, GMRES iterations per Newton step)
        tip, L = pb.tr.tip, pb.layout.state
        self.pos = np.arange(tip.start, tip.stop)[L.positions]
        self.j = int(self.pos[np.argmax(np.abs(xk[self.pos]))])
        self.mode = xk / xk[self.j]
        self.omega_h = float(s.imag)
        self.p0 = pb.params(eq.scene)

    @property
    def harmonics(self) -> int:
        return (self.stm.M - 1) // 2

    def set_harmonics(self, H: int) -> None:
        self.stm = SpaceTime(self.pb, self.dyn, 2 * H + 1, self.step.q_idx)

    def time_error(self, W: np.ndarray) -> float:
        """The two highest harmonics of the tip's coordinates over the largest first one."""
        X = np.abs(np.fft.fft(W[self.pos], axis=1))
        H = self.harmonics
        return float(np.max(X[:, H - 1:H + 1]) / max(np.max(X[:, 1]), 1e-300))

    def floquet_system(self) -> SpaceTime:
        M = 2 * max(FLOQUET_HARMONICS, self.harmonics) + 1
        return self.stm if M == self.stm.M else SpaceTime(self.pb, self.dyn, M, self.step.q_idx)

    def start(self, A: float) -> np.ndarray:
        return self.w0[:, None] + A * np.real(self.mode[:, None] * np.exp(1j * self.stm.theta)[None, :])

    def solve(self, W, om, cy, closure=None):
        """One cycle, with the preconditioner of an earlier solve on the same mesh in time while
        it works (measured on R3 at psi0 = 0: one built anywhere on C_Y 470-500 takes a cycle at
        490 in the same 13-14 GMRES iterations as its own, and the cycle then costs 55 instead
        of 80 ms); a fresh one if GMRES needs more than half as many iterations again as with
        the last fresh one, or Newton fails with the old one."""
        old = self._pre if self._pre is not None and self._pre[0] == self.stm.M else None
        try:
            out = solve_cycle(self.stm, W, om, cy, self.p0, self.j, closure,
                              preconditioner=None if old is None else old[1])
        except SolveError:
            if old is None:
                raise
            self._pre, old = None, None
            out = solve_cycle(self.stm, W, om, cy, self.p0, self.j, closure)
        rep = out[3]
        if rep.iterations:
            per_step = rep.gmres / rep.iterations
            if old is None:
                self._pre = (self.stm.M, rep.preconditioner, per_step)
            elif per_step > 1.5 * old[2] + 2:
                self._pre = None                   # stale: the next solve builds its own
        return out

    def outputs(self, W: np.ndarray, om: float, cy: float, want_floquet: bool) -> dict:
        """The cycle's period, excursions, mean and rms drag and torque, Floquet verdict."""
        stm = self.stm
        M = stm.M
        st_c = Stepper(self.pb, self.scene.replace(cauchy=cy), self.dyn)
        Q = W[stm.qglob]
        V = om * Q @ stm.D.T
        rows = [st_c.outputs(W[:, m], V[:, :, m], Q[:, :, m]) for m in range(M)]
        df = pd.DataFrame(rows)
        fine = np.linspace(0.0, 2 * np.pi, 401)
        ks = np.fft.fftfreq(M, 1.0 / M)
        basis = np.exp(1j * np.outer(fine, ks)) / M

        def pp(y):
            f = np.real(basis @ np.fft.fft(y))
            return float(f.max() - f.min())
        out = dict(cauchy=cy, period=2 * np.pi / om, omega=om)
        for c in ("x_tip", "y_tip", "z_tip"):
            out[f"amplitude_{c}"] = pp(df[c].to_numpy())
        for c in ("R", "root_torque"):
            y = df[c].to_numpy()
            out[f"mean_{c}"] = float(y.mean())
            out[f"rms_{c}"] = float(np.sqrt(np.mean((y - y.mean()) ** 2)))
        for c in ("x_tip", "y_tip", "z_tip"):
            out[f"{c}_mean"] = float(df[c].mean())
        out["A"] = float(2.0 / M * np.cos(stm.theta) @ W[self.j])
        out["harmonics"], out["time_error"] = self.harmonics, self.time_error(W)
        if want_floquet:
            # the exponents need more harmonics than the orbit (measured on R3: 5 harmonics give
            # the orbit to 1e-8 but an exponent wrong in its sign at C_Y = 654; 7, 9 and 12 agree
            # to 4 digits): the orbit resampled to FLOQUET_HARMONICS
            fs = self.floquet_system()
            p, par = fs.params(self.p0, cy)
            sig = floquet(fs, fs.linearise(resample(W, fs.M), om, p, par), n=6)
            nontrivial = sig[np.argsort(np.abs(sig))[1:]]
            worst = float(np.max(nontrivial.real))
            out["floquet_max"] = worst
            out["multiplier_max"] = float(math.exp(worst * 2 * np.pi / om))
            out["stable"] = bool(worst < -STABLE_TOL * om)
        return out


def resample(W: np.ndarray, M: int) -> np.ndarray:
    """The trigonometric interpolant of the phases W (n, M0) at M equally spaced phases."""
    M0 = W.shape[1]
    if M == M0:
        return W
    X = np.fft.fft(W, axis=1)
    H0 = min((M0 - 1) // 2, (M - 1) // 2)           # down to M: the harmonics above (M - 1)/2 dropped
    Y = np.zeros((W.shape[0], M), complex)
    Y[:, :H0 + 1] = X[:, :H0 + 1]
    Y[:, M - H0:] = X[:, M0 - H0:]
    return np.real(np.fft.ifft(Y, axis=1)) * (M / M0)


def _continue(fam: _Family, c_h: float, c_lo: float, c_hi: float, bar) -> list:
    """The branch from the Hopf point until C_Y leaves [c_lo, c_hi] (or A > A_MAX): its first
    two cycles at fixed amplitudes, then pseudo-arclength steps in the plane (A, C_Y) scaled by
    (1e-2, c_hi - c_lo), so that folds in C_Y and a saturating amplitude are both passed.
    Returns [(A, W, omega, C_Y)], the onset first (A = 0)."""
    pts = [(0.0, np.repeat(fam.w0[:, None], fam.stm.M, axis=1), fam.omega_h, c_h)]
    sA, sC = 1e-2, max(c_hi - min(c_lo, c_h), 1e-2 * c_hi)
    for A in (A_START, 2.5 * A_START):              # from the onset C - C_H ~ A^2
        W, om, cy = fam.start(A), pts[-1][2], c_h
        if len(pts) == 2:
            W = fam.w0[:, None] + (pts[1][1] - fam.w0[:, None]) * (A / pts[1][0])
        W, om, cy, _ = fam.solve(W, om, cy, (1.0, 0.0, A))
        pts.append((A, W, om, cy))
        _resolve_in_time(fam, pts)
    ds, fails = 0.1, 0
    while len(pts) < 400:
        (A1, W1, om1, c1), (A2, W2, om2, c2) = pts[-2], pts[-1]
        if not min(c_lo, c_h) * 0.9 <= c2 <= c_hi * 1.02 or A2 > A_MAX:
            break
        tA, tC = (A2 - A1) / sA, (c2 - c1) / sC
        norm = math.hypot(tA, tC)
        f = ds / norm
        Ap, Wp, omp, cp = A2 + f * (A2 - A1), W2 + f * (W2 - W1), om2 + f * (om2 - om1), c2 + f * (c2 - c1)
        a, c = tA / norm / sA, tC / norm / sC
        try:
            W, om, cy, rep = fam.solve(Wp, omp, cp, (a, c, a * Ap + c * cp))
        except SolveError:
            fails += 1
            if fails > 4:
                raise
            ds /= 2
            continue
        A = float(2.0 / fam.stm.M * np.cos(fam.stm.theta) @ W[fam.j])
        pts.append((A, W, om, cy))
        _resolve_in_time(fam, pts)
        bar.update(0, note=f"A = {pts[-1][0]:.3g}, C_Y = {pts[-1][3]:.5g}, H = {fam.harmonics}")
        ds = min(ds * (1.5 if rep.iterations <= 3 else 0.8), 0.25)
    return pts


def _resolve_in_time(fam: _Family, pts: list) -> None:
    """Raise the harmonics while the last cycle's error estimate in time exceeds TIME_TOL:
    every point of the family resampled (the predictor needs one mesh), the last one solved
    again at its amplitude."""
    while fam.adaptive and fam.harmonics < H_MAX and fam.time_error(pts[-1][1]) > TIME_TOL:
        fam.set_harmonics(min(H_MAX, fam.harmonics + max(2, fam.harmonics // 2)))
        pts[:] = [(a, resample(W, fam.stm.M), om, c) for a, W, om, c in pts]
        A, W, om, cy = pts[-1]
        W, om, cy, _ = fam.solve(W, om, cy, (1.0, 0.0, A))
        pts[-1] = (A, W, om, cy)


def _folds(pts) -> list:
    """Folds of cycles: where C_Y(A) turns, located by a parabola through three points."""
    out = []
    for i in range(1, len(pts) - 1):
        (a0, _, _, c0), (a1, _, _, c1), (a2, _, _, c2) = pts[i - 1], pts[i], pts[i + 1]
        if (c1 - c0) * (c2 - c1) < 0:
            co = np.polyfit([a0, a1, a2], [c0, c1, c2], 2)
            a = -co[1] / (2 * co[0])
            out.append(dict(cauchy=float(np.polyval(co, a)), A=float(a)))
    return out


def _quadratic_guess(pts: list, i: int, c: float):
    """(A, W, omega) at C_Y = c inside the bracket pts[i], pts[i + 1]: C_Y(A) by the parabola
    through three points of the family around it, W and omega by Lagrange interpolation in A
    (linear if no third point; a guess for Newton, measured: one Newton step fewer)."""
    (a0, W0, om0, c0), (a1, W1, om1, c1) = pts[i], pts[i + 1]
    f = (c - c0) / (c1 - c0)
    lin = (a0 + f * (a1 - a0), W0 + f * (W1 - W0), om0 + f * (om1 - om0))
    j = i + 2 if i + 2 < len(pts) else i - 1
    if j < 1:
        return lin
    tri = [pts[k] for k in sorted((i, i + 1, j))]
    a = np.array([t[0] for t in tri])
    co = np.polyfit(a, [t[3] for t in tri], 2)
    co[2] -= c
    roots = [r.real for r in np.roots(co) if abs(r.imag) < 1e-12 and min(a0, a1) <= r.real <= max(a0, a1)]
    if len(roots) != 1:
        return lin
    A = roots[0]
    w = [np.prod([(A - a[m]) / (a[k] - a[m]) for m in range(3) if m != k]) for k in range(3)]
    return A, sum(wk * t[1] for wk, t in zip(w, tri)), sum(wk * t[2] for wk, t in zip(w, tri))


def _at(fam: _Family, pts: list, c: float) -> list:
    """Every cycle of the branch at C_Y = c: [(W, omega)], one per bracket of the branch."""
    found = []
    for i in range(len(pts) - 1):
        (_, W0, om0, c0), (a1, W1, om1, c1) = pts[i], pts[i + 1]
        if not min(c0, c1) <= c <= max(c0, c1) or c0 == c1:
            continue
        if i == 0:                                 # from the onset: A ~ sqrt(C - C_H)
            A = a1 * math.sqrt(max((c - c0) / (c1 - c0), 0.0))
            if A < 1e-9:
                continue
            f = A / a1
            W, om = W0 + f * (W1 - W0), om0 + f * (om1 - om0)
        else:
            A, W, om = _quadratic_guess(pts, i, c)
        if i == 0:
            W, om, _, _ = fam.solve(W, om, c, (1.0, 0.0, A))
        W, om, cy, _ = fam.solve(W, om, c)
        found.append((W, om))
    return found


@blas_limited
def flutter(target: Scene | Specimen, cauchy=None, *, speed=None, psi0: float | None = None, points: int = 12,
            side: int = 1, harmonics: int | None = None, dynamics: Dynamics | None = None,
            stability: bool = True, disc=None, progress: bool | None = None) -> Cycles:
    """The limit cycles of the fluttering rod over a range of C_Y (or flow speed U).

    Parameters
    ----------
    target : Scene or Specimen
        As in :func:`rodnlp.sweep` (a specimen with ``psi0`` in degrees, default 0).
    cauchy, speed : (lo, hi)
        The range; give exactly one (``speed`` in m/s, for a specimen).  The cycles are solved
        at ``points`` equally spaced values of C_Y (U) in it, wherever the family from the
        onset reaches.  The onset is the range's: the last change of stability at or below
        its start if that is a flutter, else the first flutter inside it (a branch that
        flutters, restabilises and flutters again has one family per onset).
    side : int
        The pitchfork side whose branch is followed (psi0 = 90), as in :func:`rodnlp.sweep`.
    harmonics : int, optional
        Harmonics in time of the Fourier collocation (M = 2 harmonics + 1 phases).  Default:
        from 5, raised along the family while the cycle's error estimate in time (its two
        highest harmonics against the first, column ``time_error``) exceeds 1e-5; a number
        fixes them.
    dynamics : Dynamics, optional
        A specimen's own by default, else ``Dynamics()`` (its small-damping limit simulated
        with the stand-in damping 3e-3).
    stability : bool
        Floquet exponents of every cycle (the expensive part: about 60 times the cycle's own
        solve at 7 harmonics, measured; more harmonics cost more).
    progress : bool, optional
        A progress bar (default: on a terminal).

    Returns
    -------
    Cycles
        ``.table`` (one row per cycle), ``.branch``, ``.hopf``, ``.folds``, ``.static``.

    Raises
    ------
    SolveError
        No flutter onset below the range's end, or a cycle's Newton solve fails.
    """
    rng = cauchy if cauchy is not None else speed
    name = "cauchy" if cauchy is not None else "speed"
    if (cauchy is None) == (speed is None):
        raise InputError("give exactly one of `cauchy` and `speed` (a range lo, hi).", argument="cauchy")
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a range (lo, hi), got {rng!r}.", argument=name) from None
    lo = real(name, lo, lo=0.0, lo_open=True)
    hi = real(name, hi, lo=0.0, lo_open=True, hi=1e7)
    if hi < lo:
        raise InputError(f"`{name}` is a range (lo, hi) with lo <= hi, got ({lo:g}, {hi:g}).", argument=name)
    points = whole("points", points, lo=1, hi=1000)
    fixed = harmonics is not None
    harmonics = whole("harmonics", harmonics, lo=2, hi=H_MAX) if fixed else HARMONICS
    stability = flag("stability", stability)
    if isinstance(target, Specimen):
        vals = np.linspace(lo, hi, points)
        cs = np.array([target.cauchy(u) for u in vals]) if speed is not None else vals
    else:
        if speed is not None:
            raise InputError("`speed` is for a Specimen; for a Scene give `cauchy`.", argument="speed")
        cs = np.linspace(lo, hi, points)
    spec, base, static, c_h, eq = _onset(target, cs, psi0, side, dynamics, disc)
    dyn = check_dynamics(dynamics, spec, eq.scene)
    fam = _Family(eq, dyn, harmonics)
    fam.adaptive = not fixed
    with Progress(len(cs) + 1, progress, "rodnlp flutter", unit="cycle") as bar:
        pts = _continue(fam, c_h, float(cs[0]), float(cs[-1]), bar)
        bar.update()
        rows, states = [], []
        for c in cs:
            for W, om in _at(fam, pts, float(c)):
                rows.append(fam.outputs(W, om, float(c), stability))
                states.append(W)
            bar.update()
    return dataclasses.replace(_assemble(fam, pts, rows, states, c_h, static, spec, dyn, stability),
                               requested=tuple(float(c) for c in cs))


def _assemble(fam, pts, rows, states, c_h, static, spec, dyn, stability) -> Cycles:
    slope = (pts[1][3] - c_h) / pts[1][0] ** 2 if len(pts) > 1 else math.nan
    kind = "supercritical" if slope > 0 else "subcritical"
    tab = pd.DataFrame(rows)
    if len(tab):
        tab["kind"] = kind
        st = static.sort_values("cauchy")
        tab.insert(6, "static_R", np.interp(tab.cauchy, st.cauchy, st.R))
        if not stability:
            tab["stable"] = pd.NA
    br = pd.DataFrame([fam.outputs(W, om, c, False) for _, W, om, c in pts])
    if spec is not None:
        for t in (tab, br):
            if len(t):
                t.insert(1, "U", [spec.speed(c) for c in t.cauchy])
                t["period_s"] = t.period * spec.time_unit
        if len(tab):
            mm = spec.L * 1e3
            for c in ("x_tip", "y_tip", "z_tip"):
                tab[f"amplitude_{c}_mm"] = tab[f"amplitude_{c}"] * mm
            for c in ("mean_R", "rms_R", "static_R"):
                tab[c.replace("_R", "_drag_N")] = [spec.drag(r, u) for r, u in zip(tab[c], tab.U)]
    hopf = dict(cauchy=c_h, omega=fam.omega_h, period=2 * np.pi / fam.omega_h, kind=kind, slope=slope)
    if spec is not None:
        hopf["U"] = spec.speed(c_h)
    return Cycles(tab, br, hopf, tuple(_folds(pts)), static, dyn, spec, tuple(states))
