r"""Multi-objective output-feedback synthesis by LMIs.

Best read with C. Scherer, P. Gahinet and M. Chilali, "Multiobjective
output-feedback control via LMI optimization", IEEE TAC 42(7), 1997 (SGC97)
at hand; symbols follow it.

Plant (after the loop transformation that removes ``D22``, see
:func:`_undo_d22`), per goal *j* with channel ``w_j → z_j``::

    ẋ   = A x + B_j w_j + B u
    z_j = C_j x + D_j w_j + E_j u
    y   = C x + F_j w_j

Change of variables (SGC97, Sec. IV): with ``X, Y`` symmetric and
``K̂, L̂, M̂, N̂`` free,

.. math::
    \mathbf{A}(v) = \begin{bmatrix} AY + B\hat M & A + B\hat N C \\
                                    \hat K & XA + \hat L C\end{bmatrix},\quad
    \mathbf{B}_j(v) = \begin{bmatrix} B_j + B\hat N F_j \\ XB_j + \hat L F_j\end{bmatrix},

.. math::
    \mathbf{C}_j(v) = \begin{bmatrix} C_jY + E_j\hat M & C_j + E_j\hat N C\end{bmatrix},\quad
    \mathbf{D}_j(v) = D_j + E_j\hat N F_j,\quad
    \mathbf{X}(v) = \begin{bmatrix} Y & I \\ I & X\end{bmatrix} \succ 0 .

H∞ goal (bounded-real lemma with γ² on the output side — the form that stays
exact per goal when one Lyapunov matrix is shared; the symmetric −γI/−γI
form is much more conservative in the multi-objective case):

.. math::
    \begin{bmatrix} \mathbf{A} + \mathbf{A}^T & \mathbf{B}_j & \mathbf{C}_j^T \\
    \mathbf{B}_j^T & -I & \mathbf{D}_j^T \\
    \mathbf{C}_j & \mathbf{D}_j & -\gamma_j^2 I \end{bmatrix} \prec 0 .

H2 goal (needs :math:`\mathbf{D}_j(v) = 0`, imposed as an equality):

.. math::
    \begin{bmatrix} \mathbf{A} + \mathbf{A}^T & \mathbf{B}_j \\ \mathbf{B}_j^T & -I\end{bmatrix} \prec 0,\quad
    \begin{bmatrix} \mathbf{X} & \mathbf{C}_j^T \\ \mathbf{C}_j & Q_j\end{bmatrix} \succ 0,\quad
    \operatorname{tr} Q_j < \nu_j^2 .

One goal and no pole region: ``K̂`` occurs in one LMI only, in the block
``K̂ + (A + B N̂ C)ᵀ``; by the projection lemma that LMI is solvable in ``K̂``
iff its two halves (rows/columns of ``ξ2``, resp. ``ξ1``, deleted) are, so
the SDP carries two LMIs of order ``n + n_w + n_z`` instead of one of order
``2n + n_w + n_z`` and no ``K̂``; ``K̂`` is then recovered in closed form
(:meth:`_LMI._recover_Kh`).  Same optimum, half the solve time at n ≥ 40.

Controller reconstruction: ``N M^T = I - XY`` from an SVD, then (SGC97)
``D_K = N̂``, ``C_K = (M̂ - D_K C Y) M^{-T}``, ``B_K = N^{-1}(L̂ - X B D_K)``,
``A_K = N^{-1}(K̂ - N B_K C Y - X B C_K M^T - X(A + B D_K C)Y) M^{-T}``.

Strict inequalities are imposed with an explicit margin (``≼ -margin·I``);
an optional second solve (``condition=True``) keeps the objective within
``slack`` of its optimum and maximises β in ``[[Y, βI], [βI, X]] ⪰ 0``,
which bounds the eigenvalues of ``XY`` away from 1 and so keeps ``I - XY``
— and the reconstruction — well conditioned.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf.typing import ArrayLike, FloatArray, Signals

import copy
import time
import warnings

import control as ct
import cvxpy as cp
import numpy as np

from h2hinf import (CONSTRAINTS_VIOLATED, INFEASIBLE, INFEASIBLE_INACCURATE, NUMERICAL_ERROR,
                    OPTIMAL, OPTIMAL_INACCURATE, SOLVER_ERROR, UNSTABLE, UNVERIFIED, ArgumentError,
                    BackendMissingError, DimensionError, GoalError, H2HinfError, Problem, SynthesisResult,
                    UnsupportedSystemError, balance_states, scale_states, controller_matrices,
                    hinfnorm, lft_matrices, lyap)
from h2hinf.kernels import channel_matrices, check_float, check_int, h2_riccati_solutions

from ._goals import goal_lmi, goal_lower_bound
from ._regions import DecayRate, Disk, Sector, regions_of
from ._solve import solve


__all__ = ["synthesize", "matched_input_scales"]

def _sym(M):
    return (M + M.T) / 2


class _Scaled:
    """The plant in synthesis coordinates, and the maps back to physical units.

    Four exact changes of variables, none of which changes the problem:

    1. Goals.  Goal *j*'s channel is divided by its scale ``g_j`` (the bound
       of a constraint, an estimate of the optimum for the objective), split
       between its sides: ``B_j, F_j`` by ``√g_0`` (one factor for every
       goal, so that all goals still share one ``(X, Y)``), ``C_j, E_j`` by
       ``g_j/√g_0``, ``D_j`` by ``g_j``.  The SDP sees every goal at a level
       near 1 and, for the objective, input and output blocks of one size
       (dividing the output side alone left ``B_j`` 1e4 times larger than
       ``C_j`` on plants with γ ≈ 1e4, and Clarabel failed in its first
       iteration).
    2. States.  ``x = T x̃`` with ``T`` an anchor (:func:`_balancing_map`:
       the Riccati solutions of the problem, or an earlier LMI's ``X, Y``,
       congruent to one diagonal matrix), so that the LMI's ``X`` and ``Y``
       are both diagonal-dominant and of one size.
    3. Then diagonal balancing of ``(A, [B2, B_j…], [C2; C_j…])`` (powers of
       two), with the goal-normalised blocks.
    4. Signals: ``u = Su ũ``, ``y = Sy ỹ`` so that ``[B2; E_j…]`` has unit
       columns and ``[C2, F_j…]`` unit rows.

    The controller for physical signals is ``K = Su K̃ Sy^{-1}`` (its state
    coordinates are its own: the plant's state map does not enter).  ``W =
    T diag(d)`` maps synthesis states to physical ones: ``X_phys = W^{-T} X W^{-1}``,
    ``Y_phys = W Y Wᵀ``.
    """

    def __init__(self, problem, goal_scales, T=None, scale=True, split=True, input_scales=None):
        P = problem.plant
        A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
        D11, D12, D21 = P.D11, P.D12, P.D21
        n = P.nx
        extra = None
        if not isinstance(scale, (bool, np.bool_)):
            extra = np.asarray(scale, float).ravel()
            if extra.shape != (n,) or not np.all(np.isfinite(extra)) or np.any(extra <= 0):
                raise DimensionError(f"scale: expected True/False or {n} positive finite state "
                                     f"factors; got shape {extra.shape}")
            scale = True
        W = np.eye(n)
        if T is not None and n:
            W = np.asarray(T, float)
            A = np.linalg.solve(W, A @ W)
            B1, B2 = np.linalg.solve(W, B1), np.linalg.solve(W, B2)
            C1, C2 = C1 @ W, C2 @ W
        gs = [float(g) for g in goal_scales]
        self.goal_scale = [1.0 / g for g in gs]
        ch = []
        # split: the input side of every goal by one common factor √g_0, the output side of
        # goal j by g_j/√g_0.  One factor for all inputs keeps the goals' LMIs sharing the
        # same (X, Y): a per-goal input factor a_j (input_scales, times a_j in and 1/a_j out)
        # rescales the shared Lyapunov matrix by a_j² in goal j's LMI only — another
        # sufficient condition, not the same problem (its bound may be higher or lower), so it
        # is asked for (matched_input_scales), never implied
        r0 = np.sqrt(gs[0]) if split else 1.0
        a = np.ones(len(gs)) if input_scales is None else np.asarray(input_scales, float)
        for j, (iw, iz, wi, wo) in enumerate(problem.channels):
            ri, ro = r0 / a[j], gs[j] * a[j] / r0
            ch.append(dict(Bj=B1[:, iw] * wi[None, :] / ri, Cj=wo[:, None] * C1[iz] / ro,
                           Dj=wo[:, None] * D11[np.ix_(iz, iw)] * wi[None, :] / gs[j],
                           Ej=wo[:, None] * D12[iz] / ro, Fj=D21[:, iw] * wi[None, :] / ri))
        if scale and n:
            Bb = [c["Bj"] for c in ch] if split else [B1]
            Cb = [c["Cj"] for c in ch] if split else [C1]
            d = balance_states(A, np.hstack([B2] + Bb), np.vstack([C2] + Cb))
            if extra is not None:
                d = d * extra
        else:
            d = np.ones(n)
        A, B2, C2 = scale_states(d, A, B2, C2)
        for c in ch:
            _, c["Bj"], c["Cj"] = scale_states(d, None, c["Bj"], c["Cj"])
        if scale:
            su = np.linalg.norm(np.vstack([B2] + ([c["Ej"] for c in ch] if split else [D12])), axis=0)
            sy = np.linalg.norm(np.hstack([C2] + ([c["Fj"] for c in ch] if split else [D21])), axis=1)
            su = np.where(su > 0, 1.0 / np.where(su > 0, su, 1.0), 1.0)
            sy = np.where(sy > 0, sy, 1.0)
        else:
            su, sy = np.ones(P.nu), np.ones(P.ny)
        for c in ch:
            c["Ej"], c["Fj"] = c["Ej"] * su[None, :], c["Fj"] / sy[:, None]
        self.su, self.sy = su, sy
        self.A, self.B2, self.C2 = A, B2 * su[None, :], C2 / sy[:, None]
        self.D22 = P.D22 * su[None, :] / sy[:, None]
        self.n, self.nu, self.ny = n, P.nu, P.ny
        self.channels = ch
        self.W = W * d[None, :]

    def physical_controller(self, Ak, Bk, Ck, Dk):
        """Undo the signal scaling: K = Su K̃ Sy^{-1}."""
        return (Ak, Bk / self.sy[None, :], self.su[:, None] * Ck,
                self.su[:, None] * Dk / self.sy[None, :])

    def physical_lyapunov(self, X, Y):
        """``X, Y`` of the LMI in the plant's own state coordinates."""
        Wi = np.linalg.inv(self.W)
        return _sym(Wi.T @ X @ Wi), _sym(self.W @ Y @ self.W.T)


def _balancing_map(Q, P, floor=1e-14):
    r"""``T`` with :math:`T^T Q T = T^{-1} P T^{-T} = \Sigma` diagonal.

    ``Q`` transforms like an observability matrix, ``P`` like a controllability
    matrix (the LMI's ``X`` and ``Y``; the control and filter Riccati
    solutions).  Square-root balancing: ``P = R Rᵀ``, ``Rᵀ Q R = U Σ² Uᵀ``,
    ``T = R U Σ^{-1/2}``; eigenvalues below ``floor`` times the largest are
    raised to it (a singular ``Q`` or ``P`` — states that no goal sees, or
    that no disturbance excites — still gives an invertible ``T``).
    Returns ``(T, σ)``.
    """
    Q, P = _sym(np.asarray(Q, float)), _sym(np.asarray(P, float))
    w, V = np.linalg.eigh(P)
    if not np.all(np.isfinite(w)) or w[-1] <= 0:
        raise np.linalg.LinAlgError("controllability-type matrix is not positive")
    R = V * np.sqrt(np.maximum(w, floor * w[-1]))[None, :]
    s2, U = np.linalg.eigh(_sym(R.T @ Q @ R))
    if not np.all(np.isfinite(s2)) or s2[-1] <= 0:
        raise np.linalg.LinAlgError("observability-type matrix is not positive")
    sig = np.sqrt(np.maximum(s2, floor ** 2 * s2[-1]))
    return R @ U / np.sqrt(sig)[None, :], sig


def _riccati_anchor(problem, goal_scales, reg=1e-8):
    r"""State map from the H2 Riccati solutions of all goals' normalised channels.

    LQG balancing (Jonckheere & Silverman, IEEE TAC 28(10), 1983): with the
    control and filter Riccati solutions :math:`X_2, Y_2` of the plant whose
    disturbance and performance channels are every goal's, scaled as
    :class:`_Scaled` scales them, ``T`` makes :math:`T^T X_2 T = T^{-1} Y_2
    T^{-T} = \Sigma`.  At a level γ the LMI's ``Y`` is close to
    :math:`\gamma X_\infty^{-1}` and ``X`` to :math:`\gamma Y_\infty^{-1}`
    (Gahinet & Apkarian 1994, Sec. 5), both diagonal in the H2-balanced basis
    when the H2 and H∞ solutions are alike: the SDP then solves for ``X, Y``
    of one size instead of matrices whose entries span the realisation's
    conditioning.  Singular problems (``D12``, ``D21`` rank deficient) are
    regularised by ``reg`` relative to the control and measurement blocks;
    the anchor is a choice of coordinates only, so any invertible ``T`` is
    exact.  Returns ``None`` where a Riccati equation has no solution.
    """
    P = problem.plant
    if P.nx == 0:
        return None
    S = _Scaled(problem, goal_scales, None, True)
    A, B2, C2 = S.A, S.B2, S.C2
    B1 = np.hstack([c["Bj"] for c in S.channels])
    C1 = np.vstack([c["Cj"] for c in S.channels])
    F = np.hstack([c["Fj"] for c in S.channels])
    Ec = [c["Ej"] for c in S.channels]
    # the disturbance channels of all goals side by side: D12 rows follow C1's, D21 columns B1's
    D12 = np.vstack(Ec)
    try:
        X2, Y2, _, _ = h2_riccati_solutions(A, B1, B2, C1, C2, D12, F, reg)
        T, _ = _balancing_map(X2, Y2)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(T)):
        return None
    return S.W @ T


