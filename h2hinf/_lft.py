r"""The closed loop, in one place: lower LFTs, goal channels, the feedthrough rule.

Every closed loop of the library — :meth:`Problem.evaluate`, the tunable blocks
closed into the plant, the tuner's parameter map (:mod:`nonsmooth`) and the LMI
reconstruction (:mod:`lmi`) — is :func:`static_lft` of a plant and a static gain,
so they agree by construction.  A dynamic controller ``K = (A_K, B_K, C_K, D_K)``
is the static gain

.. math:: \hat K = \begin{bmatrix} A_K & B_K \\ C_K & D_K \end{bmatrix}

on the plant augmented with the controller's states (:func:`augment`; Zhou,
Doyle & Glover, Sec. 10.1 and Lemma 10.1; Skogestad & Postlethwaite, App. A.7).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf import Plant
    from .typing import ArrayLike, FloatArray

import numpy as np

from ._exceptions import DimensionError, IllPosedError
from ._statespace import as_abcd

__all__ = ["augment", "static_lft", "check_well_posed", "lft_matrices", "channel_matrices",
           "clean_feedthrough"]

#: A closed-loop feedthrough entry within this many ε of the terms that build it is rounding.
FEEDTHROUGH_RTOL = 1e3 * np.finfo(float).eps

#: ``I - D22 K`` with a condition number above this is singular: the loop is not well posed.
_ILL_POSED_COND = 1e12


def augment(A, B1, B2, C1, C2, D11, D12, D21, D22, k) -> tuple[Any, Any, Any, Any, Any, Any, Any,
                                                               Any, Any]:
    r"""The plant with ``k`` controller states absorbed (inputs ``[w; ẋ_K, u]``, outputs
    ``[z; x_K, y]``), so that the controller becomes the static gain
    :math:`\hat K = [A_K\ B_K;\ C_K\ D_K]`.  Returns the nine augmented matrices.

    Parameters
    ----------
    A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
        The plant's matrices.
    k : int
        The controller's order.

    Returns
    -------
    tuple of 9 ndarray
        The augmented plant's matrices, in the order given.
    """
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    nu, ny = B2.shape[1], C2.shape[0]
    Ab = np.block([[A, np.zeros((n, k))], [np.zeros((k, n)), np.zeros((k, k))]])
    B1b = np.vstack([B1, np.zeros((k, nw))])
    B2b = np.block([[np.zeros((n, k)), B2], [np.eye(k), np.zeros((k, nu))]])
    C1b = np.hstack([C1, np.zeros((nz, k))])
    C2b = np.block([[np.zeros((k, n)), np.eye(k)], [C2, np.zeros((ny, k))]])
    D12b = np.hstack([np.zeros((nz, k)), D12])
    D21b = np.vstack([np.zeros((k, nw)), D21])
    D22b = np.zeros((k + ny, k + nu))
    D22b[k:, k:] = D22
    return Ab, B1b, B2b, C1b, C2b, D11, D12b, D21b, D22b


def clean_feedthrough(D, D11, D12, Kt, D21):
    """``D`` with the entries that are rounding set to zero.

    ``D = D11 + D12 Kt D21`` computed in floating point is not exactly zero where
    ``Kt`` cancels ``D11`` exactly (and an inverse in ``Kt`` fills structural
    zeros); an entry within :data:`FEEDTHROUGH_RTOL` of ``|D11| + |D12||Kt||D21|``
    (the terms that build it) is zero to working precision.  An H2 channel with a
    larger entry has a real feedthrough: an infinite norm.
    """
    if not np.any(D):
        return D
    mag = np.abs(D11) + np.abs(D12) @ np.abs(Kt) @ np.abs(D21)
    return np.where(np.abs(D) <= FEEDTHROUGH_RTOL * mag, 0.0, D)


def check_well_posed(D22, K, what):
    """Raise :class:`IllPosedError` when ``I - D22 K`` is singular (condition number > 1e12)."""
    if not np.any(D22):
        return
    c = np.linalg.cond(np.eye(D22.shape[0]) - D22 @ K)
    if not c <= _ILL_POSED_COND:
        raise IllPosedError(f"the loop {what} is not well posed: I - D22·K is singular (cond "
                            f"{c:.2e}); change the feedthrough (the controller's Dk, or the block "
                            "values and bounds)")


def static_lft(A, B1, B2, C1, C2, D11, D12, D21, D22, K, what="u = K y", gain_first=False):
    r"""The lower LFT of a plant and a static gain ``u = K y``.

    With :math:`R = (I - D_{22} K)^{-1}`, :math:`L = (I - K D_{22})^{-1}` and
    :math:`\tilde K = K R`,

    .. math::
        A_{cl} = A + B_2 \tilde K C_2,\; B_{cl} = B_1 + B_2 \tilde K D_{21},\;
        C_{cl} = C_1 + D_{12} \tilde K C_2,\; D_{cl} = D_{11} + D_{12} \tilde K D_{21}

    (:math:`D_{cl}` through :func:`clean_feedthrough`).  A nilpotent loop
    (``(D22 K)² = 0``, e.g. a gain block in series with the controller) is inverted
    exactly, ``R = I + D22 K``.

    Parameters
    ----------
    A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
        The plant's matrices (inputs ``[w; u]``, outputs ``[z; y]``).
    K : ndarray, shape (nu, ny)
        The static gain.
    what : str
        How the feedback is called in the :class:`h2hinf.IllPosedError` message.
    gain_first : bool
        Apply the gain to the plant's outputs first, :math:`B_2 (L K C_2)` (the same
        matrix as :math:`K R`; fewer operations for a gain with few channels).

    Returns
    -------
    (Acl, Bcl, Ccl, Dcl), (L, R, Kt)
        ``L`` and ``R`` are ``None`` when ``D22 = 0`` (the chain rule of
        :mod:`nonsmooth` reads them).

    Raises
    ------
    IllPosedError
        When ``I - D22 K`` is exactly singular (callers that know the loop's structure
        test its conditioning first: :func:`check_well_posed`).
    """
    if np.any(D22):
        N = D22 @ K
        if not np.any(N @ N):
            R = np.eye(N.shape[0]) + N
            L = np.eye(K.shape[0]) + K @ D22
        else:
            try:
                R = np.linalg.inv(np.eye(N.shape[0]) - N)
                L = np.linalg.inv(np.eye(K.shape[0]) - K @ D22)
            except np.linalg.LinAlgError:
                raise IllPosedError(f"the loop {what} is not well posed: I - D22·K is singular; "
                                    "change the feedthrough (the controller's Dk, or the block "
                                    "values)") from None
        Kt = K @ R
    else:
        L = R = None
        Kt = K
    if gain_first:
        # K̃ applied to the plant's outputs first: B2 (K̃ C2), for a gain with few channels
        # (the tunable blocks) on a plant with many inputs
        LK = L @ K if L is not None else K
        KC, KD = LK @ C2, LK @ D21
        Acl, Bcl = A + B2 @ KC, B1 + B2 @ KD
        Ccl, Dcl = C1 + D12 @ KC, D11 + D12 @ KD
    else:
        Acl = A + B2 @ Kt @ C2
        Bcl = B1 + B2 @ Kt @ D21
        Ccl = C1 + D12 @ Kt @ C2
        Dcl = D11 + D12 @ Kt @ D21
    Dcl = clean_feedthrough(Dcl, D11, D12, Kt, D21)
    return (Acl, Bcl, Ccl, Dcl), (L, R, Kt)


def lft_matrices(plant: Plant, Ak: ArrayLike, Bk: ArrayLike, Ck: ArrayLike,
                 Dk: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    r"""Closed-loop matrices of ``F_l(P, K)`` for ``u = K y``: states ``[x; x_K]``.

    :func:`static_lft` of the plant augmented with the controller's states
    (:func:`augment`) and :math:`\hat K = [A_K\ B_K;\ C_K\ D_K]`.

    Parameters
    ----------
    plant : h2hinf.Plant
        The generalized plant.
    Ak, Bk, Ck, Dk : array_like
        The controller's matrices (``u = K y``).

    Returns
    -------
    A, B, C, D : ndarray
        The closed loop from ``w`` to ``z``, states ``[x; x_K]``.

    Raises
    ------
    IllPosedError
        When ``I - D22 Dk`` is singular.
    """
    P = plant
    nu, ny = P.nu, P.ny
    Ak, Bk, Ck, Dk = as_abcd((Ak, Bk, Ck, Dk), "K")
    if Dk.shape != (nu, ny):
        raise DimensionError(f"K must be {nu}×{ny} (ncon × nmeas); got {Dk.shape[0]}×{Dk.shape[1]}")
    check_well_posed(P.D22, Dk, "u = K y")
    k = Ak.shape[0]
    Kh = np.block([[Ak, Bk], [Ck, Dk]])
    aug = augment(P.A, P.B1, P.B2, P.C1, P.C2, P.D11, P.D12, P.D21, P.D22, k)
    cl, _ = static_lft(*aug, Kh, what="u = K y")
    return cl


def channel_matrices(cl, channel):
    """``(A, B, C, D)`` of one goal's weighted channel ``W_o T[iz, iw] W_i`` of a closed loop.

    ``channel = (iw, iz, wi, wo)`` as :meth:`Goal.resolve` gives it.

    Parameters
    ----------
    cl : tuple of ndarray
        The closed loop ``(A, B, C, D)`` from ``w`` to ``z``.
    channel : tuple
        ``(iw, iz, wi, wo)``: input and output indices and their weights.

    Returns
    -------
    A, B, C, D : ndarray
        The weighted channel.
    """
    Acl, Bcl, Ccl, Dcl = cl
    iw, iz, wi, wo = channel
    return (Acl, Bcl[:, iw] * wi[None, :], wo[:, None] * Ccl[iz, :],
            wo[:, None] * Dcl[np.ix_(iz, iw)] * wi[None, :])
