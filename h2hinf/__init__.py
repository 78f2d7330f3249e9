"""h2hinf: multi-objective (mixed H2/H∞) controller synthesis.

The shared language of the project: the partitioned plant, goals, the
:class:`Problem`, exact norms, the result type and the exception hierarchy.
The convex baseline lives in :mod:`lmi`, the non-smooth refinement in
:mod:`nonsmooth`.
"""

from ._analysis import loop_margins, loop_transfer, plot_goals
from ._blocks import TunableGain
from ._export import ExportResult, export_controller, zpk
from ._exceptions import (ArgumentError, AssumptionError, BackendMissingError, DataFormatError,
                          DataMissingError,
                          DimensionError, GoalError, H2HinfError, IllPosedError,
                          NonFiniteError, NotDetectableError, NotStabilizableError,
                          NumericalWarning, SolverError, UnknownNameError,
                          UnsupportedSystemError)
from ._fixed import FixedModes, fixed_modes
from ._goals import H2, Goal, Hinf, Margins, Poles
from ._norms import (H2Info, HinfInfo, HinfPeak, PreparedSystem, freqresp, h2_gramians, h2norm,
                     hinf_level_decision, hinf_peaks, hinf_peaks_reusing, hinfnorm, is_stable)
from ._lft import augment, channel_matrices, lft_matrices, static_lft
from ._lyapunov import lyap
from ._plant import Plant
from ._problem import Problem, controller_matrices
from ._reduce import balred, hankel_singular_values, reduce_controller, stable_unstable_split
from ._results import (CONSTRAINTS_VIOLATED, CONVERGED, INFEASIBLE, INFEASIBLE_INACCURATE,
                       MAXITER, NUMERICAL_ERROR, OPTIMAL, OPTIMAL_INACCURATE, SOLUTION_PRESENT,
                       SOLVER_ERROR, STALLED, UNBOUNDED, UNSTABLE, UNVERIFIED, SynthesisResult)
from ._riccati import h2_riccati_solutions, riccati_h2
from ._stability import is_hurwitz, stable_eigs
from ._statespace import as_abcd, balance_states, scale_states
from ._threads import one_blas_thread
from ._validate import check_float, check_int

__version__ = "0.2.0"

__all__ = [
    # problems and goals
    "Plant", "Problem", "H2", "Hinf", "Goal", "Poles", "Margins", "TunableGain",
    # norms and frequency responses
    "hinfnorm", "h2norm", "hinf_peaks", "h2_gramians", "freqresp", "HinfPeak", "HinfInfo",
    "H2Info", "PreparedSystem", "hinf_peaks_reusing", "hinf_level_decision",
    # a design's loop and margins
    "loop_transfer", "loop_margins", "plot_goals",
    # stability
    "is_stable", "is_hurwitz", "stable_eigs", "fixed_modes", "FixedModes",
    # state space, closed loops, reduction, Riccati designs
    "as_abcd", "balance_states", "scale_states", "lft_matrices", "static_lft", "augment", "channel_matrices",
    "controller_matrices",
    "lyap", "balred", "reduce_controller", "zpk", "export_controller", "ExportResult", "hankel_singular_values", "stable_unstable_split", "riccati_h2",
    "h2_riccati_solutions",
    # results and their status constants
    "SynthesisResult", "OPTIMAL", "OPTIMAL_INACCURATE", "INFEASIBLE", "INFEASIBLE_INACCURATE",
    "UNBOUNDED", "NUMERICAL_ERROR", "SOLVER_ERROR", "CONVERGED", "MAXITER", "STALLED",
    "UNSTABLE", "CONSTRAINTS_VIOLATED", "UNVERIFIED", "SOLUTION_PRESENT",
    # exceptions
    "H2HinfError", "ArgumentError", "DimensionError", "NonFiniteError",
    "UnsupportedSystemError", "AssumptionError", "NotStabilizableError", "NotDetectableError",
    "IllPosedError", "GoalError", "SolverError", "BackendMissingError", "DataMissingError", "DataFormatError",
    "UnknownNameError", "NumericalWarning",
    # argument checks shared by the packages; the BLAS threads of small kernels
    "check_float", "check_int", "one_blas_thread",
]
