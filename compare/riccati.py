"""Riccati-based references from SLICOT (through python-control / slycot).

Used by the tests as an oracle and by the comparison studies as a baseline.
slycot is GPL and optional: it is imported when this module is used, never
by the library packages (h2hinf, lmi, nonsmooth).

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
