"""
A design's goals and margins at a glance: plot_goals and loop_margins
=====================================================================

After a design, what an engineer from MATLAB reaches for is ``viewGoal``, ``allmargin``
and ``diskmargin``: each goal against its bound, the poles against their region, and the
loop's classical margins.  Here on Scherer, Gahinet & Chilali's Example 7 (the H2 norm of
``w → z2`` minimised subject to ``‖T_{w→z∞}‖∞ ≤ 15`` and every pole at ``Re λ ≤ −0.05``):
a fixed-order tune from the LMI controller, then :func:`h2hinf.plot_goals` and
:func:`h2hinf.loop_margins`.

The library's controllers are for ``u = K y``; the margins are those of
``L = −K P_yu`` (:func:`h2hinf.loop_transfer`), the loop ``control.stability_margins``
reads as it reads ``G·C``.  Run: ``python examples/loop_analysis.py``.
"""

import matplotlib.pyplot as plt

import lmi
import nonsmooth
from h2hinf import H2, Hinf, Poles, Problem, loop_margins, plot_goals
from h2hinf.models import scherer_ex7


def main(order=2):
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)],
                   poles=Poles(min_decay=0.05))
    s = nonsmooth.tune(prob, order=order, start=lmi.synthesize(prob), maxiter=100, ftol=1e-4)
    print(f"order {order}: {s.status}, H2 {s.values[0]:.4f}, Hinf {s.values[1]:.4f} (bound 15)")
    m = loop_margins(prob, s.K)
    print(f"gain margin {m['gain_margin'][0]:.3g}, phase margin {m['phase_margin'][0]:.1f} deg "
          f"at {m['gain_crossover'][0]:.3g} rad/s")
    print(f"modulus margin {m['modulus_margin']:.3f}, disk margin {m['disk_margin']:.3f} "
          f"(gains {m['disk_gain_margin'][0]:.2f}..{m['disk_gain_margin'][1]:.2f}, "
          f"phase ±{m['disk_phase_margin']:.1f} deg)")
    fig = plot_goals(prob, s.K)
    fig.suptitle(f"Scherer Ex. 7, order-{order} tune: goals and poles", fontsize=9)
    fig.tight_layout()
    return s, m, fig


if __name__ == "__main__":
    main()
    plt.show()
