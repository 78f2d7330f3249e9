r"""The library's one test of continuous-time stability (Hurwitz ``A``).

A fixed margin cannot be right both ways: relative to ‖A‖ it calls stiff
stable systems unstable (``diag(-1e-10, -1e6)``: a margin of 1e-15·‖A‖ is
1e-9), and a plain ``Re λ < 0`` trusts eigenvalues that rounding has moved
across the axis (a high-gain loop whose computed spectrum has a pole at +3.73
where the exact matrix is stable).  Instead each computed eigenvalue gets its
first-order error bound (Wilkinson; Golub & Van Loan, Sec. 7.2.2)

.. math:: |\delta\lambda_i| \lesssim c\, n\, \epsilon\, \|A\|_F\, \kappa_i, \qquad
          \kappa_i = \frac{\|y_i\|\,\|x_i\|}{|y_i^* x_i|},

with ``x_i``, ``y_i`` its right and left eigenvectors, after diagonal
balancing.  An eigenvalue whose real part lies within its bound of the axis
decides nothing in double precision: then the eigenvalues of the same
(floating-point, hence exactly rational) matrix are either certified stable
by a Lyapunov function whose residual is checked (one Bartels–Stewart solve),
or recomputed in 50-digit arithmetic (mpmath), where the decision is made
with a margin far below any physical time scale.  The last branch is rare
(marginal or nearly defective spectra the Lyapunov test cannot certify) and
costs ~0.5 s at n = 20.
"""

import warnings

import numpy as np
import scipy.linalg as sla

from ._exceptions import DimensionError, NonFiniteError, NumericalWarning, UnsupportedSystemError
from ._lyapunov import lyap
from ._statespace import balance_states, scale_states

__all__ = ["is_hurwitz", "stable_eigs", "schur_lyapunov_certificate"]

#: safety factor on the first-order eigenvalue error bound
_C = 10.0
#: digits of the high-precision decision
_DPS = 50
#: largest order decided in high precision (mpmath's eig is pure Python, its cost grows as n³)
_MP_MAX_N = 40
#: margin of the last-resort decision, relative to each eigenvalue
_REL = 1e-13


