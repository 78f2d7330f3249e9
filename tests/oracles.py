"""The tests' oracles: SLICOT (through slycot and python-control) and dense frequency grids.

Nothing here uses the code under test but to score a controller's closed loop where
said.  The comparison studies of ``compare`` use the same references as their baselines
(``compare._io.oracles``).  slycot is GPL and a test-only dependency: it is imported here,
never by the library packages (h2hinf, lmi, nonsmooth).

The Riccati controllers' values are recomputed from their own closed loop
with our norms (already checked against AB13DD): python-control's
``hinfsyn`` sometimes reports a γ its controller does not achieve.
"""

import control as ct
import numpy as np
import slycot

from h2hinf import Problem, Hinf


def riccati_hinf_achieved(P, nmeas, ncon):
    """H∞ value achieved by ``control.hinfsyn``'s controller (SB10AD), or inf."""
    prob = Problem(P, nmeas, ncon, objective=Hinf())
    try:
        K, _, _, _ = ct.hinfsyn(P, nmeas, ncon)
    except Exception:
        return np.inf
    return prob.evaluate(K)["values"][0]


def _sb10fd_value(P, nmeas, ncon, gamma, score=None):
    """The value of SB10FD's central controller at level ``gamma`` (``inf`` where SLICOT finds
    none), scored by ``score(P, nmeas, ncon, K)`` — by default our own ``evaluate``."""
    n, m, p = P.nstates, P.ninputs, P.noutputs
    try:
        Ak, Bk, Ck, Dk, _ = slycot.sb10fd(n, m, p, ncon, nmeas, gamma, P.A, P.B, P.C, P.D)
    except Exception:  # noqa: BLE001 - SLICOT's "no solution at this γ"
        return np.inf
    K = ct.ss(Ak, Bk, Ck, Dk)
    if score is not None:
        return score(P, nmeas, ncon, K)
    return Problem(P, nmeas, ncon, objective=Hinf()).evaluate(K)["values"][0]


def riccati_hinf_bisection(P, nmeas, ncon, hi=None, rtol=1e-4, score=None):
    """γ-bisection with SB10FD: the smallest γ whose central controller achieves ≤ γ.

    ``hi`` must be feasible (checked); ``None`` searches upwards from 1 by factors of 4
    (to 1e12).  ``score(P, nmeas, ncon, K)`` scores each controller (default: our
    ``evaluate``; ``compare.lmi_hard.scored_hinf`` for AB13DD).  Returns ``(gamma, achieved)``.
    """
    def value(g):
        return _sb10fd_value(P, nmeas, ncon, g, score)

    if hi is None:
        hi = 1.0
        while not value(hi) <= hi * (1 + 1e-8):
            hi *= 4.0
            if hi > 1e12:
                return np.inf, np.inf
    ach = value(hi)
    if not ach <= hi * (1 + 1e-8):
        return np.inf, np.inf
    lo, best = 0.0, ach
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        v = value(mid)
        if v <= mid * (1 + 1e-8):
            hi, best = mid, min(best, v)
        else:
            lo = mid
    return hi, best


def riccati_h2_achieved(P, nmeas, ncon, objective):
    """H2 value of ``control.h2syn``'s controller (SB10HD) on ``objective``'s channel."""
    prob = Problem(P, nmeas, ncon, objective=objective)
    K = ct.h2syn(P, nmeas, ncon)
    return prob.evaluate(K)["values"][0]


def sigma_max_direct(A, B, C, D, w):
    """σ_max(C (jωI - A)^{-1} B + D) by a dense complex solve."""
    n = A.shape[0]
    if not np.isfinite(w):
        return np.linalg.norm(D, 2)
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return np.linalg.norm(G, 2)


def grid_max(A, B, C, D, wmin=1e-3, wmax=1e4, npts=20000, extra=()):
    w = np.concatenate([np.logspace(np.log10(wmin), np.log10(wmax), npts), np.asarray(extra, float)])
    return max(sigma_max_direct(A, B, C, D, x) for x in w)


