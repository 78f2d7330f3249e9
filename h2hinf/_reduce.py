r"""Balanced truncation of possibly unstable systems (the pipeline's ``reduce`` stage).

The unstable part is kept exactly and only the stable part is truncated
(stable/antistable decomposition by an ordered real Schur form and a
Sylvester solve, then square-root balanced truncation of the stable part —
Moore 1981; Tombs & Postlethwaite 1987).  No slycot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf import Problem
    from .typing import ArrayLike, FloatArray, System

import numpy as np
import scipy.linalg as sla

from ._exceptions import DimensionError, SolverError, UnsupportedSystemError
from ._lyapunov import lyap
from ._lft import lft_matrices
from ._stability import is_hurwitz
from ._statespace import as_abcd, as_statespace, balance_states, scale_states
from ._validate import check_choice, check_int

__all__ = ["balred", "reduce_controller", "stable_unstable_split", "hankel_singular_values"]

#: Hankel singular values below this fraction of the largest are rounding, not states
_HSV_RTOL = 1e-12


def stable_unstable_split(A: ArrayLike, B: ArrayLike | None = None,
                          C: ArrayLike | None = None) -> tuple[Any, ...]:
    """``A = T diag(As, Au) T^{-1}``; returns ``(As, Bs, Cs), (Au, Bu, Cu)``.

    ``As`` holds the eigenvalues with negative real part (as LAPACK orders them), ``Au`` the rest.

    Parameters
    ----------
    A : (n, n) array_like
        The state matrix.
    B, C : array_like, optional
        Input and output matrices, transformed alike (``None``: not given).

    Returns
    -------
    (As, Bs, Cs), (Au, Bu, Cu) : tuple of tuple
        The stable and the unstable part (``Bs``... ``None`` where ``B``/``C`` were not given).
    """
    if B is None:
        B = np.zeros((np.shape(A)[0], 0))
    if C is None:
        C = np.zeros((0, np.shape(A)[0]))
    A, B, C, _ = as_abcd((A, B, C, np.zeros((np.shape(C)[0], np.shape(B)[1]))), "system")
    n = A.shape[0]
    T, Z, ns = sla.schur(A, output="real", sort="lhp")
    A11, A12, A22 = T[:ns, :ns], T[:ns, ns:], T[ns:, ns:]
    X = sla.solve_sylvester(A11, -A22, -A12) if 0 < ns < n else np.zeros((ns, n - ns))
    # [I X; 0 I]^{-1} T [I X; 0 I] = blkdiag(A11, A22)
    Bt = Z.T @ B
    Ct = C @ Z
    Bs = Bt[:ns] - X @ Bt[ns:]
    Bu = Bt[ns:]
    Cs = Ct[:, :ns]
    Cu = Ct[:, :ns] @ X + Ct[:, ns:]
    return (A11, Bs, Cs), (A22, Bu, Cu)


def _psd_sqrt(M):
    S = (M + M.T) / 2
    if not np.all(np.isfinite(S)):
        raise SolverError("balanced truncation: a Gramian is not finite (the controller or its "
                          "loop is too close to instability to be reduced)")
    try:
        w, V = np.linalg.eigh(S)
    except np.linalg.LinAlgError:
        # LAPACK's divide and conquer (syevd) did not converge: the relatively robust
        # representation (syevr) instead
        try:
            w, V = sla.eigh(S, driver="evr")
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise SolverError(f"balanced truncation: the eigendecomposition of a Gramian did "
                              f"not converge ({exc})") from exc
    w = np.clip(w, 0.0, None)
    return V * np.sqrt(w)[None, :]


def _scaled_gramians(A, B, C, rounds=3):
    """``(A', B', C', P, Q)``: the system under a diagonal state scaling (powers of two, exact)
    that makes ``diag P ≈ diag Q``, with its controllability and observability Gramians.

    The square-root method loses the Hankel singular values below ``eps·‖P‖·‖Q‖`` relative
    to the Gramians' scale in the given coordinates, not to ``σ₁²``: where ``diag P`` spans
    tens of decades, the small σ are noise and a truncation (even one keeping every state)
    may not close a stable loop.  Scaled so that ``P_ii = Q_ii``
    (``d_i = (P_ii/Q_ii)^{1/4}``, after :func:`balance_states`), the σ are reproducible
    down to ``eps·σ₁²``-level and the truncations keep the loop stable.
    """
    A, B, C = scale_states(balance_states(A, B, C), A, B, C)
    P, Q = lyap(A, B)[0], lyap(A.T, C.T)[0]
    for _ in range(rounds):
        p, q = np.abs(np.diag(P)), np.abs(np.diag(Q))
        ok = (p > 0) & (q > 0) & np.isfinite(p) & np.isfinite(q)
        e = np.zeros(A.shape[0])
        e[ok] = np.round(0.25 * np.log2(p[ok] / q[ok]))
        if not np.any(e):
            break
        A, B, C = scale_states(2.0 ** e, A, B, C)
        P, Q = lyap(A, B)[0], lyap(A.T, C.T)[0]
    return A, B, C, P, Q


def _sqrt_balancing(P, Q) -> tuple[Any, Any, Any, Any, Any]:
    """Square-root balancing of a controllability-type ``P`` and observability-type ``Q``:
    ``(Lp, Lq, U, σ, Vᵀ)`` with ``Lq^T Lp = U diag(σ) Vᵀ`` (Tombs & Postlethwaite 1987)."""
    Lp, Lq = _psd_sqrt(P), _psd_sqrt(Q)
    try:
        U, s, Vt = np.linalg.svd(Lq.T @ Lp)
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"balanced truncation: the SVD of the Gramians' factors did not "
                          f"converge ({exc})") from exc
    return Lp, Lq, U, s, Vt


def _projection(Lp, Lq, U, s, Vt, k):
    """``(Wᵀ, V)`` keeping the ``k`` leading balanced states (``Wᵀ V = I``)."""
    sk = s[:k] ** -0.5
    return (sk[:, None] * U[:, :k].T) @ Lq.T, Lp @ Vt[:k].T * sk[None, :]


def _numerical_order(s):
    """States whose Hankel singular value is above rounding (:data:`_HSV_RTOL`)."""
    return int(np.sum(s > _HSV_RTOL * s[0])) if s.size and s[0] > 0 else 0


def hankel_singular_values(sys: System) -> tuple[FloatArray, int]:
    """Hankel singular values of the stable part, and the number of unstable poles.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        The system.

    Returns
    -------
    s : ndarray
        The Hankel singular values of the stable part, descending.
    n_unstable : int
        The number of poles with non-negative real part (not reduced).

    Examples
    --------
    >>> import control as ct
    >>> from h2hinf import hankel_singular_values
    >>> s, nu = hankel_singular_values(ct.tf([1], [1, 1]))
    >>> round(float(s[0]), 12), nu
    (0.5, 0)
    """
    A, B, C, D = as_abcd(sys, "sys")
    (As, Bs, Cs), (Au, _, _) = stable_unstable_split(A, B, C)
    if As.shape[0] == 0:
        return np.zeros(0), Au.shape[0]
    P, Q = _scaled_gramians(As, Bs, Cs)[3:]
    s = np.linalg.svd(_psd_sqrt(Q).T @ _psd_sqrt(P), compute_uv=False)
    return s, Au.shape[0]


def balred(sys: System, order: int, method: str = "truncate") -> System:
    """Reduce ``sys`` to ``order`` states, keeping its unstable part exactly.

    Parameters
    ----------
    sys : control.StateSpace or (A, B, C, D)
    order : int
        States of the result at most (≥ the number of unstable poles).  A
        system already of lower order is returned unchanged; states whose
        Hankel singular value is below 1e-12 of the largest are never kept
        (they are rounding), so asking more than the numerically minimal order
        returns that minimal order.  The stable part of the result is stable.
    method : {"truncate", "matchdc"}
        Plain truncation, or singular-perturbation residualisation of the
        discarded stable states (keeps the DC gain).

    Returns
    -------
    control.StateSpace
    """
    A, B, C, D = as_abcd(sys, "sys")
    n = A.shape[0]
    order = check_int(order, "order", low=0, exc=DimensionError)
    check_choice(method, "method", {"truncate", "matchdc"})
    if order >= n:
        return as_statespace(A, B, C, D)
    (As, Bs, Cs), (Au, Bu, Cu) = stable_unstable_split(A, B, C)
    nu = Au.shape[0]
    if nu > order:
        raise UnsupportedSystemError(
            f"the system has {nu} unstable poles; it cannot be reduced to {order} states "
            "without losing them (choose order >= the number of unstable poles)")
    ks = order - nu
    As, Bs, Cs, P, Q = _scaled_gramians(As, Bs, Cs)
    factors = _sqrt_balancing(P, Q)
    Lp, Lq, U, s, Vt = factors
    # Hankel singular values at rounding level are not states of the system: their balancing
    # directions are noise, and keeping them gave unstable models of stable systems whenever
    # the order asked exceeded the minimal one, so the order is capped at the numerical one
    ks = min(ks, _numerical_order(s))
    Tl, Tr = _projection(*factors, ks)             # W^T, V with W^T V = I
    Ar, Br, Cr, Dr = Tl @ As @ Tr, Tl @ Bs, Cs @ Tr, D.copy()
    if method == "matchdc" and ks < As.shape[0]:
        # residualise the discarded balanced states
        U2 = U[:, ks:] * s[ks:] ** -0.5 if np.all(s[ks:] > 0) else None
        if U2 is not None:
            Tl2 = U2.T @ Lq.T
            Tr2 = Lp @ Vt[ks:].T * s[ks:][None, :] ** -0.5
            A11, A12 = Ar, Tl @ As @ Tr2
            A21, A22 = Tl2 @ As @ Tr, Tl2 @ As @ Tr2
            B2, C2 = Tl2 @ Bs, Cs @ Tr2
            try:
                X = np.linalg.solve(A22, np.hstack([A21, B2]))
            except np.linalg.LinAlgError:
                raise UnsupportedSystemError(
                    "matchdc: the discarded states have a pole at s = 0; use method='truncate'")
            Ar = A11 - A12 @ X[:, :ks]
            Br = Br - A12 @ X[:, ks:]
            Cr = Cr - C2 @ X[:, :ks]
            Dr = Dr - C2 @ X[:, ks:]
    # balanced truncation keeps a stable part stable in exact arithmetic when σ_k > σ_{k+1};
    # where rounding breaks it, drop the weakest kept state until it holds
    while ks > 0 and not is_hurwitz(Ar):
        ks -= 1
        Tl, Tr = _projection(*factors, ks)
        Ar, Br, Cr, Dr = Tl @ As @ Tr, Tl @ Bs, Cs @ Tr, D.copy()
    A_out = sla.block_diag(Ar, Au)
    B_out = np.vstack([Br, Bu])
    C_out = np.hstack([Cr, Cu])
    return as_statespace(A_out, B_out, C_out, Dr)


def reduce_controller(problem: Problem, K: System, order: int,
                      block_values: Sequence[ArrayLike] | None = None) -> System:
    r"""Reduce a stabilising controller with the closed loop's stability weight.

    Frequency-weighted balanced truncation (Enns 1984) of the stable part of
    ``K`` with the input weight of the additive controller perturbation,

    .. math::

        W(s) = (I - G K)^{-1} G, \qquad G = P_{22} \ (u \to y),\ u = K y,

    so that the truncation is balanced for the loop that ``K_r - K`` closes:
    by the small-gain theorem the reduced loop is stable whenever
    :math:`\|(K_r - K)\,W\|_\infty < 1` (Anderson & Liu, *IEEE TAC* 34(8),
    1989) — plain balanced truncation (:func:`balred`) balances ``K`` alone and
    ignores where the loop is sensitive.  The controllability Gramian is that
    of ``K`` driven through ``W`` (its ``K`` block), the observability Gramian
    that of ``K``; the unstable part of ``K`` is kept.  The result's loop is
    not guaranteed stable: check it (``problem.evaluate``).

    Parameters
    ----------
    problem : h2hinf.Problem
        The plant (its tunable blocks closed at ``block_values``, default their
        ``initial`` values).
    K : control.StateSpace
        A controller that stabilises the loop.
    order : int
        States of the result at most; weighted Hankel singular values below
        1e-14 of the largest are never kept.
    block_values : list of array_like, optional

    Returns
    -------
    control.StateSpace

    Raises
    ------
    UnsupportedSystemError
        ``K`` does not stabilise the loop (the weight is unstable), or has more
        unstable poles than ``order``.

    Notes
    -----
    The loop's weight keeps the states that the closed loop needs, not those of the
    controller alone: the lowest order meeting a problem's goals is typically lower than
    by :func:`balred` (compared in the ``conservatism`` study).
    """
    from ._plant import Plant
    from ._problem import controller_matrices
    order = check_int(order, "order", low=0, exc=DimensionError)
    pl = problem.plant if not problem.blocks else problem.with_blocks(
        block_values if block_values is not None else [b.initial for b in problem.blocks]).plant
    Ak, Bk, Ck, Dk = controller_matrices(K, pl.nu, pl.ny)
    if order >= Ak.shape[0]:
        return as_statespace(Ak, Bk, Ck, Dk)
    (As, Bs, Cs), (Au, Bu, Cu) = stable_unstable_split(Ak, Bk, Ck)
    nu = Au.shape[0]
    if nu > order:
        raise UnsupportedSystemError(
            f"the controller has {nu} unstable poles; it cannot be reduced to {order} states")
    # W = (I - G K)^{-1} G: the closed loop from a disturbance at u to y (lft_matrices: u = K y)
    A, B2, C2, D22 = pl.A, pl.B2, pl.C2, pl.D22
    loop = Plant((A, np.hstack([B2, B2]), np.vstack([C2, C2]), np.block([[D22, D22], [D22, D22]])),
                 pl.ny, pl.nu)

    def closed(As_, Bs_, Cs_):
        return lft_matrices(loop, sla.block_diag(As_, Au), np.vstack([Bs_, Bu]),
                            np.hstack([Cs_, Cu]), Dk)

    # the stable part in balanced coordinates first: its Gramians may span many decades in the
    # given realisation, and the weighted Gramians are then rounding.  Every state above
    # rounding is kept — and more, while the loop closed with the pre-balanced controller is
    # unstable: in a high-gain loop, states whose Hankel singular values are near rounding
    # relative to the largest can still carry the loop's stability
    Acl = None
    if As.shape[0]:
        As, Bs, Cs, P, Q = _scaled_gramians(As, Bs, Cs)
        factors = _sqrt_balancing(P, Q)
        sv = factors[3]
        for kk in range(_numerical_order(sv), int(np.sum(sv > 0)) + 1):
            Tl, Tr = _projection(*factors, kk)
            cand = Tl @ As @ Tr, Tl @ Bs, Cs @ Tr
            if not all(np.all(np.isfinite(M)) for M in cand):
                break
            cl = closed(*cand)
            if is_hurwitz(cl[0]):
                (As, Bs, Cs), Acl = cand, cl
                break
    if As.shape[0] + nu <= order:
        return as_statespace(sla.block_diag(As, Au), np.vstack([Bs, Bu]), np.hstack([Cs, Cu]), Dk)
    if Acl is None:
        # no pre-balanced realisation closes a stable loop: the given one decides
        Acl = closed(As, Bs, Cs)
    Acl, Bcl, Ccl, Dcl = Acl
    if not is_hurwitz(Acl):
        raise UnsupportedSystemError("reduce_controller: K does not stabilise the loop")
    ks, nw = As.shape[0], Acl.shape[0]
    Ac = np.block([[As, Bs @ Ccl], [np.zeros((nw, ks)), Acl]])
    Bc = np.vstack([Bs @ Dcl, Bcl])
    factors = _sqrt_balancing(lyap(Ac, Bc)[0][:ks, :ks], lyap(As.T, Cs.T)[0])
    s = factors[3]
    k = min(order - nu, int(np.sum(s > 1e-14 * s[0])) if s.size and s[0] > 0 else 0)
    Tl, Tr = _projection(*factors, k)
    return as_statespace(sla.block_diag(Tl @ As @ Tr, Au), np.vstack([Tl @ Bs, Bu]),
                         np.hstack([Cs @ Tr, Cu]), Dk)
