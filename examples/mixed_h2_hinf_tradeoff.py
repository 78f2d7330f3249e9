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


if __name__ == "__main__":
    main()
