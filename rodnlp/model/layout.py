"""Where the states and the parameters sit in the vectors of the discrete problem.

One object answers for each, and every module asks it instead of counting:

* :class:`StateLayout` -- the state of a model variant at one point of s: which entries are
  the forces (N_x, N_y, T), the curvatures (kappa_x, kappa_y, tau), the frame rows e_x and e_z
  (c11..c13, c31..c33), the centreline (x, y, z), and which vanish at the free end;
* :class:`ParamLayout` -- the NLP parameter vector p of a rod of S segments: the six scene
  parameters (:data:`LOCAL_PARAMS`, the vector the equations of one interval take), then for a
  graded rod (S > 1) lam and eta of every segment; the scene's value of each entry
  (:meth:`ParamLayout.vector`), the six local parameters of a segment
  (:meth:`ParamLayout.local`), and the factor that turns a derivative with respect to an
  entry into one with respect to the scene's own parameter (psi0 is stored in radians,
  the root spring as its compliance 1 / k_s);
* :class:`Layout` -- both, for one (variant, segments) pair, with the continuity factors of
  a graded rod (:meth:`Layout.jump_factors`: the curvatures jump where the stiffness does,
  the moments stay continuous).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import InputError

__all__ = ["LOCAL_PARAMS", "SCENE_PARAMS", "StateLayout", "ParamLayout", "Layout", "parse_segment"]

LOCAL_PARAMS = ("cauchy", "lam", "eta", "weight", "psi0_rad", "compliance")
"""The parameters of one interval's equations, in order; compliance = 1 / (k_s L/(EI)_y)."""
SCENE_PARAMS = ("cauchy", "lam", "eta", "weight", "psi0", "root_stiffness")
"""The scene's own parameters, in the order of :data:`LOCAL_PARAMS` (psi0 in degrees, the
root's stiffness k_s L/(EI)_y)."""

_FORCES = ("N_x", "N_y", "T")
_CURVATURES = ("kappa_x", "kappa_y", "tau")
_EX = ("c11", "c12", "c13")
_EZ = ("c31", "c32", "c33")


def parse_segment(name: str) -> tuple[str, int | None]:
    """``"lam[2]"`` -> ("lam", 2); a plain name -> (name, None)."""
    m = re.fullmatch(r"(lam|eta)\[(\d+)\]", name) if isinstance(name, str) else None
    return (m.group(1), int(m.group(2))) if m else (name, None)


def _block(names: tuple, wanted: tuple) -> slice | None:
    """The slice of the entries ``wanted`` that are present (contiguous), None if none is."""
    idx = [names.index(k) for k in wanted if k in names]
    if not idx:
        return None
    if idx != list(range(idx[0], idx[0] + len(idx))):
        raise ValueError(f"states {wanted} are not contiguous in {names}")   # internal invariant
    return slice(idx[0], idx[-1] + 1)


