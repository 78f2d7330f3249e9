"""Convex baseline: Scherer–Gahinet–Chilali multi-objective LMI synthesis.

>>> import lmi
>>> from h2hinf.models import third_order_mixed
>>> problem, P = third_order_mixed()
>>> lmi.synthesize(problem).success
True
"""

from ._bounds import hinf_lower_bound
from ._regions import DecayRate, Disk, Sector, regions_of
from ._synthesis import matched_input_scales, riccati_state_scaling, synthesize

__all__ = ["synthesize", "matched_input_scales", "riccati_state_scaling", "hinf_lower_bound", "DecayRate", "Disk", "Sector",
           "regions_of"]
