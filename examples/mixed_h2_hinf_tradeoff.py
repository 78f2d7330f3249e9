"""
Scherer, Gahinet & Chilali (1997), Example 7: minimise H2 subject to H∞ ≤ γ0
==============================================================================

The LMI trade-off curve (full order, pole region Re λ < -0.5) and a first-order
controller refined by ``nonsmooth.tune`` from the LMI controller, each value
recomputed from its closed loop.  Run: ``python examples/mixed_h2_hinf_tradeoff.py``.
"""

import lmi
import nonsmooth
from h2hinf import H2, Hinf, Poles, Problem
from h2hinf.models import scherer_ex7


def main(gammas=(10.0, 15.0, 30.0), order=1, maxiter=100):
    P, part = scherer_ex7()
    rows = []
    print("γ0     LMI H2 bound  LMI H2 value  H∞ value | order-%d H2  H∞" % order)
    for g0 in gammas:
        prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                       constraints=[Hinf(0, part["hinf_outputs"], bound=g0)],
                       poles=Poles(min_decay=0.5))          # Re λ ≤ −0.5: LMI and tune alike
        r = lmi.synthesize(prob)
        s = nonsmooth.tune(prob, order=order, start=r, seed=0, maxiter=maxiter)
        print(f"{g0:5.1f}  {r.bounds[0]:12.4f}  {r.values[0]:12.4f}  {r.values[1]:8.4f} | "
              f"{s.values[0]:9.4f}  {s.values[1]:6.4f}  ({s.status})")
        rows.append((g0, r, s))
    return rows


def plot(rows):
    """The trade-off curve: the H2 value against the H∞ bound γ0, full order and order 1."""
    import matplotlib.pyplot as plt
    g0 = [g for g, _, _ in rows]
    fig, ax = plt.subplots(figsize=(5.5, 3.6), constrained_layout=True)
    ax.plot(g0, [float(r.bounds[0]) for _, r, _ in rows], "o--", label="LMI bound (certificate)")
    ax.plot(g0, [float(r.values[0]) for _, r, _ in rows], "o-", label="LMI controller (full order)")
    ax.plot(g0, [float(s.values[0]) for _, _, s in rows], "s-", label="nonsmooth.tune (order 1)")
    ax.axhline(7.748350599, color="k", lw=0.8, ls=":", label="unconstrained H2 optimum")
    ax.set_xlabel("H∞ bound γ0")
    ax.set_ylabel("H2 norm")
    ax.set_title("Scherer et al. Ex. 7: min H2 s.t. H∞ ≤ γ0, Re λ ≤ −0.5")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


if __name__ == "__main__":
    plot(main(gammas=(10.0, 12.0, 15.0, 20.0, 30.0)))
