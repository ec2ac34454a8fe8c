"""rodnlp: large bending and twisting of an anisotropic rod in a flow, as a CasADi NLP.

Public names::

    Scene, Specimen, specimen, SPECIMENS      loading cases and real rods
    Segments                                  lam / eta graded along the rod (piecewise constant)
    Dynamics                                  rotary inertia and mass number of the dynamics
    Discretisation, Variant                   collocation settings; model variants
    solve, Equilibrium, SolveStats            one verified equilibrium and how it was solved
    sweep, continue_in                        continuation in C_Y / flow speed, or any parameter
    branch_points, bifurcation_diagram        branch points, switching at a pitchfork,
    arclength, critical_map                   pseudo-arclength through folds, critical maps
    Branch, BifurcationDiagram                continuation results (tables and special points)
    SpecialPoint, SpecialKind, PointStatus    special points, their kind and how well located
    BranchInfo                                how an equilibrium past a pitchfork was reached
    sensitivities, sensitivity_sweep          exact derivatives (implicit-function theorem)
    vogel, Vogel                              the Vogel exponent of a sweep over a range, with its interval
    Sensitivity                               their result
    modes, stability, Modes, Stability        vibration modes and stability of an equilibrium
    simulate, Simulation                      the nonlinear motion in time from a perturbed equilibrium
    flutter, Cycles                           limit cycles past a flutter onset (amplitude, mean drag, Floquet)
    design, DesignResult                      inverse design: where the fibres go
    calibrate, CalibrationResult              a specimen's rigidities and C_D from measurements
    Options, NewtonOptions, ContinuationOptions, StabilityOptions, IpoptOptions
                                              solver tuning, passed per call (``options=``)
    clear_caches                              forget every built solver
    kernel_status                             the compiled kernels: compiler, disk cache, fallback
    RodnlpError, InputError, SolveError       errors; Stage, SolverStatus their statuses
    AccuracyWarning, StabilityWarning, ContinuationWarning, PerformanceWarning   warnings

The package is laid out as its data flows: ``rodnlp.model`` (scenes, equations, layout) ->
``rodnlp.numerics`` (collocation, Newton, one verified point) -> ``rodnlp.results`` ->
``rodnlp.analysis`` (forward, continuation, stability, sensitivity, bifurcation, design) ->
``rodnlp.io`` (files, studies on Dask, reports, plots), ``rodnlp.paper`` (the paper's
figures), ``rodnlp.cli``; ``rodnlp.testing`` holds the independent reference solver.
"""

import os as _os
import sys as _sys

if (_os.path.basename(_sys.argv[0] if _sys.argv else "") == "rodnlp" and "numpy" not in _sys.modules
        and not any(_os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"))):
    # The `rodnlp` command: one BLAS thread unless the user chose (RODNLP_BLAS_THREADS, or
    # OPENBLAS_NUM_THREADS / OMP_NUM_THREADS).  The matrices here are small; a second OpenBLAS
    # thread only spins.  Set before numpy loads OpenBLAS, so inherited by workers.
    _n = _os.environ.get("RODNLP_BLAS_THREADS", "1").strip()
    _os.environ["OPENBLAS_NUM_THREADS"] = _n if _n.isdigit() and int(_n) > 0 else "1"

from .analysis.bifurcation import arclength, bifurcation_diagram, branch_points, critical_map
from .analysis.calibration import CalibrationResult, calibrate
from .analysis.cycles import Cycles, flutter
from .analysis.design import DesignResult, design
from .analysis.dynamics import Simulation, simulate
from .analysis.forward import solve, sweep
from .analysis.natural import continue_in
from .analysis.sensitivity import Sensitivity, sensitivities, sensitivity_sweep
from .analysis.stability import Modes, modes, stability
from .analysis.vogel import Vogel, vogel
from .errors import (AccuracyWarning, ContinuationWarning, InputError, PerformanceWarning, RodnlpError,
                     SolveError, SolverStatus, StabilityWarning, Stage)
from .model.equations import Variant
from .model.scene import SPECIMENS, Dynamics, Scene, Segments, Specimen, specimen
from .numerics.cache import clear_caches
from .numerics.collocation import Discretisation
from .numerics.kernels import kernel_status
from .options import ContinuationOptions, IpoptOptions, NewtonOptions, Options, StabilityOptions
from .version import VERSION as __version__
from .results import (BifurcationDiagram, Branch, BranchInfo, Equilibrium, PointStatus, SolveStats,
                      SpecialKind, SpecialPoint, Stability)


__all__ = [
    "AccuracyWarning", "BifurcationDiagram", "Branch", "BranchInfo", "CalibrationResult", "ContinuationOptions",
    "ContinuationWarning", "Cycles",
    "DesignResult",
    "Discretisation", "Dynamics", "Equilibrium", "InputError", "IpoptOptions", "Modes", "NewtonOptions",
    "Options", "PerformanceWarning", "PointStatus", "RodnlpError", "SPECIMENS", "Scene", "Segments", "Sensitivity", "Simulation",
    "SolveError",
    "SolveStats", "SolverStatus", "SpecialKind", "SpecialPoint", "Specimen", "Stability", "StabilityOptions",
    "StabilityWarning", "Stage", "Variant", "__version__", "arclength", "bifurcation_diagram", "branch_points",
    "calibrate", "clear_caches", "continue_in", "critical_map", "design", "flutter", "kernel_status", "modes", "sensitivities", "sensitivity_sweep",
    "simulate", "solve", "specimen", "stability", "sweep", "vogel", "Vogel",
]
