"""
python-control's ``examples/robust_siso.py``, design 2, with h2hinf beside ``hinfsyn``
========================================================================================

Mixed-sensitivity H∞ design (Skogestad & Postlethwaite, Ex. 2.11): plant
``g = 200/((10s + 1)(0.05s + 1)²)``, sensitivity weight
``w_S = (s/√M + ω_b)²/(s + ω_b A)²`` (a double pole at -1e-3, DC gain 1e8),
control weight 1.  Run: ``python examples/robust_siso.py``.
"""

import warnings

import control as ct
import numpy as np

import lmi
from h2hinf import Hinf, Problem, hinfnorm


def main():
    s = ct.tf([1, 0], 1)
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    M, wb, A = 1.5, 10, 1e-4
    ws = (s / M ** 0.5 + wb) ** 2 / (s + wb * A) ** 2
    with warnings.catch_warnings():      # augw calls python-control's deprecated connect()
        warnings.simplefilter("ignore", FutureWarning)
        P = ct.ss(ct.augw(g, ws, ct.tf(1, 1)))      # [w] -> [w_S S; K S], y = e

    _, _, gam, _ = ct.hinfsyn(P, 1, 1)                # SB10AD (Riccati), reported γ
    prob = Problem(P, nmeas=1, ncon=1, objective=Hinf())
    r = lmi.synthesize(prob)                          # SGC97 LMIs (CVXPY + Clarabel)
    print(f"control.hinfsyn reported γ        {gam:.6f}")
    print(f"lmi.synthesize: {r.status}, certificate {r.bounds[0]:.6f}, achieved {r.values[0]:.6f} "
          f"({len(r.attempts)} solves)")
    # the achieved value, recomputed on python-control's own closed loop
    cl = P.lft(r.K, nu=1, ny=1)
    print(f"‖lft(P, K)‖∞ by h2hinf.hinfnorm    {hinfnorm(cl)[0]:.6f}")
    S = ct.feedback(1, g * ct.tf(r.K))
    w = np.logspace(-4, 3, 400)
    print(f"|S| at 1e-4 rad/s {abs(S(1e-4j)):.2e}, peak |S| {np.max(np.abs(S(1j * w))):.3f}")
    return r, gam


def plot(r):
    """|S| and |KS| of the LMI design against the bounds the weights set (γ/|w_S|, γ)."""
    import matplotlib.pyplot as plt
    s = ct.tf([1, 0], 1)
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    M, wb, A = 1.5, 10, 1e-4
    ws = (s / M ** 0.5 + wb) ** 2 / (s + wb * A) ** 2
    K = ct.tf(r.K)
    S, KS = ct.feedback(1, g * K), ct.feedback(K, g)
    w = np.logspace(-4, 4, 600)
    gam = float(r.values[0])
    fig, ax = plt.subplots(figsize=(5.5, 3.6), constrained_layout=True)
    ax.loglog(w, np.abs(S(1j * w)), label="|S| (lmi.synthesize)")
    ax.loglog(w, gam / np.abs(ws(1j * w)), "--", label="γ/|w_S|")
    ax.loglog(w, np.abs(KS(1j * w)), label="|KS|")
    ax.axhline(gam, color="k", lw=0.8, ls=":", label="γ (|w_u| = 1)")
    ax.set_xlabel("ω [rad/s]")
    ax.set_title(f"mixed sensitivity, γ = {gam:.4f}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


if __name__ == "__main__":
    r, _ = main()
    plot(r)
