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
from ._reduce import balred, hankel_singular_values, stable_unstable_split  # noqa: E402
from ._riccati import h2_riccati_solutions  # noqa: E402
from ._riccati import h2syn as riccati_h2  # noqa: E402
from ._stability import is_hurwitz  # noqa: E402
from ._validate import check_float, check_int  # noqa: E402
# the prepared system and the decisions the tuner's inner loop uses (no stability test repeated)
from ._norms import _Prepared as PreparedSystem  # noqa: E402
from ._norms import _hinf_peaks_known as hinf_peaks_reusing  # noqa: E402
from ._norms import _level_decision as hinf_level_decision  # noqa: E402
from ._norms import stable_eigs  # noqa: E402

__all__ += ["balred", "hankel_singular_values", "stable_unstable_split", "riccati_h2",
            "h2_riccati_solutions", "is_hurwitz",
            "check_float", "check_int", "PreparedSystem", "hinf_peaks_reusing",
            "hinf_level_decision", "stable_eigs"]
