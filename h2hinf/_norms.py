r"""H2 and H∞ norms of continuous-time systems.

Best read with these at hand:

* N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H∞-norm
  of a transfer function matrix", *Systems & Control Letters* 14 (1990) 287–293.
* S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for computing
  the H∞ norm of a transfer matrix and related problems", *Math. Control
  Signals Systems* 2 (1989) 207–219.
* K. Zhou, J. C. Doyle and K. Glover, *Robust and Optimal Control* (1996),
  Sec. 4.4 (H2 via Gramians) and Corollary 4.7/Lemma 4.7 (the Hamiltonian).

Conventions (those of MATLAB's ``hinfnorm``/``norm``, not python-control's
L∞ convention): an unstable system, or one with poles on the imaginary axis,
has infinite H∞ and H2 norm; a stable system with a non-zero feedthrough has
an infinite H2 norm.  The H2 norm is the two-sided one,

.. math:: \|G\|_2^2 = \frac{1}{2\pi}\int_{-\infty}^{\infty}
          \operatorname{tr} G(j\omega)^* G(j\omega)\, d\omega
          = \operatorname{tr} B^T Q B,\qquad A^T Q + Q A + C^T C = 0 .

Implementation notes.  The states are first scaled diagonally (powers of two,
:func:`balance_states`), then ``A`` is brought to Hessenberg form
``A = Q H Q^T`` once (:class:`PreparedSystem`): every frequency-response
evaluation ``G(jω) = C Q (jωI - H)^{-1} Q^T B + D`` is a banded solve,
O(n² m) instead of O(n³).  The level-set iteration then
needs only eigenvalues of the 2n×2n Hamiltonian, typically 2–4 of them.
The H2 norm uses the *observability* Gramian, solved in the real Schur basis
(one Schur decomposition, one triangular Sylvester solve): the
controllability-Gramian route is measurably less accurate on disturbance-
rejection loops with large internal cancellation (SEED_MODEL.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, ComplexArray, System

import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack
from scipy.optimize import minimize_scalar

from ._exceptions import DimensionError, NumericalWarning
from ._lyapunov import lyap
from ._threads import one_blas_thread
from ._stability import is_hurwitz, schur_lyapunov_certificate
from ._statespace import as_abcd, balance_states, scale_states
from ._validate import check_choice, check_float

__all__ = ["hinfnorm", "h2norm", "hinf_peaks", "h2_gramians", "HinfPeak", "HinfInfo",
           "H2Info", "freqresp", "is_stable"]

#: Up to this order a dense LU of (jωI - H) beats the banded solver's call overhead.
_DENSE_N = 24
#: Up to this order one frequency's response is a dense LU of jωI - A (measured faster than
#: the banded Hessenberg solve up to n ≈ 100 on one thread: 79 µs against 107 µs at n = 60)
_DENSE_SOLVE_N = 96
_zgesv, _zgesdd, _dgeev, _dggev = lapack.zgesv, lapack.zgesdd, lapack.dgeev, lapack.dggev


@dataclass
class HinfPeak:
    """One local maximum of ``σ_max(G(jω))``.

    Attributes
    ----------
    omega : float
        Frequency [rad/s] (``inf`` for the feedthrough at infinite frequency).
    sigma : ndarray
        All singular values of ``G(jω)``, descending.
    U, V : ndarray
        Left and right singular vectors, ``G(jω) = U diag(sigma) V^*``.
    """

    omega: float
    sigma: np.ndarray
    U: np.ndarray
    V: np.ndarray


@dataclass
class HinfInfo:
    """What the H∞ computation found, for the non-smooth optimiser.

    Attributes
    ----------
    gamma : float
        The H∞ norm (a lower bound attained at ``omega``, within the relative
        tolerance of the supremum).
    omega : float
        A frequency [rad/s] where ``gamma`` is attained.
    peaks : list of HinfPeak
        Every local peak whose height is within ``active_rtol`` of ``gamma``,
        highest first.
    stable : bool
    iterations : int
        Hamiltonian eigenvalue problems solved.
    """

    gamma: float
    omega: float
    peaks: list = field(default_factory=list)
    stable: bool = True
    iterations: int = 0


@dataclass
class H2Info:
    """H2 norm together with both Gramians (for Gramian-adjoint gradients).

    ``P`` solves ``A P + P A^T + B B^T = 0`` and ``Q`` solves
    ``A^T Q + Q A + C^T C = 0`` (``None`` unless requested); ``value`` is
    ``sqrt(tr(B^T Q B))``.

    Attributes
    ----------
    value : float
        The H2 norm.
    P, Q : ndarray or None
        The controllability and observability Gramians.
    stable : bool
        The system is stable (else ``value`` is ``inf``).
    """

    value: float
    P: np.ndarray | None = None
    Q: np.ndarray | None = None
    stable: bool = True


class PreparedSystem:
    """A system scaled (diagonal balancing of its states) and prepared for repeated G(jω).

    Up to ``_DENSE_N`` states, ``(jωI - A) X = B`` is an LU solve of the balanced ``A``
    itself, which keeps the accuracy of graded matrices.  Above, ``A = Q H Q^T`` with
    ``H`` upper Hessenberg: ``(jωI - H) X = Q^T B`` is a banded LU solve (one
    sub-diagonal), O(n² m) per frequency and normwise backward stable.  (A Schur-based
    triangular solve is cheaper still but measurably less accurate on highly non-normal
    closed loops: 5e-5 relative error on an LMI closed loop of COMPleib AC12,
    cond(A) ≈ 3e11.)

    Parameters
    ----------
    A, B, C, D : array_like
        The state-space matrices.
    """

    #: built on first use (the line search's level decision needs only the balanced A, B, C,
    #: D): the Hessenberg form, the dense complex copies, the eigendecomposition
    _HESS = frozenset({"_H", "_mH", "Bh", "Ch", "_ab", "_lu"})
    _DENSE = frozenset({"_mA", "_Bc", "_diag"})
    _EIG = frozenset({"poles", "_modal", "_kappa"})

    def __init__(self, A, B, C, D):
        n = A.shape[0]
        self.n, self.m, self.p = n, B.shape[1], C.shape[0]
        d = balance_states(A, B, C)
        self.A, self.B, self.C = scale_states(d, A, B, C)
        self.D = D

    def __getattr__(self, name):
        if name in PreparedSystem._HESS:
            self._build()
        elif name in PreparedSystem._DENSE:
            self._mA = -self.A.astype(complex)
            self._Bc = self.B.astype(complex)
            self._diag = np.diag_indices(self.n)
        elif name in PreparedSystem._EIG:
            self._eig()
        else:
            raise AttributeError(name)
        return self.__dict__[name]

    def _build(self):
        """Hessenberg form and its banded storage (above ``_DENSE_N`` states), for the
        responses at many frequencies (:meth:`G_many`) and at one above ``_DENSE_SOLVE_N``."""
        n = self.n
        if n <= _DENSE_N:
            # dense solves on the balanced A itself: an orthogonal reduction mixes the scales
            # of a graded A (an LMI loop of COMPleib TF2, poles from -1.3e-7 to ‖A‖ = 4e3:
            # G(0) 5e-4 off through its Hessenberg form, 1e-9 through the LU of A)
            H = self.A
            self.Bh, self.Ch = self.B.astype(complex), self.C
        else:
            H, Q = sla.hessenberg(self.A, calc_q=True, check_finite=False)
            H = np.triu(H, -1)
            self.Bh, self.Ch = (Q.T @ self.B).astype(complex), self.C @ Q
        self._H = H
        self._mH = -H.astype(complex)
        if n > _DENSE_N:
            # banded storage of -H for LAPACK gbsv with (l, u) = (1, n - 1):
            # ab[u + i - j, j] = -H[i, j]
            u = n - 1
            ab = np.zeros((2 + u, n), dtype=complex)
            i, j = np.nonzero(np.triu(np.ones((n, n), bool), -1))
            ab[u + i - j, j] = -H[i, j]
            self._ab = ab
            self._lu = (1, u)

    def _eig(self):
        """Poles with their condition numbers, and a modal form when it is well conditioned.

        One eigendecomposition of the balanced ``A``, ``A V = V Λ``, serves three uses: the
        poles, the stability decision (the condition number of ``λ_i`` is ``‖w_i‖ ‖v_i‖``
        with ``w_iᵀ`` the ``i``-th row of ``V⁻¹``, :func:`h2hinf._stability.is_hurwitz`),
        and, where ``V`` is well conditioned, the modal form
        ``G(jω) ≈ Σ_i (C v_i)(w_iᵀ B)/(jω - λ_i) + D``, an O(n m p) evaluation
        that the peak searches use to locate a maximum (its value is then evaluated
        exactly).
        """
        self._modal = None
        if not self.n:
            self.poles, self._kappa = np.zeros(0, complex), np.zeros(0)
            return
        lam, V = np.linalg.eig(self.A)
        self.poles = lam
        try:
            W = np.linalg.solve(V, np.eye(self.n))
        except np.linalg.LinAlgError:          # defective: no modal form, κ infinite
            self._kappa = np.full(self.n, np.inf)
            return
        with np.errstate(over="ignore", invalid="ignore"):     # nearly defective: κ = inf
            self._kappa = np.linalg.norm(W, axis=1) * np.linalg.norm(V, axis=0)
            cv = np.linalg.norm(V, 1) * np.linalg.norm(W, 1)   # ≥ cond₁(V)
        self._kappa[~np.isfinite(self._kappa)] = np.inf
        if np.isfinite(cv) and cv < 1e8:
            Cv, Bv = self.C @ V, W @ self._Bc
            # the residues R_i = (C v_i)(w_iᵀ B) as the rows of an (n, p·m) matrix: the
            # responses at K frequencies are one (K, n) × (n, p·m) product (screen)
            res = (Cv.T[:, :, None] * Bv[:, None, :]).reshape(self.n, self.p * self.m)
            self._modal = (Cv, Bv, res)

    def screen(self, omegas):
        """Approximate σ_max(G(jω)) at many frequencies from the modal form (or None)."""
        if self._modal is None:
            return None
        res = self._modal[2]
        W = 1.0 / (1j * np.asarray(omegas)[:, None] - self.poles[None, :])      # (K, n)
        G = (W @ res).reshape(-1, self.p, self.m) + self.D[None]
        return np.linalg.svd(G, compute_uv=False)[:, 0]

    def stable(self):
        """The library's stability decision, from the poles computed once (:meth:`_eig`)."""
        if self.n == 0:
            return True
        if not np.all(np.isfinite(self.A)):
            return False
        return is_hurwitz(self.A, balanced=True, spectrum=(self.poles, self._kappa))

    def smax_approx(self, w):
        """σ_max(G(jω)) from the modal form (to locate a peak), else exact."""
        if self._modal is None or not np.isfinite(w):
            return self.smax(w)
        Cv, Bv, _ = self._modal
        G = (Cv * (1.0 / (1j * w - self.poles))) @ Bv + self.D
        if 1 in G.shape:
            return float(np.sqrt(np.sum(G.real ** 2 + G.imag ** 2)))
        return float(_zgesdd(G, compute_uv=0)[1][0])

    def G(self, w):
        """Frequency response at one frequency ``w`` [rad/s]."""
        if not np.isfinite(w) or self.n == 0:
            return self.D.astype(complex)
        if self.n <= _DENSE_N:
            M = self._mH.copy()
            M[self._diag] += 1j * w
            return self.Ch @ np.linalg.solve(M, self.Bh) + self.D
        ab = self._ab.copy()
        ab[self._lu[1]] += 1j * w
        X = sla.solve_banded(self._lu, ab, self.Bh, overwrite_ab=True, check_finite=False)
        return self.Ch @ X + self.D

    def G_many(self, ws, chunk=None):
        r"""Frequency responses at each of ``ws`` [rad/s], shape ``(len(ws), p, m)``.

        The solve of :meth:`G`, vectorised across the frequencies: up to ``_DENSE_N``
        states, stacked LAPACK solves; above, Gaussian elimination with partial pivoting
        on the Hessenberg matrix :math:`j\omega I - H`, each of its ``n`` elimination and
        ``n`` substitution steps one array operation over a chunk of frequencies, not one
        LAPACK call per frequency: the same operations in the same order as a
        per-frequency banded solve, so the same backward stability.
        """
        ws = np.asarray(ws, float).ravel()
        out = np.empty((ws.size, self.p, self.m), complex)
        fin = np.isfinite(ws)
        out[~fin] = self.D
        if self.n == 0:
            out[fin] = self.D
            return out
        idx = np.flatnonzero(fin)
        # a chunk's matrices in ~32 MB (n² K complex entries)
        chunk = chunk or int(np.clip(2 ** 21 // (self.n * self.n), 8, 1024))
        for i0 in range(0, idx.size, chunk):
            sel = idx[i0:i0 + chunk]
            if self.n <= _DENSE_N:          # stacked LAPACK solves on A (see _build)
                M = (1j * ws[sel])[:, None, None] * np.eye(self.n) - self._H
                out[sel] = self.Ch @ np.linalg.solve(M, self.Bh) + self.D
            else:
                out[sel] = self.Ch @ _hessenberg_solve(self._mH, 1j * ws[sel], self.Bh) + self.D
        return out

    def smax_many(self, ws):
        """σ_max(G(jω)) at each of ``ws`` (one stacked solve and SVD for small ``n``)."""
        ws = np.asarray(ws, float).ravel()
        if ws.size == 0:
            return np.zeros(0)
        if self.m == 0 or self.p == 0:
            return np.zeros(ws.size)
        fin = np.isfinite(ws)
        if self.n == 0 or self.n > _DENSE_N or not np.all(fin):
            return np.array([self.smax(w) for w in ws])
        M = (1j * ws)[:, None, None] * np.eye(self.n) - self._H
        G = self.Ch @ np.linalg.solve(M, self.Bh) + self.D
        if 1 in G.shape[1:]:
            return np.sqrt(np.sum(G.real ** 2 + G.imag ** 2, axis=(1, 2)))
        return np.linalg.svd(G, compute_uv=False)[:, 0]

    def smax(self, w):
        """σ_max(G(jω)) at one frequency [rad/s]."""
        if self.m and self.p and 0 < self.n <= _DENSE_SOLVE_N and np.isfinite(w):
            # the hot path of the peak search: a dense LU of the balanced jωI - A (LAPACK gesv
            # and gesdd directly, what numpy.linalg calls, without its per-call checks); up
            # to _DENSE_SOLVE_N states faster than the banded Hessenberg solve, and on A itself
            M = self._mA.copy()
            M[self._diag] += 1j * w
            G = self.C @ _zgesv(M, self._Bc, overwrite_a=1)[2] + self.D
            return float(_zgesdd(G, compute_uv=0)[1][0])
        G = self.G(w)
        if G.size == 0:
            return 0.0
        if 1 in G.shape:
            return float(np.sqrt(np.sum(G.real ** 2 + G.imag ** 2)))
        return float(np.linalg.svd(G, compute_uv=False)[0])

    def hamiltonian_eigs(self, gamma):
        """Eigenvalues of the Hamiltonian of G/γ (ZDG Lemma 4.7).

        Where ``R = I - DᵀD/γ²`` is ill-conditioned (``γ`` within 1e-3 of
        ``σ_max(D)``, where a level set starts when the bound comes from
        ``D``), the Hamiltonian carries ``R⁻¹`` and its imaginary eigenvalues
        are lost in rounding (COMPleib AC4 with a static gain: none found at
        ``γ = (1 + 2e-10) σ_max(D)`` although ``σ_max(G(0.41j)) = 1.022 γ``,
        so the norm came out 2.2 % low).  There the finite eigenvalues of the
        extended pencil, which needs no ``R⁻¹``, are returned instead.
        """
        s = np.sqrt(gamma)
        B, C, D = self.B / s, self.C / s, self.D / gamma
        if np.any(D):
            R = np.eye(self.m) - D.T @ D
            if np.linalg.eigvalsh(R)[0] < 1e-3:
                return self.pencil_eigs(gamma)
            RiDt = np.linalg.solve(R, D.T)
            Ah = self.A + B @ (RiDt @ C)
            G12 = B @ np.linalg.solve(R, B.T)
            G21 = -C.T @ (np.eye(self.p) + D @ RiDt) @ C
        else:
            Ah, G12, G21 = self.A, B @ B.T, -C.T @ C
        n = self.n
        H = np.empty((2 * n, 2 * n))
        H[:n, :n], H[:n, n:], H[n:, :n], H[n:, n:] = Ah, G12, G21, -Ah.T
        wr, wi, *_, info = _dgeev(H, compute_vl=0, compute_vr=0, overwrite_a=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"LAPACK dgeev failed (info={info})")
        return wr + 1j * wi

    def pencil_eigs(self, gamma):
        r"""Finite eigenvalues of the extended pencil ``M - λN`` of ``G`` at level ``γ``.

        With ``λx = Ax + Bu``, ``λp = -Aᵀp + Cᵀv``, ``0 = Cx + Du - γv``,
        ``0 = -Bᵀp + Dᵀv - γu``: at ``λ = jω``, ``G(jω)ᴴG(jω)u = γ²u``, so
        the imaginary eigenvalues are the frequencies where a singular value
        of ``G(jω)`` equals ``γ`` — as for the Hamiltonian, without ``R⁻¹``
        (QZ of order ``2n + m + p``).
        """
        n, m, p = self.n, self.m, self.p
        A, B, C, D = self.A, self.B, self.C, self.D
        # columns [x, p, u, v] (n, n, m, p); rows: the x and p equations, then p + m algebraic
        k = 2 * n + m + p
        M = np.zeros((k, k))
        x, q, u, v = slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + m), slice(2 * n + m, k)
        M[x, x], M[x, u] = A, B
        M[q, q], M[q, v] = -A.T, C.T
        r1, r2 = slice(2 * n, 2 * n + p), slice(2 * n + p, k)
        M[r1, x], M[r1, u], M[r1, v] = C, D, -gamma * np.eye(p)
        M[r2, q], M[r2, u], M[r2, v] = -B.T, -gamma * np.eye(m), D.T
        N = np.zeros((k, k))
        N[:2 * n, :2 * n] = np.eye(2 * n)
        ar, ai, beta, *_, info = _dggev(M, N, compute_vl=0, compute_vr=0, overwrite_a=1,
                                        overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"LAPACK dggev failed (info={info})")
        with np.errstate(divide="ignore", invalid="ignore"):
            ev = (ar + 1j * ai) / beta
        return ev[np.isfinite(ev)]


def _imag_axis_freqs(eigs, tol=1e-5):
    """Non-negative frequencies of the (numerically) imaginary eigenvalues.

    Generous on purpose: near a flat peak two crossings nearly coalesce and a
    non-structured eigensolver moves them off the axis by ~sqrt(eps·κ) (2.8e-7
    relative seen on COMPleib DIS2).  A spurious candidate only costs a
    frequency evaluation, since the bound is raised only by evaluated values.
    """
    if eigs.size == 0:
        return np.zeros(0)
    scale = np.abs(eigs) + np.finfo(float).eps * np.max(np.abs(eigs))
    on_axis = np.abs(eigs.real) <= tol * scale
    w = np.unique(np.round(np.abs(eigs[on_axis].imag), 14))
    return np.sort(w)


def _peak_in(prep, lo, hi, xtol=1e-7):
    """Maximise σ_max(G(jω)) over [lo, hi] (Brent's bounded method).

    Any point evaluated is a valid lower bound of the norm; the search only
    has to be good, not global.  Where the system has a well-conditioned modal
    form the search runs on it (:meth:`PreparedSystem.smax_approx`, O(n m p) an
    evaluation) and the value returned is the exact one at the point found; where
    the two differ by more than 1e-12 (relative) the search is repeated on exact
    evaluations in a bracket around that point.  Returns ``(ω, σ_max)``.
    """
    if not hi > lo:
        return lo, prep.smax(lo)

    def brent(f, a, b, xtol=xtol):
        res = minimize_scalar(lambda x: -f(x), bounds=(a, b), method="bounded",
                              options={"xatol": xtol * max(abs(b), 1e-300), "maxiter": 200})
        return float(res.x), float(-res.fun)

    if prep._modal is None or prep.n <= _DENSE_N:
        # (small systems: an exact evaluation costs what a modal one does, and a second
        # Hamiltonian eigenproblem less than a longer search)
        return brent(prep.smax, lo, hi)
    # the modal evaluations are cheap: the peak located to 1e-10 (its height to ~1e-12
    # relative on a peak of damping 1e-3, below the level set's step of 2 tol)
    w, fa = brent(prep.smax_approx, lo, hi, xtol=min(xtol, 1e-10))
    f = prep.smax(w)
    err = abs(f - fa) / max(f, 1e-300)
    if err > 1e-12:
        # the modal form is off by err near its peak: its peak is within ~sqrt(err) of the
        # bracket's width of the exact one (a quadratic top); search there exactly
        d = min(max(64.0 * np.sqrt(err), 1e-6), 1.0) * (hi - lo)
        w2, f2 = brent(prep.smax, max(lo, w - d), min(hi, w + d))
        if f2 > f:
            w, f = w2, f2
    return w, f


def _local_peaks(prep, lo, hi, k=16):
    """Local maxima ``[(σ, ω), ...]`` of σ_max(G(jω)) on a super-level interval [lo, hi].

    One interval can hold several peaks (a dip between them that stays above
    the level), and ω = 0 is a peak when σ falls from it (σ is even in ω, so
    0 is stationary).  A sampled grid (geometric when the interval spans a
    decade or starts at 0) locates them; each interior maximum of the samples
    is polished by Brent's method between its neighbours.  A subgradient
    built from fewer peaks than the active ones misleads the descent (COMPleib
    AC12: σ(0) and a peak at 3.77 rad/s equal to 2e-8, only one of them in
    the piece set, and every start stalled at 1.93–2.16 instead of 0.32).  (Reusing the
    level set's peak for the bracket that holds it, instead of a search there, cost
    AC12's default tune its best start: 0.161 against 0.0831.)
    """
    if lo > 0 and hi / lo < 10:
        g = np.linspace(lo, hi, k)
    else:
        g = np.r_[lo, np.geomspace(max(lo, hi * 1e-6), hi, k - 1)]
    # the samples from the modal form where there is one above _DENSE_N states (they only
    # locate the maxima; every value returned is an exact evaluation)
    sv = prep.screen(g) if prep.n > _DENSE_N else None
    exact = sv is None
    if exact:
        sv = prep.smax_many(g)
    out = []
    if lo == 0.0 and sv[0] >= sv[1]:
        out.append((float(sv[0]) if exact else prep.smax(0.0), 0.0))
    for i in range(1, g.size - 1):
        # a maximum of the samples must stand out of rounding (a flat top — beside a DC
        # peak, say — has sample "maxima" that differ in the 16th digit)
        if (sv[i] >= sv[i - 1] and sv[i] >= sv[i + 1]
                and sv[i] - min(sv[i - 1], sv[i + 1]) > 1e-12 * sv[i]):
            wk, fk = _peak_in(prep, g[i - 1], g[i + 1])
            fi = float(sv[i]) if exact else prep.smax(g[i])
            out.append((fk, wk) if fk >= fi else (fi, float(g[i])))
    if not out:
        wk, fk = _peak_in(prep, lo, hi)
        out.append((fk, wk))
    return out


def _level_set(prep, tol, maxiter=50, tangent_exit=False):
    """Bruinsma–Steinbuch iteration with local polishing; returns (γ_lb, ω, its).

    Step 1 [BS90]: a lower bound from ω = 0, ∞ and the poles' frequencies,
    polished by a local maximisation around the best of them (above 24 states every
    pole frequency is screened on the modal form and the three highest are polished,
    so that the first level is at the norm in the common case).  Step 2: at
    γ = (1 + 2 tol) γ_lb, the imaginary eigenvalues jω_i of the Hamiltonian
    are the frequencies where a singular value of G(jω) equals γ; σ_max > γ
    between consecutive ones, so the best midpoint, polished inside its
    interval, raises the lower bound.  No imaginary eigenvalue ⇒ done; with
    ``tangent_exit`` (:func:`hinfnorm`) also when nothing between the crossings rises above
    the level (a near-tangent pair at the peak that rounding put on the axis: the level
    still bounds the norm, γ ≤ ‖G‖∞ ≤ (1 + 2 tol) γ).  The tuner's values go on to the next
    level there: its line search compares values of neighbouring points, which a bound
    that is only within 2 tol made rise by 3.5e-9 along an accepted step.
    The polishing (Genin, Van Dooren et al. style) usually leaves a single
    Hamiltonian eigenvalue problem to certify the result.
    """
    sD = np.linalg.norm(prep.D, 2) if prep.D.size else 0.0
    if prep.n == 0:
        return sD, 0.0, 0
    poles = prep.poles
    mag = np.abs(poles)
    zeta = np.where(mag > 0, -poles.real / np.maximum(mag, 1e-300), 1.0)
    picked = np.argsort(zeta)[: min(12, zeta.size)]
    cand = [0.0] + list(np.abs(poles[picked].imag)) + list(mag[picked])
    czeta = [0.5] + list(zeta[picked]) * 2          # damping of the pole behind each candidate
    allw = np.r_[np.abs(poles.imag), mag]
    approx = prep.screen(allw) if prep.n > _DENSE_N else None
    if approx is not None:
        # every pole frequency screened through the modal form; the three highest (distinct)
        # polished on it and evaluated exactly: a first bound at the norm in the common case,
        # so that one Hamiltonian eigenproblem certifies it
        allz = np.r_[zeta, zeta]
        picks = []
        for i in np.argsort(approx)[::-1]:
            if approx[i] < 0.5 * approx[picks[0]] if picks else False:
                break         # a peak half as high at its pole's frequency is not the norm
            if allw[i] > 0 and all(abs(allw[i] - allw[j]) > 1e-3 * allw[i] for j in picks):
                picks.append(int(i))
                if len(picks) == 3:
                    break
        lb, wpk = prep.smax(0.0), 0.0
        for i in picks:
            r = min(0.5, 4.0 * allz[i] + 1e-6)
            for wk, fk in ((allw[i], prep.smax(allw[i])),
                           _peak_in(prep, allw[i] * (1 - r), allw[i] * (1 + r))):
                if fk > lb:
                    lb, wpk = fk, wk
        if lb < sD:
            lb, wpk = sD, np.inf
    else:
        vals = prep.smax_many(cand)
        k = int(np.argmax(vals))
        lb, wpk = vals[k], cand[k]
        if lb < sD:
            lb, wpk = sD, np.inf
        elif wpk > 0:
            r = min(0.5, 4.0 * czeta[k] + 1e-6)
            w2, f2 = _peak_in(prep, wpk * (1 - r), wpk * (1 + r))
            if f2 > lb:
                lb, wpk = f2, w2
    if lb == 0.0:
        return 0.0, 0.0, 0
    it = 0
    while it < maxiter:
        it += 1
        gam = (1.0 + 2.0 * tol) * lb
        ev = prep.hamiltonian_eigs(gam)
        w = _imag_axis_freqs(ev)
        if w.size == 0:
            # Before certifying: on a stiff loop the Hamiltonian's crossings can sit far
            # off the axis (COMPleib ROC4's LMI loop, poles -5883 and -0.0118: a crossing
            # at 0.8067 rad/s came out with Re/|λ| = 4e-4, the pencil gives 5e-10, and the
            # norm was certified at the DC value 24.8354 below the peak 24.8424 at 0.578).
            # Midpoints between the nearly imaginary eigenvalues cost one batch of
            # frequency evaluations; any value above the level resumes the iteration.
            # (COMPleib NN6's LMI loop: σ_max within 2e-6 of its peak from 0.12 to 7 rad/s,
            # both crossings with Re/|λ| = 1.6e-2: certified 2e-6 below the norm with 1e-2.)
            w = _imag_axis_freqs(ev, tol=0.1)
            if w.size == 0:
                break
            lo, hi = np.r_[0.0, w[:-1]], w
            mids = 0.5 * (lo + hi)
            vals = prep.smax_many(mids)
            if not np.max(vals) > gam:
                break
        else:
            if w.size > 1:
                lo, hi = w[:-1], w[1:]
            else:
                lo, hi = np.array([0.0]), w
            mids = 0.5 * (lo + hi)
            vals = prep.smax_many(mids)
        k = int(np.argmax(vals))
        if vals[k] <= lb:
            break  # crossings are numerical artefacts at this level: converged
        lb, wpk = vals[k], mids[k]
        w2, f2 = _peak_in(prep, lo[k], hi[k])
        if f2 > lb:
            lb, wpk = f2, w2
        if tangent_exit and lb <= gam:
            # nothing above the level between the crossings: they are a near-tangent pair
            # at the peak that rounding put on the axis, and the level bounds the norm,
            # γ ≤ ‖G‖∞ ≤ gam ≤ (1 + 2 tol) γ (another eigenproblem would say so again)
            break
    return lb, wpk, it


def hinf_peaks_reusing(sys, tol, active_rtol, known=None, value_only=False, known_stable=False):
    """:func:`hinf_peaks`, and the level-set result ``(γ, ω, its)`` to pass back as ``known``.

    With ``known`` from an earlier call on the same matrices (bitwise), the
    result is the one :func:`hinf_peaks` would return, without repeating the
    level-set iteration.  ``value_only``: the level-set value alone (``γ``
    certified to ``tol``, no peak list) — what :func:`hinfnorm` returns.
    ``known_stable``: the caller has decided stability (the tuner).

    Parameters
    ----------
    sys : control.StateSpace, (A, B, C, D) or PreparedSystem
        The system.
    tol, active_rtol : float
        As in :func:`h2hinf.hinf_peaks`.
    known : tuple, optional
        ``(γ, ω, its)`` of an earlier call on the same matrices.
    value_only : bool
        Return the certified value without the peak list.
    known_stable : bool
        The caller has decided stability.

    Returns
    -------
    info : h2hinf.HinfInfo or float
        The peaks (or, with ``value_only``, the value ``γ``).
    known : tuple
        ``(γ, ω, its)`` to pass back.
    """
    prep = sys if isinstance(sys, PreparedSystem) else PreparedSystem(*as_abcd(sys))
    trivial = _hinf_trivial(prep, known_stable)
    if trivial is not None:
        return trivial, None
    if known is None:
        known = _level_set(prep, tol)
    if value_only:
        return HinfInfo(float(known[0]), float(known[1]), [], True, known[2]), known
    return _hinf_info(prep, tol, active_rtol, known, known_stable), known


def hinf_peaks(sys: System, tol: float = 1e-10, active_rtol: float = 1e-6) -> HinfInfo:
    """H∞ norm with every active peak, for subgradient computations.

    Parameters
    ----------
    sys : control.StateSpace or (A, B, C, D)
        Continuous-time system.
    tol : float
        Relative tolerance of the norm: the returned ``gamma`` satisfies
        ``gamma <= ||G||_∞ <= (1 + 2 tol) gamma``.
    active_rtol : float
        Peaks of height ≥ ``(1 - active_rtol) gamma`` are returned.

    Returns
    -------
    HinfInfo
    """
    tol = _check_tol(tol)
    active_rtol = check_float(active_rtol, "active_rtol", low=0.0, high=1.0, high_open=True)
    A, B, C, D = as_abcd(sys)
    prep = PreparedSystem(A, B, C, D)
    return _hinf_info(prep, tol, active_rtol)


def _check_tol(tol):
    """The norms' relative tolerance: a real number in (0, 0.1]."""
    return check_float(tol, "tol", low=0.0, low_open=True, high=0.1)


def hinf_level_decision(prep, level, margin=1e-7, known_stable=False):
    """Decide ``‖G‖∞`` against ``level`` with one Hamiltonian eigenproblem.

    Returns ``-1`` when ``‖G‖∞ < level`` is proved (``σ_max(D) < level`` and no
    imaginary eigenvalue of the Hamiltonian of ``G/level``, ZDG Lemma 4.7),
    ``+1`` when ``σ_max(G(jω)) > (1 + margin)·level`` at an evaluated ω (at 0,
    ∞, or between consecutive crossings, where Bruinsma & Steinbuch's
    iteration would look next; or the system is unstable), and ``0`` when
    neither is shown (e.g. a near-tangent crossing): then compute the norm.
    ``known_stable``: the caller has checked the poles (saves an eigenproblem).
    A line search that only needs ``f(y) ≤ f_max`` thus pays one eigenproblem
    per rejected point instead of a level-set iteration.

    Parameters
    ----------
    prep : PreparedSystem
        The system, prepared once for its repeated evaluations.
    level : float
        The level ``f_max`` tested (``> 0``).
    margin : float
        Relative margin of a "+1" decision.
    known_stable : bool
        The caller has checked the poles.

    Returns
    -------
    int
        ``-1``, ``+1`` or ``0`` as above.
    """
    if prep.m == 0 or prep.p == 0:
        return -1 if level > 0 else 0
    if not known_stable and not prep.stable():
        return 1
    if not level > 0:
        return 0
    sD = np.linalg.norm(prep.D, 2) if prep.D.size else 0.0
    if sD > (1 + margin) * level:
        return 1
    if sD >= level:
        return 0
    if prep.n == 0:
        return -1
    w = _imag_axis_freqs(prep.hamiltonian_eigs(level))
    if w.size == 0:
        return -1
    cand = np.r_[0.0, 0.5 * (w[:-1] + w[1:])]
    if np.max(prep.smax_many(cand)) > (1 + margin) * level:
        return 1
    return 0


def _hinf_trivial(prep, known_stable=False):
    """The result for an empty channel or an unstable system, else None."""
    if prep.m == 0 or prep.p == 0:
        return HinfInfo(0.0, 0.0, [], True, 0)
    if not known_stable and not prep.stable():
        k = int(np.argmax(prep.poles.real))
        return HinfInfo(np.inf, float(abs(prep.poles[k].imag)), [], False, 0)
    return None


def _hinf_info(prep, tol, active_rtol, known=None, known_stable=False):
    trivial = _hinf_trivial(prep, known_stable)
    if trivial is not None:
        return trivial
    # ``known``: the (γ, ω, its) that _level_set returned for this very system
    # (a caller that computed the norm first and asks for the peaks afterwards)
    gamma, omega, it = _level_set(prep, tol) if known is None else known
    peaks = []
    if gamma > 0 and prep.n:
        # Local peaks within active_rtol of the maximum: the level set at
        # (1 - active_rtol) γ brackets each one; maximise inside each bracket.
        sD = np.linalg.norm(prep.D, 2) if prep.D.size else 0.0
        lev = max((1.0 - min(active_rtol, 0.999)) * gamma, sD * (1 + 1e-6))
        w = _imag_axis_freqs(prep.hamiltonian_eigs(lev))
        it += 1
        found = []
        # σ_max is even in ω: when σ(0) is above the level, [0, w_1] is an interval too
        if w.size and prep.smax(0.0) > lev:
            w = np.r_[0.0, w]
        mid_vals = prep.smax_many(0.5 * (w[:-1] + w[1:]))
        for lo, hi, fm in zip(w[:-1], w[1:], mid_vals):
            # above the level by more than rounding: a repeated singular value crosses the
            # level twice at (nearly) the same ω, and the sliver between the two crossings,
            # σ = lev to the last digits, holds no peak (each crossing was a "peak" before)
            if fm > lev * (1 + 1e-12):
                found.extend(_local_peaks(prep, lo, hi))
        if np.isfinite(omega) and not any(abs(wk - omega) <= 1e-6 * max(1, omega) for _, wk in found):
            found.append((gamma, omega))
        if sD >= (1.0 - active_rtol) * gamma:
            found.append((sD, np.inf))
        found.sort(reverse=True)
        if found and found[0][0] > gamma:
            gamma, omega = found[0]
        for fk, wk in found:
            Gk = prep.G(wk)
            U, s, Vh = np.linalg.svd(Gk)
            peaks.append(HinfPeak(float(wk), s, U, Vh.conj().T))
    elif prep.n == 0:
        U, s, Vh = np.linalg.svd(prep.D.astype(complex))
        peaks.append(HinfPeak(0.0, s, U, Vh.conj().T))
    return HinfInfo(float(gamma), float(omega), peaks, True, it)


def hinfnorm(sys: System, tol: float = 1e-10) -> tuple[float, float]:
    r"""H∞ norm of a continuous-time system and a frequency where it is attained.

    .. math:: \|G\|_\infty = \sup_{\omega} \sigma_{\max}(G(j\omega))

    computed by the level-set (Hamiltonian) iteration of Bruinsma & Steinbuch
    (1990): for :math:`\gamma > \sigma_{\max}(D)`, :math:`\gamma` is a
    singular value of :math:`G(j\omega)` iff :math:`j\omega` is an eigenvalue
    of the Hamiltonian of :math:`G/\gamma` (ZDG Lemma 4.7).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, (A, B, C, D) or array
        Continuous-time system; an array is a static gain.
    tol : float, optional
        Relative tolerance: ``gamma <= ||G||_∞ <= (1 + 2 tol) gamma``.

    Returns
    -------
    gamma : float
        The H∞ norm; ``inf`` when ``sys`` is unstable or has poles on the
        imaginary axis (the H∞ space, as MATLAB's ``hinfnorm``).
    omega : float
        Frequency [rad/s] with ``σ_max(G(j omega)) = gamma``; ``inf`` when the
        supremum is the feedthrough at infinite frequency, ``0`` for a static
        gain; for an unstable system the frequency of its rightmost pole.

    Raises
    ------
    UnsupportedSystemError
        For discrete-time or improper systems.

    Examples
    --------
    >>> import control as ct
    >>> gamma, omega = hinfnorm(ct.tf([100], [1, 10, 100]))
    >>> round(gamma, 7), round(omega, 6)
    (1.1547005, 7.071068)
    """
    tol = _check_tol(tol)
    A, B, C, D = as_abcd(sys)
    # the whole computation on one BLAS thread (h2hinf._threads: no BLAS thrashing), the
    # eigendecomposition of A for the stability decision too
    with one_blas_thread(A.shape[0]):
        prep = PreparedSystem(A, B, C, D)
        trivial = _hinf_trivial(prep)
        if trivial is not None:
            return trivial.gamma, trivial.omega
        gamma, omega, _ = _level_set(prep, tol, tangent_exit=True)
    return float(gamma), float(omega)


def h2_gramians(sys, gramians="Q", known_stable=False):
    r"""H2 norm with the Gramians needed for its gradient.

    Parameters
    ----------
    sys : control.StateSpace or (A, B, C, D)
    gramians : {"Q", "PQ", ""}
        Which Gramians to return besides the norm.
    known_stable : bool
        The caller has decided stability (the tuner, from its own spectral
        abscissa): skip the test.

    Returns
    -------
    H2Info
        ``value`` is ``inf`` for an unstable system or a non-zero ``D``.
    """
    check_choice(gramians, "gramians", {"", "P", "Q", "PQ", "QP"})
    A, B, C, D = as_abcd(sys)
    n = A.shape[0]
    if B.shape[1] == 0 or C.shape[0] == 0:
        return H2Info(0.0, np.zeros((n, n)), np.zeros((n, n)), True)
    if n == 0:
        return H2Info(np.inf if np.any(D) else 0.0, np.zeros((0, 0)), np.zeros((0, 0)), True)
    d = balance_states(A, B, C)
    As, Bs, Cs = scale_states(d, A, B, C)
    # the real Schur form of Aᵀ: the stability certificate (a Lyapunov function, one more
    # triangular solve) and the observability Gramian both solve on it; where the
    # certificate decides nothing, the library's eigenvalue test decides
    if not np.all(np.isfinite(As)):
        return H2Info(np.inf, None, None, False)     # (is_hurwitz's verdict on it)
    TZ = sla.schur(As.T, output="real", check_finite=False)
    if not known_stable and not schur_lyapunov_certificate(As, TZ) and \
            not is_hurwitz(As, balanced=True):
        return H2Info(np.inf, None, None, False)
    Qs, T = lyap(As.T, Cs.T, schur=TZ)       # A^T Q + Q A + C^T C = 0
    val2 = float(np.sum((Qs @ Bs) * Bs))
    Ps = None
    if not _gramian_consistent(Qs, val2, scale=float(np.sum(np.abs(Qs) @ np.abs(Bs) * np.abs(Bs)))):
        # an indefinite Gramian (or a negative trace) is no H2 norm: a second opinion from
        # the controllability Gramian, then the frequency integral
        Ps, _ = lyap(As, Bs)
        val2P = float(np.sum((Cs @ Ps) * Cs))
        scaleP = float(np.sum(np.abs(Cs) @ np.abs(Ps) * np.abs(Cs)))
        val2 = val2P if _gramian_consistent(Ps, val2P, scale=scaleP) else \
            _h2_quadrature(As, Bs, Cs) ** 2
    value = np.inf if np.any(D) else np.sqrt(max(val2, 0.0))
    P = Q = None
    if "Q" in gramians:
        Q = Qs / d[:, None] / d[None, :]          # Q = D^-1 Q_s D^-1
    if "P" in gramians:
        if Ps is None:
            Ps, _ = lyap(As, Bs)
        P = d[:, None] * Ps * d[None, :]          # P = D P_s D
    return H2Info(value, P, Q, True)


def _gramian_consistent(X, val2, rtol=1e-8, scale=0.0):
    r"""True when the Gramian ``X`` (a positive semidefinite matrix in exact arithmetic)
    and the trace ``val2`` it gives are what a Gramian can be: ``val2 ≥ −rtol·scale``
    (``scale`` the sum of the trace's terms' magnitudes: a channel that cancels exactly,
    whose value is 0, rounds to either sign) and
    :math:`\lambda_{min}(X) \ge -\text{rtol}\,\lambda_{max}(X)` (rounding only)."""
    if not np.isfinite(val2) or val2 < -rtol * scale:
        return False
    if X.size == 0:
        return True
    if not np.all(np.isfinite(X)):
        return False
    dg = np.diag(X)
    if dg.min() < -rtol * max(dg.max(), 0.0) or (dg.max() <= 0 and np.any(X)):
        return False
    # a Cholesky factorisation of X + rtol·max(diag X)·I proves λ_min(X) > -rtol·max(diag X)
    # ≥ -rtol·λ_max(X) (the common case, ~5× cheaper than the eigenvalues); where it fails,
    # the eigenvalues decide
    try:
        np.linalg.cholesky(X + (rtol * dg.max()) * np.eye(X.shape[0]))
        return True
    except np.linalg.LinAlgError:
        pass
    ev = np.linalg.eigvalsh(X)
    return bool(ev[0] >= -rtol * max(ev[-1], 0.0))


def _h2_quadrature(A, B, C, rtol=1e-9):
    r""":math:`\|G\|_2 = (\tfrac{1}{\pi}\int_0^\infty \|G(j\omega)\|_F^2 d\omega)^{1/2}`
    by adaptive quadrature in :math:`u = \ln\omega`, split at the poles' frequencies and
    half-power points (a stable, strictly proper system), with the analytic tails
    :math:`\|G(0)\|_F^2\,\omega_{lo}` and :math:`\|CB\|_F^2/\omega_{hi}`.

    The route when the Gramians are inconsistent (stiff, badly scaled systems): it forms
    no Gramian.  Warns (:class:`NumericalWarning`) when the quadrature's error estimate
    exceeds ``1e-6`` of the value.
    """
    from scipy.integrate import quad
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    mag = np.abs(lam)
    mag = mag[mag > 0]
    if mag.size == 0:
        mag = np.ones(1)
    pts = set(np.log(mag))
    for z in lam:
        if abs(z.imag) > 0:
            for k in (-10, -1, 0, 1, 10):
                w = abs(z.imag) + k * abs(z.real)
                if w > 0:
                    pts.add(np.log(w))
    lo, hi = np.log(mag.min()) - 14.0, np.log(mag.max()) + 14.0
    edges = sorted(p for p in pts if lo < p < hi)
    edges = [lo] + edges + [hi]
    I = np.eye(n)

    def g2(w):
        try:
            G = C @ np.linalg.solve(1j * w * I - A, B)
        except np.linalg.LinAlgError:
            return np.inf
        return float(np.sum(G.real ** 2 + G.imag ** 2))

    total, err = 0.0, 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                 # the error estimate is checked below
        for a, b in zip(edges[:-1], edges[1:]):
            if b > a:
                v, e = quad(lambda u: g2(np.exp(u)) * np.exp(u), a, b, epsrel=rtol, limit=200)
                total, err = total + v, err + e
    w_lo, w_hi = np.exp(lo), np.exp(hi)
    total += g2(0.0) * w_lo
    total += float(np.sum((C @ B) ** 2)) / w_hi
    if not (np.isfinite(total) and err <= 1e-6 * max(total, 1e-300)):
        warnings.warn(f"h2norm: the Gramians of this stiff system are inconsistent and the "
                      f"frequency integral's error estimate is {err / max(total, 1e-300):.1e} "
                      "relative: the value may be inaccurate", NumericalWarning, stacklevel=4)
    return float(np.sqrt(max(total, 0.0) / np.pi))


def h2norm(sys: System) -> float:
    r"""H2 norm of a continuous-time system.

    .. math:: \|G\|_2 = \sqrt{\operatorname{tr}(B^T Q B)},\qquad
              A^T Q + Q A + C^T C = 0 ,

    the two-sided norm: with a one-sided ASD convention the RMS is ``h2norm/√2``.  Solved in the real Schur basis of the
    diagonally-scaled ``A``.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, (A, B, C, D) or array

    Returns
    -------
    float
        ``inf`` for an unstable system (or poles on the imaginary axis) and
        for a non-zero feedthrough ``D``; ``0`` for an empty system.

    Examples
    --------
    >>> import control as ct
    >>> round(h2norm(ct.tf([1], [1, 1])), 12)
    0.707106781187
    """
    A, B, C, D = as_abcd(sys)
    with one_blas_thread(A.shape[0]):            # (h2hinf._threads: no BLAS thrashing)
        return float(h2_gramians((A, B, C, D), gramians="").value)


def as_frequencies(omega, name="omega"):
    """A 1-D array of real, non-NaN frequencies [rad/s] (``inf`` = the feedthrough)."""
    try:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
    except (TypeError, ValueError):
        raise DimensionError(f"{name} must be a real number or a 1-D sequence of them [rad/s]; "
                             f"got {omega!r}") from None
    if w.ndim != 1:
        raise DimensionError(f"{name} must be 1-D; got shape {w.shape}")
    if np.isnan(w).any():
        raise DimensionError(f"{name} contains NaN")
    return w


def _hessenberg_solve(mH, s, B):
    """``(s_k I + mH)⁻¹ B`` for each ``s_k``, ``mH`` upper Hessenberg: ``(K, n, m)``.

    Gaussian elimination with partial pivoting between the two rows each step touches (the
    only ones with a non-zero in the pivot column), then back substitution, each step one
    array operation over the ``K`` shifts (stored last, so that each is contiguous).
    """
    K, n = s.size, mH.shape[0]
    M = np.repeat(mH[:, :, None], K, axis=2)
    M[np.arange(n), np.arange(n), :] += s[None, :]
    X = np.repeat(B.astype(complex)[:, :, None], K, axis=2)          # (n, m, K)
    for k in range(n - 1):
        # pivot: swap rows k and k+1 where the sub-diagonal entry is the larger
        swap = np.abs(M[k + 1, k]) > np.abs(M[k, k])
        if swap.any():
            a, b = M[k, k:].copy(), M[k + 1, k:].copy()
            M[k, k:], M[k + 1, k:] = np.where(swap, b, a), np.where(swap, a, b)
            a, b = X[k].copy(), X[k + 1].copy()
            X[k], X[k + 1] = np.where(swap, b, a), np.where(swap, a, b)
        piv = M[k, k]
        lk = M[k + 1, k] / np.where(piv == 0, np.finfo(float).tiny, piv)
        M[k + 1, k + 1:] -= lk * M[k, k + 1:]
        X[k + 1] -= lk * X[k]
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            X[k] -= np.einsum("jk,jmk->mk", M[k, k + 1:], X[k + 1:])
        X[k] /= M[k, k]
    return np.moveaxis(X, 2, 0)


def freqresp(sys: System, omega: ArrayLike) -> ComplexArray:
    """Frequency response ``G(jω)`` on a grid, shape ``(len(omega), p, m)``.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, (A, B, C, D) or array
    omega : float or 1-D array_like
        Frequencies [rad/s]; ``inf`` gives ``D``.

    Returns
    -------
    ndarray, complex, shape (len(omega), p, m)
        ``G(jω_k)`` for each frequency.

    Examples
    --------
    >>> import control as ct
    >>> G = freqresp(ct.tf([1], [1, 1]), [0.0, 1.0])
    >>> G.shape, complex(G[1, 0, 0])
    ((2, 1, 1), (0.5-0.5j))
    """
    w = as_frequencies(omega)
    A, B, C, D = as_abcd(sys)
    prep = PreparedSystem(A, B, C, D)
    return prep.G_many(w).reshape(w.size, *D.shape)


def is_stable(sys: System | ArrayLike) -> bool:
    """True when every pole has a strictly negative real part.

    Each computed pole is compared with its own rounding-error bound; poles
    that double precision cannot place are decided in 50-digit arithmetic
    (:func:`h2hinf._stability.is_hurwitz`): right on stiff spectra
    (``diag(-1e-10, -1e6)``) and on ill-conditioned loops alike.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, (A, B, C, D) or array_like
        The system (its poles are the eigenvalues of ``A``; an array is a static gain).

    Returns
    -------
    bool
        True when the system is (strictly) stable.

    Examples
    --------
    >>> import numpy as np
    >>> is_stable((np.diag([-1e-10, -1e6]), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))
    True
    """
    A, B, C, D = as_abcd(sys)
    if A.shape[0] == 0:
        return True
    d = balance_states(A, B, C)
    return is_hurwitz(scale_states(d, A)[0], balanced=True)
