"""Tuning of the solvers, as frozen option objects passed per call.

Every figure here is the default of a field, so a call can change it without touching the
package (``rodnlp.solve(sc, options=rodnlp.Options(
newton=rodnlp.NewtonOptions(max_iter=80)))``).  Each object checks itself when built and
raises an :class:`~rodnlp.InputError` naming the field.

* :class:`NewtonOptions` -- the condensed Newton (and CasADi's rootfinder): tolerances,
  iterations, when a kept factorisation is refreshed, what a verified answer must meet.
* :class:`ContinuationOptions` -- the stepping of sweeps and branches: halvings, the jump
  checks, the location of branch points, the ramp of a cold solve.
* :class:`StabilityOptions` -- the eigenvalue checks of the linearised dynamics: modes,
  thresholds, where they are made along a path and how finely changes are located.
* :class:`IpoptOptions` -- IPOPT, for forward solves and designs alike: the figures rodnlp
  sets, and a pass-through of any other IPOPT option (:func:`ipopt_settings` writes the one
  dictionary CasADi receives).
* :class:`Options` -- the four together, the ``options=`` argument of the analyses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType

from .checks import real, whole
from .errors import InputError

__all__ = ["NewtonOptions", "ContinuationOptions", "StabilityOptions", "IpoptOptions", "Options",
           "ipopt_settings", "check_options"]


def _number(owner: str, name: str, value, *, lo: float, hi: float = math.inf, integer: bool = False,
            lo_open: bool = False) -> float | int:
    """One option's value (:func:`rodnlp.checks.real` / :func:`~rodnlp.checks.whole`); the error
    names ``owner.name`` and its ``argument`` is ``name``."""
    try:
        if integer:
            return whole(f"{owner}.{name}", value, lo=int(lo) + (1 if lo_open else 0),
                         hi=None if math.isinf(hi) else int(hi))
        return real(f"{owner}.{name}", value, lo=lo, hi=None if math.isinf(hi) else hi, lo_open=lo_open)
    except InputError as e:
        e.argument = name
        raise


class _Checked:
    """Frozen options that check their fields (``_limits``: name -> keyword arguments of
    :func:`_number`) and can be copied with changes."""

    _limits: dict = {}

    def __post_init__(self) -> None:
        for name, lim in self._limits.items():
            object.__setattr__(self, name, _number(type(self).__name__, name, getattr(self, name), **lim))

    def replace(self, **changes):
        """A copy with some fields changed (checked again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise InputError(f"{type(self).__name__} has no option {sorted(unknown)[0]!r}; its options are "
                             f"{', '.join(f.name for f in fields(self))}.", argument=sorted(unknown)[0])
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return type(self)(**kw)


@dataclass(frozen=True)
class NewtonOptions(_Checked):
    """The condensed Newton iteration and what a returned solution must meet."""

    abstol: float = 1e-13
    """Stop when the max-norm of the collocation residual is at most this."""
    steptol: float = 1e-13
    """Stop when a step is at most this relative to 1 + max |w|."""
    max_iter: int = 40
    """Newton iterations (chord steps included) before giving up."""
    theta_max: float = 0.25
    """A kept factorisation is refreshed when a chord step contracts by less than this
    (|dw_k| / |dw_{k-1}| above it) or does not lower the residual."""
    residual_tol: float = 1e-9
    """Largest accepted collocation residual of a returned solution, relative to 1 + max |w|."""
    ortho_tol: float = 1e-4
    """Largest accepted deviation of the discrete frame from orthonormality at the mesh nodes
    (a discretisation error of the size of the tips' error: this only rejects garbage; with
    ``tol`` set the mesh is refined until the deviation is below ``tol`` too)."""
    max_intervals: int = 384
    """Mesh refinement (for ``tol`` or a failed orthonormality check) stops here."""

    _limits = {"abstol": dict(lo=0.0, lo_open=True, hi=1.0), "steptol": dict(lo=0.0, lo_open=True, hi=1.0),
               "max_iter": dict(lo=1, hi=10_000, integer=True), "theta_max": dict(lo=0.0, lo_open=True, hi=1.0),
               "residual_tol": dict(lo=0.0, lo_open=True, hi=1.0), "ortho_tol": dict(lo=0.0, lo_open=True, hi=1.0),
               "max_intervals": dict(lo=1, hi=4000, integer=True)}


@dataclass(frozen=True)
class ContinuationOptions(_Checked):
    """The stepping loop of sweeps, branches and the ramp of a cold solve."""

    max_halvings: int = 12
    """How many times a failed natural-continuation step may be halved before giving up."""
    max_step_iterations: int = 10
    """A step whose corrector needs more Newton iterations is halved instead (it may have
    jumped to another equilibrium)."""
    bp_rtol: float = 1e-10
    """Branch points are located to this width in the continuation coordinate (relative to
    max(1, |x|))."""
    bp_step: float = 1e-3
    """A step across which det J changes sign is accepted only if it is at most this long in
    the continuation coordinate (relative to max(1, |x|)); longer ones are halved."""
    ramp_from: float = 1.0
    """A cold solve above this C_Y ramps the load up from it."""
    ramp_factor: float = 1.5
    """Ratio of successive C_Y in the ramp of a cold solve."""
    snap_time: float = 10.0
    """Past a fold of the branch a solve or sweep follows, the rod is released at rest just past
    it and its motion simulated for up to this long (units T) to find the stable equilibrium it
    snaps to (:mod:`rodnlp.analysis.snap`); 0 refuses at the fold without simulating.  A
    damped rod comes to rest within a few T (R3's first mode decays like e^{-0.8 t} near C_Y
    100); 30 T of a rod that does not, with R3's dynamics, cost 9 minutes of CPU (measured)."""

    _limits = {"max_halvings": dict(lo=0, hi=60, integer=True), "max_step_iterations": dict(lo=1, hi=1000, integer=True),
               "bp_rtol": dict(lo=0.0, lo_open=True, hi=0.1), "bp_step": dict(lo=0.0, lo_open=True, hi=10.0),
               "ramp_from": dict(lo=0.0, lo_open=True, hi=1e7), "ramp_factor": dict(lo=1.0, lo_open=True, hi=100.0),
               "snap_time": dict(lo=0.0, hi=1e4)}

    def __post_init__(self) -> None:
        super().__post_init__()
        if 0.0 < self.snap_time < MIN_SNAP_TIME:
            raise InputError(f"ContinuationOptions.snap_time must be 0 (refuse at a fold) or in [{MIN_SNAP_TIME:g}, "
                             f"10000] (units T), got {self.snap_time:g}.", argument="snap_time")


MIN_SNAP_TIME = 0.01
"""The shortest release simulation past a fold (units T): a first natural period is about 1.8 T."""


@dataclass(frozen=True)
class StabilityOptions(_Checked):
    """The eigenvalue checks of the linearised dynamics."""

    modes: int = 6
    """Modes computed per check (one per conjugate pair)."""
    growth_tol: float = 1e-7
    """An eigenvalue is unstable when Re(sigma) > growth_tol max(1, |sigma|) (the undamped
    stable eigenvalues have |Re sigma| ~ 1e-12 |sigma|)."""
    locate_rtol: float = 1e-6
    """Changes of stability between two checks are located to this width in the
    continuation coordinate (ln C_Y for a sweep)."""
    check_every: int = 1
    """Along a sweep, check every this many points (1, the default: every row carries the
    verdict computed at it).  Larger values check fewer rows besides the first, those after a
    branch point, the last and those past ``check_span``, and the rows between copy the last
    verdict (``stability_checked`` False): faster, but a window narrower than the spacing can
    be stepped over."""
    check_span: float = 1.0
    """Along a sweep, also check the first point past which ln C_Y moved by more than this
    since the last check (a factor e), so a window of instability wider than that cannot be
    stepped over."""

    _limits = {"modes": dict(lo=1, hi=200, integer=True), "growth_tol": dict(lo=0.0, lo_open=True, hi=1.0),
               "locate_rtol": dict(lo=0.0, lo_open=True, hi=0.1), "check_every": dict(lo=0, hi=10**6, integer=True),
               "check_span": dict(lo=0.0, lo_open=True, hi=100.0)}


_IPOPT_FIXED = {"print_level": 0, "sb": "yes",
                # MUMPS's scaling made IPOPT hang on large meshes (endless reallocation,
                # INFO(1) = -9); without it the factorisations are as fast here
                "mumps_permuting_scaling": 0, "mumps_scaling": 0}


@dataclass(frozen=True)
class IpoptOptions(_Checked):
    """IPOPT settings.  ``None`` leaves a figure to the problem: a forward solve uses tol
    1e-12, constr_viol_tol 1e-11, 200 iterations; a design its ``tol``, 1e-10, 500."""

    tol: float | None = None
    constr_viol_tol: float | None = None
    max_iter: int | None = None
    extra: Mapping = field(default_factory=dict)
    """Any other IPOPT option by its IPOPT name (``{"mu_strategy": "adaptive"}``), passed
    through unchanged (IPOPT itself rejects unknown ones: the solve then fails with status
    Invalid_Option)."""

    def __post_init__(self) -> None:
        for name, lim in (("tol", dict(lo=0.0, lo_open=True, hi=1.0)),
                          ("constr_viol_tol", dict(lo=0.0, lo_open=True, hi=1.0)),
                          ("max_iter", dict(lo=1, hi=10**6, integer=True))):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _number("IpoptOptions", name, getattr(self, name), **lim))
        if not isinstance(self.extra, Mapping) or not all(isinstance(k, str) for k in self.extra):
            raise InputError(f"`IpoptOptions.extra` must be a dict of IPOPT option names to values, got "
                             f"{self.extra!r}.", argument="extra")
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))

    def __hash__(self) -> int:
        return hash((self.tol, self.constr_viol_tol, self.max_iter, tuple(sorted(self.extra.items()))))


