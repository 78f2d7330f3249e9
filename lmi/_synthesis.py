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

import time
import warnings

import control as ct
import cvxpy as cp
import numpy as np

from h2hinf import (DimensionError, GoalError, INFEASIBLE, NUMERICAL_ERROR, OPTIMAL, OPTIMAL_INACCURATE,
                    UNBOUNDED, UNSTABLE, UNVERIFIED, CONSTRAINTS_VIOLATED, Problem,
                    SynthesisResult, balance_states)

__all__ = ["synthesize"]

_STATUS = {
    cp.OPTIMAL: OPTIMAL,
    cp.OPTIMAL_INACCURATE: OPTIMAL_INACCURATE,
    cp.INFEASIBLE: INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: INFEASIBLE,
    cp.UNBOUNDED: UNBOUNDED,
    cp.UNBOUNDED_INACCURATE: UNBOUNDED,
}


def _sym(M):
    return (M + M.T) / 2


class _Scaled:
    """The plant in scaled coordinates, and the maps back to physical units.

    States: diagonal balancing ``x = T x̃`` (powers of two).  Signals:
    ``u = Su ũ``, ``y = Sy ỹ`` so that ``[B2; D12]`` has unit columns and
    ``[C2, D21]`` unit rows.  Goals: each constraint's channel is divided by
    its bound (bound 1), the objective's by ``obj_scale``.  The controller
    for physical signals is ``K = Su K̃ Sy^{-1}``.
    """

    def __init__(self, problem, scale, obj_scale=1.0):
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
        if scale and n:
            d = balance_states(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
            if extra is not None:
                d = d * extra
        else:
            d = np.ones(n)
        A = A * d[None, :] / d[:, None]
        B1, B2 = B1 / d[:, None], B2 / d[:, None]
        C1, C2 = C1 * d[None, :], C2 * d[None, :]
        if scale:
            su = np.linalg.norm(np.vstack([B2, D12]), axis=0)
            sy = np.linalg.norm(np.hstack([C2, D21]), axis=1)
            su = np.where(su > 0, 1.0 / np.where(su > 0, su, 1.0), 1.0)
            sy = np.where(sy > 0, sy, 1.0)
        else:
            su, sy = np.ones(P.nu), np.ones(P.ny)
        self.su, self.sy = su, sy
        self.A, self.B2, self.C2 = A, B2 * su[None, :], C2 / sy[:, None]
        self.D22 = P.D22 * su[None, :] / sy[:, None]
        self.B1, self.C1, self.D11 = B1, C1, D11
        self.D12, self.D21 = D12 * su[None, :], D21 / sy[:, None]
        self.n, self.nu, self.ny = n, P.nu, P.ny
        self.goal_scale = []
        for g in problem.goals[1:]:
            self.goal_scale.append(1.0 / g.bound)
        self.goal_scale.insert(0, 1.0 / obj_scale)
        self.channels = []
        for j, (iw, iz, wi, wo) in enumerate(problem.channels):
            wo = wo * self.goal_scale[j]
            self.channels.append(dict(
                Bj=self.B1[:, iw] * wi[None, :], Cj=wo[:, None] * self.C1[iz],
                Dj=wo[:, None] * self.D11[np.ix_(iz, iw)] * wi[None, :],
                Ej=wo[:, None] * self.D12[iz], Fj=self.D21[:, iw] * wi[None, :]))

    def physical_controller(self, Ak, Bk, Ck, Dk):
        """Undo the signal scaling: K = Su K̃ Sy^{-1}."""
        return (Ak, Bk / self.sy[None, :], self.su[:, None] * Ck,
                self.su[:, None] * Dk / self.sy[None, :])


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
    """CVXPY model of the SGC97 conditions for the scaled plant."""

    def __init__(self, S, kinds, regions, margin, max_norm, active=None, eliminate=True):
        margin, m_xx = _margins(margin)
        n, nu, ny = S.n, S.nu, S.ny
        active = range(len(kinds)) if active is None else active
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
        N0, Z = _feedthrough_subspace(S, kinds, active)
        self.N0, self.Zn = N0, Z
        if Z.shape[1]:
            self.theta = cp.Variable(Z.shape[1], name="theta_N")
            self.Nh = N0 + cp.reshape(Z @ self.theta, (nu, ny), order="F")
        else:
            self.theta = None
            self.Nh = cp.Constant(N0)
        X, Y, Kh, Lh, Mh, Nh = self.X, self.Y, self.Kh, self.Lh, self.Mh, self.Nh
        A, B, C = S.A, S.B2, S.C2
        I = np.eye(n)
        XX = cp.bmat([[Y, I], [I, X]])
        AA = None if self.eliminate_K else cp.bmat([[A @ Y + B @ Mh, A + B @ Nh @ C],
                                                    [Kh, X @ A + Lh @ C]])
        self.AA, self.XX = AA, XX
        self.t = cp.Variable(nonneg=True, name="t0")       # objective: γ0² or ν0²
        cons = [_sym(XX) >> m_xx * np.eye(2 * n)]        # first: replaced in the conditioning solve
        if max_norm is not None:
            cons += [X << max_norm * I, Y << max_norm * I]
        self.goal_cons = []
        self.S, self.kinds, self.active = S, kinds, list(active)
        for j in active:
            ch, kind = S.channels[j], kinds[j]
            Bj, Cj, Dj, Ej, Fj = ch["Bj"], ch["Cj"], ch["Dj"], ch["Ej"], ch["Fj"]
            nwj, nzj = Bj.shape[1], Cj.shape[0]
            bound2 = self.t if j == 0 else 1.0
            # ξ1 and ξ2 parts of B_j(v) (rows) and C_j(v) (columns)
            B1h, B2h = Bj + B @ Nh @ Fj, X @ Bj + Lh @ Fj
            C1h, C2h = Cj @ Y + Ej @ Mh, Cj + Ej @ Nh @ C
            # the goal LMI is [[A(v) + A(v)ᵀ, [M1r; M2r]], [·, Mrr]] ≺ 0 with r = (w, z) for
            # H∞ and r = w for H2; the H2 goal adds [[X(v), C_j(v)ᵀ], [C_j(v), Q]] ≻ 0, tr Q < ν²
            if kind == "Hinf":
                DD = Dj + Ej @ Nh @ Fj
                M1r, M2r = cp.hstack([B1h, C1h.T]), cp.hstack([B2h, C2h.T])
                Mrr = cp.bmat([[-np.eye(nwj), DD.T], [DD, -bound2 * np.eye(nzj)]])
                h2_extra = []
            else:
                M1r, M2r, Mrr = B1h, B2h, cp.Constant(-np.eye(nwj))
                Q = cp.Variable((nzj, nzj), symmetric=True, name=f"Q{j}")
                CC = cp.hstack([C1h, C2h])
                h2_extra = [_sym(cp.bmat([[XX, CC.T], [CC, Q]])) >> margin * np.eye(2 * n + nzj),
                            cp.trace(Q) <= bound2]
            if self.eliminate_K:
                cj = self._split_goal(M1r, M2r, Mrr, margin)
            else:
                Mr = cp.vstack([M1r, M2r])
                M = cp.bmat([[AA + AA.T, Mr], [Mr.T, Mrr]])
                cj = [_sym(M) << -margin * np.eye(M.shape[0])]
            cj += h2_extra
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
        A, B, C = self.S.A, self.S.B2, self.S.C2
        M11, M22 = A @ Y + B @ Mh, X @ A + Lh @ C
        # kept for _recover_Kh: the blocks it needs, and A + B N̂ C of M21 = K̂ + (A + B N̂ C)ᵀ
        self._blocks = (M1r, M2r, Mrr, A + B @ Nh @ C)
        halves = [cp.bmat([[M + M.T, Mr], [Mr.T, Mrr]]) for M, Mr in ((M11, M1r), (M22, M2r))]
        return [_sym(H) << -margin * np.eye(H.shape[0]) for H in halves]

    def values(self):
        v = {k: getattr(self, k).value for k in ("X", "Y", "Lh", "Mh")}
        v["Nh"] = np.asarray(self.Nh.value, float).reshape(self.N0.shape)
        v["Kh"] = self._recover_Kh(v) if self.eliminate_K else self.Kh.value
        return v

    def _recover_Kh(self, v):
        """K̂ that makes the full goal LMI negative given its two halves (see _split_goal).

        ``M21 = M2r Mrr⁻¹ Mr1`` cancels the off-diagonal block of the Schur
        complement with respect to ``Mrr ≺ 0``, which leaves the two halves'
        Schur complements on the diagonal — both negative definite.
        """
        M1r, M2r, Mrr, ANC = (np.atleast_2d(np.asarray(e.value, float)) for e in self._blocks)
        return M2r @ np.linalg.solve(Mrr, M1r.T) - ANC.T


def _feedthrough_subspace(S, kinds, active=None):
    """``N0, Z`` with ``{N : D_j + E_j N F_j = 0, H2 goals j} = {N0 + vec⁻¹(Z θ)}``.

    ``vec(E N F) = (Fᵀ ⊗ E) vec N``; ``N0`` is the least-squares solution and
    ``Z`` an orthonormal basis of the null space (SVD, rank at ``1e-12·σ_max``).
    Without H2 goals ``Z = I``.  An inconsistent system (no ``N`` cancels the
    feedthrough) leaves ``N0`` with a residual; the goal check reports it.
    """
    nu, ny = S.nu, S.ny
    active = range(len(kinds)) if active is None else active
    rows, rhs = [], []
    for j in active:
        ch = S.channels[j]
        if kinds[j] == "H2" and (np.any(ch["Dj"]) or (np.any(ch["Ej"]) and np.any(ch["Fj"]))):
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


def _project_feedthrough(S, kinds, Nh):
    """Project ``N̂`` onto ``{N : D_j + E_j N F_j = 0}`` for every H2 goal.

    ``N̂`` is built on that set (:func:`_feedthrough_subspace`); the solver's
    ``θ`` and the affine map leave rounding the H2 norm must not see.
    Orthogonal projection onto ``{N0 + vec⁻¹(Z θ)}``, tiny entries zeroed.
    """
    if "H2" not in kinds:
        return Nh
    N0, Z = _feedthrough_subspace(S, kinds)
    x0, x = N0.ravel(order="F"), Nh.ravel(order="F")
    x = x0 + Z @ (Z.T @ (x - x0))
    x[np.abs(x) <= 1e-13 * max(1.0, np.max(np.abs(x)))] = 0.0
    return x.reshape(Nh.shape, order="F")


def _solve(prob, solver, options, verbose):
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # CVXPY warns "Solution may be inaccurate"; we report the status instead
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, verbose=verbose, **options)
        status = _STATUS.get(prob.status, NUMERICAL_ERROR)
        raw = prob.status
    except cp.error.SolverError as exc:
        status, raw = NUMERICAL_ERROR, f"SolverError: {exc}"
    return status, raw, time.perf_counter() - t0


