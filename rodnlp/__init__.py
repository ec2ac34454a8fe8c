"""rodnlp: large bending and twisting of an anisotropic rod in a flow, as a CasADi NLP.

Public names::

    Scene, Specimen, specimen, SPECIMENS      loading cases and real rods
    Discretisation                            collocation settings
    solve, Equilibrium                        one equilibrium
    sweep                                     continuation in C_Y or flow speed
    RodnlpError, InputError, SolveError       errors
"""

from .collocation import Discretisation
from .continuation import continue_in, sweep
from .errors import InputError, RodnlpError, SolveError
from .model import Variant
from .scene import SPECIMENS, Scene, Specimen, specimen
from .design import DesignResult, design
from .sensitivity import sensitivities, sensitivity_sweep
from .solvers import AccuracyWarning, Equilibrium, solve

__version__ = "0.1.0"

__all__ = [
    "AccuracyWarning", "DesignResult", "Discretisation", "Equilibrium", "InputError", "RodnlpError",
    "SPECIMENS", "Scene", "continue_in",
    "SolveError", "Specimen", "Variant", "__version__", "design", "sensitivities", "sensitivity_sweep",
    "solve", "specimen", "sweep",
]
