"""Convex baseline: Scherer–Gahinet–Chilali multi-objective LMI synthesis.

>>> import lmi
>>> r = lmi.synthesize(problem)          # doctest: +SKIP
"""

from ._regions import DecayRate, Disk, Sector
from ._synthesis import riccati_state_scaling, synthesize

__all__ = ["synthesize", "riccati_state_scaling", "DecayRate", "Disk", "Sector"]