def _lmi_anchor(X, Y):
    """State map that balances an earlier solve's ``X, Y`` (physical coordinates)."""
    try:
        T, _ = _balancing_map(X, Y)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return T if np.all(np.isfinite(T)) else None


def _closed_loop_anchor(problem, K, goal_scales, input_scales=None):
    r"""``(X0, Y0)`` from the closed loop of a verified controller ``K``.

    The controllability Gramian ``P`` of ``lft(P, K)`` driven by every goal's
    normalised inputs is the H2 certificate of that loop (SGC97, Sec. III):
    :math:`Y_0 = P_{11}`, :math:`X_0 = (P^{-1})_{11} = (P_{11} - P_{12}P_{22}^{-1}P_{21})^{-1}`
    (regularised at 1e-12 of its largest eigenvalue).  Where an inaccurate
    solve's own ``(X, Y)`` is a poor anchor (a loose certificate far above its controller's
    value, from which an anchored refinement may fail), the certificate of the
    controller it produced is consistent by construction.  Returns ``None``
    when the loop is unstable or a Lyapunov solve fails.
    """
    Acl, Bcl, _, _ = lft_matrices(problem.plant, *controller_matrices(K, problem.ncon,
                                                                      problem.nmeas))
    n = problem.plant.nx
    if not n:
        return None
    r0 = np.sqrt(goal_scales[0])
    a = np.ones(len(problem.channels)) if input_scales is None else input_scales
    Bw = np.hstack([Bcl[:, iw] * (a[j] * wi[None, :] / r0)
                    for j, (iw, _, wi, _) in enumerate(problem.channels)])
    try:
        with np.errstate(all="ignore"):
            d = balance_states(Acl, Bw, np.eye(Acl.shape[0])[:1])
            As, Bs, _ = scale_states(d, Acl, Bw)
            Ps, _ = lyap(As, Bs)
        Ps = _sym(Ps)
        w, V = np.linalg.eigh(Ps)
        if not np.all(np.isfinite(w)) or w[-1] <= 0:
            return None
        Ps = (V * np.maximum(w, 1e-12 * w[-1])[None, :]) @ V.T
        P = d[:, None] * Ps * d[None, :]
        Y0 = _sym(P[:n, :n])
        X0 = _sym(np.linalg.inv(Y0 - P[:n, n:] @ np.linalg.solve(P[n:, n:], P[n:, :n])))
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not (np.all(np.isfinite(X0)) and np.all(np.isfinite(Y0))):
        return None
    return X0, Y0


def matched_input_scales(problem: Problem, tol: float = 1e-9) -> FloatArray:
    r"""Per-goal input factors ``a_j`` that give a constraint the objective's own inputs.

    Goal *j* enters the LMI as the channel :math:`(a_j B_j, C_j / a_j, D_j)`
    (and ``a_j F_j``, ``E_j / a_j``): the same transfer function for every
    :math:`a_j > 0`, so each choice is a sufficient condition and the bounds
    stay certificates, but with the Lyapunov pair shared the conservatism
    depends on it (the goal-*j* LMI at :math:`a_j` is the one at 1 with the
    shared closed-loop Lyapunov matrix :math:`P` replaced by :math:`a_j^2 P`).
    Where every input column of goal *j*, :math:`[B_1; D_{21}]` with its
    weight, is parallel to an input column of the objective (the disturbance
    ``d`` of a sensitivity constraint, entering ``y`` where the sensing noise
    enters, at another size), :math:`a_j` is their norm ratio: both goals'
    certificates are then driven by the same input.  Parallel columns stay
    parallel under any change of state coordinates, so the factor is
    coordinate-free.  ``a_j = 1`` elsewhere (and for the objective).

    For example a sensitivity constraint driven by an input ``d`` [m] that enters the
    measurement beside a sensing noise of size ``ε`` gets ``a = ε``: its LMI block is then
    of the objective's size, not decades away from it.

    Parameters
    ----------
    problem : h2hinf.Problem
        The problem.
    tol : float
        Relative tolerance of "parallel" (columns) and of "one ratio" (all of a goal's columns).

    Returns
    -------
    ndarray, shape (len(problem.goals),)
        The factors ``a_j`` (``synthesize(..., input_scales=a)``).
    """
    P = problem.plant
    cols = np.vstack([P.B1, P.D21])
    iw0, _, wi0, _ = problem.channels[0]
    obj = cols[:, iw0] * wi0[None, :]
    on = np.linalg.norm(obj, axis=0)
    a = np.ones(len(problem.channels))
    for j, (iw, _, wi, _) in enumerate(problem.channels[1:], start=1):
        cj = cols[:, iw] * wi[None, :]
        ratios: list[float] = []
        for c in cj.T:
            cn = np.linalg.norm(c)
            if cn == 0:
                continue
            r = None
            for o, n_o in zip(obj.T, on):
                if n_o > 0 and min(np.linalg.norm(c / cn - o / n_o),
                                   np.linalg.norm(c / cn + o / n_o)) <= tol:
                    r = n_o / cn
                    break
            if r is None:
                ratios = []
                break
            ratios.append(r)
        if ratios and max(ratios) <= min(ratios) * (1 + tol):
            a[j] = float(np.sqrt(max(ratios) * min(ratios)))
    return a


def _input_scales(problem, input_scales):
    """The per-goal input factors of :func:`synthesize` (``None``: all ones)."""
    n = len(problem.goals)
    if input_scales is None or (isinstance(input_scales, str) and input_scales == "none"):
        return None
    if isinstance(input_scales, str):
        if input_scales != "matched":
            raise ArgumentError(f"input_scales must be 'matched', 'none', None or {n} positive "
                                f"factors; got {input_scales!r}")
        a = matched_input_scales(problem)
    else:
        a = np.asarray(input_scales, float).ravel()
        if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise DimensionError(f"input_scales: expected {n} positive finite factors (one per "
                                 f"goal); got {input_scales!r}")
    return None if np.all(a == 1.0) else a


