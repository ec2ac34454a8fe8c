"""rodnlp: large bending and twisting of an anisotropic rod in a flow, as a CasADi NLP.

Public names::

    Scene, Specimen, specimen, SPECIMENS      loading cases and real rods
    Dynamics                                  rotary inertia and mass number of the dynamics
    Discretisation                            collocation settings
    solve, Equilibrium                        one verified equilibrium
    sweep, continue_in                        continuation in C_Y / flow speed, or any parameter
    sensitivities, sensitivity_sweep          exact derivatives (implicit-function theorem)
    modes, stability                          vibration modes and stability of an equilibrium
    design, DesignResult                      inverse design: where the fibres go
    Branch, SpecialPoint                      continuation results (rodnlp.bifurcation)
    RodnlpError, InputError, SolveError       errors; Stage, SolverStatus their statuses
    AccuracyWarning, StabilityWarning         warnings
    Variant                                   model variants (the smallest exact model)

Modules for the rest: ``rodnlp.bifurcation`` (branch points, switching, pseudo-arclength,
critical maps), ``rodnlp.study`` (parameter studies on Dask), ``rodnlp.reproduce`` (the
paper's figures), ``rodnlp.reference`` (an independent scipy solver for cross-checks).
"""

from .collocation import Discretisation
from .continuation import Branch, SpecialPoint
from .design import DesignResult, design
from .equilibrium import Equilibrium
from .errors import (AccuracyWarning, InputError, RodnlpError, SolveError, SolverStatus,
                     StabilityWarning, Stage)
from .model import Variant
from .scene import SPECIMENS, Dynamics, Scene, Specimen, specimen
from .sensitivity import sensitivities, sensitivity_sweep
from .solvers import continue_in, solve, sweep
from .stability import modes, stability

__version__ = "0.1.0"

__all__ = [
    "AccuracyWarning", "Branch", "Dynamics", "DesignResult", "Discretisation", "Equilibrium", "InputError",
    "RodnlpError", "SPECIMENS", "Scene", "SolveError", "SolverStatus", "SpecialPoint", "Specimen",
    "StabilityWarning", "Stage", "Variant", "__version__", "continue_in", "design", "modes", "sensitivities",
    "sensitivity_sweep", "solve", "specimen", "stability", "sweep",
]
