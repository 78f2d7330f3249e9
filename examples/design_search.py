"""
The whole chain on a benchmark: LMI full order, weighted reduction, tuned lower orders
======================================================================================

Scherer, Gahinet & Chilali's Example 7 (1997): minimise the H2 norm of ``w → z2``
subject to ``‖T_{w→z∞}‖∞ ≤ 15`` and every closed-loop pole at ``Re λ ≤ −0.05``
(:class:`h2hinf.Poles`).  :func:`lmi.synthesize` gives the full-order controller with
certified bounds; :func:`nonsmooth.design_search` then reduces it (balanced truncation
weighted by the loop) to the lowest order whose loop meets every goal, tunes that order,
and goes down one order at a time while a tuned design meets every requirement.  Each
tune stops on its stationarity or relative-progress test; the result records every
tune (order, start, status, stop test, iterations, objective).

The H2-optimal full-order value without the constraint, 7.748 (python-control's
``h2syn``), bounds every order from below.  Run: ``python examples/design_search.py``.
"""

import matplotlib.pyplot as plt

import lmi
import nonsmooth
from h2hinf import H2, Hinf, Poles, Problem
from h2hinf.models import scherer_ex7


def main(bound=15.0, min_decay=0.05):
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=bound)],
                   poles=Poles(min_decay=min_decay))
    r = lmi.synthesize(prob)                          # full order, certified bounds
    s = nonsmooth.design_search(prob, r, maxiter=300, ftol=1e-4)
    print(f"LMI, order {r.K.nstates}: H2 {r.values[0]:.4f} (bound {r.bounds[0]:.4f}), "
          f"H-inf {r.values[1]:.4f} <= {bound}")
    print(f"lowest order whose reduced LMI controller meets every goal: {s.k_min}")
    for rec in s.orders:
        print(f"  order {rec['order']:2d} from {rec['start']}: {rec['status']} "
              f"({rec['convergence'] or 'budget'}, {rec['nit']} iterations), "
              f"H2 {rec['values'][0]:.4f}, H-inf {rec['values'][1]:.4f}, "
              f"requirements met: {rec['requirements_met']}")
    print(f"result: order {s.order}, H2 {s.values[0]:.4f}, H-inf {s.values[1]:.4f}, "
          f"stop: {s.convergence}, success: {s.success}")
    return r, s


if __name__ == "__main__":
    r, s = main()
    met = [rec for rec in s.orders if rec["requirements_met"]]
    fig, ax = plt.subplots(figsize=(5.5, 3.2), constrained_layout=True)
    ax.plot([rec["order"] for rec in met], [rec["values"][0] for rec in met], "o",
            label="tuned designs meeting every requirement")
    ax.axhline(r.values[0], color="k", ls="--", lw=0.8, label=f"LMI, order {r.K.nstates}")
    ax.axhline(7.748350599360575, color="r", ls=":", lw=0.8, label="H2 optimum, no constraint")
    ax.set_xlabel("controller order")
    ax.set_ylabel("H2 norm w -> z2")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    plt.show()
