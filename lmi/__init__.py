"""Convex baseline: Scherer–Gahinet–Chilali multi-objective LMI synthesis.

>>> import lmi
>>> r = lmi.synthesize(problem)          # doctest: +SKIP
"""

from ._bounds import hinf_lower_bound
from ._regions import DecayRate, Disk, Sector, regions_of
from ._synthesis import matched_input_scales, riccati_state_scaling, synthesize

__all__ = ["synthesize", "matched_input_scales", "riccati_state_scaling", "hinf_lower_bound", "DecayRate", "Disk", "Sector",
           "regions_of"]
