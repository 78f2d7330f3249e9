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


def _sb10fd_value(P, nmeas, ncon, gamma):
    n, m, p = P.nstates, P.ninputs, P.noutputs
    try:
        Ak, Bk, Ck, Dk, _ = slycot.sb10fd(n, m, p, ncon, nmeas, gamma, P.A, P.B, P.C, P.D)
    except Exception:
        return np.inf
    prob = Problem(P, nmeas, ncon, objective=Hinf())
    return prob.evaluate(ct.ss(Ak, Bk, Ck, Dk))["values"][0]


def riccati_hinf_bisection(P, nmeas, ncon, hi, rtol=1e-4):
    """γ-bisection with SB10FD: the smallest γ whose central controller achieves ≤ γ.

    ``hi`` must be feasible (checked).  Returns ``(gamma, achieved)``.
    """
    ach = _sb10fd_value(P, nmeas, ncon, hi)
    if not ach <= hi * (1 + 1e-8):
        return np.inf, np.inf
    lo, best = 0.0, ach
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        v = _sb10fd_value(P, nmeas, ncon, mid)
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
