"""h2hinf: multi-objective (mixed H2/H∞) controller synthesis.

The shared language of the project: the partitioned plant, goals, the
:class:`Problem`, exact norms, the result type and the exception hierarchy.
The convex baseline lives in :mod:`lmi`, the non-smooth refinement in
:mod:`nonsmooth`.
"""

from ._exceptions import *  # noqa: F401,F403
from ._exceptions import __all__ as _exc_all
from ._norms import (H2Info, HinfInfo, HinfPeak, freqresp, h2_gramians, h2norm,
                     hinf_peaks, hinfnorm, is_stable)
from ._results import *  # noqa: F401,F403
from ._results import __all__ as _res_all

__version__ = "0.1.0"

__all__ = ["hinfnorm", "h2norm", "hinf_peaks", "h2_gramians", "HinfPeak", "HinfInfo",
           "H2Info", "freqresp", "is_stable"] + list(_exc_all) + list(_res_all)
from ._blocks import TunableGain  # noqa: E402
from ._goals import H2, Goal, Hinf  # noqa: E402
from ._plant import Plant, lft_matrices  # noqa: E402
from ._problem import Problem, controller_matrices  # noqa: E402
from ._statespace import as_abcd, balance_states  # noqa: E402

__all__ += ["TunableGain", "H2", "Hinf", "Goal", "Plant", "Problem", "lft_matrices", "controller_matrices",
            "as_abcd", "balance_states"]
from ._reduce import balred, stable_unstable_split  # noqa: E402

__all__ += ["balred", "stable_unstable_split"]
