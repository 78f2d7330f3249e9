"""Non-smooth fixed-order refinement (Apkarian–Noll style).

``nonsmooth.tune(problem, order=k, start=lmi_result, starts=N, seed=s)``; the whole chain
(weighted reduction, tunes, order search) from a full-order start:
``nonsmooth.design_search(problem, lmi.synthesize(problem))``
"""

from ._closedloop import Structure
from ._pid import PIDF
from ._search import design_search
from ._tune import DEFAULT_MIN_DECAY, tune

__all__ = ["tune", "design_search", "Structure", "PIDF", "DEFAULT_MIN_DECAY"]
