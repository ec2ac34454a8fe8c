"""Scenes (dimensionless) and specimens (dimensional), with validation.

A :class:`Scene` is one loading case of the dimensionless problem of the paper
(Eqs. 24-29): Cauchy number, stiffness ratios, weight, angle of incidence and
root stiffness.  A :class:`Specimen` is a real rod (SI units) in a flow of given
density and drag coefficient; it converts a flow speed to a scene and
dimensionless outputs back to SI.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from ..checks import real, reals
from ..errors import InputError
from ..limits import MIN_ROOT_STIFFNESS

__all__ = ["Scene", "Segments", "graded_fields", "Specimen", "Dynamics", "SPECIMENS", "specimen", "check_real", "check_range"]

G_ACCEL = 9.81
"""Gravitational acceleration used for the weight number W = m g L^2 / (EI)_y, in m/s^2."""


def check_real(name: str, value: object) -> float:
    """Return ``value`` as a float (infinities allowed), or raise InputError naming ``name``."""
    return real(name, value, finite=False)


def check_range(name: str, value: object, *, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False, hi_open: bool = False, finite: bool = True,
                what: str = "") -> float:
    """Validate one real argument against an interval; return it as a float
    (:func:`rodnlp.checks.real`)."""
    return real(name, value, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, finite=finite, what=what)


@dataclass(frozen=True)
class Segments:
    """A piecewise-constant profile along the arclength s in [0, 1] (a graded rod).

    ``breaks``: increasing interior points in (0, 1); ``values``: one per segment
    (``len(breaks) + 1``), root first.  Used for a scene's ``lam`` or ``eta``: across a break
    the bending and twisting moments are continuous and the curvatures jump (the mesh puts
    a node on every break, so the collocation order is kept).

    Examples
    --------
    >>> import rodnlp
    >>> sc = rodnlp.Scene(cauchy=30.0, lam=rodnlp.Segments([0.5], [0.2, 1.0]), psi0=45.0)
    >>> sc.lam.at(0.25), sc.lam.at(0.75)
    (0.2, 1.0)
    """

    breaks: tuple
    values: tuple

    def __post_init__(self) -> None:
        br = tuple(reals("breaks", self.breaks, nonempty=False))
        vals = tuple(reals("values", self.values))
        if any(not (0.0 < b < 1.0) for b in br) or any(b >= c for b, c in zip(br, br[1:])):
            raise InputError(f"Segments: `breaks` must be increasing points inside (0, 1), got {list(br)}.",
                             argument="breaks")
        if len(vals) != len(br) + 1:
            raise InputError(f"Segments: {len(br)} break(s) need {len(br) + 1} value(s), got {len(vals)}.",
                             argument="values")
        if any(not math.isfinite(v) for v in vals):
            raise InputError(f"Segments: every value must be a finite number, got {list(vals)}.",
                             argument="values")
        object.__setattr__(self, "breaks", br)
        object.__setattr__(self, "values", vals)

    def at(self, s: float) -> float:
        """The value at arclength s (a break belongs to the segment after it)."""
        k = sum(1 for b in self.breaks if s >= b)
        return self.values[k]

    def on(self, breaks: tuple) -> tuple:
        """The values on the finer segments cut by ``breaks`` (which contain this profile's)."""
        edges = (0.0,) + tuple(breaks)
        return tuple(self.at(e) for e in edges)

    def __str__(self) -> str:
        return format(self, "")

    def __format__(self, spec: str) -> str:
        vals = ", ".join(format(v, spec or "g") for v in self.values)
        return f"[{vals}] (breaks {', '.join(f'{b:g}' for b in self.breaks)})"


@dataclass(frozen=True)
class Scene:
    """One dimensionless loading case of the rod (paper Eqs. 19-29).

    Examples
    --------
    >>> import rodnlp
    >>> sc = rodnlp.Scene(cauchy=30.0, lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
    >>> sc.replace(cauchy=100.0).cauchy
    100.0
    """

    cauchy: float = 1.0
    """Cauchy number C_Y = C_D rho U^2 L^3 d / (2 (EI)_y) (Eq. 19), >= 0."""
    lam: float = 1.0
    """Bending rigidity ratio lambda = (EI)_y / (EI)_x (Eq. 22), in (0, 1]; or a
    :class:`Segments` profile along s (a graded rod)."""
    eta: float = 1.0
    """Twist-to-bend ratio eta = (EI)_y / GJ (Eq. 23), > 0; or a :class:`Segments` profile."""
    weight: float = 0.0
    """Weight number W = m g L^2 / (EI)_y (m the total mass), >= 0; gravity along +Z."""
    psi0: float = 0.0
    """Angle of incidence of the soft direction e_x(0) to the flow at the root, degrees, in [0, 90]."""
    root_stiffness: float = math.inf
    """Dimensionless root spring stiffness k_s L / (EI)_y (Eq. 3), > 0; infinity is a rigid clamp."""
    dynamics: "Dynamics | None" = None
    """The rod's inertia and damping, which every stability verdict on this scene uses (a
    specimen's scenes carry its own, :meth:`Specimen.dynamics`); None: ``Dynamics()``, no rotary
    inertia and the small-damping limit.  It does not change the equilibrium."""
    specimen: "Specimen | None" = dataclasses.field(default=None, compare=False, repr=False)
    """The specimen whose scene this is (set by :meth:`Specimen.scene`): messages then give
    the flow speed beside C_Y.  Not compared, not part of the loading."""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.dynamics is not None and not isinstance(self.dynamics, Dynamics):
            raise InputError(f"`dynamics` must be a rodnlp.Dynamics or None, got {type(self.dynamics).__name__}.",
                             argument="dynamics")
        set_(self, "cauchy", check_range("cauchy", self.cauchy, lo=0.0, hi=1e7,
                                    what="the Cauchy number C_Y"))
        set_(self, "lam", _profile("lam", self.lam, dict(lo=0.0, hi=1.0, lo_open=True,
                                   what="lambda = (EI)_y/(EI)_x; swap the axes if it is above 1")))
        set_(self, "eta", _profile("eta", self.eta, dict(lo=0.0, lo_open=True, hi=1e6,
                                   what="eta = (EI)_y/GJ")))
        set_(self, "weight", check_range("weight", self.weight, lo=0.0, hi=1e4,
                                    what="the weight number W"))
        set_(self, "psi0", check_range("psi0", self.psi0, lo=0.0, hi=90.0,
                                  what="degrees; other angles follow by symmetry"))
        ks = check_real("root_stiffness", self.root_stiffness)
        if not ks >= MIN_ROOT_STIFFNESS:
            raise InputError(f"`root_stiffness` must be >= {MIN_ROOT_STIFFNESS:g} (k_s L/(EI)_y; use "
                             f"math.inf for a rigid clamp), got {ks!r}.", argument='root_stiffness')
        set_(self, "root_stiffness", ks)

    @property
    def rigid_root(self) -> bool:
        """True when the root is a rigid clamp (``root_stiffness`` is infinite)."""
        return math.isinf(self.root_stiffness)

    @property
    def planar(self) -> bool:
        """True when the exact solution stays in the X-Z plane with no twist.

        That is the case for psi0 = 0 (soft direction facing the flow) or lam = 1
        (isotropic section).  At psi0 = 90 with lam < 1 the planar state is only the
        symmetric branch, which loses stability at the pitchfork, so it is not planar here.
        """
        lams = self.lam.values if isinstance(self.lam, Segments) else (self.lam,)
        return self.psi0 == 0.0 or all(v == 1.0 for v in lams)

    @property
    def breaks(self) -> tuple:
        """The breaks of a graded rod (the union of those of ``lam`` and ``eta``); () if uniform."""
        out = set()
        for v in (self.lam, self.eta):
            if isinstance(v, Segments):
                out.update(v.breaks)
        return tuple(sorted(out))

    def segment_values(self, name: str) -> tuple:
        """``lam`` or ``eta`` on each segment cut by :attr:`breaks` (root first)."""
        v = getattr(self, name)
        return v.on(self.breaks) if isinstance(v, Segments) else (v,) * (len(self.breaks) + 1)

    def with_value(self, name: str, value: float) -> "Scene":
        """A copy with one parameter changed: a field, or one segment's value of a graded rod
        (``lam[1]``: lam on segment 1 of :attr:`breaks`)."""
        if not isinstance(name, str):
            raise InputError(f"a scene parameter's name must be a string like 'cauchy' or 'lam[1]', got "
                             f"{name!r}.", argument="param")
        m = re.fullmatch(r"(lam|eta)\[(\d+)\]", name)
        if m is None:
            return self.replace(**{name: value})
        base, i = m.group(1), int(m.group(2))
        vals = list(self.segment_values(base))
        if not self.breaks or i >= len(vals):
            raise InputError(f"`{name}`: the rod has {len(vals)} segment(s).", argument="param")
        vals[i] = value
        return self.replace(**{base: Segments(self.breaks, vals)})

    def replace(self, **changes: float) -> "Scene":
        """Return a copy with some fields changed (validated again)."""
        names = [f.name for f in dataclasses.fields(self)]
        unknown = [k for k in changes if k not in names]
        if unknown:
            raise InputError(f"`{unknown[0]}` is not a field of a Scene; the fields are {', '.join(names)} "
                             "(and a graded rod's lam[i], eta[i]).", argument=unknown[0])
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The six loading fields as a plain dict (a graded rod's lam / eta stay Segments; not
        the dynamics)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name not in ("dynamics", "specimen")}

    def where(self, cauchy: float | None = None) -> str:
        """``C_Y = ...`` at this scene's (or the given) Cauchy number, and the flow speed for a
        specimen's scene whose rod was not changed since."""
        c = self.cauchy if cauchy is None else float(cauchy)
        text = f"C_Y = {c:.6g}"
        sp = self.specimen
        if sp is not None:
            try:
                sp.check_solved(self)
            except InputError:
                return text
            text += f" (U = {sp.speed(c):.4g} m/s)"
        return text


