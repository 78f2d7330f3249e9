"""Front-door normalisation of linear systems to float (A, B, C, D) arrays."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, FloatArray, System

import numbers

import control as ct
import numpy as np

from ._exceptions import DimensionError, NonFiniteError, UnsupportedSystemError

__all__ = ["as_abcd", "as_statespace", "balance_states", "scale_states"]


def _reject_complex(M, name):
    if np.iscomplexobj(M):
        raise UnsupportedSystemError(
            f"{name} is complex; h2hinf handles real systems only (a complex matrix was "
            "about to lose its imaginary part). Realise the system in real form.")


def _as_2d_float(M, name):
    _reject_complex(np.asarray(M) if not isinstance(M, np.ndarray) else M, name)
    try:
        M = np.array(M, dtype=float, ndmin=2)
    except (TypeError, ValueError) as exc:
        raise DimensionError(f"{name} must be a numeric array; got {type(M).__name__}") from exc
    if M.ndim != 2:
        raise DimensionError(f"{name} must be 2-D; got an array of shape {M.shape}")
    return M


def as_abcd(sys: System,
            name: str = "sys") -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return ``(A, B, C, D)`` as 2-D float arrays of a continuous-time system.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, tuple (A, B, C, D) or array_like
        The system.  An array is a static gain (a system with no states).
    name : str
        How the system is called in error messages.

    Returns
    -------
    A, B, C, D : ndarray
        Float arrays of shapes ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)``.

    Raises
    ------
    UnsupportedSystemError
        For a discrete-time system or an improper transfer function.
    DimensionError
        When the matrices do not fit together.
    NonFiniteError
        When a matrix holds NaN or Inf.
    """
    if isinstance(sys, ct.TransferFunction):
        if sys.isdtime(strict=True):
            raise UnsupportedSystemError(
                f"{name} is discrete-time (dt={sys.dt}); h2hinf handles continuous time only. "
                "Convert with a bilinear (Tustin) map or use python-control's discrete routines."
            )
        try:
            sys = tf_to_ss(sys)
        except ValueError as exc:
            raise UnsupportedSystemError(
                f"{name} is an improper transfer function and has no state-space "
                f"realisation ({exc}); add poles (e.g. a roll-off filter) to make it proper."
            ) from exc
    if isinstance(sys, ct.StateSpace):
        if sys.isdtime(strict=True):
            raise UnsupportedSystemError(
                f"{name} is discrete-time (dt={sys.dt}); h2hinf handles continuous time only. "
                "Convert with a bilinear (Tustin) map or use python-control's discrete routines."
            )
        for M, k in zip((sys.A, sys.B, sys.C, sys.D), "ABCD"):
            _reject_complex(np.asarray(M), f"{name}.{k}")
        A, B, C, D = (np.array(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
        n, m, p = sys.nstates, sys.ninputs, sys.noutputs
        A, B, C, D = A.reshape(n, n), B.reshape(n, m), C.reshape(p, n), D.reshape(p, m)
    elif isinstance(sys, (tuple, list)) and len(sys) == 4:
        A, B, C, D = (_as_2d_float(M, f"{name}.{k}") for M, k in zip(sys, "ABCD"))
        n = A.shape[0]
        if A.size == 0:
            A = np.zeros((0, 0))
            n = 0
            B = B.reshape(0, D.shape[1]) if B.size == 0 else B
            C = C.reshape(D.shape[0], 0) if C.size == 0 else C
        if A.shape != (n, n):
            raise DimensionError(f"{name}.A must be square; got shape {A.shape}")
        if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
            raise DimensionError(
                f"{name}: shapes A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape} do not fit; "
                f"expected B (n, m), C (p, n), D (p, m) with n = {n}"
            )
    elif isinstance(sys, numbers.Number) or isinstance(sys, np.ndarray):
        D = _as_2d_float(sys, name)
        A = np.zeros((0, 0))
        B = np.zeros((0, D.shape[1]))
        C = np.zeros((D.shape[0], 0))
    else:
        raise UnsupportedSystemError(
            f"{name} must be a control.StateSpace, a TransferFunction, a tuple (A, B, C, D) "
            f"or an array (static gain); got {type(sys).__name__}"
        )
    for M, k in zip((A, B, C, D), "ABCD"):
        if not np.all(np.isfinite(M)):
            raise NonFiniteError(f"{name}.{k} contains NaN or Inf; check the model data")
    return A, B, C, D


def tf_to_ss(sys):
    """A state-space realisation of a transfer function that does not depend on what is
    installed: SciPy's controllable canonical form for a SISO system (``ct.ss(tf)`` takes
    SLICOT's TD04AD when slycot is installed and SciPy's otherwise — two realisations with
    different rounding, so a result would depend on what is installed), python-control's
    conversion for MIMO."""
    if sys.ninputs == 1 and sys.noutputs == 1:
        return ct.tf2ss(sys, method="scipy")
    return ct.ss(sys)


def as_statespace(A, B, C, D):
    """Build a continuous-time ``control.StateSpace`` (keeping empty shapes and all states)."""
    return ct.StateSpace(A, B, C, D, remove_useless_states=False)


def scale_states(d: FloatArray, A: FloatArray | None, B: Any = (), C: Any = ()
                 ) -> tuple[Any, Any, Any]:
    r"""The state similarity :math:`x = D\tilde x`, :math:`D = \operatorname{diag}(d)`.

    Returns ``(D⁻¹ A D, D⁻¹ B, C D)``; ``B`` and ``C`` may each be one array or a
    tuple of arrays (returned as a tuple); ``A=None`` gives ``None`` in its place.  With ``d`` from :func:`balance_states`
    (powers of two) the scaling is exact.

    Parameters
    ----------
    d : ndarray, shape (n,)
        The diagonal of ``D`` (e.g. from :func:`balance_states`).
    A : ndarray or None
        The state matrix.
    B, C : ndarray or tuple of ndarray
        Input and output matrices (one array or several).

    Returns
    -------
    A, B, C
        The transformed matrices, each as given (an array, a tuple of arrays or ``None``).
    """
    def rows(M):
        return M / d[:, None]

    def cols(M):
        return M * d[None, :]
    Bs = tuple(map(rows, B)) if isinstance(B, (tuple, list)) else rows(B)
    Cs = tuple(map(cols, C)) if isinstance(C, (tuple, list)) else cols(C)
    return (None if A is None else A * d[None, :] / d[:, None]), Bs, Cs


def balance_states(A: ArrayLike, B: ArrayLike, C: ArrayLike, iters: int = 40) -> FloatArray:
    """Diagonal state scaling equalising row and column norms (SLICOT TB01ID-like).

    Returns ``d`` such that ``(A', B', C') = (D^-1 A D, D^-1 B, C D)`` with
    ``D = diag(d)`` has rows of ``[A' B']`` and columns of ``[A'; C']`` of
    comparable 1-norm.  Powers of two, so the scaling itself is exact.  The
    input/output scaling (and so every norm) is unchanged.

    Parameters
    ----------
    A, B, C : array_like
        The state-space matrices, ``(n, n)``, ``(n, m)``, ``(p, n)``.
    iters : int
        Passes of the row/column equilibration.

    Returns
    -------
    d : ndarray, shape (n,)
        The scaling, powers of two (apply it with :func:`scale_states`).
    """
    try:
        A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    except (TypeError, ValueError):
        raise DimensionError("balance_states takes real arrays A (n, n), B (n, m), "
                             "C (p, n)") from None
    if A.ndim != 2 or B.ndim != 2 or C.ndim != 2 or A.shape[0] != A.shape[1] or \
            B.shape[0] != A.shape[0] or C.shape[1] != A.shape[0]:
        raise DimensionError(f"balance_states: shapes A {A.shape}, B {B.shape}, C {C.shape} do "
                             "not fit; expected A (n, n), B (n, m), C (p, n)")
    n = A.shape[0]
    d = np.ones(n)
    if n == 0:
        return d
    absA = np.abs(A)
    absA.flat[::n + 1] = 0.0
    rb = np.abs(B).sum(axis=1)
    cc = np.abs(C).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        for it in range(iters):
            # the scaled matrices' entries are A'_ij = A_ij d_j / d_i: their column and row
            # sums by two vector-matrix products (d is a power of two: exact scalings)
            di = 1.0 / d
            col = d * (di @ absA + cc)
            row = di * (absA @ d + rb)
            # k = log2 of the power of two nearest sqrt(row/col); 0 where a sum is zero
            k = np.round(np.log2(np.sqrt(row / col)))
            k[~np.isfinite(k)] = 0.0
            if not k.any():
                break
            if it > 5:
                # damped simultaneous update (half step in the exponent) avoids oscillation
                k = np.round(0.5 * k)
                if not k.any():
                    break           # the damped step is a no-op, and so would every later one be
            d *= np.exp2(k)
    return d
