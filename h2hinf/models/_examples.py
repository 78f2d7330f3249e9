"""Published example plants."""

import control as ct
import numpy as np

__all__ = ["scherer_ex7"]


def scherer_ex7():
    r"""Scherer, Gahinet & Chilali (1997), Example 7: the mixed H2/H∞ plant.

    One exogenous input ``w``, one control ``u``, one measurement ``y``;
    ``z = [z_inf (2); z_2 (3)]``.  Channels: ``w → z_inf`` (H∞; optimum
    9.5081 by SLICOT SB10AD) and ``w → z_2`` (H2; optimum 7.748350599,
    python-control's ``examples/scherer_etal_ex7_H2_h2syn.py``).

    Returns
    -------
    P : control.StateSpace
        Inputs ``[w, u]``, outputs ``[z_inf0, z_inf1, z_20, z_21, z_22, y]``.
    partition : dict
        ``nmeas``, ``ncon``, ``hinf_outputs`` and ``h2_outputs`` (indices into z).
    """
    A = np.array([[0.0, 10, 2], [-1, 1, 0], [0, 2, -5]])
    B = np.array([[1.0, 0], [0, 1], [1, 0]])
    C = np.array([[1.0, 0, 0], [0, 0, 0],            # z_inf
                  [0, 1, 0], [0, 0, 1], [0, 0, 0],   # z_2
                  [0, 1, 0]])                        # y
    D = np.array([[0.0, 0], [0, 1],
                  [0, 0], [0, 0], [0, 1],
                  [2, 0]])
    P = ct.ss(A, B, C, D, inputs=["w", "u"],
              outputs=["zinf0", "zinf1", "z20", "z21", "z22", "y"], name="SGC97_ex7")
    return P, {"nmeas": 1, "ncon": 1, "hinf_outputs": [0, 1], "h2_outputs": [2, 3, 4]}
