"""h2hinf: multi-objective (mixed H2/H∞) controller synthesis.

The shared language of the project: the partitioned plant, goals, the
:class:`Problem`, exact norms, the result type and the exception hierarchy.
The convex baseline lives in :mod:`lmi`, the non-smooth refinement in
:mod:`nonsmooth`.
"""

from ._analysis import loop_margins, loop_transfer, plot_goals
from ._blocks import TunableGain
from ._export import ExportResult, export_controller, zpkdata
from ._exceptions import (ArgumentError, AssumptionError, BackendMissingError, DataFormatError,
                          DataMissingError,
                          DimensionError, GoalError, H2HinfError, IllPosedError,
                          NonFiniteError, NotDetectableError, NotStabilizableError,
                          NumericalWarning, SolverError, UnknownNameError,
                          UnsupportedSystemError)
from ._fixed import FixedModes, fixed_modes
from ._goals import H2, Goal, Hinf, Margins, Poles
from ._norms import HinfInfo, HinfPeak, freqresp, h2norm, hinf_peaks, hinfnorm, is_stable
from ._lft import lft_matrices
from ._lyapunov import lyap
from ._plant import Plant
from ._problem import Problem, controller_matrices
from ._reduce import balred, hankel_singular_values, reduce_controller, stable_unstable_split
from ._results import (CONSTRAINTS_VIOLATED, CONVERGED, INFEASIBLE, INFEASIBLE_INACCURATE,
                       MAXITER, NUMERICAL_ERROR, OPTIMAL, OPTIMAL_INACCURATE, SOLUTION_PRESENT,
                       SOLVER_ERROR, STALLED, UNBOUNDED, UNSTABLE, UNVERIFIED, SynthesisResult)
from ._riccati import riccati_h2
from ._statespace import as_abcd, balance_states, scale_states
from ._threads import one_blas_thread
from . import kernels

__version__ = "0.3.0"

__all__ = [
    # problems and goals
    "Plant", "Problem", "H2", "Hinf", "Goal", "Poles", "Margins", "TunableGain",
    # norms and frequency responses
    "hinfnorm", "h2norm", "hinf_peaks", "freqresp", "HinfPeak", "HinfInfo",
    # a design's loop and margins
    "loop_transfer", "loop_margins", "plot_goals",
    # stability
    "is_stable", "fixed_modes", "FixedModes",
    # state space, closed loops, reduction, Riccati designs, export
    "as_abcd", "balance_states", "scale_states", "lft_matrices", "controller_matrices",
    "lyap", "balred", "reduce_controller", "hankel_singular_values", "stable_unstable_split",
    "riccati_h2", "zpkdata", "export_controller", "ExportResult",
    # results and their status constants
    "SynthesisResult", "OPTIMAL", "OPTIMAL_INACCURATE", "INFEASIBLE", "INFEASIBLE_INACCURATE",
    "UNBOUNDED", "NUMERICAL_ERROR", "SOLVER_ERROR", "CONVERGED", "MAXITER", "STALLED",
    "UNSTABLE", "CONSTRAINTS_VIOLATED", "UNVERIFIED", "SOLUTION_PRESENT",
    # exceptions
    "H2HinfError", "ArgumentError", "DimensionError", "NonFiniteError",
    "UnsupportedSystemError", "AssumptionError", "NotStabilizableError", "NotDetectableError",
    "IllPosedError", "GoalError", "SolverError", "BackendMissingError", "DataMissingError", "DataFormatError",
    "UnknownNameError", "NumericalWarning",
    # the BLAS threads of small kernels
    "one_blas_thread",
]

#: names of the 0.2 namespace that moved: (new home, new name); still reachable here for one
#: release, with a DeprecationWarning
_MOVED = {n: ("h2hinf.kernels", n) for n in kernels.__all__}
_MOVED["zpk"] = ("h2hinf", "zpkdata")


def __getattr__(name):
    if name in _MOVED:
        import importlib
        import warnings
        where, new = _MOVED[name]
        warnings.warn(f"h2hinf.{name} is deprecated and will be removed in 0.4: use "
                      f"{where}.{new}" + (" (extracts zeros, poles and gain, as MATLAB's "
                                          "zpkdata)" if name == "zpk" else
                                          " (a building block for method authors)"),
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(where), new)
    raise AttributeError(f"module 'h2hinf' has no attribute {name!r}")
