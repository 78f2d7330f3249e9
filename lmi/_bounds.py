r"""A lower bound of the full-order H∞ optimum that needs no regularity.

The full-order output-feedback H∞ problem with level γ is solvable iff there
are :math:`R, S \succ 0` with (Gahinet & Apkarian, Int. J. Robust Nonlinear
Control 4, 1994, Thm. 4.3; Iwasaki & Skelton, Automatica 30, 1994)

.. math::
    \begin{bmatrix} N_{12} & 0 \\ 0 & I \end{bmatrix}^T
    \begin{bmatrix} A R + R A^T & R C_1^T & B_1 \\ C_1 R & -\gamma I & D_{11} \\
                    B_1^T & D_{11}^T & -\gamma I \end{bmatrix}
    \begin{bmatrix} N_{12} & 0 \\ 0 & I \end{bmatrix} \prec 0, \qquad
    \begin{bmatrix} N_{21} & 0 \\ 0 & I \end{bmatrix}^T
    \begin{bmatrix} A^T S + S A & S B_1 & C_1^T \\ B_1^T S & -\gamma I & D_{11}^T \\
                    C_1 & D_{11} & -\gamma I \end{bmatrix}
    \begin{bmatrix} N_{21} & 0 \\ 0 & I \end{bmatrix} \prec 0,

    \begin{bmatrix} R & I \\ I & S \end{bmatrix} \succeq 0,

with :math:`N_{12}` a basis of :math:`\ker [B_2^T\ D_{12}^T]` and
:math:`N_{21}` of :math:`\ker [C_2\ D_{21}]`.  Dropping the coupling leaves
two independent conditions — the full-information and the full-control
problems, each a relaxation of output feedback — so the larger of their
optimal levels, :math:`\gamma_{FI}` and :math:`\gamma_{FC}`, is a lower bound
of the full-order optimum, and so of every fixed-order value.  Neither needs
:math:`D_{12}` or :math:`D_{21}` of full rank, so it applies where the
output-feedback LMI's margins keep its certificate far above the infimum
(COMPleib AC18, CSE1, CM1_IS: :math:`D_{21}` rank deficient).

Each bound is one small SDP (order :math:`n + n_w + n_z`, one Lyapunov
matrix), solved without margins: its value is the infimum to the solver's
accuracy (Clarabel's default relative gap 1e-8), which is how the comparison
uses it (with a relative tolerance far above that).
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from h2hinf import (INFEASIBLE, OPTIMAL, OPTIMAL_INACCURATE, ArgumentError, Plant, Problem,
                    balance_states, scale_states)

from ._solve import solve

def _kernel(M, rtol=1e-10):
    """Orthonormal basis of ker M (columns); M with zero rows gives the identity."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    _, s, Vh = np.linalg.svd(M)
    r = int(np.sum(s > rtol * max(s[0] if s.size else 0.0, 1e-300)))
    return Vh[r:].T


def _bounded_real(A, B1, C1, D11, N, g):
    """The N-projected bounded-real LMI at level ``g`` (a float or a CVXPY variable)."""
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    L = cp.Variable((n, n), symmetric=True)
    M = cp.bmat([[A @ L + L @ A.T, L @ C1.T, B1],
                 [C1 @ L, -g * np.eye(nz), D11],
                 [B1.T, D11.T, -g * np.eye(nw)]])
    T = sla.block_diag(N, np.eye(nw))
    lmi = T.T @ M @ T
    return [(lmi + lmi.T) / 2 << 0, L >> 0]


#: Levels below an inaccurate optimum, as fractions of it, at which infeasibility is tried
_LADDER = (0.999, 0.997, 0.99, 0.97, 0.9, 0.8, 0.7, 0.5)


def _side(A, B1, C1, D11, N, solver):
    """inf γ: N-projected bounded-real LMI in one Lyapunov matrix L ⪰ 0 (A L + L Aᵀ form).

    Returns ``(level, status)``.  ``OPTIMAL`` means the level is the infimum to
    the solver's accuracy.  Where the minimisation ends inaccurate (the infimum
    sits where L turns singular, so the LMI has no interior there: Scherer's
    example 7, γ_FC), its value is no bound; the LMI at fixed levels
    ``value·f`` (f from 0.999 down to 0.5) is then tried instead, and the
    highest level the solver certifies infeasible is returned as ``OPTIMAL``
    (a proven bound, below the infimum).
    """
    if N.shape[1] == 0:
        return 0.0, OPTIMAL            # nothing to constrain: the relaxation allows γ → 0
    g = cp.Variable()
    prob = cp.Problem(cp.Minimize(g), _bounded_real(A, B1, C1, D11, N, g))
    status = solve(prob, solver)[0]
    if status not in (OPTIMAL, OPTIMAL_INACCURATE) or g.value is None:
        return np.nan, status
    value = float(g.value)
    if status == OPTIMAL or value <= 0:
        return value, status
    for f in _LADDER:
        level = f * value
        if solve(cp.Problem(cp.Minimize(0), _bounded_real(A, B1, C1, D11, N, level)),
                 solver)[0] == INFEASIBLE:
            return level, OPTIMAL
    return value, status


def hinf_lower_bound(plant: Plant | Problem, solver: str = "CLARABEL") -> Any:
    """``max(γ_FI, γ_FC)``: a lower bound of the full-order H∞ optimum of w → z.

    Parameters
    ----------
    plant : h2hinf.Plant (or a Problem's ``.plant``)
    solver : str
        CVXPY solver.

    Returns
    -------
    dict with ``bound`` (``nan`` when a side failed), ``fi``, ``fc`` (the two
    levels), ``status`` (the two solver statuses, h2hinf's constants) and ``reliable``
    (both ``OPTIMAL``, or certified by an infeasible LMI just below an inaccurate
    optimum: an ``optimal_inaccurate`` primal value can lie far above the
    infimum — COMPleib ROC4, D12 = D21 = 0: γ_FC 20.48 against a full-order
    controller achieving 17.92 — and is then no lower bound at all).
    """
    if isinstance(plant, Problem):
        plant = plant.plant
    if not isinstance(plant, Plant):
        raise ArgumentError(f"hinf_lower_bound takes an h2hinf.Plant or Problem; got "
                            f"{type(plant).__name__}")
    P = plant
    d = balance_states(P.A, P.B, P.C)               # exact (powers of two) state scaling
    A, (B1, B2), (C1, C2) = scale_states(d, P.A, (P.B1, P.B2), (P.C1, P.C2))
    D11, D12, D21 = P.D11, P.D12, P.D21
    # full information: kernel of [B2ᵀ D12ᵀ] in the (x, z) space, L = R
    N12 = _kernel(np.hstack([B2.T, D12.T]))
    fi, s1 = _side(A, B1, C1, D11, N12, solver)
    # full control: the dual system (Aᵀ, C1ᵀ, B1ᵀ, D11ᵀ), kernel of [C2 D21] in (x, w), L = S
    N21 = _kernel(np.hstack([C2, D21]))
    fc, s2 = _side(A.T, C1.T, B1.T, D11.T, N21, solver)
    bound = max(fi, fc) if np.isfinite(fi) and np.isfinite(fc) else np.nan
    return {"bound": bound, "fi": fi, "fc": fc, "status": (s1, s2),
            "reliable": bool(np.isfinite(bound) and s1 == s2 == OPTIMAL)}
