"""Type aliases of the public API's annotations (PEP 484; checked by mypy in CI).

python-control is not typed: ``System`` is its ``StateSpace`` or ``TransferFunction``
(``Any`` to a type checker), the systems every public function takes and returns.
"""

from __future__ import annotations

from typing import Sequence, Union

import control as ct
import numpy as np
import numpy.typing as npt

__all__ = ["System", "ArrayLike", "FloatArray", "ComplexArray", "Signals"]

#: a linear time-invariant system as python-control holds it
System = Union[ct.StateSpace, ct.TransferFunction]
#: anything :func:`numpy.asarray` takes
ArrayLike = npt.ArrayLike
#: a float64 array
FloatArray = npt.NDArray[np.float64]
#: a complex128 array
ComplexArray = npt.NDArray[np.complex128]
#: a goal's inputs or outputs: indices or signal names, one or several (``None``: all)
Signals = Union[int, str, Sequence[Union[int, str]], None]