def graded_fields(fields: dict, breaks, spell=lambda k: f"`{k}`") -> dict:
    """Scene fields with lam / eta given as lists (one value per segment, root first) made
    into :class:`Segments` cut at ``breaks``; InputErrors name the argument as ``spell``
    writes it (``--lam`` on the command line, `lam` in a file)."""
    out = dict(fields)
    lists = [k for k in ("lam", "eta") if isinstance(out.get(k), (list, tuple))]
    if breaks is None and lists:
        k = lists[0]
        raise InputError(f"{spell(k)} lists {len(out[k])} values (one per segment): give "
                         f"{spell('breaks')}, the point(s) where the segments meet.", argument="breaks")
    if breaks is not None:
        if not isinstance(breaks, (list, tuple)) or not lists:
            raise InputError(f"{spell('breaks')} needs {spell('lam')} or {spell('eta')} with one "
                             "value per segment.", argument="breaks")
        for k in lists:
            if len(out[k]) != len(breaks) + 1:
                raise InputError(f"{spell(k)} has {len(out[k])} value(s) but {spell('breaks')} "
                                 f"makes {len(breaks) + 1} segments.", argument=k)
            out[k] = Segments(breaks, out[k])
    return out


def _ratio_of(unit: float, ratio):
    """unit / ratio, per segment for a Segments ratio."""
    if isinstance(ratio, Segments):
        return Segments(ratio.breaks, [unit / v for v in ratio.values])
    return unit / ratio