def _objective_estimate(problem, reg=1e-8):
    """Cheap estimate of the objective's optimum: its value under an H2 controller.

    The controller is the (regularised) H2 Riccati design on the objective's
    own channel — an upper bound of the full-order H∞ optimum, used only to scale the
    goals — or ``1.0`` where that design fails or does not stabilise.
    """
    P = problem.plant
    iw, iz, wi, wo = problem.channels[0]
    if P.nx == 0:
        return 1.0
    d = balance_states(P.A, P.B, P.C)
    A, (B1, B2), (C1, C2) = scale_states(d, P.A, (P.B1[:, iw] * wi[None, :], P.B2),
                                         (wo[:, None] * P.C1[iz], P.C2))
    D12, D21 = wo[:, None] * P.D12[iz], P.D21[:, iw] * wi[None, :]
    su = np.linalg.norm(np.vstack([B2, D12]), axis=0)
    sy = np.linalg.norm(np.hstack([C2, D21]), axis=1)
    su = np.where(su > 0, 1.0 / np.where(su > 0, su, 1.0), 1.0)
    sy = np.where(sy > 0, 1.0 / np.where(sy > 0, sy, 1.0), 1.0)
    B2, D12 = B2 * su[None, :], D12 * su[None, :]
    C2, D21 = C2 * sy[:, None], D21 * sy[:, None]
    try:
        X, Y, R1, R2 = h2_riccati_solutions(A, B1, B2, C1, C2, D12, D21, reg)
        Fc = -np.linalg.solve(R1, B2.T @ X + D12.T @ C1)
        Lf = -np.linalg.solve(R2, (Y @ C2.T + B1 @ D21.T).T).T
    except (np.linalg.LinAlgError, ValueError):
        return 1.0
    D22 = P.D22 * su[None, :] * sy[:, None]
    Ak = A + B2 @ Fc + Lf @ C2 + Lf @ D22 @ Fc
    # u = Su ũ, ỹ = Sy y:  K = Su K̃ Sy
    K = (Ak, -Lf * sy[None, :], su[:, None] * Fc, np.zeros((P.nu, P.ny)))
    if not all(np.all(np.isfinite(M)) for M in K):
        return 1.0
    try:
        ev = problem.evaluate(ct.StateSpace(*K, remove_useless_states=False), tol=1e-6)
    except Exception:  # an ill-posed or singular loop: no estimate
        return 1.0
    v = ev["values"][0]
    if not ev["stable"] or not np.isfinite(v) or v <= 0:
        if ev["stable"] and problem.goals[0].needs_zero_feedthrough:
            # an uncancelled feedthrough (Dk = 0): the H∞ norm of the channel instead
            ch = problem.goal_channels(ct.StateSpace(*K, remove_useless_states=False))[0]
            v = hinfnorm(ch, tol=1e-6)[0]
            return float(v) if np.isfinite(v) and v > 0 else 1.0
        return 1.0
    return float(v)


def _undo_d22(Ak, Bk, Ck, Dk, D22):
    """Controller for the plant with ``D22`` from the one designed without it.

    The design uses ``y0 = y - D22 u``; ``K = K̃ (I + D22 K̃)^{-1}`` closes
    ``u = K̃ (y - D22 u)``.
    """
    if not np.any(D22):
        return Ak, Bk, Ck, Dk
    Mi = np.linalg.inv(np.eye(Dk.shape[0]) + Dk @ D22)
    return (Ak - Bk @ D22 @ Mi @ Ck, Bk - Bk @ D22 @ Mi @ Dk, Mi @ Ck, Mi @ Dk)


class _LMI:
    r"""CVXPY model of the SGC97 conditions for the scaled plant.

    ``dx, dy`` (positive vectors, default ones) solve for the variables of the
    congruence :math:`\mathrm{diag}(D_y^{-1}, D_x^{-1}, I)` of every LMI:
    :math:`\tilde X = D_x^{-1} X D_x^{-1}`, :math:`\tilde Y = D_y^{-1} Y D_y^{-1}`,
    :math:`\tilde L = D_x^{-1}\hat L`, :math:`\tilde M = \hat M D_y^{-1}`,
    :math:`\tilde K = D_x^{-1}\hat K D_y^{-1}` — the ξ1 (``Y``) rows in the
    coordinates ``x = D_y x̃`` and the ξ2 (``X``) rows in ``x = D_x^{-1} x̃``,
    with :math:`J = D_y^{-1} D_x^{-1}` in place of ``I`` in
    :math:`\mathbf{X}(v) = [[\tilde Y, J], [J, \tilde X]]`.  With ``dx, dy``
    the square roots of an earlier solution's diagonals (``X ≈ D_x², Y ≈
    D_y²``) the SDP solves for O(1) corrections ``X̃ ≈ Ỹ ≈ I`` of it, however
    far apart the scales of ``X`` and ``Y`` are: ``λ(XY)`` is coordinate-free
    (1e15 on python-control's robust_siso design 2), so no single state basis
    makes both well scaled, but two congruences, one per side, do.
    ``values`` returns the variables of the original LMI.
    """

    def __init__(self, S, goals, regions, margin, max_norm, active=None, eliminate=True,
                 dx=None, dy=None):
        margin, m_xx = _margins(margin)
        n, nu, ny = S.n, S.nu, S.ny
        dx = np.ones(n) if dx is None else np.asarray(dx, float)
        dy = np.ones(n) if dy is None else np.asarray(dy, float)
        self.dx, self.dy = dx, dy
        active = range(len(goals)) if active is None else active
        # K̂ occurs only in the (ξ2, ξ1) block of A(v) + A(v)ᵀ; when a single LMI
        # contains A(v) (one goal, no pole region) it is eliminated: that LMI splits
        # into its ξ1- and ξ2-halves and K̂ is recovered in closed form (_recover_Kh)
        self.eliminate_K = eliminate and len(active) == 1 and not regions
        self.X = cp.Variable((n, n), symmetric=True, name="X")
        self.Y = cp.Variable((n, n), symmetric=True, name="Y")
        self.Kh = None if self.eliminate_K else cp.Variable((n, n), name="K_hat")
        self.Lh = cp.Variable((n, ny), name="L_hat")
        self.Mh = cp.Variable((nu, n), name="M_hat")
        # N̂ on the affine set {N : D_j + E_j N F_j = 0 for every H2 goal} (SGC97, eq. (27)):
        # N̂ = N0 + reshape(Z θ), so the feedthrough conditions are met exactly and the SDP
        # has no equality constraints (some interior-point codes split free variables of
        # equalities, which leaves the problem without an interior)
        N0, Z = _feedthrough_subspace(S, goals, active)
        self.N0, self.Zn = N0, Z
        if Z.shape[1]:
            self.theta = cp.Variable(Z.shape[1], name="theta_N")
            self.Nh = N0 + cp.reshape(Z @ self.theta, (nu, ny), order="F")
        else:
            self.theta = None
            self.Nh = cp.Constant(N0)
        X, Y, Kh, Lh, Mh, Nh = self.X, self.Y, self.Kh, self.Lh, self.Mh, self.Nh
        A, B, C = S.A, S.B2, S.C2
        # side data: A_y = D_y⁻¹ A D_y, B_y = D_y⁻¹ B (ξ1 rows); A_x = D_x A D_x⁻¹,
        # C_x = C D_x⁻¹ (ξ2 rows); J = D_y⁻¹ D_x⁻¹ (plain SGC97: all ones, J = I)
        Ay, By, _ = scale_states(dy, A, B)
        Ax, Cx = A * dx[:, None] / dx[None, :], C / dx[None, :]
        J = np.diag(1.0 / (dx * dy))
        self.J = J
        self._side = (Ay, By, Ax, Cx, J)
        I = np.eye(n)
        XX = cp.bmat([[Y, J], [J, X]])
        AA = None if self.eliminate_K else cp.bmat([[Ay @ Y + By @ Mh, J @ Ax + By @ Nh @ Cx],
                                                    [Kh, X @ Ax + Lh @ Cx]])
        self.AA, self.XX = AA, XX
        self.t = cp.Variable(nonneg=True, name="t0")       # objective: γ0² or ν0²
        cons = [_sym(XX) >> m_xx * np.eye(2 * n)]        # first: replaced in the conditioning solve
        if max_norm is not None:
            cons += [X << max_norm * I, Y << max_norm * I]
        self.goal_cons = []
        self.S, self.goals, self.active = S, goals, list(active)
        for j in active:
            ch = S.channels[j]
            Bj, Cj, Dj, Ej, Fj = ch["Bj"], ch["Cj"], ch["Dj"], ch["Ej"], ch["Fj"]
            bound2 = self.t if j == 0 else 1.0
            # ξ1 and ξ2 parts of B_j(v) (rows) and C_j(v) (columns), each in its side's data
            Bjy, Bjx = Bj / dy[:, None], Bj * dx[:, None]
            Cjy, Cjx = Cj * dy[None, :], Cj / dx[None, :]
            B1h, B2h = Bjy + By @ Nh @ Fj, X @ Bjx + Lh @ Fj
            C1h, C2h = Cjy @ Y + Ej @ Mh, Cjx + Ej @ Nh @ Cx
            # the goal LMI is [[A(v) + A(v)ᵀ, [M1r; M2r]], [·, Mrr]] ≺ 0, its border the
            # goal type's (lmi._goals.goal_lmi)
            M1r, M2r, Mrr, extra = goal_lmi(goals[j], B1h, B2h, C1h, C2h, Dj + Ej @ Nh @ Fj,
                                            XX, bound2, margin, j)
            if self.eliminate_K:
                cj = self._split_goal(M1r, M2r, Mrr, margin)
            else:
                Mr = cp.vstack([M1r, M2r])
                M = cp.bmat([[AA + AA.T, Mr], [Mr.T, Mrr]])
                cj = [_sym(M) << -margin * np.eye(M.shape[0])]
            cj += extra
            self.goal_cons.append(cj)
            cons += cj
        for reg in regions:
            R = reg.lmi(AA, XX)
            cons.append(_sym(R) << -margin * np.eye(R.shape[0]))
        self.constraints = cons

    def _split_goal(self, M1r, M2r, Mrr, margin):
        """The goal's LMI without K̂: its ξ1-half and its ξ2-half (projection lemma).

        In coordinates ``(ξ1, ξ2, r)``, ``r`` = ``(w, z)`` (H∞) or ``w`` (H2), the
        goal LMI is ``[[M11, M21ᵀ, M1r], [M21, M22, M2r], [Mr1, Mr2, Mrr]] ≺ 0`` with
        ``M21 = K̂ + (A + B N̂ C)ᵀ`` the only place of K̂.  It has a solution K̂ iff
        ``[[M11, M1r], [Mr1, Mrr]] ≺ 0`` and ``[[M22, M2r], [Mr2, Mrr]] ≺ 0``.  Two
        LMIs of order ``n + n_r`` replace one of order ``2n + n_r`` and the ``n²``
        entries of K̂ leave the SDP: on seeded random plants (H∞, one goal) one
        Clarabel solve took 14 s instead of 30 s at n = 40, 64 s instead of 112 s at n = 50.
        """
        X, Y, Lh, Mh, Nh = self.X, self.Y, self.Lh, self.Mh, self.Nh
        Ay, By, Ax, Cx, J = self._side
        M11, M22 = Ay @ Y + By @ Mh, X @ Ax + Lh @ Cx
        # kept for _recover_Kh: the blocks it needs, and A + B N̂ C of M21 = K̂ + (A + B N̂ C)ᵀ
        self._blocks = (M1r, M2r, Mrr, J @ Ax + By @ Nh @ Cx)
        halves = [cp.bmat([[M + M.T, Mr], [Mr.T, Mrr]]) for M, Mr in ((M11, M1r), (M22, M2r))]
        return [_sym(H) << -margin * np.eye(H.shape[0]) for H in halves]

    def values(self):
        """The variables of the unscaled SGC97 LMI (``X = D_x X̃ D_x``, …)."""
        v = {k: np.asarray(getattr(self, k).value, float) for k in ("X", "Y", "Lh", "Mh")}
        v["Nh"] = np.asarray(self.Nh.value, float).reshape(self.N0.shape)
        Kt = self._recover_Kh(v) if self.eliminate_K else np.asarray(self.Kh.value, float)
        dx, dy = self.dx, self.dy
        v["X"] = dx[:, None] * v["X"] * dx[None, :]
        v["Y"] = dy[:, None] * v["Y"] * dy[None, :]
        v["Lh"] = dx[:, None] * v["Lh"]
        v["Mh"] = v["Mh"] * dy[None, :]
        v["Kh"] = dx[:, None] * Kt * dy[None, :]
        return v

    def _recover_Kh(self, v):
        """K̂ that makes the full goal LMI negative given its two halves (see _split_goal).

        ``M21 = M2r Mrr⁻¹ Mr1`` cancels the off-diagonal block of the Schur
        complement with respect to ``Mrr ≺ 0``, which leaves the two halves'
        Schur complements on the diagonal — both negative definite.
        """
        M1r, M2r, Mrr, ANC = (np.atleast_2d(np.asarray(e.value, float)) for e in self._blocks)
        return M2r @ np.linalg.solve(Mrr, M1r.T) - ANC.T


