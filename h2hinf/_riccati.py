r"""H2-optimal full-order controller from two Riccati equations (no slycot).

Zhou, Doyle & Glover (1996), Theorem 14.7, for the regular problem
(D12 full column rank, D21 full row rank), D11 = 0 on the H2 channel:

.. math::
    X = \mathrm{CARE}(A, B_2, C_1^T C_1, D_{12}^T D_{12}, C_1^T D_{12}),\quad
    Y = \mathrm{CARE}(A^T, C_2^T, B_1 B_1^T, D_{21} D_{21}^T, B_1 D_{21}^T),

.. math::
    F = -(D_{12}^T D_{12})^{-1}(B_2^T X + D_{12}^T C_1),\quad
    L = -(Y C_2^T + B_1 D_{21}^T)(D_{21} D_{21}^T)^{-1},

and :math:`K = (A + B_2 F + L C_2 + L D_{22} F,\; -L,\; F,\; 0)` for ``u = K y``.
The CAREs are solved by SciPy (generalised Schur), after diagonal state
scaling.

A decay rate :math:`\alpha` (``riccati_h2(..., decay=α)``) is the classical shift
(Anderson & Moore, *Optimal Control*, Sec. 3.5) restricted to the modes a controller
moves: the H2 controller :math:`K'` of the plant with :math:`A' = A + \alpha R L`
(:math:`R, L` the projection onto the controllable and observable part,
:func:`h2hinf.fixed_modes`) gives :math:`K = (A_{K'} - \alpha I, B_{K'}, C_{K'},
D_{K'})`, whose movable closed-loop poles are those of :math:`(A', K')` shifted by
:math:`-\alpha` (the closed loop is block triangular in Kalman's basis, the movable
block with the controller's states in the middle): all at :math:`\mathrm{Re} \le
-\alpha`.  The fixed modes (a disturbance model's poles) are not shifted: they need
only be stable.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf import Plant
    from .typing import Signals, System

import numpy as np
import scipy.linalg as sla

from ._exceptions import AssumptionError, SolverError
from ._fixed import fixed_modes
from ._results import OPTIMAL, SynthesisResult
from ._stability import is_hurwitz
from ._statespace import as_statespace, balance_states, scale_states

__all__ = ["riccati_h2", "h2_riccati_solutions"]


def h2_riccati_solutions(A, B1, B2, C1, C2, D12, D21, reg=0.0):
    """Control and filter Riccati solutions ``(X, Y, R1, R2)`` of the H2 problem.

    ``R1 = D12ᵀD12``, ``R2 = D21D21ᵀ``, each plus ``reg·max(tr R, 1)·I``
    (``reg > 0`` regularises singular problems, as the LMI's anchor does;
    ``0`` is the regular problem of :func:`riccati_h2`).  Raises ``LinAlgError`` or
    ``ValueError`` where a Riccati equation has no stabilising solution.

    Parameters
    ----------
    A, B1, B2, C1, C2, D12, D21 : ndarray
        The plant's matrices.
    reg : float
        Relative regularisation of ``R1`` and ``R2``.

    Returns
    -------
    X, Y, R1, R2 : ndarray
        The control and filter Riccati solutions and the (regularised) weights.
    """
    R1, R2 = D12.T @ D12, D21 @ D21.T
    if reg:
        R1 = R1 + reg * max(np.trace(R1), 1.0) * np.eye(R1.shape[0])
        R2 = R2 + reg * max(np.trace(R2), 1.0) * np.eye(R2.shape[0])
    with np.errstate(all="ignore"):
        X = sla.solve_continuous_are(A, B2, C1.T @ C1, R1, s=C1.T @ D12)
        Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, R2, s=B1 @ D21.T)
    return X, Y, R1, R2


def riccati_h2(plant: Plant | System, inputs: Signals = None, outputs: Signals = None,
               decay: float = 0.0) -> Any:
    """H2-optimal controller for ``plant`` (an :class:`h2hinf.Plant`) on a w/z sub-channel.

    The state-space formulas of Zhou, Doyle & Glover, Thm. 14.7, with the controls
    and measurements normalised (``R1 = R2 = I``) and the states balanced first.

    Parameters
    ----------
    plant : h2hinf.Plant
    inputs, outputs : array_like of int, optional
        The H2 channel ``w[inputs] → z[outputs]`` (default: all).
    decay : float
        ``α ≥ 0``: every closed-loop pole a controller moves at ``Re λ ≤ −α`` (the
        α-shifted problem on the movable modes, module docstring): the H2-optimal
        controller of the shifted plant, not of the plant; ``0``: the H2 optimum.

    Returns
    -------
    SynthesisResult
        ``K`` (``control.StateSpace``, ``u = K y``), the Riccati solutions ``X``, ``Y``
        (original state coordinates), ``cond_X``, ``cond_Y``; ``success`` True (both
        solutions stabilising, else :class:`SolverError`).  Its goal values are the
        caller's to compute (``Problem.evaluate``).

    Raises
    ------
    SolverError
        When a Riccati solution fails or is not stabilising.
    """
    P = plant
    decay = float(decay)
    if not (np.isfinite(decay) and decay >= 0):
        raise AssumptionError(f"riccati_h2: decay must be finite and >= 0; got {decay!r}")
    iw = np.arange(P.nw) if inputs is None else np.asarray(inputs)
    iz = np.arange(P.nz) if outputs is None else np.asarray(outputs)
    A, B2, C2 = P.A, P.B2, P.C2
    if decay > 0:
        fm = fixed_modes(A, B2, C2)
        if np.any(fm.poles.real >= 0):
            raise AssumptionError(f"riccati_h2: fixed modes {fm.poles[fm.poles.real >= 0]} are "
                                  "not stable: no controller stabilises the plant")
        A = A + decay * (np.eye(A.shape[0]) if fm.R is None else fm.R @ fm.L)
    B1, C1 = P.B1[:, iw], P.C1[iz]
    D12, D21 = P.D12[iz], P.D21[:, iw]
    R1, R2 = D12.T @ D12, D21 @ D21.T
    for M, what in ((R1, "D12 full column rank"), (R2, "D21 full row rank")):
        if M.size and np.linalg.matrix_rank(M) < M.shape[0]:
            raise AssumptionError(f"riccati_h2 needs {what} on the chosen channel")
    # controls and measurements normalised (R1 = R2 = I): the design is invariant under
    # u = Su·u_s, y_s = Sy·y, and SciPy's Riccati solver is not — a measurement in metres
    # with a 1e-17 m/√Hz noise (R2 = 5e-35) returns a non-stabilising Y without a word
    su = 1.0 / np.sqrt(np.diag(R1)) if R1.size else np.ones(0)
    sy = 1.0 / np.sqrt(np.diag(R2)) if R2.size else np.ones(0)
    B2, D12 = B2 * su[None, :], D12 * su[None, :]
    C2, D21 = sy[:, None] * C2, sy[:, None] * D21
    D22 = sy[:, None] * P.D22 * su[None, :]
    d = balance_states(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
    As, (B1s, B2s), (C1s, C2s) = scale_states(d, A, (B1, B2), (C1, C2))
    try:
        X, Y, R1, R2 = h2_riccati_solutions(As, B1s, B2s, C1s, C2s, D12, D21)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(f"Riccati solution failed ({exc}); check stabilisability/detectability "
                          "and the scaling of the plant") from exc
    F = -np.linalg.solve(R1, B2s.T @ X + D12.T @ C1s)
    L = -np.linalg.solve(R2, (Y @ C2s.T + B1s @ D21.T).T).T
    for M, what in ((As + B2s @ F, "control"), (As + L @ C2s, "filter")):
        if not is_hurwitz(M):
            raise SolverError(f"the {what} Riccati solution is not stabilising (SciPy's CARE "
                              "lost it); check stabilisability/detectability and the plant's "
                              "scaling")
    Ak = As + B2s @ F + L @ C2s + L @ D22 @ F - decay * np.eye(As.shape[0])
    # back to the original state coordinates of the controller (x̂ = D^-1 x̂_s) and to the
    # physical controls and measurements
    K = as_statespace(Ak, -L * sy[None, :], su[:, None] * F, np.zeros((P.nu, P.ny)))
    return SynthesisResult(
        K=K, success=True, status=OPTIMAL, message="H2 Riccati controller (both solutions "
        "stabilising" + (f"; movable poles shifted by {-decay:g}" if decay else "") + ")",
        cond_X=float(np.linalg.cond(X)), cond_Y=float(np.linalg.cond(Y)),
        X=X / d[:, None] / d[None, :], Y=d[:, None] * Y * d[None, :])