@dataclass(frozen=True)
class StateLayout:
    """The state vector of a model variant at one point of s (its names in storage order)."""

    names: tuple

    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of a state by name."""
        return self.names.index(name)

    @property
    def spatial(self) -> bool:
        """The 3-D model (frame rows as states) rather than the planar elastica (an angle)."""
        return "c11" in self.names

    @cached_property
    def forces(self) -> slice:
        """N_x, N_y, T (planar: N_x, T)."""
        return _block(self.names, _FORCES)

    @cached_property
    def curvatures(self) -> slice:
        """kappa_x, kappa_y, tau (planar: kappa_y)."""
        return _block(self.names, _CURVATURES)

    @cached_property
    def e_x(self) -> slice | None:
        """c11, c12, c13: e_x in the fixed frame (3-D model only)."""
        return _block(self.names, _EX)

    @cached_property
    def e_z(self) -> slice | None:
        """c31, c32, c33: the tangent e_z in the fixed frame (3-D model only)."""
        return _block(self.names, _EZ)

    @cached_property
    def positions(self) -> slice | None:
        """x, y, z (planar: x, z) when the centreline is carried as states, else None."""
        return _block(self.names, ("x", "y", "z"))

    @cached_property
    def free_end(self) -> int:
        """The leading states that vanish at the free end: the forces and the curvatures."""
        return self.curvatures.stop


@dataclass(frozen=True)
class ParamLayout:
    """The NLP parameter vector of a rod of ``segments`` segments (module docstring)."""

    segments: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.segments, int) or self.segments < 1:
            raise ValueError(f"segments must be a positive int, got {self.segments!r}")

    @property
    def graded(self) -> bool:
        return self.segments > 1

    @property
    def size(self) -> int:
        """Length of p."""
        return len(LOCAL_PARAMS) + (2 * self.segments if self.graded else 0)

    def index(self, name: str) -> int:
        """Position in p of a scene parameter (:data:`SCENE_PARAMS`; psi0 and root_stiffness
        name their stored forms) or of one segment's ``lam[i]`` / ``eta[i]``.  For a graded rod
        plain ``lam`` / ``eta`` are refused (each segment has its own)."""
        base, seg = parse_segment(name)
        if seg is not None:
            if not seg < self.segments or (not self.graded and seg != 0):
                raise InputError(f"`{name}`: the rod has {self.segments} segment(s).", argument="param")
            if not self.graded:
                return LOCAL_PARAMS.index(base)
            return len(LOCAL_PARAMS) + seg + (self.segments if base == "eta" else 0)
        if name in ("lam", "eta") and self.graded:
            raise InputError(f"a graded rod has one `{name}` per segment: name it {name}[i].", argument="param")
        if name in SCENE_PARAMS:
            return SCENE_PARAMS.index(name)
        if name in LOCAL_PARAMS:
            return LOCAL_PARAMS.index(name)
        raise InputError(f"unknown parameter {name!r}; known: {', '.join(self.inputs)}.", argument="param")

    @cached_property
    def inputs(self) -> tuple:
        """The independent scene inputs a derivative can be taken with respect to: cauchy,
        lam, eta, weight, psi0, root_stiffness; for a graded rod lam[i] and eta[i] of every
        segment in place of lam and eta."""
        if not self.graded:
            return SCENE_PARAMS
        S = self.segments
        return (("cauchy",) + tuple(f"lam[{i}]" for i in range(S)) + tuple(f"eta[{i}]" for i in range(S))
                + ("weight", "psi0", "root_stiffness"))

    @cached_property
    def input_columns(self) -> tuple:
        """The position in p of each of :attr:`inputs`."""
        return tuple(self.index(k) for k in self.inputs)

    def vector(self, scene) -> np.ndarray:
        """The parameter vector of a scene: the six local parameters (for a graded rod those
        of the root segment), then lam and eta of every segment."""
        comp = 0.0 if math.isinf(scene.root_stiffness) else 1.0 / scene.root_stiffness
        lam, eta = scene.segment_values("lam"), scene.segment_values("eta")
        if len(lam) != self.segments:
            raise InputError(f"the scene has {len(lam)} segment(s), the problem {self.segments}.",
                             argument="scene")
        head = [scene.cauchy, lam[0], eta[0], scene.weight, math.radians(scene.psi0), comp]
        return np.array(head + (list(lam) + list(eta) if self.graded else []), float)

    def factor(self, name: str, p) -> float:
        """d p[index(name)] / d (the scene's value of ``name``): pi/180 for psi0 (degrees ->
        radians), -c^2 for root_stiffness (p holds the compliance c = 1/k), 1 otherwise."""
        if name == "psi0":
            return math.pi / 180.0
        if name == "root_stiffness":
            c = float(p[LOCAL_PARAMS.index("compliance")])
            return -c * c
        return 1.0

    def local(self, p, segment: int = 0):
        """The six local parameters of one segment (root first), on numbers or CasADi symbols:
        [cauchy, lam_s, eta_s, weight, psi0_rad, compliance]."""
        if not self.graded:
            return [p[i] for i in range(len(LOCAL_PARAMS))]
        S, n6 = self.segments, len(LOCAL_PARAMS)
        return [p[0], p[n6 + segment], p[n6 + S + segment], p[3], p[4], p[5]]


@dataclass(frozen=True)
class Layout:
    """States and parameters of one model variant on a rod of ``params.segments`` segments."""

    state: StateLayout
    params: ParamLayout

    def jump_factors(self, p, segment_of) -> list:
        """The factors of the continuity equation at the end of every interval (a list of N
        lists of n entries, numbers or CasADi symbols): 1, except where the next interval
        lies in another segment, where kappa_x is scaled by lam_next / lam and tau by
        eta_next / eta, so that the moments M_x = kappa_x / lam and M_z = tau / eta are
        continuous (kappa_y: (EI)_y is the unit, uniform)."""
        N, n = len(segment_of), self.state.n
        out = [[1.0] * n for _ in range(N)]
        if not self.params.graded or not self.state.spatial:
            return out
        kx, tz = self.state.index("kappa_x"), self.state.index("tau")
        for k in range(N - 1):
            a, b = int(segment_of[k]), int(segment_of[k + 1])
            if a != b:
                la, lb = self.params.local(p, a), self.params.local(p, b)
                out[k][kx] = lb[1] / la[1]
                out[k][tz] = lb[2] / la[2]
        return out