def _feedthrough_subspace(S, goals, active=None):
    """``N0, Z`` with ``{N : D_j + E_j N F_j = 0, H2 goals j} = {N0 + vec⁻¹(Z θ)}``.

    ``vec(E N F) = (Fᵀ ⊗ E) vec N``; ``N0`` is the least-squares solution and
    ``Z`` an orthonormal basis of the null space (SVD, rank at ``1e-12·σ_max``).
    Without H2 goals ``Z = I``.  An inconsistent system (no ``N`` cancels the
    feedthrough) leaves ``N0`` with a residual; the goal check reports it.
    """
    nu, ny = S.nu, S.ny
    active = range(len(goals)) if active is None else active
    rows, rhs = [], []
    for j in active:
        ch = S.channels[j]
        if goals[j].needs_zero_feedthrough and (np.any(ch["Dj"]) or (np.any(ch["Ej"]) and np.any(ch["Fj"]))):
            rows.append(np.kron(ch["Fj"].T, ch["Ej"]))
            rhs.append(-ch["Dj"].ravel(order="F"))
    if not rows:
        return np.zeros((nu, ny)), np.eye(nu * ny)
    Mat, b = np.vstack(rows), np.concatenate(rhs)
    U, s, Vt = np.linalg.svd(Mat)
    r = int(np.sum(s > 1e-12 * s[0])) if s.size and s[0] > 0 else 0
    x0 = Vt[:r].T @ ((U[:, :r].T @ b) / s[:r]) if r else np.zeros(nu * ny)
    return x0.reshape((nu, ny), order="F"), Vt[r:].T


def _margins(margin):
    """``(goal margin, coupling margin)`` from a float or a pair."""
    if np.ndim(margin) == 0:
        return float(margin), float(margin)
    m_goal, m_xx = (float(m) for m in margin)
    return m_goal, m_xx


def _project_feedthrough(S, goals, Nh):
    """Project ``N̂`` onto ``{N : D_j + E_j N F_j = 0}`` for every H2 goal.

    ``N̂`` is built on that set (:func:`_feedthrough_subspace`); the solver's
    ``θ`` and the affine map leave rounding the H2 norm must not see.
    Orthogonal projection onto ``{N0 + vec⁻¹(Z θ)}``, tiny entries zeroed.
    """
    if not any(g.needs_zero_feedthrough for g in goals):
        return Nh
    N0, Z = _feedthrough_subspace(S, goals)
    x0, x = N0.ravel(order="F"), Nh.ravel(order="F")
    x = x0 + Z @ (Z.T @ (x - x0))
    x[np.abs(x) <= 1e-13 * max(1.0, np.max(np.abs(x)))] = 0.0
    return x.reshape(Nh.shape, order="F")


def _reconstruct(S, v, how="svd"):
    r"""Controller matrices from the LMI variables (SGC97, Sec. IV).

    The change of variables (SGC97, eq. (27)) with any factorisation
    :math:`N M^T = I - XY`:

    .. math::
        \hat K = N A_K M^T + N B_K C_2 Y + X B_2 C_K M^T + X (A + B_2 D_K C_2) Y,\quad
        \hat L = N B_K + X B_2 D_K,\quad \hat M = C_K M^T + D_K C_2 Y,\quad
        \hat N = D_K,

    solved for :math:`(A_K, B_K, C_K, D_K)`.  ``how="svd"`` factors :math:`I - XY` by
    its SVD in the solve's coordinates; ``how="balanced"`` first changes the plant's
    state coordinates, :math:`x = T\tilde x`, to those where :math:`\tilde X = T^T X T`
    and :math:`\tilde Y = T^{-1} Y T^{-T}` are one diagonal :math:`\Sigma` (the LMI
    is invariant: :math:`\hat K \to T^T \hat K T^{-T}`, :math:`\hat L \to T^T \hat L`,
    :math:`\hat M \to \hat M T^{-T}`), where :math:`I - \tilde X\tilde Y =
    I - \Sigma^2` is diagonal and its condition number is the pair's own, not that of
    the coordinates.  Returns ``((Ak, Bk, Ck, Dk), cond(I - XY))``.
    """
    X, Y, Kh, Lh, Mh, Nh = (v[k] for k in ("X", "Y", "Kh", "Lh", "Mh", "Nh"))
    X, Y = (X + X.T) / 2, (Y + Y.T) / 2
    n = S.n
    A, B, C = S.A, S.B2, S.C2
    if how == "balanced" and n:
        return _reconstruct_balanced(A, B, C, X, Y, Kh, Lh, Mh, Nh)
    U, s, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    cond = s[0] / s[-1] if s[-1] > 0 else np.inf
    rs = np.sqrt(s)
    N, Mt = U * rs[None, :], rs[:, None] * Vt        # N M^T = I - XY
    Ninv = (U / rs[None, :]).T                       # S^-1/2 U^T
    MtInv = Vt.T / rs[None, :]                       # (M^T)^-1 = V S^-1/2
    Dk = Nh
    Ck = (Mh - Dk @ C @ Y) @ MtInv
    Bk = Ninv @ (Lh - X @ B @ Dk)
    Ak = Ninv @ (Kh - N @ Bk @ C @ Y - X @ B @ Ck @ Mt - X @ (A + B @ Dk @ C) @ Y) @ MtInv
    return (Ak, Bk, Ck, Dk), cond


def _reconstruct_balanced(A, B, C, X, Y, Kh, Lh, Mh, Nh):
    """:func:`_reconstruct` in the coordinates where ``X`` and ``Y`` are one diagonal."""
    lx, Vx = np.linalg.eigh(X)
    R = np.sqrt(np.maximum(lx, np.finfo(float).tiny))[:, None] * Vx.T     # X = RᵀR
    l2, U = np.linalg.eigh(_sym(R @ Y @ R.T))                                # = U Σ² Uᵀ
    sig = np.sqrt(np.maximum(l2, np.finfo(float).tiny))
    rs = np.sqrt(sig)
    T = np.linalg.solve(R, U * rs[None, :])             # T = R⁻¹ U Σ^½: TᵀXT = Σ
    Ti = (U / rs[None, :]).T @ R                        # T⁻¹ = Σ^-½ Uᵀ R: T⁻¹YT⁻ᵀ = Σ
    At, Bt, Ct = Ti @ A @ T, Ti @ B, C @ T
    Kt, Lt, Mt = T.T @ Kh @ Ti.T, T.T @ Lh, Mh @ Ti.T
    e = 1.0 - sig ** 2                                  # I - X̃Ỹ = diag(e) = N Mᵀ
    ae = np.abs(e)
    cond = ae.max() / ae.min() if ae.min() > 0 else np.inf
    d1 = np.sqrt(ae)                                    # N = diag(d1), Mᵀ = diag(d2)
    d2 = np.sign(e) * d1
    Dk = Nh
    Ck = (Mt - Dk @ Ct * sig[None, :]) / d2[None, :]
    Bk = (Lt - sig[:, None] * (Bt @ Dk)) / d1[:, None]
    Ak = (Kt - d1[:, None] * (Bk @ Ct) * sig[None, :] - sig[:, None] * (Bt @ Ck) * d2[None, :]
          - sig[:, None] * (At + Bt @ Dk @ Ct) * sig[None, :]) / d1[:, None] / d2[None, :]
    return (Ak, Bk, Ck, Dk), cond


