"""Non-smooth fixed-order refinement (Apkarian–Noll style).

``nonsmooth.tune(problem, order=k, start=lmi_result, starts=N, seed=s)``
"""

from ._closedloop import Structure
from ._pid import PIDF
from ._tune import DEFAULT_MIN_DECAY, tune

__all__ = ["tune", "Structure", "PIDF", "DEFAULT_MIN_DECAY"]