def ipopt_settings(opts: IpoptOptions, *, tol: float, constr_viol_tol: float, max_iter: int,
                   **problem: object) -> dict:
    """The options dictionary of ``casadi.nlpsol(..., "ipopt", ...)``: rodnlp's fixed settings
    (quiet, MUMPS without scaling), the problem's defaults for the figures ``opts`` leaves at
    None, the problem's own IPOPT settings (``problem``, IPOPT names), then ``opts.extra``."""
    ip = dict(_IPOPT_FIXED)
    ip.update(tol=opts.tol if opts.tol is not None else tol,
              constr_viol_tol=opts.constr_viol_tol if opts.constr_viol_tol is not None else constr_viol_tol,
              max_iter=opts.max_iter if opts.max_iter is not None else max_iter)
    ip.update(problem)
    ip.update(opts.extra)
    out = {f"ipopt.{k}": v for k, v in ip.items()}
    out.update(print_time=False, error_on_fail=False)
    return out


@dataclass(frozen=True)
class Options:
    """All tuning of one call: ``rodnlp.Options(stability=rodnlp.StabilityOptions(modes=10))``."""

    newton: NewtonOptions = field(default_factory=NewtonOptions)
    continuation: ContinuationOptions = field(default_factory=ContinuationOptions)
    stability: StabilityOptions = field(default_factory=StabilityOptions)
    ipopt: IpoptOptions = field(default_factory=IpoptOptions)

    def __post_init__(self) -> None:
        for f, kind in (("newton", NewtonOptions), ("continuation", ContinuationOptions),
                        ("stability", StabilityOptions), ("ipopt", IpoptOptions)):
            if not isinstance(getattr(self, f), kind):
                raise InputError(f"`Options.{f}` must be a rodnlp.{kind.__name__}, got "
                                 f"{type(getattr(self, f)).__name__}.", argument=f)

    def replace(self, **changes) -> "Options":
        """A copy with some groups changed."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return Options(**kw)


DEFAULT = Options()
"""The defaults (every field's default)."""


def check_options(options, kind: type = Options):
    """``options`` if it is a ``kind`` (default :class:`Options`), its defaults if None, else an
    InputError naming the argument."""
    if options is None:
        return DEFAULT if kind is Options else kind()
    if not isinstance(options, kind):
        raise InputError(f"`options` must be a rodnlp.{kind.__name__}, got {type(options).__name__}.",
                         argument="options")
    return options
