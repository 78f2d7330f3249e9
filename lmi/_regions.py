r"""LMI pole regions (Chilali & Gahinet, IEEE TAC 41(3), 1996).

In the Scherer–Gahinet–Chilali change of variables the closed-loop
conditions become linear in :math:`\mathbf{A}(v)` and :math:`\mathbf{X}(v)`:

* :class:`DecayRate` ``alpha``: Re λ < -α,
  :math:`\mathbf{A} + \mathbf{A}^T + 2\alpha\mathbf{X} \prec 0`;
* :class:`Disk` centred at ``-q`` with radius ``r``:
  :math:`\begin{bmatrix} -r\mathbf{X} & q\mathbf{X} + \mathbf{A} \\
  q\mathbf{X} + \mathbf{A}^T & -r\mathbf{X}\end{bmatrix} \prec 0`;
* :class:`Sector` of half-angle ``theta`` about the negative real axis:
  :math:`\begin{bmatrix} \sin\theta(\mathbf{A} + \mathbf{A}^T) & \cos\theta(\mathbf{A} - \mathbf{A}^T) \\
  \cos\theta(\mathbf{A}^T - \mathbf{A}) & \sin\theta(\mathbf{A} + \mathbf{A}^T)\end{bmatrix} \prec 0`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf import Poles

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from h2hinf import GoalError
from h2hinf.kernels import check_float

__all__ = ["DecayRate", "Disk", "Sector", "regions_of"]


@dataclass(frozen=True)
class DecayRate:
    r"""All closed-loop poles with Re λ < -alpha.

    Parameters
    ----------
    alpha : float
        The decay rate [rad/s] (``alpha > 0``; :math:`\mathrm{Re}\,\lambda < -\alpha`).
    """

    alpha: float

    def __post_init__(self):
        object.__setattr__(self, "alpha", check_float(self.alpha, "DecayRate alpha", low=0.0))

    def lmi(self, AA, XX):
        return AA + AA.T + 2.0 * self.alpha * XX

    def contains(self, poles):
        return bool(np.all(poles.real < -self.alpha))


@dataclass(frozen=True)
class Disk:
    """All closed-loop poles in the disk ``|λ + center| < radius``.

    Parameters
    ----------
    center : float
        ``-center`` is the disk's centre on the real axis.
    radius : float
        The radius (``> 0``).
    """

    center: float
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", check_float(self.center, "Disk center"))
        object.__setattr__(self, "radius", check_float(self.radius, "Disk radius", low=0.0,
                                                       low_open=True))


    def lmi(self, AA, XX):
        q, r = self.center, self.radius
        return cp.bmat([[-r * XX, q * XX + AA], [q * XX + AA.T, -r * XX]])

    def contains(self, poles):
        return bool(np.all(np.abs(poles + self.center) < self.radius))


@dataclass(frozen=True)
class Sector:
    """All closed-loop poles in the sector ``|arg(-λ)| < theta`` (damping ≥ cos theta).

    Parameters
    ----------
    theta : float
        The half-angle [rad] about the negative real axis, in ``(0, π/2]``.
    """

    theta: float

    def __post_init__(self):
        object.__setattr__(self, "theta", check_float(self.theta, "Sector theta"))
        if not 0 < self.theta < np.pi / 2:
            raise GoalError(f"Sector half-angle must be in (0, π/2); got {self.theta}")

    def lmi(self, AA, XX):
        s, c = np.sin(self.theta), np.cos(self.theta)
        return cp.bmat([[s * (AA + AA.T), c * (AA - AA.T)], [c * (AA.T - AA), s * (AA + AA.T)]])

    def contains(self, poles):
        return bool(np.all(np.abs(np.angle(-poles)) < self.theta))


def regions_of(poles: Poles | None) -> tuple[Any, ...]:
    """The LMI regions of an :class:`h2hinf.Poles` (empty for ``None``).

    ``min_decay`` → :class:`DecayRate`, ``min_damping`` → :class:`Sector` of half-angle
    ``arccos ζ_min``, ``max_frequency`` → :class:`Disk` of that radius at the origin.

    Parameters
    ----------
    poles : h2hinf.Poles or None
        The pole constraint.

    Returns
    -------
    tuple
        Its :class:`DecayRate`, :class:`Sector` and :class:`Disk` regions (those it sets).
    """
    if poles is None:
        return ()
    out: list[Any] = []
    if poles.min_decay > 0:
        out.append(DecayRate(poles.min_decay))
    if poles.min_damping > 0:
        out.append(Sector(float(np.arccos(poles.min_damping))))
    if np.isfinite(poles.max_frequency):
        out.append(Disk(0.0, poles.max_frequency))
    return tuple(out)
