r"""A non-smooth constrained descent method in the style of Apkarian & Noll.

Best read with P. Apkarian, D. Noll, "Nonsmooth H∞ synthesis", IEEE TAC
51(1), 2006, and P. Apkarian, D. Noll, A. Rondepierre, "Mixed H2/H∞ control
via nonsmooth optimization", SIAM J. Control Optim. 47(3), 2008 (ANR08).

Program: minimise :math:`f(x)` subject to :math:`c(x) = \max_j c_j(x) \le 0`.
At the iterate :math:`x` the *progress function* (ANR08, eq. (7))

.. math:: F(y, x) = \max\{\, f(y) - f(x) - \mu\, c(x)_+,\; c(y) - c(x)_+ \,\}

has :math:`F(x, x) = 0`; a step that makes it negative either decreases
:math:`f` while keeping feasibility, or reduces the infeasibility.  Each
branch is itself a finite max of smooth *pieces* (one per active peak
frequency and singular value, per H2 goal, per constraint).  The tangent
program is the quadratic model over the ε-enriched set of pieces
:math:`(v_i, g_i)` (values relative to :math:`F(x,x) = 0`):

.. math:: \min_d\; \max_i\, (v_i + g_i^T d) + \tfrac12 d^T B d
          \;=\; \max_{\lambda \in \Delta}\; \lambda^T v - \tfrac12 (G\lambda)^T B^{-1} (G\lambda),

solved in its dual over the simplex (an exact active-set method);
:math:`d = -B^{-1} G \lambda`.
:math:`B^{-1}` is a BFGS approximation updated with the aggregate
subgradients (as in Lewis & Overton's non-smooth BFGS); the step is accepted
by an Armijo test on :math:`F` along :math:`d` with backtracking.  Deviation
from ANR08: where singular values coalesce the Clarke subdifferential (a set
of PSD multipliers) is approximated from inside by a polyhedron — one piece per
singular value and, for each nearly coalescing pair, the four combinations
``(e_a ± e_b)/√2``, ``(e_a ± i e_b)/√2`` (:func:`nonsmooth._pieces._directions`)
— instead of a semidefinite tangent program.
"""

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["Evaluation", "progress_descent"]


@dataclass
class Evaluation:
    """What the optimiser needs at a point.

    ``ok`` False means the point is not admissible (closed loop unstable).
    ``f`` objective; ``c`` list of normalised constraint values (≤ 0 feasible);
    ``f_pieces`` list of ``(value, grad)``; ``c_pieces`` one such list per constraint.
    """

    ok: bool
    f: float = np.inf
    c: list = field(default_factory=list)
    f_pieces: list = field(default_factory=list)
    c_pieces: list = field(default_factory=list)
    #: the evaluator proved ``f > f_max`` or some ``c_j > c_max`` without computing all goals
    rejected: bool = False
    #: the evaluator proved ``f ≤ f_max`` and every ``c_j ≤ c_max`` (values not computed)
    accepted: bool = False

    @property
    def cmax(self):
        return max(self.c) if self.c else -np.inf