def riccati_state_scaling(problem: Problem, iw: Signals, iz: Signals) -> FloatArray:
    """Diagonal state factors that balance the H2 Riccati solutions' diagonals.

    With ``X`` the control and ``Y`` the filter Riccati solution of the H2
    problem on channel ``iw → iz`` (regular ``D12``, ``D21``), in the balanced
    coordinates ``synthesize`` uses, ``s_i = (Y_ii / X_ii)^{1/4}`` (powers of
    two) makes ``X̃_ii = Ỹ_ii = sqrt(X_ii Y_ii)``: the diagonal part of the
    Riccati-based congruence scaling, exact (no eigenvalue clipping).
    Returns the factors for ``synthesize(..., scale=s)``.

    Parameters
    ----------
    problem : h2hinf.Problem
        The problem (its plant and, for the channel's weights, its goals).
    iw, iz : int, str or sequence of them
        The H2 channel's inputs ``w`` and outputs ``z`` (indices or signal names).

    Returns
    -------
    ndarray, shape (n,)
        The state factors ``s``, powers of two.

    Raises
    ------
    ArgumentError
        When ``problem`` is not an :class:`h2hinf.Problem`.
    """
    from h2hinf import riccati_h2
    if not isinstance(problem, Problem):
        raise ArgumentError(f"riccati_state_scaling takes an h2hinf.Problem; got "
                            f"{type(problem).__name__}")
    P = problem.plant
    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    d = balance_states(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
    info = riccati_h2(P, iw, iz)
    X = info["X"] * d[:, None] * d[None, :]          # x = D x̃:  X̃ = D X D,  Ỹ = D⁻¹ Y D⁻¹
    Y = info["Y"] / d[:, None] / d[None, :]
    x, y = np.abs(np.diag(X)), np.abs(np.diag(Y))
    x, y = np.maximum(x, 1e-16 * x.max()), np.maximum(y, 1e-16 * y.max())
    return np.exp2(np.round(np.log2((y / x) ** 0.25)))


def synthesize(problem: Problem, *, regions: Sequence[Any] = (), margin: float = 1e-6,
               scale: bool = True, anchor: bool = True, obj_scale: float | None = None,
               retry: bool = True, condition: bool = False, slack: float = 1e-3,
               max_norm: float | None = None, solver: str = "CLARABEL",
               solver_options: dict[str, Any] | None = None, verbose: bool = False,
               eliminate: bool = True, max_refine: int = 8,
               input_scales: str | ArrayLike = "matched") -> SynthesisResult:
    r"""Full-order multi-objective controller by the SGC97 LMIs.

    Minimises the objective's norm subject to every constraint, all goals
    sharing one Lyapunov pair ``(X, Y)`` (SGC97, Sec. IV).  The result's
    ``bounds`` are certificates: the LMI proves ``value ≤ bound`` for every
    goal, and ``success`` is set only when the returned controller is
    verified — closed loop stable and every recomputed value at or below its
    bound, without tolerance.

    Parameters
    ----------
    problem : h2hinf.Problem
        One model (a model set has no convex counterpart: :func:`nonsmooth.tune` takes
        it).  Its ``controller_poles`` region is not an LMI constraint either: the
        controller is synthesised without it and checked against it (outside it:
        ``constraints_violated``, ``result.controller_poles_ok``).
    regions : sequence of DecayRate, Disk or Sector
        Closed-loop pole regions (Chilali & Gahinet 1996), besides the problem's own
        ``poles`` (an :class:`h2hinf.Poles`, imposed through :func:`regions_of`); the
        returned loop's poles are checked against every region.
    margin : float or (float, float)
        Strictness: ``≺ 0`` is imposed as ``≼ -margin·I`` in the normalised
        units of the SDP (every goal near 1).  A pair sets the goal LMIs' and
        the coupling ``[[Y, I], [I, X]] ≽ m·I`` separately.  Keep it above the
        solver's feasibility tolerance (Clarabel: 1e-8).
    scale : bool or array_like
        Solve in synthesis coordinates (goal normalisation, anchored and
        balanced states, unit control/measurement blocks; see Notes).  An
        array of ``nx`` positive factors applies an extra diagonal state
        scaling.  ``False`` solves the plant as given (for comparisons).
    anchor : bool
        Anchor the state coordinates at the problem's H2 Riccati solutions
        (and, in the refinement, at the last solve's ``X, Y``).
    obj_scale : float, optional
        Expected size of the objective's optimum; default: its value under an
        H2 Riccati controller.
    retry : bool
        When the first solve is off its scale, inaccurate or not verified,
        refine: re-solve anchored at the last certificate ``(X, Y)`` (states
        balancing it, variables O(1) corrections of it) and normalised at its
        bound, while the bound falls (at most ``max_refine`` times); where no
        solve is verified, a conditioning solve, then other coordinates.  A step whose
        controller is not verified is retried from the same certificate in a trust region
        (corrections ``X̃, Ỹ ≼ ρ·I``, ρ = 10 first).  Every solve is listed in
        ``result.attempts``; the verified one with the smallest objective bound is
        returned; where an unverified one (stable, every constraint met, the objective
        above its LMI bound) does better, it is returned certified by analysis
        (``result.certificate``).
    condition : bool
        Re-solve each attempt within ``1 + slack`` of its optimum maximising β
        in ``[[Y, βI], [βI, X]] ≽ 0`` (keeps ``I - XY`` well conditioned).
    slack : float
        Relative objective slack of the conditioning solve.
    max_norm : float, optional
        Bound ``X, Y ≼ max_norm·I`` in synthesis coordinates.
    solver : str
        A CVXPY SDP solver (default Clarabel).
    solver_options : dict, optional
        Passed to ``cvxpy.Problem.solve``.
    verbose : bool
        The solver's own output.
    max_refine : int
        Most refinement solves (see ``retry``).
    eliminate : bool
        One goal and no region: solve the two K̂-free halves of the goal LMI
        and recover K̂ in closed form (projection lemma; half the time at
        n ≥ 40).  ``False`` keeps K̂ as an SDP variable.
    input_scales : {"matched", "none"} or array_like
        Per-goal input factors :math:`a_j`: goal *j* enters the LMI as
        :math:`(a_j B_j, C_j/a_j)`, the same transfer function, so every
        choice gives certificates, with another conservatism where goals share
        ``(X, Y)``.  ``"matched"`` (default, :func:`matched_input_scales`): a
        constraint whose inputs enter the plant where objective inputs enter
        gets their size (e.g. a disturbance scaled to the sensing noise beside it);
        ``"none"``: all ones; or one positive factor per goal (every solve's).
        ``"matched"`` adds one first solve with those factors beside the plain
        one; the better verified of the two leads the refinement, and the
        fallback routes use the factors 1.

    Returns
    -------
    h2hinf.SynthesisResult
        ``K``, ``bounds``, ``values``, ``success``, ``status``, ``message``,
        ``stable``, ``solver_status``, ``solve_time``, ``X``, ``Y`` (the
        certificate in the plant's state coordinates), ``cond_I_minus_XY``,
        ``beta``, ``attempts``, ``certificate`` (``"lmi"`` or ``"analysis"``), ``reconstruction``
        (``"svd"`` or ``"balanced"``: :func:`_reconstruct`).

    Examples
    --------
    H2 of ``[d, n] → [y, 0.1 u]`` for ``1/(s+1)³`` subject to ``‖S‖∞ ≤ 1.5`` and
    ``‖KS‖∞ ≤ 5``:

    >>> import lmi
    >>> from h2hinf.models import third_order_mixed
    >>> problem, P = third_order_mixed()
    >>> r = lmi.synthesize(problem)
    >>> r.success, r.certificate, r.K.nstates
    (True, 'lmi', 3)
    >>> all(v <= b for v, b in zip(r.values, r.bounds))    # every value at or below its bound
    True
    >>> round(float(r.values[0]), 1), [float(b) for b in r.bounds[1:]]
    (0.4, [1.5, 5.0])

    Raises
    ------
    NotStabilizableError, NotDetectableError
        Before any solve, when no controller can stabilise the plant.
    GoalError
        When an H2 goal's closed-loop feedthrough ``D11 + D12 Dk D21`` cannot vanish.

    Notes
    -----
    The LMIs are solved in coordinates chosen to take the plant's scale out
    of the SDP (:class:`_Scaled`): each goal normalised to a level near 1 on
    both its input and output side (the objective by ``obj_scale``), the
    states LQG-balanced (:func:`_riccati_anchor`) and then diagonally
    balanced, controls and measurements normalised.  Each is an exact change
    of variables.  The first solve is then refined at its own certificate
    (``retry``).  On 200 seeded random plants (n 2…12, optimal γ 1…1e6;
    ``python -m compare lmi-hard``) every result is within 1 % of an SB10FD
    γ-bisection, in a median of 2 solves.
    """
    problem, k_poles, regions, obj_scale, slack, max_norm, max_refine = _validated(
        problem, regions, margin, obj_scale, slack, max_norm, max_refine, solver, solver_options)
    _check_h2_feedthrough(problem, scale)
    ladder = _Ladder(problem, regions=regions, margin=margin, scale=scale, anchor=anchor,
                     obj_scale=obj_scale, condition=condition, slack=slack, max_norm=max_norm,
                     solver=solver, solver_options=solver_options, verbose=verbose,
                     eliminate=eliminate, max_refine=max_refine, input_scales=input_scales)
    ladder.climb(retry)
    return _with_rounding_floor(problem, _assembled(ladder.best(), ladder.attempts, k_poles))


def _warn_poles_spelling(regions):
    """``regions=`` that ``h2hinf.Poles`` expresses (a decay rate, a damping sector, a disk at
    the origin) is deprecated: the problem's ``poles`` is the one spelling, held by the LMI
    and by the tuner alike.  A disk off the origin (an LMI region only) stays here."""
    said = [r for r in regions if isinstance(r, (DecayRate, Sector))
            or (isinstance(r, Disk) and r.center == 0)]
    if said:
        warnings.warn(
            f"synthesize(regions={list(said)!r}) is deprecated for what h2hinf.Poles expresses: "
            "give Problem(..., poles=Poles(min_decay=..., min_damping=..., max_frequency=...)), "
            "which lmi.synthesize and nonsmooth.tune both hold (regions= stays for a disk off "
            "the origin)", DeprecationWarning, stacklevel=4)


def _validated(problem, regions, margin, obj_scale, slack, max_norm, max_refine, solver,
               solver_options):
    """:func:`synthesize`'s checks of its arguments and of the problem, before any solve;
    returns ``(problem, k_poles, regions, obj_scale, slack, max_norm, max_refine)``."""
    if isinstance(problem, (list, tuple)) and problem and all(isinstance(p, Problem)
                                                              for p in problem):
        raise ArgumentError(
            "synthesize takes one h2hinf.Problem; a common controller for a model set is not "
            "convex in the LMI variables (each model needs its own X, Y). Synthesize on the "
            "nominal model and tune the set from it: nonsmooth.tune(models, start="
            "lmi.synthesize(models[0]))")
    if not isinstance(problem, Problem):
        raise ArgumentError(f"synthesize takes an h2hinf.Problem; got {type(problem).__name__}")
    k_poles = problem.controller_poles
    if k_poles is not None:
        # not an LMI constraint (not convex in the variables): solved without it, checked after
        problem = copy.copy(problem)
        problem.controller_poles = None
    if np.ndim(margin) == 0:
        check_float(margin, "margin", low=0.0)
    else:
        if len(margin) != 2:
            raise ArgumentError(f"margin must be a number or a pair (goals, coupling); got {margin!r}")
        for m in margin:
            check_float(m, "margin", low=0.0)
    obj_scale = check_float(obj_scale, "obj_scale", low=0.0, low_open=True, allow_none=True)
    slack = check_float(slack, "slack", low=0.0)
    max_norm = check_float(max_norm, "max_norm", low=0.0, low_open=True, allow_none=True)
    max_refine = check_int(max_refine, "max_refine", low=0)
    if isinstance(regions, (str, bytes)) or not hasattr(regions, "__iter__"):
        raise ArgumentError(f"regions must be a sequence of lmi.DecayRate, lmi.Disk or lmi.Sector; "
                            f"got {regions!r}")
    for r in regions:
        if not hasattr(r, "lmi") or not hasattr(r, "contains"):
            raise ArgumentError(f"regions must hold lmi.DecayRate, lmi.Disk or lmi.Sector objects; "
                                f"got {r!r}")
    _warn_poles_spelling(regions)
    # the problem's own pole region (h2hinf.Poles), as LMI regions, beside any given here
    regions = tuple(regions) + regions_of(problem.poles)
    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise BackendMissingError(
            f"solver {solver!r} is not an installed CVXPY solver; installed: "
            f"{', '.join(cp.installed_solvers())} (Clarabel is the default)")
    if solver_options is not None and not isinstance(solver_options, dict):
        raise ArgumentError(f"solver_options must be a dict; got {type(solver_options).__name__}")
    if problem.plant.nx == 0:
        raise UnsupportedSystemError(
            "the plant has no states: the full-order controller is static; use "
            "nonsmooth.tune(problem, order=0)")
    problem.check_assumptions()
    fixed = problem.fixed_modes.poles
    for r in regions:
        # the region LMI is on the whole closed loop: a mode no controller moves must already
        # lie in it, else the LMI is infeasible for a reason no solver status tells
        out = [z for z in fixed if not r.contains(np.array([z]))]
        if out:
            raise GoalError(
                f"the closed loop has fixed mode(s) {', '.join(f'{z:.4g}' for z in out)} "
                f"outside the pole region {r!r}: no controller moves them (uncontrollable from u "
                "or unobservable from y, e.g. a disturbance or weight model's own poles), and the "
                "LMI region constrains every closed-loop pole; relax the region, or use "
                "nonsmooth.tune, whose pole constraints skip fixed modes")
    return problem, k_poles, regions, obj_scale, slack, max_norm, max_refine


def _check_h2_feedthrough(problem, scale):
    """Each goal that needs a zero feedthrough (H2) can have it, alone and with the others
    (the controller's ``D_K`` is one for all), else a :class:`GoalError`."""
    goals = list(problem.goals)
    bounds_c = [g.bound for g in problem.goals[1:]]
    S0 = _Scaled(problem, [1.0] + bounds_c, None, scale)
    for j, ch in enumerate(S0.channels):
        if goals[j].needs_zero_feedthrough and np.any(ch["Dj"]) and not (np.any(ch["Ej"]) and np.any(ch["Fj"])):
            raise GoalError(
                f"{problem.goal_label(j)}: the channel has feedthrough D11 ≠ 0 that no controller "
                "can cancel (D12 or D21 is zero on it), so its H2 norm is infinite for every K; "
                "remove the direct term or use an Hinf goal")
    N0, _ = _feedthrough_subspace(S0, goals)
    for j, ch in enumerate(S0.channels):
        if goals[j].needs_zero_feedthrough:
            res = ch["Dj"] + ch["Ej"] @ N0 @ ch["Fj"]
            if np.max(np.abs(res), initial=0.0) > 1e-9 * max(1.0, np.max(np.abs(ch["Dj"]), initial=0.0)):
                raise GoalError(
                    f"{problem.goal_label(j)}: no controller feedthrough D_K makes "
                    "D11 + D12 D_K D21 vanish on this channel (together with the other H2 goals), "
                    "so its H2 norm is infinite for every K; use an Hinf goal for it")


class _Ladder:
    """:func:`synthesize`'s solve strategy: named rungs of attempts (:meth:`climb`), each in
    ``attempts``, and the choice among them (:meth:`best`)."""

    def __init__(self, problem, *, regions, margin, scale, anchor, obj_scale, condition,
                 slack, max_norm, solver, solver_options, verbose, eliminate, max_refine,
                 input_scales):
        self.problem, self.regions, self.margin, self.max_norm = problem, regions, margin, max_norm
        self.obj_scale, self.slack, self.max_refine = obj_scale, slack, max_refine
        self.goals = list(problem.goals)
        self.bounds_c = bounds_c = [g.bound for g in problem.goals[1:]]
        options = {} if solver_options is None else dict(solver_options)
        use_anchor = bool(anchor) and not (isinstance(scale, (bool, np.bool_)) and not scale)
        g0 = float(obj_scale) if obj_scale is not None else _objective_estimate(problem)
        gs = [g0] + bounds_c
        a_in = _input_scales(problem, input_scales)
        # given factors are every solve's; "matched" ones are one more first solve beside the 1s
        a_base = None if isinstance(input_scales, str) else a_in
        a_extra = a_in if isinstance(input_scales, str) else None
        T1 = _riccati_anchor(problem, gs) if use_anchor else None
        base = dict(regions=regions, margin=margin, slack=slack, condition=condition, scale=scale,
                    max_norm=max_norm, solver=solver, options=options, verbose=verbose,
                    eliminate=eliminate, input_scales=a_base)
        self.use_anchor, self.g0, self.gs, self.T1 = use_anchor, g0, gs, T1
        self.a_extra, self.base = a_extra, base
        self.attempts, self.verified, self.unverified = [], [], []

    def run(self, label, T, gsc, lyap=None, **over):
        """One attempt (:func:`_attempt`) with the ladder's settings, ``over`` changed;
        recorded in ``attempts`` and, verified or not, kept for the selection."""
        base, problem, goals = self.base, self.problem, self.goals
        attempts, verified, unverified = self.attempts, self.verified, self.unverified
        kw = {**base, **over}
        r = _attempt(problem, goals, goal_scales=gsc, T=T, lyap=lyap, **kw)
        r.route = label
        a_used = kw["input_scales"]
        attempts.append({"route": label, "obj_scale": gsc[0], "margin": kw["margin"],
                         "input_scales": None if a_used is None else [float(x) for x in a_used],
                         "condition": kw["condition"], "status": r.status,
                         "solver_status": r.solver_status, "bound": r.bounds[0],
                         "value": r.values[0], "success": r.success,
                         "seconds": r.setup_time + r.solve_time})
        if r.success:
            verified.append(r)
        elif r.status == UNVERIFIED:
            unverified.append(r)
        return r

    def refine(self, cur, scale_used, tag):
        """Re-solve anchored at the last certificate while the bound falls.

        Where a step from a verified certificate ends with a controller that is not
        verified (the LMI optimum far from it, where ``I - XY`` is nearly singular and ``X``
        unbounded), the step is rejected and retried from the same certificate in a trust
        region, corrections ``X̃, Ỹ ≼ ρ·I`` of it (``ρ = REFINE_TRUST``); the region stays
        for the steps that follow, ten times wider after a step that ends on its boundary,
        ten times smaller after another rejection (down to ``REFINE_TRUST_MIN``).
        """
        run, problem, bounds_c, margin = self.run, self.problem, self.bounds_c, self.margin
        max_norm, slack, use_anchor = self.max_norm, self.slack, self.use_anchor
        radius = None
        for k in range(self.max_refine):
            solved = cur.X is not None and np.isfinite(cur.bounds[0]) and cur.bounds[0] > 0
            if not solved or not use_anchor:
                return
            ratio = cur.bounds[0] / scale_used
            if (k == 0 and cur.success and cur.status == OPTIMAL and 0.8 <= ratio <= 1.25
                    and cur.xx_min > 1e3 * _margins(margin)[1]):
                # on its scale, accurate, and the coupling [[Y, J], [J, X]] ≽ m·I not at
                # its margin m (where it is, the margin bounds the objective)
                return
            T2, gsc = _lmi_anchor(cur.X, cur.Y), [cur.bounds[0]] + bounds_c
            a_k = cur.input_scales
            # a verified certificate is trusted: solve for O(1) corrections of it (lyap); an
            # unverified one (its controller unstable or above the bound) gives coordinates only
            anchored = {"lyap": (cur.X, cur.Y)} if cur.success else {}
            trusted = cur.success and max_norm is None
            if trusted and radius is not None:
                anchored["max_norm"] = radius
            nxt = run(f"{tag}-{k + 1}", T2, gsc, input_scales=a_k, **anchored)
            if nxt.X is None and cur.success:
                # the solver failed at that anchor: the certificate of the controller it
                # produced instead (consistent by construction), at that controller's value
                cl = _closed_loop_anchor(problem, cur.K, [cur.values[0]] + bounds_c, a_k)
                if cl is not None:
                    nxt = run(f"{tag}-closed-loop-{k + 1}", _lmi_anchor(*cl),
                              [cur.values[0]] + bounds_c, lyap=cl, input_scales=a_k)
                if nxt.X is None:
                    nxt = run(f"{tag}-coordinates-{k + 1}", T2, gsc, input_scales=a_k)
            if nxt.X is None or not np.isfinite(nxt.bounds[0]):
                return
            if not nxt.success and nxt.K is not None and radius is None:
                # solved, but the controller misses its certificate (reconstruction at the
                # boundary, I - XY nearly singular): the same solve within 1e-3 of its optimum,
                # maximising β in [[Y, βJ], [βJ, X]] — an interior, reconstructable point
                pol = run(f"{tag}-conditioned-{k + 1}", T2, gsc, condition=True,
                          slack=max(slack, 1e-3), input_scales=a_k, **anchored)
                if pol.success:
                    nxt = pol
            if trusted and not nxt.success:
                # rejected: a smaller step from the same certificate
                if radius is not None and radius <= REFINE_TRUST_MIN:
                    return
                radius = REFINE_TRUST if radius is None else max(radius / 10, REFINE_TRUST_MIN)
                continue
            if radius is not None and nxt.success and nxt.xy_max >= 0.5 * radius:
                radius *= 10.0                  # ended on the region's boundary: go on
                scale_used, cur = cur.bounds[0], nxt
                continue
            improved = nxt.bounds[0] < (1 - 1e-3) * cur.bounds[0]
            scale_used, cur = cur.bounds[0], nxt
            if not nxt.success and k > 0:
                return
            if not improved and (nxt.success or k > 0):
                return


    def climb(self, retry):
        """The rungs: the first solves, then (``retry``) the refinement and the fallback
        routes where no solve is verified or every one is inaccurate."""
        run, refine, problem, goals = self.run, self.refine, self.problem, self.goals
        regions, T1, gs, g0, bounds_c = self.regions, self.T1, self.gs, self.g0, self.bounds_c
        a_extra, verified, margin, slack = self.a_extra, self.verified, self.margin, self.slack
        obj_scale, use_anchor = self.obj_scale, self.use_anchor
        first = run("riccati-anchor" if T1 is not None else "balanced", T1, gs)
        # constraints whose inputs enter where the objective's do: the same solve with their inputs
        # at the objective's size (matched_input_scales), another sufficient condition; the better
        # verified one leads (either may fail where the other solves: the tests hold a case of
        # each)
        matched = run("matched-inputs", T1, gs, input_scales=a_extra) if a_extra is not None else None
        lead = first
        if matched is not None and matched.success and (
                not first.success or matched.bounds[0] < first.bounds[0]):
            lead = matched

        certain_infeasible = (first.solver_status == cp.INFEASIBLE and (len(goals) > 1 or regions)
                              and (matched is None or matched.solver_status == cp.INFEASIBLE))
        if retry and not certain_infeasible:
            # refinement: re-solve anchored at the last solve's own certificate — states that
            # balance its (X, Y), variables that are O(1) corrections of it (lyap), the objective
            # normalised at its bound — while the bound falls (robust_siso design 2: 421, 6.55,
            # 2.20828 against the optimum 2.20827; one solve suffices on well-scaled plants)
            refine(lead, g0, "lmi-anchor")
            if not verified:
                run("conditioned", T1, gs, condition=True, slack=max(slack, 1e-2))
            if not verified and T1 is not None:
                run("balanced", None, gs)
            if not verified or all(r.status == OPTIMAL_INACCURATE for r in verified):
                # every solve inaccurate: a singular problem (infimum approached with unbounded
                # gains: COMPleib ROC4, D12 = D21 = 0) or an intrinsically ill-conditioned
                # certificate (python-control's robust_siso design 2, λ(XY) ~ 1e15 at
                # γ = 1.36 γ_opt).  The routes then give different, all inaccurate, answers (ROC4:
                # 15.0 … 21.6): the output-side normalisation (split=False) at the default scale
                # and at the best bound so far, with and without the anchor; keep the best
                sc = min(r.bounds[0] for r in verified) if verified else g0
                run("plain", None, [1.0 if obj_scale is None else float(obj_scale)] + bounds_c,
                    split=False)
                run("plain-rescaled", None, [sc] + bounds_c, split=False)
                if use_anchor:
                    Ts = _riccati_anchor(problem, [sc] + bounds_c)
                    if Ts is not None:
                        run("plain-riccati-anchor", Ts, [sc] + bounds_c, split=False)
            if not verified:
                run("larger-margin", T1, gs, margin=tuple(max(m, 1e-4) for m in _margins(margin)))
            if verified:
                # a fallback route did best: refine from it too
                top = min(verified, key=lambda x: x.bounds[0])
                if top is not first and top is not lead and not top.route.startswith("lmi-anchor"):
                    refine(top, top.bounds[0] * 2.0, "refine")
        self.first = first

    def best(self):
        """The verified attempt of the smallest objective bound (an unverified one
        certified by analysis where it does better), or the first with its diagnosis."""
        problem, goals, regions, margin = self.problem, self.goals, self.regions, self.margin
        max_norm, base, first = self.max_norm, self.base, self.first
        verified, unverified = self.verified, self.unverified
        if unverified:
            # a controller that misses its LMI bound (reconstruction at the boundary, I - XY
            # nearly singular) but is stable and meets every constraint is certified by
            # analysis instead: its bound is its own recomputed value; kept where it beats the
            # best LMI-certified one
            top = min(unverified, key=lambda x: x.values[0])
            if not verified or top.values[0] * (1 + ANALYSIS_RTOL) < min(r.bounds[0] for r in verified):
                verified.append(_certify_by_analysis(top))
        if verified:
            best = min(verified, key=lambda x: x.bounds[0])
        else:
            best = first
            if (len(goals) == 1 and not regions and max_norm is None and best.status == INFEASIBLE
                    and max(_margins(margin)) < 0.5):
                # one goal, no pole region, no norm cap, margins below the unit blocks' 1: the LMI
                # is feasible for every stabilisable, detectable plant (checked above; a large
                # enough bound admits any stabilising controller),
                # so a solver's infeasibility certificate here is a numerical failure, not a proof
                best.status = NUMERICAL_ERROR
                best.message = (f"the solver reported '{best.solver_status}', but with one goal and "
                                "no pole region the LMI is feasible for every stabilisable and "
                                "detectable plant (checked): a numerical failure of the solver, "
                                "not a property of the problem; try other coordinates (scale=, "
                                "anchor=, obj_scale=) or another solver")
            if len(goals) > 1 and first.status in (INFEASIBLE, INFEASIBLE_INACCURATE, NUMERICAL_ERROR,
                                                    SOLVER_ERROR):
                _explain_infeasibility(problem, best, base)
        return best


#: an objective bound below this fraction of the objective channel's open-loop size is at the
#: rounding level of the plant's data (the controller cancels the channel to rounding): the
#: norms of such a loop are not accurate below it, so the certificate is that floor
ROUNDING_FLOOR = 1e-12


def _open_loop_size(problem):
    """The size of the objective's weighted open-loop channel ``P_11`` (``K = 0``): its own
    norm where it is finite (the norms are infinite for an unstable ``A``), else
    ``‖D‖ + ‖C‖‖B‖/‖A‖`` (spectral norms)."""
    pl = problem.plant
    A, B, C, D = channel_matrices((pl.A, pl.B1, pl.C1, pl.D11), problem.channels[0])
    try:
        v = float(problem.goals[0].norm(ct.ss(A, B, C, D)))
        if np.isfinite(v) and v > 0:
            return v
    except (np.linalg.LinAlgError, ValueError, H2HinfError):
        pass
    nA = np.linalg.norm(A, 2) if A.size else 0.0
    return float(np.linalg.norm(D, 2) + (np.linalg.norm(C, 2) * np.linalg.norm(B, 2) / nA
                                        if nA > 0 else 0.0))


def _with_rounding_floor(problem, res):
    """The objective's bound lifted to :data:`ROUNDING_FLOOR` of its open-loop size where it
    is below (a bound at the data's rounding level certifies nothing the norms can check),
    said in the message."""
    b = res.get("bounds")
    if b is None or not len(b) or not np.isfinite(b[0]):
        return res
    size = _open_loop_size(problem)
    floor = ROUNDING_FLOOR * size
    if b[0] < floor:
        res.bounds = [floor] + list(b[1:])
        res.message += (f"; the objective's bound {b[0]:.3g} is below {ROUNDING_FLOOR:g} of "
                        f"its open-loop size {size:.3g} (the data's rounding level): the "
                        f"certificate is that floor, {floor:.3g}")
    return res


def _assembled(best, attempts, k_poles):
    """The returned result: every attempt listed, and the controller-pole check."""
    best.attempts = attempts
    best.solve_time = sum(a["seconds"] for a in attempts)
    if len(attempts) > 1:
        best.message += f" (best of {len(attempts)} solves, see result.attempts)"
    if k_poles is not None and best.get("K") is not None and best.K.nstates:
        best.controller_poles_ok = k_poles.contains(np.linalg.eigvals(best.K.A))
        if best.success and not best.controller_poles_ok:
            best.success = False
            best.status = CONSTRAINTS_VIOLATED
            best.message = (f"controller verified on every goal, but its poles lie outside "
                            f"{k_poles!r}: the LMI cannot impose controller pole limits (not "
                            "convex in its variables); refine with nonsmooth.tune(problem, "
                            "start=result), which does. " + best.message)
    return best




def _attempt(problem, goals, *, goal_scales, T, regions, margin, slack, condition, scale,
             max_norm, solver, options, verbose, eliminate=True, split=True, lyap=None,
             input_scales=None):
    """One solve in synthesis coordinates, reconstruction and verification.

    ``lyap = (X0, Y0)`` (physical coordinates, e.g. an earlier solve's
    certificate) solves for corrections of it (``dx, dy`` of :class:`_LMI`).
    """
    S = _Scaled(problem, goal_scales, T, scale, split, input_scales)
    t_setup = time.perf_counter()
    dx, dy = _anchor_scales(S, lyap)
    lmi = _LMI(S, goals, regions, margin, max_norm, eliminate=eliminate, dx=dx, dy=dy)
    cvx = cp.Problem(cp.Minimize(lmi.t), lmi.constraints)
    setup_time = time.perf_counter() - t_setup
    status, raw, solve_time = solve(cvx, solver, options, verbose, dense=True)
    res = SynthesisResult(K=None, bounds=[np.nan] * len(goals), values=[np.inf] * len(goals),
                          success=False, status=status, solver_status=raw, setup_time=setup_time,
                          solve_time=solve_time, stable=False, beta=1.0, X=None, Y=None,
                          input_scales=input_scales)
    if status not in (OPTIMAL, OPTIMAL_INACCURATE) or lmi.X.value is None:
        res.message = _failure_message(goals, regions, status, raw)
        return res
    t_opt = float(lmi.t.value)
    v, solved = lmi.values(), lmi
    if condition and S.n:
        lmi2 = _LMI(S, goals, regions, margin, max_norm, eliminate=eliminate, dx=dx, dy=dy)
        if _conditioning_solve(lmi2, S, margin, slack, t_opt, solver, options, verbose, res):
            v, solved = lmi2.values(), lmi2
            t_opt = max(float(lmi2.t.value), t_opt)
    v["Nh"] = _project_feedthrough(S, goals, v["Nh"])
    res.X, res.Y = S.physical_lyapunov(v["X"], v["Y"])
    # the coupling block's smallest eigenvalue in the solve's coordinates: at its margin,
    # the margin, not the problem, bounds the objective (refine: re-solve anchored)
    res.xx_min = float(np.linalg.eigvalsh(_sym(solved.XX).value)[0]) if S.n else np.inf
    res.xy_max = max(float(np.linalg.eigvalsh(_sym(M.value))[-1]) for M in (solved.X, solved.Y)) \
        if S.n else 0.0
    bounds = [np.sqrt(max(t_opt, 0.0)) / S.goal_scale[0]] + [g.bound for g in problem.goals[1:]]
    res.bounds = bounds
    best = _best_reconstruction(problem, S, v, regions, bounds)
    res.cond_I_minus_XY, res.reconstruction = best["cond"], best["how"]
    _verdict(res, problem, best, bounds, raw)
    return res


def _anchor_scales(S, lyap):
    """``(dx, dy)`` of an anchored solve (:class:`_LMI`): the square roots of the diagonals of
    the certificate ``lyap = (X0, Y0)`` in the solve's coordinates; ``(None, None)`` without
    one (or where it is not finite and positive)."""
    if lyap is None or not S.n:
        return None, None
    Wi = np.linalg.inv(S.W)
    xs = np.abs(np.einsum("ij,jk,ki->i", S.W.T, lyap[0], S.W))
    ys = np.abs(np.einsum("ij,jk,ki->i", Wi, lyap[1], Wi.T))
    if np.all(np.isfinite(xs)) and np.all(np.isfinite(ys)) and xs.max() > 0 and ys.max() > 0:
        return np.sqrt(np.maximum(xs, 1e-12 * xs.max())), np.sqrt(np.maximum(ys, 1e-12 * ys.max()))
    return None, None


def _conditioning_solve(lmi2, S, margin, slack, t_opt, solver, options, verbose, res):
    """The conditioning solve on the fresh LMI ``lmi2``: the objective within ``slack`` of
    ``t_opt``, β maximised in ``[[Y, βJ], [βJ, X]] ≻ 0`` (``I − XY`` away from singular), or
    λ_min of the coupling block where that fails.  True where it solved (``res.beta`` and
    the solve time and status updated)."""
    beta = cp.Variable(name="beta2")
    cons2 = [c for c in lmi2.constraints[1:]] + [
        _sym(cp.bmat([[lmi2.Y, beta * lmi2.J], [beta * lmi2.J, lmi2.X]]))
        >> _margins(margin)[1] * np.eye(2 * S.n),
        lmi2.t <= (1 + slack) * t_opt + _margins(margin)[0], beta >= 1, beta <= 1e3]
    st2, raw2, t2 = solve(cp.Problem(cp.Maximize(beta), cons2), solver, options, verbose,
                          dense=True)
    res.solve_time += t2
    if st2 not in (OPTIMAL, OPTIMAL_INACCURATE):
        # the same within slack, maximising λ_min([[Y, J], [J, X]]) instead (β ≥ 1 and
        # β ≤ 1e3 failed: Clarabel's numerical error at its first iterate)
        beta = cp.Variable(name="lambda2")
        cons2 = [c for c in lmi2.constraints[1:]] + [
            _sym(lmi2.XX) >> beta * np.eye(2 * S.n), beta >= _margins(margin)[1],
            lmi2.t <= (1 + slack) * t_opt + _margins(margin)[0]]
        st2, raw2, t2 = solve(cp.Problem(cp.Maximize(beta), cons2), solver, options,
                              verbose, dense=True)
        res.solve_time += t2
    res.conditioning_status = raw2
    if st2 in (OPTIMAL, OPTIMAL_INACCURATE) and lmi2.X.value is not None:
        res.beta = float(beta.value)
        if st2 == OPTIMAL_INACCURATE:
            res.status = OPTIMAL_INACCURATE
        return True
    return False


def _best_reconstruction(problem, S, v, regions, bounds):
    """Both reconstructions of one LMI solution (eq. (27) by SVD and balanced), each
    evaluated on the plant; the better is kept: verified before unverified before failed,
    then the lower objective."""
    best = None
    for how in ("svd", "balanced"):
        Kt, cond = _reconstruct(S, v, how)
        Km = S.physical_controller(*_undo_d22(*Kt, S.D22))
        if not all(np.all(np.isfinite(M)) for M in Km):
            cand = dict(K=None, cond=cond, rank=(3, np.inf), how=how)
        else:
            K = problem.plant.controller(*Km)
            ev = problem.evaluate(K)
            lam = np.linalg.eigvals(problem.closed_loop(K).A) if regions else None
            outside = [r for r in regions if not r.contains(lam)]
            within = all(val <= b for val, b in zip(ev["values"], bounds))
            grade = (0 if within else 1) if ev["stable"] and not outside and not \
                ev["violations"] else 2
            cand = dict(K=K, ev=ev, outside=outside, within=within, cond=cond, how=how,
                        rank=(grade, ev["values"][0] if grade < 2 else np.inf))
        if best is None or cand["rank"] < best["rank"]:
            best = cand
    return best


def _verdict(res, problem, best, bounds, raw):
    """The status and message of an attempt from its kept reconstruction ``best``: a
    certificate only where every achieved value is at or below its bound, without
    tolerance."""
    cond = best["cond"]
    if best["K"] is None:
        res.status = UNSTABLE
        res.message = (f"LMI {raw} but the controller reconstruction overflowed "
                       f"(cond(I - XY) = {cond:.1e})")
        return
    res.K, ev, outside, within = best["K"], best["ev"], best["outside"], best["within"]
    res.values, res.stable = ev["values"], ev["stable"]
    if not ev["stable"]:
        res.status = UNSTABLE
        res.message = (f"LMI {raw} but the reconstructed controller does not stabilise "
                       f"the loop (cond(I - XY) = {cond:.1e})")
    elif outside:
        res.status = CONSTRAINTS_VIOLATED
        res.message = (f"LMI {raw} but closed-loop poles of the reconstructed controller lie "
                       f"outside {', '.join(map(repr, outside))} (reconstruction error; "
                       f"cond(I - XY) = {cond:.1e})")
    elif ev["violations"]:
        res.status = CONSTRAINTS_VIOLATED
        names = ", ".join(f"{problem.goal_label(i)} ({res.values[i]:.6g} > {bounds[i]:.6g})"
                          for i in ev["violations"])
        res.message = (f"LMI {raw} but the reconstructed controller violates {names} "
                       f"(reconstruction error; cond(I - XY) = {cond:.1e})")
    elif not within:
        res.lmi_status = res.status                 # optimal or optimal_inaccurate
        res.status = UNVERIFIED
        worst = max(range(len(bounds)), key=lambda i: res.values[i] / bounds[i])
        res.message = (f"LMI {raw} but the controller does not achieve the certificate: "
                       f"{problem.goal_label(worst)} is {res.values[worst]:.6g} > bound "
                       f"{bounds[worst]:.6g} (reconstruction error; cond(I - XY) = {cond:.1e})")
    else:
        res.success, res.certificate = True, "lmi"
        res.message = (f"LMI {raw}; controller verified: closed loop stable, every goal "
                       "at or below its certified bound")
    res.within_bounds = within


#: first and smallest trust radius of an anchored refinement step (:func:`synthesize`'s
#: ``refine``: the corrections ``X̃, Ỹ`` of the last certificate, ``≈ I``, stay ``≼ ρ·I``)
REFINE_TRUST, REFINE_TRUST_MIN = 10.0, 2.0

#: relative margin of a bound certified by analysis over the recomputed value (the norms'
#: own accuracy is 1e-10 relative: :func:`h2hinf.hinfnorm`'s level-set tolerance)
ANALYSIS_RTOL = 1e-6


def _certify_by_analysis(res):
    """Turn an ``unverified`` attempt into a result certified by analysis.

    Its closed loop is stable and every constraint is met (``res.values``, the library's
    norms); only the objective is above the LMI's bound.  The objective's bound becomes
    its recomputed value times ``1 + ANALYSIS_RTOL``, ``res.certificate = "analysis"``;
    the LMI's own bound stays in ``res.lmi_bound``.
    """
    lmi_bound = res.bounds[0]
    res.lmi_bound = lmi_bound
    res.bounds = [res.values[0] * (1 + ANALYSIS_RTOL)] + list(res.bounds[1:])
    res.certificate = "analysis"
    res.within_bounds = True
    res.success = True
    res.status = res.lmi_status
    res.message = (f"{res.message}; certified by analysis instead: closed loop stable, every "
                   f"constraint met, the objective's bound is its recomputed value "
                   f"{res.values[0]:.6g} (+{ANALYSIS_RTOL:g} relative), "
                   f"{100 * (res.values[0] / lmi_bound - 1):.3g} % above the LMI's "
                   f"{lmi_bound:.6g}")
    return res


def _failure_message(goals, regions, status, raw):
    if status == INFEASIBLE:
        return ("infeasible (certified by the solver): no controller meets the LMI conditions"
                + (" with these pole regions" if regions else "")
                + ("; with several goals the LMI shares one Lyapunov matrix, which is "
                   "conservative: relax the bounds, or use nonsmooth.tune" if len(goals) > 1 else ""))
    if status == INFEASIBLE_INACCURATE:
        return (f"the solver ended '{raw}': infeasibility suspected, not proven"
                + (" (pole regions in force)" if regions else ""))
    return f"the solver ended with {raw}"


def _explain_infeasibility(problem, res, base):
    """Say which constraint is at fault where the LMI found no controller.

    Each constraint is minimised alone (one goal: the SGC97 LMI has no
    common-Lyapunov conservatism).  Where the goal-alone solve is verified
    below the constraint's bound, the constraint is achievable alone and the
    failure is joint; where an H∞ constraint's lower bound (full-information /
    full-control LMIs, :func:`hinf_lower_bound`) exceeds its bound, it is
    impossible for every controller.  Nothing else is claimed.
    """
    notes, impossible = [], []
    for j, g in enumerate(problem.goals[1:], start=1):
        solo = problem.goal_alone(j)
        # the bound of this goal's own weighted channel w_j -> z_j (with every control and
        # measurement), not of the whole plant's w -> z; None where the goal type has none
        lb = goal_lower_bound(g, solo)
        if lb is not None and lb["reliable"] and lb["bound"] > g.bound * (1 + 1e-6):
            impossible.append(j)
            notes.append(f"{problem.goal_label(j)} is impossible: no controller gets it "
                         f"below {lb['bound']:.6g} (proven lower bound) > bound {g.bound:.6g}")
            continue
        regions = base["regions"]
        r = synthesize(solo, retry=False, margin=base["margin"], solver=base["solver"],
                       solver_options=base["options"], regions=regions)
        where = " with the pole regions" if regions else ""
        if r.success and r.values[0] <= g.bound:
            notes.append(f"{problem.goal_label(j)} alone is achievable{where} "
                         f"({r.values[0]:.6g} ≤ {g.bound:.6g}, verified)")
        elif r.success:
            notes.append(f"{problem.goal_label(j)} alone{where}: the LMI reached {r.values[0]:.6g} "
                         f"> bound {g.bound:.6g} (an achieved value, not a proven optimum)")
    if impossible:
        # a proven-impossible goal explains the failure; the solver's own status stays what it
        # was (a numerical failure is not turned into a certificate)
        res.infeasible_goals = impossible
    res.message += ". " + "; ".join(notes) if notes else ""
