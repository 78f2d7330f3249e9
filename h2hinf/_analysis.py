r"""A design's loop, in the sign convention classical margins expect.

The library's feedback law is ``u = K y`` (positive feedback, as ``hinfsyn`` and ``systune``
return it): a stabilising ``K`` of a plant with positive DC gain usually has a negative one.
The classical loop is broken with negative feedback, :math:`1 + L`, so

.. math:: L_u = -K P_{yu} \;(\text{at the controls}), \qquad
          L_y = -P_{yu} K \;(\text{at the measurements}),

with :math:`P_{yu}` the plant from the controls to the measurements (tunable blocks closed at
their values).  :math:`S = (I + L)^{-1}` is the sensitivity at that point.
"""

import control as ct
import numpy as np

from ._exceptions import ArgumentError
from ._norms import hinfnorm
from ._problem import Problem, controller_matrices

__all__ = ["loop_transfer", "loop_margins"]


def loop_transfer(problem, K, at="u", block_values=None):
    r"""The open loop :math:`L` at the controls or the measurements (MATLAB's ``getLoopTransfer``).

    Parameters
    ----------
    problem : h2hinf.Problem
    K : control.StateSpace or (A, B, C, D)
        The controller, ``u = K y``.
    at : {"u", "y"}
        Break the loop at the plant input (``L_u = −K P_yu``, ``ncon × ncon``) or at the
        measurements (``L_y = −P_yu K``, ``nmeas × nmeas``).
    block_values : list of array_like, optional
        Values of the tunable blocks (default: their initial values).

    Returns
    -------
    control.StateSpace
        ``L`` with the negative-feedback sign: the loop is ``(I + L)^{-1}``, and
        ``control.stability_margins(L)`` reads it as it reads ``G·C``.
    """
    if not isinstance(problem, Problem):
        raise ArgumentError(f"loop_transfer takes an h2hinf.Problem; got {type(problem).__name__}")
    if at not in ("u", "y"):
        raise ArgumentError(f"at must be 'u' (the controls) or 'y' (the measurements); got {at!r}")
    pl = problem._plant_at(block_values)
    P = ct.ss(pl.A, pl.B2, pl.C2, pl.D22)
    Kss = ct.ss(*controller_matrices(K, problem.ncon, problem.nmeas))
    L = -(Kss * P) if at == "u" else -(P * Kss)      # (K * P: P first, then K)
    return ct.ss(L.A, L.B, L.C, L.D)


def loop_margins(problem, K, at="u", block_values=None):
    r"""Gain, phase, modulus and disk margins of a design (MATLAB's ``allmargin``/``diskmargin``).

    With :math:`L` from :func:`loop_transfer` and :math:`S = (I + L)^{-1}`,
    :math:`T = I - S`:

    * **modulus margin** :math:`1 / \|S\|_\infty` (SISO: :math:`\min_\omega |1 + L|`, the
      distance of the Nyquist curve to −1);
    * **disk margin** (balanced, Seiler, Packard & Gahinet 2020)
      :math:`\alpha = 2 / \|S - T\|_\infty`: every simultaneous gain in
      :math:`[(2-\alpha)/(2+\alpha),\,(2+\alpha)/(2-\alpha)]` and phase within
      :math:`\pm 2\arctan(\alpha/2)` keeps the loop stable; for MIMO loops this is the
      full-block (unstructured) margin, a lower bound of the multiloop one that
      ``control.disk_margins`` bounds with μ (independent perturbations per channel);
    * **loop-at-a-time** classical gain and phase margins and their crossovers
      (``control.stability_margins`` of each channel's loop, the other loops closed).

    Both H∞ norms are the library's :func:`hinfnorm` (exact, not a grid).

    Parameters
    ----------
    problem, K, at, block_values
        As :func:`loop_transfer`.

    Returns
    -------
    dict
        ``L`` (the open loop), ``stable`` (the loop ``(I + L)^{-1}``), ``modulus_margin``,
        ``disk_margin``, ``disk_gain_margin`` ``(low, high)``, ``disk_phase_margin`` [deg], and
        per channel (lists): ``gain_margin`` (a factor; ``inf`` where the phase never
        crosses −180°), ``phase_margin`` [deg], ``phase_crossover`` and ``gain_crossover``
        [rad/s].
    """
    L = loop_transfer(problem, K, at, block_values)
    m = L.ninputs
    I = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((m, 0)), np.eye(m))
    S = ct.feedback(I, L)                                    # (I + L)^-1
    S = ct.ss(S.A, S.B, S.C, S.D)
    gS = hinfnorm(S)[0]
    stable = bool(np.isfinite(gS))
    D2 = ct.ss(S.A, S.B, 2 * S.C, 2 * S.D - np.eye(m))       # S - T = 2S - I
    gST = hinfnorm(D2)[0]
    alpha = 2.0 / gST if stable and gST > 0 else 0.0
    if alpha < 2:
        dgm = ((2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha))
    else:
        dgm = (0.0, np.inf)
    out = {"L": L, "stable": stable, "modulus_margin": 1.0 / gS if stable else 0.0,
           "disk_margin": alpha, "disk_gain_margin": dgm,
           "disk_phase_margin": float(np.degrees(2 * np.arctan(alpha / 2))),
           "gain_margin": [], "phase_margin": [], "phase_crossover": [], "gain_crossover": []}
    for i in range(m):
        # channel i's loop with the others closed: [L (I + E L)^-1]_ii, E = I but e_i
        E = np.eye(m)
        E[i, i] = 0.0
        Li = ct.feedback(L, ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((m, 0)), E))
        Li = ct.ss(Li.A, Li.B[:, [i]], Li.C[[i], :], Li.D[[i]][:, [i]])
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(Li)
        out["gain_margin"].append(float(gm))
        out["phase_margin"].append(float(pm))
        out["phase_crossover"].append(float(wpc))
        out["gain_crossover"].append(float(wgc))
    return out