def _simplex_qp(M, v, tol=1e-12):
    """max_λ∈Δ λᵀv - ½ λᵀMλ  (M ⪰ 0), by a primal active-set method.

    Exact in finitely many steps (the piece sets are small: 2 to a few
    dozen).  Solved in the variables ``μ = s∘λ``, ``s_i = √M_ii``, in which the
    Hessian ``C = S⁻¹MS⁻¹`` has a unit diagonal: piece gradients differ by up
    to eight decades (COMPleib ROC9: diag M from 1.8e-2 to 5.2e15), and in
    ``λ`` a KKT solve and a regularisation scaled to the largest piece lose the
    small ones (the returned λ predicted an increase along d; in ``μ``,
    primal and dual values agree).  On the support S,
    ``[C_SS a_S; a_Sᵀ 0][μ_S; τ] = [u_S; 1]`` with ``a = 1/s``, ``u = v/s``; a
    candidate leaving the orthant is cut back by a ratio test and the blocking
    index dropped; otherwise the index with the most negative multiplier
    ``ν_j = (Cμ - u + τa)_j`` enters.  ``C`` is projected onto the PSD cone
    (rounding) and regularised by ``1e-12 I``.  (Accelerated projected
    gradient, used before, stopped at 400 iterations short of the optimum on
    30–80 % of the 3- and 4-piece problems of COMPleib runs; SLSQP returned
    non-optimal vertices on badly scaled piece sets.)
    """
    m = v.size
    if m == 1:
        return np.ones(1)
    M = 0.5 * (M + M.T)
    s = np.sqrt(np.maximum(np.diag(M), 0.0))
    # pieces whose gradient vanishes (‖g‖ ≤ 1e-12 of the largest: a constraint these
    # variables do not move) keep the largest scale: scaled by their own, u = v/s and
    # a = 1/s become huge and the active set never lets the informative pieces in (λ on the
    # constant piece alone, d = 0, a false "converged")
    s = np.where(s > 1e-12 * s.max(), s, max(s.max(), 1.0))
    C = M / s[:, None] / s[None, :]
    ev, V = np.linalg.eigh(C)
    if ev[0] < 0:
        C = (V * np.maximum(ev, 0.0)) @ V.T
    C = C + 1e-12 * np.eye(m)
    a, u = 1.0 / s, v / s
    k = int(np.argmin(0.5 * np.diag(M) - v))        # the best vertex starts
    mu = np.zeros(m)
    mu[k] = s[k]
    S = [k]
    for _ in range(20 * m):
        Sa = np.array(S)
        K = np.zeros((Sa.size + 1, Sa.size + 1))
        K[:-1, :-1] = C[np.ix_(Sa, Sa)]
        K[:-1, -1] = K[-1, :-1] = a[Sa]
        try:
            sol = np.linalg.solve(K, np.r_[u[Sa], 1.0])
        except np.linalg.LinAlgError:                # (not seen with finite pieces)
            sol = np.linalg.lstsq(K, np.r_[u[Sa], 1.0], rcond=None)[0]
        cand, tau = sol[:-1], sol[-1]
        if np.any(cand < 0):
            p = cand - mu[Sa]                        # step towards the candidate, cut at μ_i = 0
            neg = np.nonzero(p < 0)[0]
            r = mu[Sa[neg]] / -p[neg]
            i = int(np.argmin(r))
            mu[Sa] = np.maximum(mu[Sa] + r[i] * p, 0.0)
            mu[Sa[neg[i]]] = 0.0
            S.remove(int(Sa[neg[i]]))
            continue
        mu = np.zeros(m)
        mu[Sa] = cand
        nu = C @ mu - u + tau * a
        nu[Sa] = np.inf
        j = int(np.argmin(nu))
        if not nu[j] < -tol * (np.max(np.abs(u)) + np.max(np.abs(tau * a)) + 1e-300):
            break
        S.append(j)
    lam = mu * a
    return lam / lam.sum()


def _tangent_qp(Hinv, G, v):
    """λ of the tangent program with ``M = Gᵀ B⁻¹ G`` formed as ``ZᵀZ``, ``Z = B^{-1/2} G``
    (``Hinv = None``: ``B = I``).

    The product ``Gᵀ B⁻¹ G`` of gradients many decades apart, through an
    ill-conditioned BFGS matrix, comes out indefinite in floating point (an
    eigenvalue -8e-8 of the unit-scaled M on COMPleib ROC9): the QP is then not
    convex, its KKT point not its minimum, and the tangent program predicted an
    *increase* along d (the run then stopped as "converged").  The Gram form is
    PSD to rounding.  Negative eigenvalues of ``B⁻¹`` itself (rounding of the
    updates) are clipped.  Where piece gradients differ by more than about
    eight decades (ROC9: 2e8 against 0.1) even this leaves θ > 0 at a
    non-stationary point now and then; the run then ends as "converged" too.
    """
    # (the program is invariant under (M, v) → (M, v)/c: scale G to unit size first,
    # so that ZᵀZ cannot overflow — abscissa gradients at near-defective eigenvalues
    # reach 1e160)
    c = np.max(np.abs(G)) if G.size else 1.0
    c = c if np.isfinite(c) and c > 0 else 1.0
    if Hinv is None:
        Z = G / c
    else:
        try:
            # B⁻¹ = R Rᵀ (Cholesky, cheaper than eigh): Z = Rᵀ G
            Z = np.linalg.cholesky(Hinv).T @ (G / c)
        except np.linalg.LinAlgError:
            w, U = np.linalg.eigh(Hinv)          # not numerically PD: clip its eigenvalues
            Z = (np.sqrt(np.maximum(w, 0.0))[:, None] * U.T) @ (G / c)
    return _simplex_qp(Z.T @ Z, v / c / c)


