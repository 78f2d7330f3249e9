"""
python-control's ``examples/robust_mimo.py`` with h2hinf beside ``hinfsyn``
=============================================================================

Mixed-sensitivity H∞ design of a 2×2 plant with a right-half-plane zero at
s = 0.5 (Skogestad & Postlethwaite, *Multivariable Feedback Control*, Ex. 3.8):
``G(s) = [[1, 1], [2s + 1, 2]] / (0.2s² + 1.2s + 1)``, performance weights
``w_P,i(s) = (s/M + ω_b,i)/(s + ω_b,i A)`` (M = 1.5, A = 1e-4) on each
output, control weight I.  Three designs differ in the bandwidths
``(ω_b,1, ω_b,2)``; the book reports γ = 2.80, 2.92 and 6.73.

Each design is solved twice — by ``control.hinfsyn`` (SLICOT SB10AD,
Riccati γ-iteration) and by ``lmi.synthesize`` (the SGC97 LMIs, CVXPY +
Clarabel) — and each controller is scored on python-control's own closed
loop ``P.lft(K)`` by :func:`h2hinf.hinfnorm`.

Run: ``python examples/robust_mimo.py``.
"""

import warnings

import control as ct
import numpy as np

import lmi
from h2hinf import Hinf, Problem, hinfnorm

#: (ω_b,1, ω_b,2) of the three designs and the book's γ (Skogestad & Postlethwaite, Ex. 3.8)
DESIGNS = [((0.25, 0.25), 2.80), ((0.25, 25.0), 2.92), ((25.0, 0.25), 6.73)]


def weight(wb, M=1.5, A=1e-4):
    """Performance weight ``(s/M + ω_b)/(s + ω_b A)``: ``1/|w_P|`` is ``A`` at DC, ``M`` at ∞."""
    s = ct.tf("s")
    return (s / M + wb) / (s + wb * A)


def plant():
    den = [0.2, 1.2, 1]
    return ct.ss(ct.tf([[[1], [1]], [[2, 1], [2]]], [[den, den], [den, den]]))


def generalized_plant(wb1, wb2):
    """``[w; u] → [w_P S w; K S w; e]`` (python-control's ``augw``: w_S on S, w_u = I on KS)."""
    wp = ct.append(ct.ss(weight(wb1)), ct.ss(weight(wb2)))
    with warnings.catch_warnings():      # augw calls python-control's deprecated connect()
        warnings.simplefilter("ignore", FutureWarning)
        return ct.augw(plant(), wp, ct.ss([], [], [], np.eye(2)))


def main(designs=DESIGNS):
    """Print and return ``[(bandwidths, book γ, hinfsyn γ, hinfsyn achieved, LMI result)]``."""
    rows = []
    print("design  (ω_b1, ω_b2)    book γ   hinfsyn γ  achieved  |  LMI bound  achieved  status")
    for i, ((wb1, wb2), book) in enumerate(designs, 1):
        P = generalized_plant(wb1, wb2)
        K_ric, _, gam, _ = ct.hinfsyn(P, 2, 2)
        ach_ric = hinfnorm(P.lft(K_ric, nu=2, ny=2))[0]
        r = lmi.synthesize(Problem(P, nmeas=2, ncon=2, objective=Hinf()))
        ach_lmi = hinfnorm(P.lft(r.K, nu=2, ny=2))[0]
        print(f"{i:6d}  ({wb1:5.2f}, {wb2:5.2f})  {book:7.2f}  {gam:9.4f}  {ach_ric:8.4f}  |  "
              f"{r.bounds[0]:9.4f}  {ach_lmi:8.4f}  {r.status}")
        rows.append(((wb1, wb2), book, gam, ach_ric, r))
    return rows


def plot(rows):
    """Singular values of the sensitivity ``S = (I + G K)⁻¹`` of each LMI design."""
    import matplotlib.pyplot as plt
    w = np.logspace(-3, 3, 400)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for i, ((wb1, wb2), *_, r) in enumerate(rows, 1):
        S = ct.feedback(ct.ss([], [], [], np.eye(2)), plant() * r.K)
        sv = np.linalg.svd(np.moveaxis(ct.frequency_response(S, w).complex, -1, 0), compute_uv=False)
        ax.loglog(w, sv[:, 0], label=f"design {i}: σ̄(S), ω_b = ({wb1:g}, {wb2:g})")
    ax.set(xlabel="ω [rad/s]", ylabel="σ̄(S)", title="LMI designs: largest singular value of S")
    ax.legend(fontsize=7)
    fig.tight_layout()


if __name__ == "__main__":
    plot(main())
