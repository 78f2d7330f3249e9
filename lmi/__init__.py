"""Convex baseline: Scherer–Gahinet–Chilali multi-objective LMI synthesis.

>>> import lmi
>>> r = lmi.synthesize(problem)          # doctest: +SKIP
"""

from ._regions import DecayRate, Disk, Sector
from ._synthesis import synthesize

__all__ = ["synthesize", "DecayRate", "Disk", "Sector"]
