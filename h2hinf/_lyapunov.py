r"""The library's Lyapunov solver (Bartels–Stewart with refinement).

One solver for every Gramian and Lyapunov certificate: the H2 norm and its
gradient, balanced truncation, the stability certificate and the LMI anchor.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, FloatArray

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

__all__ = ["lyap"]


def lyap(F: ArrayLike, M: ArrayLike, schur: tuple[FloatArray, FloatArray] | None = None
         ) -> tuple[FloatArray, FloatArray]:
    """Solve ``F X + X F^T + M M^T = 0`` by Bartels–Stewart on the real Schur form of ``F``.

    Always in the non-transposed form ``T Y + Y T^T = -M̃ M̃^T`` (LAPACK dtrsyl with
    trana = 'N', tranb = 'T'): the observability Gramian is computed from the
    Schur form of ``A^T``, not with trana = 'T' on that of ``A``, which can lose every
    digit on ill-conditioned closed loops (observer-based loops with cond(A) ~ 1e14) where
    this form keeps them (checked against a frequency-domain grid in the tests).
    Returns ``(X, T)``.

    Parameters
    ----------
    F : (n, n) array_like
        A stable matrix.
    M : (n, m) array_like
        The factor of the constant term ``M Mᵀ``.
    schur : tuple of ndarray, optional
        ``(T, Z)``, the real Schur form of ``F`` (``F = Z T Zᵀ``) where the caller has it.

    Returns
    -------
    X : ndarray, shape (n, n)
        The symmetric solution.
    T : ndarray, shape (n, n)
        The real Schur form of ``F`` (reused by callers that solve again with it).
    """
    T, Z = sla.schur(F, output="real", check_finite=False) if schur is None else schur
    Mt = Z.T @ M
    R = -(Mt @ Mt.T)
    Y, scale, info = lapack.dtrsyl(T, T, R, trana="N", tranb="T", isgn=1)
    if info < 0:
        raise RuntimeError(f"LAPACK dtrsyl failed (info={info})")
    if info == 1:
        # dtrsyl met λ_i + λ_j below eps·‖T‖ and *perturbed* it (a stable pole at -1e-10 beside
        # one at -1e6 gave Q11 = -4.5e9 for the exact 5e9): solve without perturbation
        Y = _quasi_triangular_lyap(T, R)
    else:
        Y = Y / scale
    X = Z @ Y @ Z.T
    X = (X + X.T) / 2
    # two steps of iterative refinement, the residual in extended precision, where the
    # diagonal of X spans more than eight decades (else skipped: ~3× the cost): the solve's
    # backward error is eps·‖F‖‖X‖, so where X spans many decades (one output's variance far
    # below the others') its small entries, and the norm and gradient that depend on them,
    # carry a relative error of eps·‖X‖/|x_ij| that differs between neighbouring points; the
    # refinement restores them (tests/test_norms.py checks the value on a dense grid and
    # the gradient by finite differences on such a system)
    dg = np.abs(np.diag(X))
    if not dg.size or dg.min() >= 1e-8 * dg.max():
        return X, T             # no entry near the rounding of the largest: nothing to regain
    Fl, Ml = np.asarray(F, np.longdouble), np.asarray(M, np.longdouble)
    MMl = Ml @ Ml.T
    for _ in range(2):
        FX = Fl @ np.asarray(X, np.longdouble)          # X symmetric: X Fᵀ = (F X)ᵀ
        Res = np.asarray(FX + FX.T + MMl, float)
        if not (np.all(np.isfinite(Res)) and np.any(Res)):
            break
        dY, scale2, info2 = lapack.dtrsyl(T, T, -(Z.T @ Res @ Z), trana="N", tranb="T", isgn=1)
        if info2 != 0:
            break
        dX = Z @ (dY / scale2) @ Z.T
        X = X + (dX + dX.T) / 2
    return X, T


def _quasi_triangular_lyap(T, R):
    """``T Y + Y Tᵀ = R`` for quasi-upper-triangular ``T``, block column by block column.

    Column block ``j`` (1×1 or 2×2 diagonal block of ``T``) satisfies
    ``T Y_j + Y_j T_jjᵀ = R_j - Σ_{k>j} Y_k T_jkᵀ``, solved as one dense system
    (Kronecker form of size n or 2n) with partial pivoting and no perturbation
    of near-singular denominators.  O(n⁴): a fallback for LAPACK's perturbed case.
    """
    n = T.shape[0]
    Y = np.zeros((n, n))
    blocks, i = [], 0
    while i < n:
        k = 2 if i + 1 < n and T[i + 1, i] != 0.0 else 1
        blocks.append((i, k))
        i += k
    for i, k in reversed(blocks):
        cols = slice(i, i + k)
        rhs = R[:, cols] - Y[:, i + k:] @ T[cols, i + k:].T
        Tjj = T[cols, cols]
        # vec(T Y_j + Y_j Tjjᵀ) = (I_k ⊗ T + Tjj ⊗ I_n) vec(Y_j)
        K = np.kron(np.eye(k), T) + np.kron(Tjj, np.eye(n))
        try:
            Y[:, cols] = np.linalg.solve(K, rhs.reshape(-1, order="F")).reshape((n, k), order="F")
        except np.linalg.LinAlgError:          # λ_i + λ_j = 0 exactly: no solution
            return np.full((n, n), np.nan)
    return Y
