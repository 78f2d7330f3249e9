r"""What each goal type contributes to the tuner: the one place per goal type in ``nonsmooth``.

A new goal type registers its implementation of each function here
(``@goal_value.register`` …); nothing else in the package looks at a goal's type.

* :func:`goal_value` — the goal's norm of the closed-loop channel;
* :func:`goal_pieces` — the norm and its smooth pieces (value, gradient in the tuned
  parameters x) at the current point: the Clarke subdifferential's generators
  (Apkarian & Noll 2006, Sec. III);
* :func:`level_decision` — whether the norm is below a level, without computing it
  (``None`` where the goal type has no cheaper test than its value);
* :func:`proved_above` — whether samples at known frequencies already prove it above a level.
"""

from functools import singledispatch

import numpy as np

from h2hinf import H2, Goal, GoalError, Hinf
from h2hinf.kernels import h2_gramians, hinf_level_decision, hinf_peaks_reusing

from ._pieces import Piece, _directions


def _no_method(goal, what):
    kind = type(goal).__name__ if isinstance(goal, Goal) else repr(goal)
    return GoalError(f"nonsmooth.tune has no {what} for goal type {kind}; register one with "
                     f"@nonsmooth._goals.{what}.register")


#: the relative tolerance of the tuner's H∞ values (the level set's: γ ≤ ‖G‖∞ ≤ (1 + 2 tol)γ)
HINF_TOL = 1e-8


@singledispatch
def goal_value(goal, m, j, cl, tol=HINF_TOL, level=None):
    """Value of goal ``j`` of the closed-loop map ``m`` on the closed loop ``cl``; an H∞ goal
    leaves its level-set result in ``level[j]`` (a dict) for :func:`goal_pieces`."""
    raise _no_method(goal, "goal_value")


@goal_value.register
def _(goal: H2, m, j, cl, tol=HINF_TOL, level=None):
    return h2_gramians(m.channel(j, cl), gramians="", known_stable=True).value


@goal_value.register
def _(goal: Hinf, m, j, cl, tol=HINF_TOL, level=None):
    info, known = hinf_peaks_reusing(m.prepared(j, cl), tol, 0.0, value_only=True,
                                     known_stable=True)
    if level is not None:
        level[j] = known
    return info.gamma


@singledispatch
def goal_pieces(goal, m, j, cl, aux, active_rtol=1e-3, tol=HINF_TOL, known=None):
    """``(value, [Piece, …])`` of goal ``j``: the norm and its active smooth pieces."""
    raise _no_method(goal, "goal_pieces")


@goal_pieces.register
def _(goal: H2, m, j, cl, aux, active_rtol=1e-3, tol=HINF_TOL, known=None):
    # ν = sqrt(tr(C P Cᵀ)): dν = tr(Q dA P + Q dB Bᵀ + dC P Cᵀ)/ν with P, Q the Gramians
    A, B, C, D = m.channel(j, cl)
    if np.any(D):
        return np.inf, []
    info = h2_gramians((A, B, C, D), gramians="PQ", known_stable=True)
    nu_ = info.value
    if not np.isfinite(nu_) or nu_ == 0:
        return nu_, []
    P, Q = info.P, info.Q
    FB, FC, _ = m._lift(j, Q @ B / nu_, C @ P / nu_, None, cl)
    return nu_, [Piece(nu_, m.grad_x(Q @ P / nu_, FB, FC, None, aux), j)]


@goal_pieces.register
def _(goal: Hinf, m, j, cl, aux, active_rtol=1e-3, tol=HINF_TOL, known=None):
    # at each active peak ω and singular direction y: dσ = Re(u* dG(jω) v) with
    # dG = C R dA R B + dC R B + C R dB + dD, R = (jωI - A)⁻¹
    A, B, C, D = m.channel(j, cl)
    info, _ = hinf_peaks_reusing(m.prepared(j, cl), tol, active_rtol, known, known_stable=True)
    if not np.isfinite(info.gamma):
        return np.inf, []
    pieces = []
    n = A.shape[0]
    for pk in info.peaks:
        idx = np.nonzero(pk.sigma >= (1 - active_rtol) * info.gamma)[0]
        if idx.size == 0:
            continue
        finite = np.isfinite(pk.omega)
        if finite:
            Mres = 1j * pk.omega * np.eye(n) - A
            RBV = np.linalg.solve(Mres, B @ pk.V[:, idx])                 # R B v_a
            UCR = np.linalg.solve(Mres.T, C.T @ pk.U[:, idx].conj())      # (u_a* C R)^T
        for y, sval in _directions(pk.sigma[idx], max(active_rtol / 4, 1e-6)):
            u = pk.U[:, idx] @ y
            v = pk.V[:, idx] @ y
            if finite:
                RBv, uCR = RBV @ y, UCR @ y.conj()
                GA = np.real(np.outer(uCR, RBv))
                GB = np.real(np.outer(uCR, v))
                GC = np.real(np.outer(u.conj(), RBv))
            else:
                GA, GB, GC = np.zeros_like(A), np.zeros_like(B), np.zeros_like(C)
            GD = np.real(np.outer(u.conj(), v))
            FB, FC, FD = m._lift(j, GB, GC, GD, cl)
            pieces.append(Piece(float(sval), m.grad_x(GA, FB, FC, FD, aux), j, pk.omega))
    return info.gamma, pieces


@singledispatch
def level_decision(goal, m, j, cl, limit):
    """-1: the value is proved at or below ``limit``; 1: proved above; 0: undecided;
    ``None``: no test cheaper than the value (the caller computes it)."""
    if not isinstance(goal, Goal):
        raise _no_method(goal, "level_decision")
    return None


@level_decision.register
def _(goal: Hinf, m, j, cl, limit):
    # one Hamiltonian eigenproblem at the limit (h2hinf.kernels.hinf_level_decision)
    return hinf_level_decision(m.prepared(j, cl), limit, known_stable=True)


@singledispatch
def proved_above(goal, m, j, cl, omegas, limit):
    """True when the response at ``omegas`` (the last peaks) already proves the value above
    ``limit``; False when it does not, or when the goal type has no such test."""
    if not isinstance(goal, Goal):
        raise _no_method(goal, "proved_above")
    return False


@proved_above.register
def _(goal: Hinf, m, j, cl, omegas, limit):
    # hinf_peaks(tol) returns γ ≥ ‖G‖∞ / (1 + 2 tol): a sample above (1 + 1e-7)·limit
    # means the full evaluation exceeds limit too
    prep = m.prepared(j, cl)
    if prep.D.size == 0 or not omegas:
        return False
    return prep.smax_many(omegas).max() > (1 + 1e-7) * limit
