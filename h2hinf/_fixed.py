r"""Fixed modes: the closed-loop poles that no feedback moves.

For a loop closed by any gain :math:`\tilde K` (a controller with its states
absorbed, and tunable plant blocks),

.. math:: A_{cl} = A + B_2 \tilde K C_2 ,

the controllable subspace :math:`\mathcal V_c` of :math:`(A, B_2)` and the
unobservable subspace :math:`\mathcal N_o` of :math:`(A, C_2)` are
:math:`A_{cl}`-invariant for every :math:`\tilde K`, and so is
:math:`\mathcal V_c \cap \mathcal N_o`.  In an orthonormal basis adapted to
the flag :math:`\mathcal V_c\cap\mathcal N_o \subset \mathcal V_c \subset
\mathbb R^n` the closed loop is block triangular (Kalman's decomposition;
Zhou, Doyle & Glover, Sec. 3.3), and

.. math:: \operatorname{eig} A_{cl} = \operatorname{eig}(L A_{cl} R)\ \cup\
          \Lambda_{\rm fixed}, \qquad L = R^T,

with :math:`R` an orthonormal basis of :math:`\mathcal V_c \ominus
(\mathcal V_c \cap \mathcal N_o)` (the controllable and observable part) and
:math:`\Lambda_{\rm fixed}` the eigenvalues of :math:`A` on the rest: modes
the controls cannot reach or the measurements cannot see (the states of a
disturbance model are the usual case).  A pole constraint on such a mode is
unattainable by any design; the tuner applies pole constraints to
:math:`\operatorname{eig}(L A_{cl} R)` and only requires the fixed modes to be
stable (systune's tuning goals on poles ignore fixed poles likewise).

The subspaces come from the orthogonal staircase (Van Dooren 1981; each
step multiplies only the newest orthonormal block by ``A``) after diagonal
balancing, with the input and output columns normalised; every mode it calls
fixed is confirmed by the PBH rank test, else none is (the classification then
errs on the side of constraining every pole).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike

from dataclasses import dataclass

import numpy as np

from ._exceptions import DimensionError, NonFiniteError
from ._statespace import balance_states, scale_states

__all__ = ["FixedModes", "fixed_modes"]

#: rank threshold of the staircase (relative to the normalised blocks)
_RANK_TOL = 1e-10
#: PBH confirmation: σ_min([A − λI, B]) below this times ‖[A B]‖ (balanced, normalised)
_PBH_TOL = 1e-8


@dataclass
class FixedModes:
    """The fixed modes of ``(A, B2, C2)`` and the projection onto the others.

    Attributes
    ----------
    poles : ndarray (complex)
        The fixed modes Λ_fixed (empty when every mode can be moved).
    L, R : ndarray or None
        ``(m, n)`` and ``(n, m)`` with ``L R = I``: the movable closed-loop poles are
        ``eig(L A_cl R)``.  ``None`` when there are no fixed modes (``L = R = I``).
    """

    poles: np.ndarray
    L: np.ndarray | None = None
    R: np.ndarray | None = None

    def movable(self, Acl):
        """``L A_cl R`` on the plant's states, the controller's states (appended after
        them, always movable) left as they are."""
        if self.R is None:
            return Acl
        L, R = self.extended(Acl.shape[0])
        return L @ Acl @ R

    def extended(self, n_cl):
        """``(L, R)`` for a closed loop of ``n_cl`` states ``[x; x_K]``."""
        n, m = self.R.shape
        k = n_cl - n
        Le = np.zeros((m + k, n_cl))
        Re = np.zeros((n_cl, m + k))
        Le[:m, :n], Re[:n, :m] = self.L, self.R
        Le[m:, n:] = Re[n:, m:] = np.eye(k)
        return Le, Re


def _staircase(A, B, tol):
    """An orthonormal basis of the controllable subspace of ``(A, B)``."""
    n = A.shape[0]
    Q = np.zeros((n, 0))
    if B.size == 0 or n == 0:
        return Q
    nb = np.linalg.norm(B, axis=0)
    Z = B[:, nb > 0] / nb[nb > 0]
    na = max(np.linalg.norm(A, 2), 1e-300)
    while Q.shape[1] < n and Z.shape[1]:
        for _ in range(2):                       # twice is enough (Kahan–Parlett)
            Z = Z - Q @ (Q.T @ Z)
        U, s, _ = np.linalg.svd(Z, full_matrices=False)
        r = int(np.sum(s > tol))
        if r == 0:
            break
        Qn = U[:, :r]
        Q = np.hstack([Q, Qn])
        Z = A @ Qn / na
    return Q


def pbh_smin(A, B, lam):
    """σ_min([A − λI, B]): zero exactly when λ is an uncontrollable eigenvalue of (A, B)
    (the PBH rank test; of (Aᵀ, Cᵀ) for observability)."""
    return np.linalg.svd(np.hstack([A - lam * np.eye(A.shape[0]), B]), compute_uv=False)[-1]


def _pbh_fails(A, B, lam, tol):
    scale = max(np.linalg.norm(np.hstack([A, B]), 2), 1e-300)
    return pbh_smin(A, B, lam) <= tol * scale


def fixed_modes(A: ArrayLike, B2: ArrayLike, C2: ArrayLike, tol: float = 1e-10) -> FixedModes:
    r"""The modes of ``(A, B2, C2)`` that no feedback ``u = K̃ y`` moves.

    Parameters
    ----------
    A : (n, n) array_like
    B2 : (n, m) array_like
        Every input a tunable element drives (the controls, and the block channels).
    C2 : (p, n) array_like
        Every output a tunable element reads (the measurements, and the block channels).
    tol : float, optional
        Rank threshold of the staircase, relative to normalised blocks.

    Returns
    -------
    FixedModes
        ``poles`` (uncontrollable from ``B2`` or unobservable from ``C2``) and the
        projection ``L, R`` onto the controllable and observable part, where
        ``eig(A + B2 K̃ C2) = eig(L (A + B2 K̃ C2) R) ∪ poles`` for every ``K̃``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.diag([-1.0, -0.005])        # the second mode: no input reaches it
    >>> fm = fixed_modes(A, np.array([[1.0], [0.0]]), np.array([[1.0, 1.0]]))
    >>> fm.poles.real.round(6).tolist()
    [-0.005]
    """
    A, B2, C2 = (np.asarray(M, float) for M in (A, B2, C2))
    if A.ndim != 2 or B2.ndim != 2 or C2.ndim != 2 or A.shape[0] != A.shape[1] or \
            B2.shape[0] != A.shape[0] or C2.shape[1] != A.shape[0]:
        raise DimensionError(f"fixed_modes: shapes A {A.shape}, B2 {B2.shape}, C2 {C2.shape} do "
                             "not fit; expected A (n, n), B2 (n, m), C2 (p, n)")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B2)) and np.all(np.isfinite(C2))):
        raise NonFiniteError("fixed_modes: A, B2 or C2 holds NaN or Inf")
    n = A.shape[0]
    none = FixedModes(np.zeros(0, complex))
    if n == 0:
        return none
    d = balance_states(A, B2, C2)
    As, Bs, Cs = scale_states(d, A, B2, C2)
    Bn = Bs / np.where(np.linalg.norm(Bs, axis=0) > 0, np.linalg.norm(Bs, axis=0), 1.0)
    Cn = Cs / np.where(np.linalg.norm(Cs, axis=1) > 0, np.linalg.norm(Cs, axis=1), 1.0)[:, None]
    Vc = _staircase(As, Bn, tol)
    Wo = _staircase(As.T, Cn.T, tol)              # the observable subspace N_o^⊥
    if Vc.shape[1] == n and Wo.shape[1] == n:
        return none
    # V_c ⊖ (V_c ∩ N_o): the part of V_c that W_o sees
    if Vc.shape[1] and Wo.shape[1]:
        _, s, Vt = np.linalg.svd(Wo.T @ Vc)
        r = int(np.sum(s > np.sqrt(tol)))
        R = Vc @ Vt[:r].T
    else:
        R = np.zeros((n, 0))
    # the fixed modes: eig(A) on the orthogonal complement of range R (block triangular)
    full, _ = np.linalg.qr(np.hstack([R, np.eye(n)]))
    Nperp = full[:, R.shape[1]:n]
    lam = np.linalg.eigvals(Nperp.T @ As @ Nperp) if Nperp.size else np.zeros(0, complex)
    # each must fail a PBH test, else the classification is not trusted
    for mu in lam:
        if not (_pbh_fails(As, Bn, mu, _PBH_TOL) or _pbh_fails(As.T, Cn.T, mu, _PBH_TOL)):
            return none
    # back to the original coordinates: x = D x̃, so L = Rᵀ D⁻¹ and R ← D R
    return FixedModes(np.sort_complex(lam), R.T / d[None, :], d[:, None] * R)
