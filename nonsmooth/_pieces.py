"""A goal's smooth pieces at the current point, and the subdifferential directions of σ_max."""

from dataclasses import dataclass

import numpy as np

__all__ = ["Piece"]


@dataclass
class Piece:
    """One smooth branch of a goal at the current point: value and gradient in x."""

    value: float
    grad: np.ndarray
    goal: int
    omega: float = np.nan


def _directions(sig, gap):
    """Unit vectors y selecting elements Re(y* U* dG V y) of the subdifferential.

    One per singular value; where two of them (nearly) coalesce, also the
    combinations (e_a ± e_b)/√2 and (e_a ± i e_b)/√2 — the vertices of an
    octahedron inscribed in the set of trace-one PSD 2×2 multipliers, a
    polyhedral inner approximation of the Clarke subdifferential of σ_max at
    a repeated singular value.  Returns ``[(y, value), ...]``.
    """
    r = sig.size
    out = [(np.eye(r, dtype=complex)[:, a], sig[a]) for a in range(r)]
    for a in range(r):
        for b in range(a + 1, r):
            if sig[a] - sig[b] <= gap * sig[0]:
                for ph in (1, -1, 1j, -1j):
                    y = np.zeros(r, complex)
                    y[a], y[b] = 1 / np.sqrt(2), ph / np.sqrt(2)
                    out.append((y, 0.5 * (sig[a] + sig[b])))
    return out