def _ab13dd(A, B, C, D):
    n = A.shape[0]
    if n and np.max(np.linalg.eigvals(A).real) >= 0:
        return np.inf
    return float(slycot.ab13dd("C", "I", "S", "D", n, B.shape[1], C.shape[0], A, np.eye(n),
                               B, C, D, 1e-10)[0])


def closed_loop(P, nmeas, ncon, K):
    """``lft(P, K)`` by python-control (``u = K y``), independent of h2hinf."""
    K = ct.ss(K)
    return P.lft(K, nu=ncon, ny=nmeas)


def scored_hinf(P, nmeas, ncon, K, iw=None, iz=None):
    """AB13DD H∞ norm of the (sub)channel of ``lft(P, K)``, inf when unstable."""
    cl = closed_loop(P, nmeas, ncon, K)
    A, B, C, D = (np.asarray(M, float) for M in (cl.A, cl.B, cl.C, cl.D))
    if iw is not None:
        B, D = B[:, iw], D[:, iw]
    if iz is not None:
        C, D = C[iz], D[iz]
    return _ab13dd(A, B, C, D)


def grid_hinf(P, nmeas, ncon, K, omega=None, extra=()):
    """max σ(F_l(P(jω), K(jω))) on a dense log grid plus ``extra`` frequencies.

    The plant's and the controller's responses are evaluated separately
    (numpy solves) and closed frequency by frequency: no closed-loop
    realisation, nothing of h2hinf.  A lower bound of the H∞ norm that no
    stiff realisation spoils (AB13DD overstated a stiff loop's norm by 4e-4,
    a pole at -2e6 beside one at -0.014: grid and level set agree to 1e-14).
    """
    omega = np.logspace(-9, 7, 20001) if omega is None else np.asarray(omega, float)
    # DC always (python-control's hinfsyn controller for robust_siso design 2 reports γ 2.2083
    # and reaches 75.9 at ω = 0: its slow poles miss the weight's by 6e-6 rad/s)
    omega = np.r_[0.0, omega, [w for w in extra if np.isfinite(w)]]
    K = ct.ss(K)
    Pa, Pb, Pc, Pd = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    Ka, Kb, Kc, Kd = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    nz, nw = Pc.shape[0] - nmeas, Pb.shape[1] - ncon
    best = 0.0
    for w in omega:
        try:   # a pole of the plant or the controller on the grid: skip that point
            G = Pc @ np.linalg.solve(1j * w * np.eye(Pa.shape[0]) - Pa, Pb) + Pd
            Kj = (Kc @ np.linalg.solve(1j * w * np.eye(Ka.shape[0]) - Ka, Kb) + Kd) if Ka.size \
                else Kd
            T = G[:nz, :nw] + G[:nz, nw:] @ Kj @ np.linalg.solve(
                np.eye(nmeas) - G[nz:, nw:] @ Kj, G[nz:, :nw])
        except np.linalg.LinAlgError:
            continue
        best = max(best, np.linalg.norm(T, 2))
    return float(best)


def sb10fd_bisection(P, nmeas, ncon, rtol=1e-5):
    """Smallest γ (to ``rtol``) at which SB10FD's central controller achieves ≤ γ (AB13DD)."""
    return riccati_hinf_bisection(P, nmeas, ncon, hi=None, rtol=rtol, score=scored_hinf)


def ab13dd(sys):
    """SLICOT AB13DD's H∞ norm of a continuous-time StateSpace (the oracle; slycot imported here)."""
    A, B, C, D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return slycot.ab13dd("C", "I", "S", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B, C, D,
                         1e-10)[0]


def ab13bd(sys):
    """SLICOT AB13BD's H2 norm of a continuous-time StateSpace."""
    A, B, C, D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
    return slycot.ab13bd("C", "H", A.shape[0], B.shape[1], C.shape[0], A, B, C, D)
