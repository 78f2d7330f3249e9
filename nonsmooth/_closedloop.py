r"""Closed loop as a function of the tunable parameters, and its derivatives.

The controller states are absorbed into an augmented plant so that every
tunable element — ``K = (A_K, B_K, C_K, D_K)`` and the plant blocks ``Δ`` —
sits in one static gain

.. math::
    \hat K = \begin{bmatrix} A_K & 0 & B_K \\ 0 & \Delta & 0 \\ C_K & 0 & D_K \end{bmatrix},
    \qquad [\dot x_K;\ v;\ u] = \hat K\, [x_K;\ r;\ y],

closed around the augmented plant :math:`\bar P` (Apkarian & Noll, IEEE TAC
51(1), 2006, Sec. II).  With :math:`\tilde K = \hat K (I - \bar D_{22}\hat K)^{-1}`
the closed loop is affine in :math:`\tilde K`:

.. math::
    A_{cl} = \bar A + \bar B_2 \tilde K \bar C_2,\;
    B_{cl} = \bar B_1 + \bar B_2 \tilde K \bar D_{21},\;
    C_{cl} = \bar C_1 + \bar D_{12} \tilde K \bar C_2,\;
    D_{cl} = \bar D_{11} + \bar D_{12} \tilde K \bar D_{21},

and :math:`d\tilde K = (I - \hat K\bar D_{22})^{-1}\, d\hat K\, (I - \bar D_{22}\hat K)^{-1}`.
A scalar function with partials :math:`G_A, G_B, G_C, G_D` of the
closed-loop matrices therefore has

.. math::
    \nabla_{\tilde K} = \bar B_2^T G_A \bar C_2^T + \bar B_2^T G_B \bar D_{21}^T
                      + \bar D_{12}^T G_C \bar C_2^T + \bar D_{12}^T G_D \bar D_{21}^T,\quad
    \nabla_{\hat K} = (I - \hat K\bar D_{22})^{-T} \nabla_{\tilde K} (I - \bar D_{22}\hat K)^{-T}.

Derivatives of the goals (in closed-loop matrices):

* H2, :math:`\nu = \sqrt{\operatorname{tr} B^T Q B}`:
  :math:`G_A = QP/\nu,\ G_B = QB/\nu,\ G_C = CP/\nu` (Gramian adjoint);
* H∞, at a peak ω with singular pair (u, v) and :math:`R = (j\omega I - A)^{-1}`:
  :math:`G_A = \mathrm{Re}(R B v u^* C R)^T,\ G_B = \mathrm{Re}(v u^* C R)^T,\
  G_C = \mathrm{Re}(R B v u^*)^T,\ G_D = \mathrm{Re}(v u^*)^T` — one such
  "piece" per active peak and per singular value within the activity
  tolerance, and where two singular values nearly coalesce also the pieces of
  their combinations ``(e_a ± e_b)/√2``, ``(e_a ± i e_b)/√2`` (a polyhedral inner
  approximation of the Clarke subdifferential, :func:`_directions`);
* a function φ(λ) of the closed-loop poles (spectral abscissa φ = Re λ, damping,
  modulus; :meth:`ClosedLoopMap.pole_pieces`), at a simple eigenvalue λ with
  right/left vectors v, w: :math:`G_A = \mathrm{Re}((\varphi_x - i\varphi_y)\, v w^* / (w^* v))^T`;
  of the controller's poles likewise with ``A_K`` for ``A_cl``
  (:meth:`ClosedLoopMap.controller_pole_pieces`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf.typing import ArrayLike

import numpy as np

from h2hinf import ArgumentError, DimensionError
from h2hinf.kernels import PreparedSystem, augment, channel_matrices, static_lft
from h2hinf import Problem

from ._goals import HINF_TOL, goal_pieces, goal_value
from ._pieces import Piece

__all__ = ["Structure", "ClosedLoopMap", "Piece"]


class Structure:
    """Which controller entries are tunable.

    Parameters
    ----------
    order : int
        Controller states (0: static output feedback).
    nu, ny : int
    free : dict, optional
        Boolean masks ``{"A": (k, k), "B": (k, ny), "C": (nu, k), "D": (nu, ny)}``;
        entries marked False keep their start value.  A single ``True``/``False``
        stands for the whole matrix (``{"A": False, "B": False}``: only ``C``, ``D``
        tuned).  Default: all free.
    """

    def __init__(self, order: int, nu: int, ny: int,
                 free: dict[str, ArrayLike] | None = None) -> None:
        if int(order) != order or order < 0:
            raise DimensionError(f"controller order must be a non-negative integer; got {order!r}")
        self.k, self.nu, self.ny = int(order), nu, ny
        shapes = {"A": (self.k, self.k), "B": (self.k, ny), "C": (nu, self.k), "D": (nu, ny)}
        self.masks = {}
        free = {} if free is None else free
        if not isinstance(free, dict):
            raise ArgumentError(f"structure must be a dict of masks keyed 'A', 'B', 'C', 'D'; "
                                f"got {type(free).__name__}")
        unknown = sorted(map(str, set(free) - set(shapes)))
        if unknown:
            raise ArgumentError(f"structure has unknown key(s) {unknown}; the masks are keyed "
                                "'A', 'B', 'C', 'D'")
        for key, shp in shapes.items():
            if key not in free:
                m = np.ones(shp, bool)
            else:
                raw = np.asarray(free[key])
                if raw.dtype != bool and not (np.issubdtype(raw.dtype, np.number)
                                              and np.all(np.isin(raw, (0, 1)))):
                    raise ArgumentError(f"structure mask {key} must be boolean (True = tunable) "
                                        f"or 0/1; got {raw.dtype} values {np.unique(raw)[:4]}")
                m = raw.astype(bool)
                if m.ndim == 0:                      # one flag for the whole matrix
                    m = np.full(shp, bool(m))
            if m.shape != shp:
                raise DimensionError(f"structure mask {key} has shape {m.shape}; expected {shp}")
            self.masks[key] = m
        self.nfree = sum(int(m.sum()) for m in self.masks.values())


class ClosedLoopMap:
    """x ↦ closed-loop matrices and goal values/pieces, with x-gradients.

    ``x = [free controller entries / scale, block parameters]``; the block
    parameters are ``log10 θ`` for log-parameterised blocks.
    """

    def __init__(self, problem, structure, K0, block0=None, scale=None):
        if not isinstance(problem, Problem):
            raise TypeError("ClosedLoopMap needs an h2hinf.Problem")
        self.prob, self.st = problem, structure
        k, nu, ny = structure.k, structure.nu, structure.ny
        pl = problem.block_plant if problem.blocks else problem.plant
        nb = problem.nblock
        self.nb = nb
        self.n, self.k = pl.nx, k
        # augmented plant (controller states absorbed): inputs [w; xk_dot, v, u], outputs
        # [z; xk, r, y]; the controller and the blocks are then one static gain K̂ (Khat)
        (self.Abar, self.B1, self.B2, self.C1, self.C2, self.D11, self.D12, self.D21,
         self.D22) = augment(pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11, pl.D12, pl.D21, pl.D22, k)
        # parameters
        Ak, Bk, Ck, Dk = K0
        self.K0 = {"A": np.array(Ak, float).reshape(k, k), "B": np.array(Bk, float).reshape(k, ny),
                   "C": np.array(Ck, float).reshape(nu, k), "D": np.array(Dk, float).reshape(nu, ny)}
        if scale is None:
            scale = {}
            for key, M in self.K0.items():
                ref = np.max(np.abs(M)) if M.size else 1.0
                ref = ref if ref > 0 else 1.0
                scale[key] = np.maximum(np.abs(M), 1e-3 * ref)
        self.scale = scale
        self.blocks = problem.blocks
        self.block0 = [b.initial for b in self.blocks] if block0 is None else list(block0)
        self.nx_K = structure.nfree
        self.nx_blk = sum(b.size for b in self.blocks)
        self.dim = self.nx_K + self.nx_blk
        lo, hi = [-np.inf] * self.nx_K, [np.inf] * self.nx_K
        for b in self.blocks:
            lo.extend(np.log10(b.lower) if b.log else b.lower)
            hi.extend(np.log10(b.upper) if b.log else b.upper)
        self.lower, self.upper = np.array(lo), np.array(hi)
        fm = problem.fixed_modes
        self.movable_projection = None if fm.R is None else fm.extended(self.n + k)
        self._last = None           # (x bytes, closed loop) of the last closed_loop call
        self._prepared = None       # (closed loop, {channel: PreparedSystem}) of prepared()

    def __getstate__(self):
        # the memos stay behind (a run's result travels back from a worker process)
        return {**self.__dict__, "_last": None, "_prepared": None}

    # -- parameter vector -----------------------------------------------------------
    def x0(self):
        parts = [self.K0[key][self.st.masks[key]] / self.scale[key][self.st.masks[key]] for key in "ABCD"]
        for b, v in zip(self.blocks, self.block0):
            v = b.clip(np.asarray(v, float))
            parts.append(np.log10(v) if b.log else v)
        return np.concatenate(parts) if parts else np.zeros(0)

    def unpack(self, x):
        K = {key: M.copy() for key, M in self.K0.items()}
        i = 0
        for key in "ABCD":
            m = self.st.masks[key]
            c = int(m.sum())
            K[key][m] = x[i:i + c] * self.scale[key][m]
            i += c
        blocks = []
        for b in self.blocks:
            v = x[i:i + b.size]
            blocks.append(10.0 ** v if b.log else v.copy())
            i += b.size
        return K, blocks

    def Khat(self, K, blocks):
        k, nb, nu, ny = self.k, self.nb, self.st.nu, self.st.ny
        Kh = np.zeros((k + nb + nu, k + nb + ny))
        Kh[:k, :k], Kh[:k, k + nb:] = K["A"], K["B"]
        Kh[k + nb:, :k], Kh[k + nb:, k + nb:] = K["C"], K["D"]
        if nb:
            Kh[k:k + nb, k:k + nb] = self.prob.block_matrix(blocks)
        return Kh

    # -- closed loop ----------------------------------------------------------------
    def closed_loop(self, x):
        # the line search evaluates an accepted point twice (value, then pieces): the second
        # call returns the first's closed loop (same object), and so its prepared channels
        key = x.tobytes()
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        out = self._closed_loop(x)
        self._last = (key, out)
        return out

    def _closed_loop(self, x):
        K, blocks = self.unpack(x)
        Kh = self.Khat(K, blocks)
        cl, (L, R, _) = static_lft(self.Abar, self.B1, self.B2, self.C1, self.C2, self.D11,
                                   self.D12, self.D21, self.D22, Kh)
        return cl, (L, R, K, blocks)

    def grad_x(self, GA, GB, GC, GD, aux):
        """Chain rule from closed-loop partials to x."""
        L, R, K, blocks = aux
        GKt = self.B2.T @ GA @ self.C2.T
        if GB is not None:
            GKt = GKt + self.B2.T @ GB @ self.D21.T
        if GC is not None:
            GKt = GKt + self.D12.T @ GC @ self.C2.T
        if GD is not None:
            GKt = GKt + self.D12.T @ GD @ self.D21.T
        GKh = L.T @ GKt @ R.T if L is not None else GKt
        k, nb = self.k, self.nb
        parts = {"A": GKh[:k, :k], "B": GKh[:k, k + nb:], "C": GKh[k + nb:, :k], "D": GKh[k + nb:, k + nb:]}
        g = [parts[key][self.st.masks[key]] * self.scale[key][self.st.masks[key]] for key in "ABCD"]
        i = k
        for b, v in zip(self.blocks, blocks):
            dD = np.diag(GKh[i:i + b.nchannels, i:i + b.nchannels]).reshape(b.copies, b.size).sum(axis=0)
            g.append(dD * v * np.log(10.0) if b.log else dD)
            i += b.nchannels
        return np.concatenate(g) if g else np.zeros(0)

    def channel(self, j, cl):
        return channel_matrices(cl, self.prob.channels[j])

    def prepared(self, j, cl):
        """Channel ``j`` of the closed loop ``cl`` as a :class:`h2hinf.kernels.PreparedSystem`,
        built once per closed loop: the line search's lower-bound test, level decision and
        value of one trial point share one balancing (and its lazy factorisations)."""
        memo = self._prepared
        if memo is None or memo[0] is not cl:       # (memo holds cl: ``is`` is safe)
            memo = self._prepared = (cl, {})
        prep = memo[1].get(j)
        if prep is None:
            prep = memo[1][j] = PreparedSystem(*self.channel(j, cl))
        return prep

    def _lift(self, j, GB, GC, GD, cl):
        """Channel partials → full closed-loop partials (selection and weights)."""
        Acl, Bcl, Ccl, Dcl = cl
        iw, iz, wi, wo = self.prob.channels[j]
        FB = np.zeros_like(Bcl)
        FC = np.zeros_like(Ccl)
        FD = np.zeros_like(Dcl)
        if GB is not None:
            FB[:, iw] = GB * wi[None, :]
        if GC is not None:
            FC[iz, :] = wo[:, None] * GC
        if GD is not None:
            FD[np.ix_(iz, iw)] = wo[:, None] * GD * wi[None, :]
        return FB, FC, FD

    # -- goals ------------------------------------------------------------------------
    def goal_value(self, j, cl, tol=HINF_TOL, level=None):
        """Value of goal j; for an H∞ goal, ``level`` (a dict) receives the level-set result
        that :meth:`goal_pieces` can reuse on the same closed loop (per goal type:
        :func:`nonsmooth._goals.goal_value`)."""
        return goal_value(self.prob.goals[j], self, j, cl, tol, level)

    def goal_pieces(self, j, cl, aux, active_rtol=1e-3, tol=HINF_TOL, known=None):
        """Value and the pieces (value, x-gradient) of goal j (per goal type:
        :func:`nonsmooth._goals.goal_pieces`).

        ``known``: the level-set result of :meth:`goal_value` on the same closed loop."""
        return goal_pieces(self.prob.goals[j], self, j, cl, aux, active_rtol, tol, known)

    def pole_pieces(self, cl, aux, phi, active_abs=0.0):
        r"""``max_i φ(λ_i)`` over the closed-loop poles and its pieces (x-gradients).

        The poles are the movable ones, ``eig(L A_cl R)`` with the problem's fixed modes
        projected out (:func:`h2hinf.fixed_modes`): no parameter moves a fixed mode.

        ``phi(lam) -> (φ, ∂φ/∂Re λ, ∂φ/∂Im λ)`` elementwise.  With
        :math:`d\lambda = w^* dA\, v / (w^* v)` (simple eigenvalue, left/right vectors),
        :math:`d\varphi = \operatorname{Re}((\varphi_x - i\varphi_y)\, d\lambda)`.
        """
        top, active = _eig_function_gradients(self._movable_A(cl[0]), phi, active_abs)
        LR = self.movable_projection
        if LR is not None:          # dλ = w* L dA_cl R v / (w* v): G_A = Lᵀ G_M Rᵀ
            active = [(val, LR[0].T @ GA @ LR[1].T) for val, GA in active]
        return top, [Piece(val, self.grad_x(GA, None, None, None, aux), -1) for val, GA in active]

    def movable_poles(self, Acl):
        """The closed-loop poles the tunable elements move (``eig(A_cl)`` less the
        problem's fixed modes, :attr:`h2hinf.Problem.fixed_modes`)."""
        M = self._movable_A(Acl)
        return np.linalg.eigvals(M) if M.size else np.zeros(0, complex)

    def _movable_A(self, Acl):
        """``L A_cl R`` (``A_cl`` itself without fixed modes)."""
        LR = self.movable_projection
        return Acl if LR is None else LR[0] @ Acl @ LR[1]

    def controller_pole_pieces(self, Ak, phi, active_abs=0.0):
        r"""``max_i φ(λ_i)`` over the controller's poles ``eig(A_K)`` and its pieces.

        As :meth:`pole_pieces`, with :math:`d\lambda = w^* dA_K\, v / (w^* v)`: the
        gradient lives in the tunable entries of ``A_K`` only (zero when ``A_K`` is fixed).
        """
        top, active = _eig_function_gradients(Ak, phi, active_abs)
        mask, sc = self.st.masks["A"], self.scale["A"]
        pieces = []
        for val, GA in active:
            g = np.zeros(self.dim)
            g[:int(mask.sum())] = GA[mask] * sc[mask]
            pieces.append(Piece(val, g, -2))
        return top, pieces

    def abscissa_pieces(self, cl, aux, active_abs=0.0):
        """The spectral abscissa ``max Re λ`` and its pieces."""
        return self.pole_pieces(cl, aux, lambda lam: (lam.real, np.ones(lam.size),
                                                       np.zeros(lam.size)), active_abs)


def _eig_function_gradients(M, phi, active_abs):
    r"""``(max_i φ(λ_i), [(φ(λ_i), ∂φ(λ_i)/∂M)])`` over the active eigenvalues of ``M``.

    With :math:`d\lambda = w^* dM\, v / (w^* v)` (simple eigenvalue, left/right vectors),
    :math:`d\varphi = \operatorname{Re}((\varphi_x - i\varphi_y)\, d\lambda)`, so
    :math:`\partial\varphi/\partial M = \operatorname{Re}((\varphi_x - i\varphi_y)\,
    \bar w v^T / (w^* v))`; eigenvalues within ``active_abs`` of the largest φ are active.
    """
    if M.shape[0] == 0:        # no eigenvalue to place (every pole fixed, a static controller)
        return -np.inf, []
    lam, W, V = _eig_lr(M)
    val, fx, fy = phi(lam)
    top = float(np.max(val))
    out = []
    for i in np.nonzero(val >= top - active_abs)[0]:
        v, w = V[:, i], W[:, i]
        den = np.vdot(w, v)
        if abs(den) < 1e-300:
            continue
        out.append((float(val[i]), np.real((fx[i] - 1j * fy[i]) * np.outer(v, w.conj()) / den).T))
    return top, out


def _eig_lr(A):
    import scipy.linalg as sla
    lam, W, V = sla.eig(A, left=True, right=True)
    return lam, W, V