def _box_direction(Hinv, G, v, lam, x, lower, upper):
    r"""The tangent program's step with the box's active bounds held: ``(d, λ)``.

    ``d = -B⁻¹ G λ``; a variable at a bound that ``d`` would leave is fixed and the
    program solved again on the free variables (the free block of ``B⁻¹``), until no
    fixed variable is left: the step, and its predicted decrease
    :math:`\theta = \max_i (v_i + g_i^T d) \le 0`, are the program's on the face of the box
    (clipping ``d`` instead can predict an increase).
    """
    n = x.size
    fixed = np.zeros(n, bool)
    d = -Hinv @ (G @ lam)
    for _ in range(n):
        leave = ~fixed & (((x <= lower) & (d < 0)) | ((x >= upper) & (d > 0)))
        if not leave.any():
            break
        fixed |= leave
        free = ~fixed
        d = np.zeros(n)
        if free.any():
            Hf, Gf = Hinv[np.ix_(free, free)], G[free]
            lam = _tangent_qp(Hf, Gf, v)
            d[free] = -Hf @ (Gf @ lam)
        else:
            lam = _tangent_qp(None, G[:0], v)
    return d, lam


def _pieces_of_F(E, f_ref, mu, eps):
    """Pieces (v_i, g_i) of F(·, x) at x, within eps of the max (= 0)."""
    cp = max(E.cmax, 0.0)
    vals, grads = [], []
    for v, g in E.f_pieces:
        vals.append((v - E.f) / f_ref - mu * cp)
        grads.append(g / f_ref)
    for pieces in E.c_pieces:
        for v, g in pieces:
            vals.append(v - cp)
            grads.append(g)
    vals = np.array(vals)
    if vals.size == 0:
        return vals, np.zeros((0, 0))
    grads = np.array(grads)
    # a piece whose gradient overflowed (the spectral abscissa at a defective
    # eigenvalue: w*v → 0) carries no direction
    finite = np.isfinite(vals) & np.all(np.isfinite(grads), axis=1)
    if not np.any(finite):
        return vals[:0], np.zeros((grads.shape[1], 0))
    top = np.max(vals[finite])
    keep = finite & (vals >= top - eps)
    return vals[keep], grads[keep].T


def _F(Ey, Ex, f_ref, mu):
    if not Ey.ok or Ey.rejected:
        return np.inf
    cp = max(Ex.cmax, 0.0)
    a = (Ey.f - Ex.f) / f_ref - mu * cp
    b = (Ey.cmax - cp) if Ey.c else -np.inf
    return max(a, b)


def _better(Ea, Eb):
    """True when ``Ea`` is a better point than ``Eb``: feasible with a lower objective, or
    feasible where ``Eb`` is not, or (both infeasible) a smaller worst violation."""
    fa, fb = Ea.cmax <= 0, Eb.cmax <= 0
    if fa != fb:
        return fa
    return Ea.f < Eb.f if fa else Ea.cmax < Eb.cmax

