"""Models: benchmark plants (COMPleib, published examples) and the ET-LF suspension."""

from ._compleib import compleib_names, load_compleib
from ._examples import scherer_ex7

__all__ = ["load_compleib", "compleib_names", "scherer_ex7"]