def _profile(name: str, value, limits: dict):
    """A uniform value (a float), or a Segments profile with each value checked; a profile
    with no breaks is its one value."""
    if isinstance(value, Segments):
        vals = tuple(check_range(f"{name}[{i}]", v, **limits) for i, v in enumerate(value.values))
        return vals[0] if not value.breaks else Segments(value.breaks, vals)
    return check_range(name, value, **limits)


@dataclass(frozen=True)
class Dynamics:
    """Inertia and fluid damping of the linearised dynamics (:mod:`rodnlp.analysis.stability`).

    Lengths in L, time in T = sqrt(mu L^4 / (EI)_y), mu the mass per unit length.

    ``mass_number=None`` (the default) asks for the **small-damping limit**: the verdict of the
    rod under a fluid damping that tends to zero, which is what a real rod in a real fluid
    shows.  It differs from the undamped verdict (``mass_number=0``) where the drag, a
    non-conservative load, makes the undamped rod only neutrally stable: there any damping,
    however small, makes it flutter (the destabilisation paradox; ``docs/guide/stability.md``).

    Examples
    --------
    >>> import rodnlp
    >>> rodnlp.Dynamics()          # Euler-Bernoulli bending, quasi-static torsion, small damping
    Dynamics(j_x=0.0, j_y=0.0, j_z=0.0, mass_number=None)
    >>> rodnlp.Dynamics().label
    'small-damping limit, no rotary inertia'
    >>> round(rodnlp.specimen("R3").dynamics().mass_number, 4)
    0.0281
    """

    j_x: float = 0.0
    """Mass moment of inertia per unit length for rotation about e_x, units mu L^2."""
    j_y: float = 0.0
    """Same about e_y."""
    j_z: float = 0.0
    """Polar mass moment of inertia per unit length, units mu L^2 (0: quasi-static torsion)."""
    mass_number: float | None = None
    """M_a = rho C_D d L / (2 mu), fluid to structure mass per unit length: the fluid
    damping of the dynamics is sqrt(C_Y M_a) (0: undamped; None: the limit M_a -> 0+)."""

    def __post_init__(self) -> None:
        for name in ("j_x", "j_y", "j_z", "mass_number"):
            if name == "mass_number" and self.mass_number is None:
                continue
            object.__setattr__(self, name, check_range(name, getattr(self, name), lo=0.0, hi=1e3))

    @classmethod
    def circle(cls, d_over_L: float, mass_number: float | None = None) -> "Dynamics":
        """A solid circular section of diameter d: j_x = j_y = (d/L)^2 / 16, j_z = (d/L)^2 / 8."""
        r = check_range("d_over_L", d_over_L, lo=0.0, hi=1.0, lo_open=True)
        return cls(r * r / 16.0, r * r / 16.0, r * r / 8.0, mass_number)

    @property
    def rotary(self) -> bool:
        """True when any rotary inertia is given."""
        return self.j_x > 0 or self.j_y > 0 or self.j_z > 0

    @property
    def damping_limit(self) -> bool:
        """True for the small-damping limit (``mass_number=None``)."""
        return self.mass_number is None

    @property
    def undamped(self) -> bool:
        """True for the undamped rod (``mass_number=0``)."""
        return self.mass_number == 0.0

    @property
    def label(self) -> str:
        """What gave a verdict, in words (printed beside it in summaries, tables and reports)."""
        damp = ("small-damping limit" if self.mass_number is None else
                "undamped" if self.mass_number == 0.0 else f"mass number M_a = {self.mass_number:.4g}")
        if not self.rotary:
            return f"{damp}, no rotary inertia"
        return f"{damp}, rotary inertia j = ({self.j_x:.3g}, {self.j_y:.3g}, {self.j_z:.3g})"

    def with_mass_number(self, mass_number: float | None) -> "Dynamics":
        """A copy with another mass number (None: the small-damping limit)."""
        return Dynamics(self.j_x, self.j_y, self.j_z, mass_number)