def _metric(Hinv, prev, G, v):
    """The inverse Hessian of this step and the tangent program's multipliers under it.

    On a (re)start (``prev`` None) the identity, scaled so that the first step moves x by
    ~0.1; else the BFGS update of ``Hinv`` with the last step ``s`` and the change of the
    aggregate gradient, where its curvature ``s·y`` is positive.
    """
    n = Hinv.shape[0]
    if prev is None:
        lam = _tangent_qp(None, G, v)
        ga = G @ lam
        ga_max = np.max(np.abs(ga)) if ga.size else 0.0
        gn = ga_max * np.linalg.norm(ga / ga_max) if ga_max > 0 else 0.0   # no overflow
        Hinv = np.eye(n) * (0.1 / gn if gn > 0 else 1.0)
    lam = _tangent_qp(Hinv, G, v)
    if prev is not None:                     # BFGS update of the inverse Hessian
        s, g_old = prev
        yk = G @ lam - g_old
        sy = s @ yk
        if sy > 1e-12 * np.linalg.norm(s) * np.linalg.norm(yk):
            rho = 1.0 / sy
            V = np.eye(n) - rho * np.outer(s, yk)
            Hinv = V @ Hinv @ V.T + rho * np.outer(s, s)
            Hinv = 0.5 * (Hinv + Hinv.T)
            lam = _tangent_qp(Hinv, G, v)
    return Hinv, lam


def _armijo_search(evaluate, x, d, E, theta, f_ref, mu, lower, upper, max_backtracks):
    r"""Backtracking along ``d`` from ``x`` until the Armijo test
    :math:`F(y, x) \le 10^{-4} t \theta` holds on the full values of ``y``.

    Returns ``(y, E_y, t, evaluations)``; ``y`` is None where ``max_backtracks`` halvings
    found no such point.
    """
    t, nfev = 1.0, 0
    cp_x = max(E.cmax, 0.0)
    for _ in range(max_backtracks):
        y = np.clip(x + t * d, lower, upper)
        thr = 1e-4 * t * theta               # Armijo: F(y, x) <= thr, F as in _F
        Ey = evaluate(y, False, reject=(E.f + f_ref * (thr + mu * cp_x), cp_x + thr))
        nfev += 1
        if Ey.accepted or _F(Ey, E, f_ref, mu) <= thr:
            # the test again on the full values (with the pieces the next step needs):
            # an early acceptance that the values do not confirm is a backtrack
            Ey = evaluate(y, True)
            nfev += 1
            if Ey.ok and _F(Ey, E, f_ref, mu) <= thr:
                return y, Ey, t, nfev
        t *= 0.5
    return None, None, t, nfev



def _feasible_decrease(history, window, rtol):
    """The relative decrease of ``f`` over the last ``window`` accepted steps where it is at
    most ``rtol`` and both ends are feasible (``history`` of ``(f, cmax)``), else None."""
    if not (rtol > 0 and len(history) > window):
        return None
    (f0, c0), (f1, c1) = history[-1 - window], history[-1]
    if c1 <= 0 and c0 <= 0 and f0 - f1 <= rtol * abs(f1):
        return (f0 - f1) / abs(f0) if f0 else 0.0
    return None


