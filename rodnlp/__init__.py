"""rodnlp: large bending and twisting of an anisotropic rod in a flow, as a CasADi NLP.

Public names::

    Scene, Specimen, specimen, SPECIMENS      loading cases and real rods
    Segments                                  lam / eta graded along the rod (piecewise constant)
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

import os as _os
import sys as _sys

if (_os.path.basename(_sys.argv[0] if _sys.argv else "") == "rodnlp" and "numpy" not in _sys.modules
        and not any(_os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"))):
    # The `rodnlp` command: one BLAS thread unless the user chose (RODNLP_BLAS_THREADS, or
    # OPENBLAS_NUM_THREADS / OMP_NUM_THREADS).  The matrices here are small; a second OpenBLAS
    # thread only spins (README "Command line": the main sweep 2.6 s of CPU with it, 1.55 s
    # without, the same wall time).  Set before numpy loads OpenBLAS, so inherited by workers.
    _n = _os.environ.get("RODNLP_BLAS_THREADS", "1").strip()
    _os.environ["OPENBLAS_NUM_THREADS"] = _n if _n.isdigit() and int(_n) > 0 else "1"

from .numerics.collocation import Discretisation
from .analysis.continuation import Branch, SpecialPoint
from .analysis.design import DesignResult, design
from .results import Equilibrium
from .errors import (AccuracyWarning, InputError, RodnlpError, SolveError, SolverStatus,
                     StabilityWarning, Stage)
from .model.equations import Variant
from .model.scene import SPECIMENS, Dynamics, Scene, Segments, Specimen, specimen
from .analysis.sensitivity import sensitivities, sensitivity_sweep
from .analysis.forward import continue_in, solve, sweep
from .analysis.stability import modes, stability

__version__ = "0.1.0"

__all__ = [
    "AccuracyWarning", "Branch", "Dynamics", "DesignResult", "Discretisation", "Equilibrium", "InputError",
    "RodnlpError", "SPECIMENS", "Scene", "Segments", "SolveError", "SolverStatus", "SpecialPoint", "Specimen",
    "StabilityWarning", "Stage", "Variant", "__version__", "continue_in", "design", "modes", "sensitivities",
    "sensitivity_sweep", "solve", "specimen", "stability", "sweep",
]