@dataclass(frozen=True)
class Specimen:
    """A real rod in a flow, in SI units, with its conversion to and from scenes.

    Examples
    --------
    >>> import rodnlp
    >>> r3 = rodnlp.specimen("R3")
    >>> sc = r3.scene(U=20.0, psi0=45.0)
    >>> round(r3.speed(sc.cauchy), 12)
    20.0
    """

    name: str
    """Label used in tables and plots."""
    L: float
    """Length of the rod, m."""
    d: float
    """Diameter of the rod, m."""
    EI_y: float
    """Soft bending rigidity (EI)_y, N m^2."""
    eta: float
    """Twist-to-bend ratio (EI)_y / GJ (a :class:`Segments` profile for a graded rod)."""
    lam: float
    """Bending rigidity ratio (EI)_y / (EI)_x, in (0, 1] (or a :class:`Segments` profile)."""
    mass: float
    """Total mass of the rod, kg."""
    rho: float = 1.2
    """Fluid density, kg/m^3 (the laboratory's air, docs/model.md)."""
    C_D: float = 0.95
    """Drag coefficient of the rigid cylinder (Sec. 2.2)."""
    root_stiffness: float = math.inf
    """Root spring stiffness k_s, N m/rad (Eq. 3); infinity is a rigid clamp."""
    g: float = G_ACCEL
    """Gravitational acceleration, m/s^2."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"`name` must be a non-empty string, got {self.name!r}.", argument='name')
        set_ = object.__setattr__
        for fname in ("L", "d", "EI_y", "rho", "C_D"):
            set_(self, fname, check_range(fname, getattr(self, fname), lo=0.0, lo_open=True))
        set_(self, "g", check_range("g", self.g, lo=0.0, what="g = 0: no weight"))
        set_(self, "eta", _profile("eta", self.eta, dict(lo=0.0, lo_open=True)))
        set_(self, "lam", _profile("lam", self.lam, dict(lo=0.0, hi=1.0, lo_open=True,
                                                        what="(EI)_y/(EI)_x")))
        set_(self, "mass", check_range("mass", self.mass, lo=0.0))
        ks = check_real("root_stiffness", self.root_stiffness)
        if not ks > 0.0:
            raise InputError(f"`root_stiffness` must be > 0 N m/rad (math.inf: rigid clamp), got {ks!r}.", argument='root_stiffness')
        set_(self, "root_stiffness", ks)

    # -- derived rigidities -------------------------------------------------
    @property
    def EI_x(self) -> float:
        """Stiff bending rigidity (EI)_x = (EI)_y / lam, N m^2 (per segment if graded)."""
        return _ratio_of(self.EI_y, self.lam)

    @property
    def GJ(self) -> float:
        """Torsional rigidity GJ = (EI)_y / eta, N m^2 (per segment if graded)."""
        return _ratio_of(self.EI_y, self.eta)

    @classmethod
    def from_rigidities(cls, name: str, *, L: float, d: float, EI_y: float, EI_x, GJ, mass: float,
                        breaks=(), **kwargs) -> "Specimen":
        """A specimen from its rigidities in N m^2; ``EI_x`` and ``GJ`` may list one value per
        segment (root first) of a graded rod cut at ``breaks`` ((EI)_y, the unit, is uniform)."""
        def ratio(field, v):
            if isinstance(v, (list, tuple)):
                if len(v) != len(breaks) + 1:
                    raise InputError(f"`{field}` has {len(v)} value(s) but `breaks` makes "
                                     f"{len(breaks) + 1} segments.", argument=field)
                return Segments(breaks, [EI_y / check_range(field, x, lo=0.0, lo_open=True) for x in v])
            return EI_y / check_range(field, v, lo=0.0, lo_open=True)
        return cls(name, L=L, d=d, EI_y=EI_y, eta=ratio("GJ", GJ), lam=ratio("EI_x", EI_x),
                   mass=mass, **kwargs)

    # -- the rigidities and coefficients a calibration fits ---------------------
    def rigidities(self) -> dict:
        """EI_y, EI_x and GJ in N m^2 (``EI_x[i]``, ``GJ[i]`` per segment of a graded rod),
        C_D, and root_stiffness (k_s, N m/rad) for a spring root: the quantities a
        calibration can fit (:meth:`with_values` sets them)."""
        out = {"EI_y": self.EI_y}
        for base, prof in (("EI_x", self.lam), ("GJ", self.eta)):
            if isinstance(prof, Segments):
                out.update({f"{base}[{i}]": self.EI_y / v for i, v in enumerate(prof.values)})
            else:
                out[base] = self.EI_y / prof
        out["C_D"] = self.C_D
        if not math.isinf(self.root_stiffness):
            out["root_stiffness"] = self.root_stiffness
        return out

    def with_values(self, **values: float) -> "Specimen":
        """A copy with some of :meth:`rigidities` changed, the others held (changing EI_y keeps
        EI_x and GJ, so lam and eta change with it).  Names as :meth:`rigidities`; pass segment
        values by dict unpacking (``**{"EI_x[1]": 0.02}``)."""
        cur = self.rigidities()
        unknown = sorted(set(values) - set(cur))
        if unknown:
            raise InputError(f"`{unknown[0]}` is not a rigidity of specimen {self.name}; known: "
                             f"{', '.join(cur)}.", argument=unknown[0])
        cur.update({k: check_range(k, v, lo=0.0, lo_open=True) for k, v in values.items()})
        EI_y = cur["EI_y"]

        def ratio(base, prof):
            if isinstance(prof, Segments):
                return Segments(prof.breaks, [EI_y / cur[f"{base}[{i}]"] for i in range(len(prof.values))])
            return EI_y / cur[base]
        ks = cur.get("root_stiffness", self.root_stiffness)
        return dataclasses.replace(self, EI_y=EI_y, lam=ratio("EI_x", self.lam), eta=ratio("GJ", self.eta),
                                   C_D=cur["C_D"], root_stiffness=ks)

    def to_dict(self) -> dict:
        """The specimen's fields as plain JSON-able values (a graded rod's profiles as
        {"breaks": [...], "values": [...]}); :meth:`from_dict` reads them back."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Segments):
                v = {"breaks": list(v.breaks), "values": list(v.values)}
            elif isinstance(v, float) and math.isinf(v):
                v = "inf"
            out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Specimen":
        """The specimen of :meth:`to_dict`'s output; InputError naming a missing or bad field."""
        if not isinstance(data, dict):
            raise InputError(f"a specimen must be a table of fields, got {type(data).__name__}.", argument="specimen")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise InputError(f"unknown specimen field `{unknown[0]}`; fields are {', '.join(sorted(names))}.",
                             argument=unknown[0])
        kw = {}
        for k, v in data.items():
            if isinstance(v, dict) and k in ("lam", "eta"):
                v = Segments(v.get("breaks", ()), v.get("values", ()))
            elif v == "inf":
                v = math.inf
            kw[k] = v
        missing = sorted({"name", "L", "d", "EI_y", "eta", "lam", "mass"} - set(kw))
        if missing:
            raise InputError(f"the specimen misses the field `{missing[0]}`.", argument=missing[0])
        return cls(**kw)

    @property
    def weight(self) -> float:
        """Weight number W = m g L^2 / (EI)_y."""
        return self.mass * self.g * self.L ** 2 / self.EI_y

    @property
    def drag_scale(self) -> float:
        """Drag of the rigid bar per U^2: (1/2) rho C_D d L, N s^2/m^2 (Eq. 20)."""
        return 0.5 * self.rho * self.C_D * self.d * self.L

    @property
    def time_unit(self) -> float:
        """T = sqrt(mu L^4 / (EI)_y) in s, mu = mass / L: the time unit of the dynamics."""
        return math.sqrt(self.mass / self.L * self.L ** 4 / self.EI_y)

    @property
    def mass_number(self) -> float:
        """M_a = rho C_D d L / (2 mu), mu = mass / L (fluid to structure mass per length)."""
        return self.rho * self.C_D * self.d * self.L ** 2 / (2.0 * self.mass)

    def dynamics(self) -> Dynamics:
        """The specimen's dynamics: a solid circular section of its diameter, its mass number."""
        return Dynamics.circle(self.d / self.L, self.mass_number)

    # -- conversions --------------------------------------------------------
    def cauchy(self, U: float) -> float:
        """Cauchy number for flow speed ``U`` (m/s), Eq. 19."""
        u = check_range("U", U, lo=0.0, what="flow speed in m/s")
        return self.C_D * self.rho * u ** 2 * self.L ** 3 * self.d / (2.0 * self.EI_y)

    def speed(self, cauchy: float) -> float:
        """Flow speed (m/s) for Cauchy number ``cauchy``; the inverse of :meth:`cauchy`."""
        c = check_range("cauchy", cauchy, lo=0.0)
        return math.sqrt(2.0 * self.EI_y * c / (self.C_D * self.rho * self.L ** 3 * self.d))

    def scene(self, U: float | None = None, psi0: float = 0.0, *, cauchy: float | None = None) -> Scene:
        """The dimensionless scene of this specimen at speed ``U`` (or at ``cauchy``)."""
        if (U is None) == (cauchy is None):
            raise InputError("give exactly one of `U` (m/s) and `cauchy`.", argument="U")
        cy = self.cauchy(U) if U is not None else check_range("cauchy", cauchy, lo=0.0)
        ks = self.root_stiffness * self.L / self.EI_y
        return Scene(cauchy=cy, lam=self.lam, eta=self.eta, weight=self.weight,
                     psi0=psi0, root_stiffness=ks, dynamics=self.dynamics(), specimen=self)

    def check_solved(self, scene: "Scene", argument: str = "specimen",
                     fields: tuple = ("lam", "eta", "weight", "root_stiffness")) -> None:
        """Raise an InputError unless ``scene`` is one of this specimen's scenes in ``fields``
        (default: its lam, eta, weight and root stiffness; the units of time and the weight
        alone: ``("weight",)``): derivatives or frequencies of one rod converted with another
        rod's units would be silently wrong."""
        mine = self.scene(cauchy=scene.cauchy, psi0=scene.psi0)

        def same(a, b) -> bool:
            if isinstance(a, Segments) or isinstance(b, Segments):
                return isinstance(a, Segments) and isinstance(b, Segments) and a.breaks == b.breaks and \
                    all(math.isclose(x, y, rel_tol=1e-9) for x, y in zip(a.values, b.values))
            return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)

        for f in fields:
            if not same(getattr(mine, f), getattr(scene, f)):
                raise InputError(f"`{argument}` {self.name} is not the rod that was solved: its {f} is "
                                 f"{getattr(mine, f)}, the equilibrium's {getattr(scene, f)}; pass the "
                                 "specimen whose scene was solved.", argument=argument)

    def drag(self, R: float, U: float) -> float:
        """Drag in N from the reconfiguration number ``R`` at speed ``U`` (Eq. 20)."""
        return R * self.drag_scale * U ** 2

    def torque(self, root_torque: float) -> float:
        """Root torque M_Z in N m from its dimensionless value (units (EI)_y / L)."""
        return root_torque * self.EI_y / self.L

    def length_mm(self, value: float) -> float:
        """A length in units of L, converted to mm."""
        return value * self.L * 1e3

    def dimensional(self, values, cauchy: float, U: float | None = None) -> dict:
        """The SI columns of an equilibrium's outputs ``values`` (R, tips, root torque) at
        Cauchy number ``cauchy``: specimen, U (m/s), drag_N, torque_Nm, x_tip_mm, y_tip_mm,
        z_tip_mm.  ``U``: the speed asked for, whose Cauchy number ``cauchy`` is (kept exactly:
        ``speed(cauchy(U))`` can differ from U in its last bits)."""
        U = self.speed(cauchy) if U is None else U
        return {"specimen": self.name, "U": U, "drag_N": self.drag(values["R"], U),
                "torque_Nm": self.torque(values["root_torque"]),
                "x_tip_mm": self.length_mm(values["x_tip"]), "y_tip_mm": self.length_mm(values["y_tip"]),
                "z_tip_mm": self.length_mm(values["z_tip"])}


# Table 2 of the paper.  W follows from mass, g, L and (EI)_y (R3: W = 3.716).
SPECIMENS: dict[str, Specimen] = {
    "R1": Specimen("R1", L=0.30, d=0.0317, EI_y=0.0563, eta=1.00, lam=0.41, mass=0.120),
    "R2": Specimen("R2", L=0.28, d=0.0254, EI_y=0.0262, eta=1.26, lam=0.24, mass=0.065),
    "R3": Specimen("R3", L=0.25, d=0.0158, EI_y=0.0033, eta=1.20, lam=0.21, mass=0.020),
}
"""The paper's specimens R1, R2, R3 (Table 2), rigid clamp, rho = 1.2, C_D = 0.95."""


def specimen(name: str, **changes: float) -> Specimen:
    """A built-in specimen by name ("R1", "R2", "R3"), optionally with fields changed."""
    key = str(name).strip().upper()
    if key not in SPECIMENS:
        raise InputError(f"unknown specimen {name!r}; built-in specimens are "
                         f"{', '.join(sorted(SPECIMENS))}.", argument="name")
    sp = SPECIMENS[key]
    return dataclasses.replace(sp, **changes) if changes else sp