def progress_descent(evaluate, x0, lower, upper, *, maxiter=300, tol=1e-7, mu=1.0, eps=0.1,
                     f_ref=None, stop=None, max_backtracks=30, ftol=0.0, window=10,
                     target=None, callback=None, vtol=0.0, vwindow=30):
    r"""Run the progress-function descent from an admissible ``x0``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x, pieces: bool, eps=None, reject=None) -> Evaluation``; ``eps``
        widens the activity threshold of the pieces when the line search fails;
        ``reject=(f_max, c_max)`` lets the evaluator stop early with
        ``rejected=True`` once it has proved ``f(x) > f_max`` or a
        ``c_j(x) > c_max`` (the Armijo test then fails, as it would have), or
        return ``accepted=True`` once it has proved ``f ≤ f_max`` and every
        ``c_j ≤ c_max``.  An early acceptance is a shortcut only: the accepted point is
        evaluated in full and the Armijo test repeated on its values before the step is
        taken, so a wrong early decision costs a backtrack, never a rise of ``F``.
    x0, lower, upper : ndarray
        Start and box bounds (``x0`` is projected into the box).
    stop : callable, optional
        ``stop(E)`` True ends the run early (e.g. stabilisation reached).
    ftol, window : float, int
        Relative-progress test: at a feasible iterate, stop ("converged") when
        ``f`` decreased by at most ``ftol·|f|`` over the last ``window``
        accepted steps.  ``ftol = 0`` (default) disables it: only the
        stationarity test ``θ > -tol`` ends the run.
    vtol, vwindow : float, int
        The relative accuracy of the values of ``f`` (an H∞ objective's level set is
        certain to :math:`\gamma \le \|G\|_\infty \le (1 + 2\,tol)\gamma`: ``vtol = 2 tol``).
        At a feasible iterate, a decrease of at most ``vtol·|f|`` over the last ``vwindow``
        accepted steps is below what the values can tell from no decrease: the run stops
        ("converged", convergence ``"accuracy"``).  ``vtol = 0`` (default): off.  The window
        is longer than ``ftol``'s: over 10 steps, COMPleib AC11 and HF2D18 have plateaus
        of less than 2e-8 after which the descent resumes (AC11: 2.88456 → 2.87882).
    target : float, optional
        Stop ("converged", convergence ``"target"``) at the first feasible iterate (the
        start included) with ``f ≤ target``: the objective is a goal to reach, not to drive
        further down (systune's ``SoftTarget``).
    callback : callable, optional
        ``callback(it, E, t, stationarity)`` after each accepted step (``t`` the step
        length along ``d``), e.g. for progress output.

    Returns
    -------
    dict
        ``x``, ``E`` — the *best* point met (a feasible one with the lowest ``f``; where
        none is feasible, the one with the smallest violation ``c(x)``), never worse than
        an admissible start —, ``status``, ``message``, ``nit``, ``nfev``, ``history``
        (list of ``(f, cmax)`` of the accepted iterates), ``stationarity`` (the last
        predicted decrease :math:`-\theta` of the tangent program, ``nan`` before the
        first), ``convergence`` (``"stationary"``, ``"relative_progress"``, ``"accuracy"``,
        ``"target"``, ``"stop"`` or ``None``) and ``best_iteration`` (the index of the returned point in ``history``).

    Notes
    -----
    Along the accepted iterates a feasible ``x`` is followed by a feasible ``y`` with
    :math:`f(y) \le f(x) + 10^{-4} t \theta f_{ref} < f(x)` (the Armijo test on the first
    branch of :math:`F` with :math:`c(x)_+ = 0`): the objective never rises on feasible
    iterates.
    """
    x = np.clip(np.asarray(x0, float), lower, upper)
    E = evaluate(x, True)
    nfev = 1
    if not E.ok:
        return dict(x=x, E=E, status="unstable_start", nit=0, nfev=nfev, history=[],
                    message="start point is not admissible (closed loop unstable)",
                    stationarity=np.nan, convergence=None, best_iteration=0)
    f_ref = f_ref or max(abs(E.f), 1e-300)
    n = x.size
    Hinv = np.eye(n)
    eps_k = eps
    history = [(E.f, E.cmax)]
    best_x, best_E, best_i = x, E, 0
    prev = None
    status, message = "maxiter", f"iteration limit ({maxiter}) reached"
    convergence, stationarity = None, np.nan

    def reached(E):
        return target is not None and E.cmax <= 0 and E.f <= target
    it = 0
    for it in range(1, maxiter + 1):
        if reached(E):
            it -= 1                               # (this iteration takes no step)
            status, convergence = "converged", "target"
            message = f"target reached: f = {E.f:.4g} ≤ {target:.4g}, constraints met"
            break
        if stop is not None and stop(E):
            status, message, convergence = "converged", "stopping criterion met", "stop"
            break
        v, G = _pieces_of_F(E, f_ref, mu, eps_k)
        if v.size == 0:
            if E.f_pieces or any(E.c_pieces):
                status, message = "stalled", "no active piece has a finite gradient"
            else:
                status, message, convergence = "converged", "no active pieces", "stationary"
                stationarity = 0.0
            break
        Hinv, lam = _metric(Hinv, prev, G, v)
        d, lam = _box_direction(Hinv, G, v, lam, x, lower, upper)
        g_agg = G @ lam
        Gd = G.T @ d if G.size else np.zeros(0)
        theta = float(np.max(v + Gd)) if G.size else 0.0
        if np.isfinite(theta) and theta > 1e3 * tol + 1e-6 * (
                float(np.max(np.abs(v), initial=0.0)) + float(np.max(np.abs(Gd), initial=0.0))):
            # the tangent program predicts a clear increase (not a rounding-level one at a
            # stationary point): its solve failed (pieces decades apart through an
            # ill-conditioned metric), the point is not shown stationary
            if prev is not None:
                Hinv = np.eye(n)
                prev = None
                continue
            status, message = "stalled", (f"the tangent program predicts an increase "
                                          f"({theta:.2e}) along its own step: no descent "
                                          "direction computed")
            break
        if np.isfinite(theta):
            stationarity = max(-theta, 0.0)
        if not np.isfinite(theta) or theta > -tol or np.linalg.norm(d) <= tol * (1 + np.linalg.norm(x)):
            if prev is not None:
                # model exhausted with curvature: restart from the identity once
                Hinv = np.eye(n)
                prev = None
                continue
            status, message, convergence = "converged", (
                f"stationary: predicted decrease {-theta:.2e} ≤ tol {tol:.1e}"), "stationary"
            break
        y, Ey, t, evals = _armijo_search(evaluate, x, d, E, theta, f_ref, mu, lower, upper,
                                         max_backtracks)
        nfev += evals
        if y is None:
            if prev is not None:
                Hinv = np.eye(n)        # curvature model failed: retry steepest descent
                prev = None
                continue
            if eps_k < 0.5:
                eps_k = min(0.5, 4 * eps_k)   # enrich the piece set (ε-subdifferential)
                E_wide = evaluate(x, True, eps_k)
                nfev += 1
                # x keeps the values it was accepted with: the wider piece set may hold a
                # peak above them within the level set's tolerance (γ ≤ ‖G‖∞ ≤ (1 + 2 tol)γ),
                # and a value of x that moved up would let the next accepted step rise
                # above the iterate recorded (f 4e-9 up at one x, eps 0.1 → 0.5)
                if E_wide.ok:
                    E = replace(E_wide, f=E.f, c=list(E.c))
                continue
            status, message = "stalled", "line search found no decrease of the progress function"
            break
        eps_k = eps
        prev = (y - x, g_agg)
        x, E = y, Ey
        history.append((E.f, E.cmax))
        if callback is not None:
            callback(it, E, t, stationarity)
        if _better(E, best_E):
            best_x, best_E, best_i = x, E, len(history) - 1
        fell = _feasible_decrease(history, window, ftol)
        if fell is not None:
            status, convergence = "converged", "relative_progress"
            message = f"relative decrease of f {fell:.1e} ≤ ftol {ftol:.0e} over the last {window} steps"
            break
        # (a nonsmooth descent that creeps along a kink: on COMPleib AC6, the last 232 of a
        # start's 500 iterations and 72 % of its evaluations moved f by 3.7e-8)
        fell = _feasible_decrease(history, vwindow, vtol)
        if fell is not None:
            status, convergence = "converged", "accuracy"
            message = (f"relative decrease of f {fell:.1e} over the last {vwindow} steps, "
                       f"within the accuracy of its values ({vtol:.0e})")
            break
    if status == "maxiter" and reached(E):       # (reached by the budget's last step)
        status, convergence = "converged", "target"
        message = f"target reached: f = {E.f:.4g} ≤ {target:.4g}, constraints met"
    return dict(x=best_x, E=best_E, status=status, message=message, nit=it, nfev=nfev,
                history=history, stationarity=stationarity, convergence=convergence,
                best_iteration=best_i)