def _condition_numbers(A):
    """Eigenvalues and their condition numbers κ_i (inf for a defective eigenvalue)."""
    ev, vl, vr = sla.eig(A, left=True, right=True, check_finite=False)
    num = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
    den = np.abs(np.sum(np.conj(vl) * vr, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(den > 0, num / den, np.inf)
    return ev, kappa


def _hurwitz_mp(A):
    """All eigenvalues of the exact matrix ``A`` in the open left half-plane (50 digits)."""
    import mpmath
    ctx = mpmath.MPContext()
    ctx.dps = _DPS
    M = ctx.matrix(A.tolist())
    ev = ctx.eig(M, left=False, right=False)
    scale = max(float(np.abs(A).max()), 1e-300)
    # eigenvalues of a 50-digit computation are good to ~1e-50·‖A‖·κ; a pole this close to
    # the axis is on it for every purpose
    return all(float(e.real) < -1e-30 * scale for e in ev)


def _lyapunov_certificate(A, schur=None, frobenius=False):
    """True when a Lyapunov function proves ``A`` Hurwitz despite rounding.

    ``P`` solves ``AᵀP + PA = -I``; if ``P ≻ 0`` and the residual
    ``R = AᵀP + PA + I`` has ``‖R‖₂ < 1/2`` (both with a margin for the
    rounding of their own evaluation), then ``AᵀP + PA ≺ 0`` and every
    eigenvalue of ``A`` has negative real part (Lyapunov).  Cheap (one
    Bartels–Stewart solve) and certain when it says True; False decides nothing.

    ``schur``: the real Schur form ``(T, Z)`` of ``Aᵀ`` where the caller has it (the H2
    norm's observability Gramian solves on it); ``frobenius``: bound the 2-norms of ``A``
    and ``R`` by their Frobenius norms (conservative, no SVD: the H2 norm's first test,
    before any eigendecomposition of ``A``).
    """
    n = A.shape[0]
    try:
        with np.errstate(all="ignore"):
            P, _ = lyap(A.T, np.eye(n), schur=schur)
    except (np.linalg.LinAlgError, ValueError, RuntimeError):
        return False
    if not np.all(np.isfinite(P)):
        return False
    P = (P + P.T) / 2
    eps = np.finfo(float).eps
    if frobenius:
        # ‖P‖_F ≥ ‖P‖₂, and P ≻ 0 by a Cholesky factorisation with a margin (no eigenvalues)
        nP = float(np.linalg.norm(P))
        norm = np.linalg.norm
    else:
        ev = np.linalg.eigvalsh(P)
        nP = max(-ev[0], ev[-1])                   # ‖P‖₂ of the symmetric P
        norm = (lambda M: np.linalg.norm(M, 2))
    rounding = 4 * n * eps * (2 * norm(A) * nP + 1)
    R = A.T @ P + P @ A + np.eye(n)
    if not norm(R) + rounding < 0.5:
        return False
    if frobenius:
        # a factorisation that succeeds is exact for M + ΔM, |ΔM| ≤ γ_{n+1}|Rᵀ||R| (Higham,
        # Accuracy and Stability, Thm 10.3), and ‖|Rᵀ||R|‖₂ ≤ ‖R‖_F² = tr(M + ΔM) ≤ n‖P‖₂:
        # M = P - 2n(n+1)ε‖P‖_F·I factorised means λ_min(P) > 0
        try:
            np.linalg.cholesky(P - 2 * n * (n + 1) * eps * nP * np.eye(n))
        except np.linalg.LinAlgError:
            return False
        return True
    return bool(ev[0] > 4 * n * eps * nP)


def schur_lyapunov_certificate(A, schur):
    """:func:`_lyapunov_certificate` on the real Schur form ``(T, Z)`` of ``Aᵀ`` that the
    caller has, with Frobenius bounds (one triangular Sylvester solve, no eigendecomposition
    or SVD).  True is certain (``A`` Hurwitz); False decides nothing (unstable, marginal,
    or ill-conditioned: then :func:`is_hurwitz`)."""
    return _lyapunov_certificate(A, schur=schur, frobenius=True)


#: Relative margin under which a pole counts as on the imaginary axis.
_STAB_RTOL = 1e-13


def stable_eigs(ev, norm_a=0.0):
    """True when every eigenvalue satisfies ``Re λ < -1e-13·abs(λ) - 1e-15·‖A‖``.

    The tuner's inner-loop admissibility test on eigenvalues it has computed
    anyway: conservative (a margin, no certificate), so an iterate it accepts is
    inside the stable set; :func:`is_hurwitz` is the library's stability decision.

    The margin is relative to each eigenvalue (not to the spectral radius: a
    high-gain loop with poles from 1e-2 to 1e14 rad/s has slow poles that a
    radius-relative margin would call unstable), plus a floor at rounding level
    of the (balanced) matrix for poles at the origin.

    Parameters
    ----------
    ev : array_like, complex
        The eigenvalues.
    norm_a : float
        A norm of the (balanced) matrix, for the absolute floor.

    Returns
    -------
    bool
        True when every eigenvalue is inside the margin.
    """
    if ev.size == 0:
        return True
    return bool(np.all(ev.real < -_STAB_RTOL * np.abs(ev) - 1e-15 * norm_a))


def _square(A, name="A"):
    """``A`` as a finite, real, square float array (named errors otherwise)."""
    try:
        A = np.asarray(A)
        if np.iscomplexobj(A):
            raise UnsupportedSystemError(f"{name} is complex; h2hinf handles real systems only")
        A = A.astype(float)
    except (TypeError, ValueError):
        raise DimensionError(f"{name} must be a real square matrix; got {type(A).__name__}") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise DimensionError(f"{name} must be a square matrix; got shape {A.shape}")
    return A


def is_hurwitz(A, balanced=False, spectrum=None):
    """True when every eigenvalue of ``A`` has a strictly negative real part.

    Decided in double precision where every eigenvalue's real part exceeds
    its error bound (see the module notes), else in 50-digit arithmetic.

    Parameters
    ----------
    A : (n, n) array_like
    balanced : bool
        ``A`` is already diagonally balanced (skip the scaling).
    spectrum : tuple of ndarray, optional
        ``(ev, kappa)``: the eigenvalues of (the balanced) ``A``, or of a matrix
        orthogonally similar to it, with their condition numbers, where the caller has
        computed them anyway (:class:`h2hinf.kernels.PreparedSystem`): saves the
        eigendecomposition.

    Returns
    -------
    bool
        The decision.
    """
    A = _square(A)
    n = A.shape[0]
    if n == 0:
        return True
    if not balanced:
        if not np.all(np.isfinite(A)):
            raise NonFiniteError("A contains NaN or Inf; check the model data")
        d = balance_states(A, np.zeros((n, 0)), np.zeros((0, n)))
        A, _, _ = scale_states(d, A)
    if not np.all(np.isfinite(A)):
        return False
    ev, kappa = _condition_numbers(A) if spectrum is None else spectrum
    err = _C * n * np.finfo(float).eps * np.linalg.norm(A) * kappa
    re = ev.real
    if np.all(re < -err):
        return True
    if np.any(re > err):
        return False
    # undecided in double precision: a Lyapunov certificate (cheap, certain when found)
    # before 50-digit eigenvalues (certain, and far dearer)
    if _lyapunov_certificate(A):
        return True
    if n <= _MP_MAX_N:
        return _hurwitz_mp(A)
    # too large for the 50-digit route (e.g. nearly coincident poles of a cascade of equal
    # filter sections, whose eigenvalue condition numbers reach 1e11): the computed signs,
    # said aloud
    # one text for all such systems, so that the warning is shown once per call site
    warnings.warn("stability decided from double-precision eigenvalues that rounding could move "
                  "across the axis (nearly coincident poles, first-order bounds exceeded; the "
                  f"50-digit check runs up to n = {_MP_MAX_N})", NumericalWarning, stacklevel=3)
    return bool(np.all(re < -_REL * np.abs(ev)))
