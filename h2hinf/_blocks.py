r"""Tunable plant blocks: static diagonal gains such as the actuator gains Ka.

A block is a diagonal gain :math:`\Delta = \mathrm{diag}(\theta_1, \dots, \theta_m)`,
repeated ``copies`` times when the same physical gain appears at several
places of the interconnection (e.g. Ka inside the loop and in an open-loop
noise channel): the block then occupies
:math:`I_{\text{copies}} \otimes \mathrm{diag}(\theta)`.  Box bounds
``lower ≤ θ ≤ upper`` hold elementwise; the tuner works in
:math:`\log_{10}\theta` when ``log=True`` (the default, for gains spanning
decades).

In a :class:`~h2hinf.Problem` with blocks, the plant's inputs are ordered
``[w, v, u]`` and its outputs ``[z, r, y]``: ``v = Δ r`` closes each block,
in the order the blocks are listed, each block's copies consecutively.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike

import numpy as np

from ._exceptions import ArgumentError, DimensionError, GoalError
from ._validate import check_int

__all__ = ["TunableGain"]


class TunableGain:
    """A tunable diagonal static gain with box bounds.

    Parameters
    ----------
    name : str
    size : int
        Number of independent gains (the diagonal's length).
    initial : float or array_like
        Start value(s), > 0 when ``log``.
    lower, upper : float or array_like
        Box bounds (default: 0.01× and 100× ``initial`` when ``log``, else ±inf).
    copies : int
        How many times the block appears in the interconnection.
    log : bool
        Tune ``log10(θ)`` (requires positive values and bounds).
    """

    def __init__(self, name: str, size: int, initial: ArrayLike, lower: ArrayLike | None = None,
                 upper: ArrayLike | None = None, copies: int = 1, log: bool = True) -> None:
        if not isinstance(name, str) or not name:
            raise ArgumentError(f"block name must be a non-empty string; got {name!r}")
        self.name = name
        self.size = check_int(size, f"block {name!r}: size", low=1)
        self.copies = check_int(copies, f"block {name!r}: copies", low=1)
        if not isinstance(log, (bool, np.bool_)):
            raise ArgumentError(f"block {name!r}: log must be True or False; got {log!r}")
        self.log = bool(log)
        self.initial = self._vec(initial, "initial")
        dlo, dhi = (self.initial / 100, self.initial * 100) if log else (-np.inf, np.inf)
        self.lower = self._vec(dlo if lower is None else lower, "lower")
        self.upper = self._vec(dhi if upper is None else upper, "upper")
        if np.any(self.lower > self.upper):
            raise GoalError(f"block {name!r}: lower bound above upper bound")
        if log and (np.any(self.lower <= 0) or np.any(self.initial <= 0)):
            raise GoalError(f"block {name!r}: log parameterisation needs positive values and "
                            "bounds; use log=False for gains that may change sign")
        out = (self.initial < self.lower) | (self.initial > self.upper)
        if np.any(out):
            raise GoalError(f"block {name!r}: initial value(s) {self.initial[out]} outside the "
                            f"bounds [{self.lower[out]}, {self.upper[out]}]")

    def _vec(self, v, what):
        if np.iscomplexobj(np.asarray(v)):
            raise ArgumentError(f"block {self.name!r}: {what} must be real; got {v!r}")
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ArgumentError(f"block {self.name!r}: {what} must be numeric; got {v!r}") from exc
        v = np.broadcast_to(arr, (self.size,)).copy() if arr.ndim == 0 else arr.ravel()
        if v.shape != (self.size,):
            raise DimensionError(f"block {self.name!r}: {what} has {v.size} entries, expected {self.size}")
        if np.any(np.isnan(v)):
            raise GoalError(f"block {self.name!r}: {what} contains NaN")
        if what == "initial" and not np.all(np.isfinite(v)):
            raise GoalError(f"block {self.name!r}: initial value must be finite")
        return v

    @property
    def nchannels(self):
        """Inputs (= outputs) the block occupies in the interconnection."""
        return self.size * self.copies

    def matrix(self, theta):
        """The block's gain matrix ``I_copies ⊗ diag(θ)``."""
        return np.kron(np.eye(self.copies), np.diag(np.asarray(theta, float)))

    def clip(self, theta):
        return np.clip(theta, self.lower, self.upper)

    def __repr__(self):
        return f"TunableGain({self.name!r}, size={self.size}, copies={self.copies})"