def _reconstruct(S, v):
    """Controller matrices from the LMI variables (SGC97, Sec. IV)."""
    X, Y, Kh, Lh, Mh, Nh = (v[k] for k in ("X", "Y", "Kh", "Lh", "Mh", "Nh"))
    X, Y = (X + X.T) / 2, (Y + Y.T) / 2
    n = S.n
    A, B, C = S.A, S.B2, S.C2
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


def riccati_state_scaling(problem, iw, iz):
    """Diagonal state factors that balance the H2 Riccati solutions' diagonals.

    With ``X`` the control and ``Y`` the filter Riccati solution of the H2
    problem on channel ``iw → iz`` (regular ``D12``, ``D21``), in the balanced
    coordinates ``synthesize`` uses, ``s_i = (Y_ii / X_ii)^{1/4}`` (powers of
    two) makes ``X̃_ii = Ỹ_ii = sqrt(X_ii Y_ii)``: the diagonal part of the
    Riccati-based congruence scaling, exact (no eigenvalue clipping).
    Returns the factors for ``synthesize(..., scale=s)``.
    """
    from h2hinf._riccati import h2syn
    P = problem.plant
    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    d = balance_states(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
    _, info = h2syn(P, iw, iz)
    X = info["X"] * d[:, None] * d[None, :]          # x = D x̃:  X̃ = D X D,  Ỹ = D⁻¹ Y D⁻¹
    Y = info["Y"] / d[:, None] / d[None, :]
    x, y = np.abs(np.diag(X)), np.abs(np.diag(Y))
    x, y = np.maximum(x, 1e-16 * x.max()), np.maximum(y, 1e-16 * y.max())
    return np.exp2(np.round(np.log2((y / x) ** 0.25)))


def synthesize(problem, *, regions=(), margin=1e-6, slack=1e-3, condition=False, scale=True,
               max_norm=None, obj_scale=None, retry=True, solver="CLARABEL",
               solver_options=None, verbose=False, eliminate=True):
    r"""Full-order multi-objective controller by the SGC97 LMIs.

    Minimises the objective's norm subject to every constraint, all goals
    sharing one Lyapunov pair ``(X, Y)``.  The result's ``bounds`` are the
    LMI certificates; its ``values`` are recomputed from ``lft(P, K)`` with
    :func:`h2hinf.hinfnorm`/:func:`h2hinf.h2norm` — usually better than the
    bounds, since the common Lyapunov matrix is conservative.

    Parameters
    ----------
    problem : h2hinf.Problem
    regions : sequence of DecayRate, Disk or Sector
        Optional closed-loop pole regions (Chilali & Gahinet 1996).
    margin : float or (float, float)
        Strictness margin: ``≺ 0`` is imposed as ``≼ -margin·I`` (scaled units).
        A pair ``(m_goals, m_coupling)`` sets the goal LMIs' and the coupling
        ``[[Y, I], [I, X]] ≽ m_coupling·I`` separately.  Both trade the
        certificate against a reconstructable controller where the certificate
        has a large dynamic range: on ET-LF (SDPA, 200 bit) margins (0, 0) gave
        the optimum 0.83997 but cond(I - XY) = 6e26, (0, 1e-9) a certificate
        3.64 and still no stable reconstruction, (1e-9, 1e-9) a certificate
        5.23 with a verified controller (``python -m compare etlf-lmi``).
        1e-6 sits above Clarabel's feasibility tolerance (1e-8): with 1e-8 the
        reference cases ended 'optimal_inaccurate' and achieved values could
        exceed their bounds.
    slack : float
        Relative objective slack allowed in the conditioning solve.
    condition : bool
        Re-solve at ``(1 + slack)`` times the optimum maximising β (see module
        notes) for a better-conditioned reconstruction.  Off by default: on
        the reference cases it raised β only to 1.001–1.04 and cost accuracy
        (Clarabel ended 'optimal_inaccurate' more often).
    scale : bool or array_like
        Balance states and normalise controls/measurements before solving.
        An array of ``nx`` positive factors ``s`` applies the extra diagonal
        state scaling ``x = diag(s) x̃`` on top of the balancing (e.g. chosen
        from Riccati solutions, see :func:`riccati_state_scaling`).
    max_norm : float or None
        Explicit bound ``X, Y ≼ max_norm·I`` (scaled units); none by default
        (a cap of 1e4 made Skogestad–Postlethwaite Ex. 2.11 18 % worse).
    obj_scale : float, optional
        Expected size of the objective's norm; its channel is divided by it
        so that the solver sees a value near 1 (default: 1, then adapted).
    retry : bool
        When an attempt fails (solver error, or a reconstructed controller
        that is unstable or violates a constraint), retry along a fixed
        ladder — larger margin, the conditioning solve, objective scales
        ×10 … ×1e7 — and re-solve once with the objective scaled by the
        bound found when that bound is far from the scale used (ratio
        outside [1/3, 100]) or the solve ended 'optimal_inaccurate'.  Every
        attempt is listed in ``result.attempts``; the verified attempt with
        the smallest objective bound is returned.
    solver : str
        A CVXPY SDP solver (default Clarabel).
    solver_options : dict, optional
        Passed to ``cvxpy.Problem.solve``.
    eliminate : bool
        With one goal and no pole region, solve the K̂-eliminated LMIs and
        recover K̂ in closed form (see module notes; half the time at n ≥ 40).
        ``False`` keeps K̂ as an SDP variable: where ``I - XY`` is extremely
        ill-conditioned the solver's own K̂ is more consistent with its X, Y
        than the recovered one (ET-LF with SDPA at margin 1e-9: the full form
        gave a verified controller, the eliminated form an unstable one).

    Returns
    -------
    h2hinf.SynthesisResult
        ``K``, ``bounds``, ``values``, ``success``, ``status``, ``message``,
        ``stable``, ``solver_status`` (CVXPY's), ``solve_time``, ``X``, ``Y``,
        ``cond_I_minus_XY``, ``beta``, ``attempts``.

    Raises
    ------
    NotStabilizableError, NotDetectableError
        Before any solve, when no controller can stabilise the plant.
    GoalError
        When an H2 goal's closed-loop feedthrough ``D11 + D12 Dk D21`` cannot vanish.
    """
    if not isinstance(problem, Problem):
        raise TypeError(f"synthesize takes an h2hinf.Problem; got {type(problem).__name__}")
    problem.check_assumptions()
    kinds = [g.kind for g in problem.goals]
    S0 = _Scaled(problem, scale)
    for j, ch in enumerate(S0.channels):
        if kinds[j] == "H2" and np.any(ch["Dj"]) and not (np.any(ch["Ej"]) and np.any(ch["Fj"])):
            raise GoalError(
                f"{problem.goal_label(j)}: the channel has feedthrough D11 ≠ 0 that no controller "
                "can cancel (D12 or D21 is zero on it), so its H2 norm is infinite for every K; "
                "remove the direct term or use an Hinf goal")
    N0, _ = _feedthrough_subspace(S0, kinds)
    for j, ch in enumerate(S0.channels):
        if kinds[j] == "H2":
            res = ch["Dj"] + ch["Ej"] @ N0 @ ch["Fj"]
            if np.max(np.abs(res), initial=0.0) > 1e-9 * max(1.0, np.max(np.abs(ch["Dj"]), initial=0.0)):
                raise GoalError(
                    f"{problem.goal_label(j)}: no controller feedthrough D_K makes "
                    "D11 + D12 D_K D21 vanish on this channel (together with the other H2 goals), "
                    "so its H2 norm is infinite for every K; use an Hinf goal for it")
    options = {} if solver_options is None else dict(solver_options)
    if str(solver).upper() == "CLARABEL":
        # Clarabel's chordal decomposition splits the dense LMI blocks into overlapping
        # cliques that cost more than they save: one solve at n = 30 (seeded random
        # plant, H∞) took 41 s with it and 8.4 s without
        options.setdefault("chordal_decomposition_enable", False)
    s0 = 1.0 if obj_scale is None else float(obj_scale)
    base = dict(regions=regions, margin=margin, slack=slack, condition=condition, scale=scale,
                max_norm=max_norm, solver=solver, options=options, verbose=verbose,
                eliminate=eliminate)
    ladder = [dict(obj_scale=s0)]
    if retry:
        ladder += [dict(obj_scale=s0, margin=tuple(max(m, 1e-4) for m in _margins(margin))),
                   dict(obj_scale=s0, condition=True, slack=max(slack, 1e-2))]
        ladder += [dict(obj_scale=s0 * 10.0 ** k) for k in range(1, 8)]
    attempts, verified, rescaled, first = [], [], False, None
    queue = list(ladder)
    while queue:
        over = queue.pop(0)
        kw = {**base, **over}
        r = _attempt(problem, kinds, **kw)
        first = first or r
        attempts.append({"obj_scale": kw["obj_scale"], "margin": kw["margin"],
                         "condition": kw["condition"], "status": r.status,
                         "solver_status": r.solver_status, "bound": r.bounds[0],
                         "value": r.values[0], "success": r.success,
                         "seconds": r.setup_time + r.solve_time})
        if r.success:
            verified.append(r)
            ratio = r.bounds[0] / kw["obj_scale"]
            # re-solve at the scale found when the objective came out far from its scale
            # (t = (γ/s)² outside [1/9, 1e4]) or the solve was inaccurate; a first solve at
            # γ/s = 11 (n = 20 random plant, 'optimal') is not repeated: that doubled the time
            off_scale = not 1 / 3 <= ratio <= 100 or r.status == OPTIMAL_INACCURATE
            if retry and not rescaled and off_scale and r.bounds[0] > 0:
                rescaled = True
                queue = [dict(obj_scale=r.bounds[0])]
                continue
            break
        if len(attempts) == 1 and len(kinds) > 1 and r.status in (INFEASIBLE, NUMERICAL_ERROR):
            culprits = _diagnose_constraints(problem, {**base, "obj_scale": s0})
            if culprits:
                r.status = INFEASIBLE
                r.message = "infeasible: " + "; ".join(
                    f"{problem.goal_label(j)} cannot be met: its best achievable value alone is "
                    f"{best:.6g} > bound {bnd:.6g}" for j, best, bnd in culprits) + \
                    "; relax that bound"
                r.infeasible_goals = [j for j, _, _ in culprits]
                break
        if (r.status == INFEASIBLE and r.solver_status == cp.INFEASIBLE
                and (len(kinds) > 1 or regions)):
            break  # certified infeasible constraints: retrying does not help
        # (without constraints the LMI is always feasible for a stabilisable,
        # detectable plant: an infeasibility claim there is numerical, so retry)
    if verified:
        best = min(verified, key=lambda x: x.bounds[0])
    else:
        best = first
    best.attempts = attempts
    best.solve_time = sum(a["seconds"] for a in attempts)
    if len(attempts) > 1:
        best.message += f" (after {len(attempts)} attempts, see result.attempts)"
    return best


def _attempt(problem, kinds, *, regions, margin, slack, condition, scale, max_norm, obj_scale,
             solver, options, verbose, eliminate=True):
    """One scaled solve, reconstruction and verification."""
    S = _Scaled(problem, scale, obj_scale)
    t_setup = time.perf_counter()
    lmi = _LMI(S, kinds, regions, margin, max_norm, eliminate=eliminate)
    cvx = cp.Problem(cp.Minimize(lmi.t), lmi.constraints)
    setup_time = time.perf_counter() - t_setup
    status, raw, solve_time = _solve(cvx, solver, options, verbose)
    res = SynthesisResult(K=None, bounds=[np.nan] * len(kinds), values=[np.inf] * len(kinds),
                          success=False, status=status, solver_status=raw, setup_time=setup_time,
                          solve_time=solve_time, stable=False, beta=1.0)
    if status not in (OPTIMAL, OPTIMAL_INACCURATE) or lmi.X.value is None:
        res.message = _failure_message(kinds, regions, status, raw)
        return res
    t_opt = float(lmi.t.value)
    v = lmi.values()
    if condition and S.n:
        # conditioning solve: objective within slack, maximise β
        beta = cp.Variable(name="beta2")
        lmi2 = _LMI(S, kinds, regions, margin, max_norm, eliminate=eliminate)
        cons2 = [c for c in lmi2.constraints[1:]] + [
            _sym(cp.bmat([[lmi2.Y, beta * np.eye(S.n)], [beta * np.eye(S.n), lmi2.X]]))
            >> _margins(margin)[1] * np.eye(2 * S.n),
            lmi2.t <= (1 + slack) * t_opt + _margins(margin)[0], beta >= 1, beta <= 1e3]
        cvx2 = cp.Problem(cp.Maximize(beta), cons2)
        st2, raw2, t2 = _solve(cvx2, solver, options, verbose)
        res.solve_time += t2
        if st2 in (OPTIMAL, OPTIMAL_INACCURATE) and lmi2.X.value is not None:
            v = lmi2.values()
            t_opt = float(lmi2.t.value)
            res.beta = float(beta.value)
            if st2 == OPTIMAL_INACCURATE:
                res.status = OPTIMAL_INACCURATE
        res.conditioning_status = raw2
    v["Nh"] = _project_feedthrough(S, kinds, v["Nh"])
    Kt, cond = _reconstruct(S, v)
    Ak, Bk, Ck, Dk = _undo_d22(*Kt, S.D22)
    Ak, Bk, Ck, Dk = S.physical_controller(Ak, Bk, Ck, Dk)
    res.K = ct.StateSpace(Ak, Bk, Ck, Dk, remove_useless_states=False)
    res.X, res.Y = v["X"], v["Y"]
    res.cond_I_minus_XY = cond
    bounds = [np.sqrt(max(t_opt, 0.0)) / S.goal_scale[0]] + [g.bound for g in problem.goals[1:]]
    res.bounds = bounds
    ev = problem.evaluate(res.K)
    res.values, res.stable = ev["values"], ev["stable"]
    # achieved ≤ certified, up to the solver's relative accuracy
    within = all(val <= b * (1 + 1e-4) for val, b in zip(res.values, bounds))
    if not ev["stable"]:
        res.status = UNSTABLE
        res.message = (f"LMI solved ({raw}) but the reconstructed controller does not stabilise "
                       f"the loop (cond(I - XY) = {cond:.1e}); try a larger margin or "
                       "condition=True")
    elif not within:
        res.status = UNVERIFIED
        worst = max(range(len(bounds)), key=lambda i: res.values[i] / bounds[i])
        res.message = (f"LMI {raw} but the controller does not achieve the certificate: "
                       f"{problem.goal_label(worst)} is {res.values[worst]:.6g} > bound "
                       f"{bounds[worst]:.6g} (solver inaccuracy; cond(I - XY) = {cond:.1e})")
    elif ev["violations"]:
        res.status = CONSTRAINTS_VIOLATED
        names = ", ".join(problem.goal_label(i) for i in ev["violations"])
        res.message = (f"LMI solved ({raw}) but the controller violates {names} when "
                       f"re-evaluated (cond(I - XY) = {cond:.1e})")
    else:
        res.success = True
        res.message = (f"LMI {raw}; controller verified: closed loop stable, every goal "
                       "within its bound")
    res.within_bounds = within
    return res


def _failure_message(kinds, regions, status, raw):
    if status == INFEASIBLE:
        return ("infeasible: no controller meets the LMI conditions"
                + (" with these pole regions" if regions else "")
                + ("; the constraints may be jointly infeasible with one common Lyapunov "
                   "matrix (the LMI relaxation is conservative): relax the bounds or use "
                   "nonsmooth.tune" if len(kinds) > 1 else ""))
    return (f"solver ended with {raw}; the problem may be badly scaled — check the plant's "
            "units, try obj_scale near the expected norm, a larger margin, or another solver")


def _diagnose_constraints(problem, base):
    """Minimise each constraint's norm alone; those whose optimum exceeds the bound.

    For one goal the SGC97 LMI is exact (no common-Lyapunov conservatism), so
    a constraint whose own optimum is above its bound is infeasible for every
    controller.  Returns ``[(index, best, bound), ...]``.
    """
    out = []
    for j, g in enumerate(problem.goals[1:], start=1):
        solo = Problem(problem.plant.sys, problem.nmeas, problem.ncon,
                       objective=type(g)(g.inputs, g.outputs, input_weight=g.input_weight,
                                         output_weight=g.output_weight))
        solo.channels = [problem.channels[j]]
        r = _attempt(solo, [g.kind], **{**base, "obj_scale": g.bound})
        if r.status in (OPTIMAL, OPTIMAL_INACCURATE, UNVERIFIED, UNSTABLE) and \
                r.bounds[0] > g.bound * (1 + 1e-6):
            out.append((j, float(r.bounds[0]), g.bound))
    return out
