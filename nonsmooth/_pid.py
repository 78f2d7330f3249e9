r"""A tunable PID block (systune's ``tunablePID``) for :func:`nonsmooth.tune`.

The parallel PIDF

.. math:: C(s) = K_p + \frac{K_i}{s} + \frac{K_d\, s}{T_f s + 1}

is the state-space controller (integrator state, filter state)

.. math::
    A_K = \begin{bmatrix} 0 & 0 \\ 0 & -1/T_f \end{bmatrix},\;
    B_K = \begin{bmatrix} 1 \\ 1 \end{bmatrix},\;
    C_K = \begin{bmatrix} K_i & -K_d/T_f^2 \end{bmatrix},\;
    D_K = K_p + K_d/T_f,

(check: :math:`K_d/T_f - (K_d/T_f^2)/(s + 1/T_f) = K_d s/(T_f s + 1)`), so that with
``B_K`` and the integrator's row of ``A_K`` held, the free entries ``C_K``, ``D_K`` and
(when ``T_f`` is tunable) ``A_K[1, 1] = -1/T_f`` are exactly ``(K_p, K_i, K_d, T_f)`` in
one-to-one correspondence.  Without the integral term (``Ki=None``) or the derivative
term (``Kd=None``) the state is left out (PD, PI, P).  The library's feedback is
``u = K y``: for the usual ``u = -C e`` loop the gains come out with the opposite sign.
"""

from __future__ import annotations

import control as ct
import numpy as np

from h2hinf import ArgumentError
from h2hinf.kernels import check_float

__all__ = ["PIDF"]


class PIDF:
    """A parallel PIDF controller block: start values and which entries are tuned.

    Parameters
    ----------
    Kp, Ki, Kd : float or None
        Start gains; ``None`` leaves the term out (``Ki=None``: no integrator,
        ``Kd=None``: no derivative).
    Tf : float
        Derivative filter time constant [s] (> 0), the start value when tunable.
    tune_Tf : bool
        Tune ``Tf`` too (default: held).

    Examples
    --------
    python-control's mixed-sensitivity example (``robust_siso.py``, design 2) with a PIDF:

    >>> import nonsmooth
    >>> from h2hinf import Hinf, Problem
    >>> from h2hinf.models import robust_siso_design2
    >>> problem = Problem(robust_siso_design2(), 1, 1, objective=Hinf())
    >>> r = nonsmooth.tune(problem, start=nonsmooth.PIDF(Kp=1.0, Ki=1.0, Kd=0.1))
    >>> r.success, sorted(r.gains)
    (True, ['Kd', 'Ki', 'Kp', 'Tf'])
    >>> round(float(r.values[0]), 1)       # the full-order optimum (hinfsyn) is 2.21
    9.6
    """

    def __init__(self, Kp: float = 0.0, Ki: float = 0.0, Kd: float = 0.0, Tf: float = 0.1,
                 tune_Tf: bool = False) -> None:
        self.Kp = check_float(Kp, "Kp")
        self.Ki = None if Ki is None else check_float(Ki, "Ki")
        self.Kd = None if Kd is None else check_float(Kd, "Kd")
        self.Tf = check_float(Tf, "Tf", low=0.0, low_open=True)
        if tune_Tf and self.Kd is None:
            raise ArgumentError("tune_Tf needs the derivative term (Kd=None leaves it out)")
        self.tune_Tf = bool(tune_Tf)

    @property
    def order(self):
        return int(self.Ki is not None) + int(self.Kd is not None)

    def ss(self, Kp=None, Ki=None, Kd=None, Tf=None):
        """The block as a ``control.StateSpace`` (the start's gains where not given)."""
        Kp = self.Kp if Kp is None else Kp
        Ki = self.Ki if Ki is None else Ki
        Kd = self.Kd if Kd is None else Kd
        Tf = self.Tf if Tf is None else Tf
        a, c, d = [], [], Kp
        if self.Ki is not None:
            a.append(0.0)
            c.append(Ki)
        if self.Kd is not None:
            a.append(-1.0 / Tf)
            c.append(-Kd / Tf ** 2)
            d = d + Kd / Tf
        k = len(a)
        return ct.ss(np.diag(a).reshape(k, k), np.ones((k, 1)), np.reshape(c, (1, k)), [[d]])

    @property
    def structure(self):
        """The masks of :func:`nonsmooth.tune`: ``C_K``, ``D_K`` free, ``A_K[-1, -1]`` if
        ``tune_Tf``, the rest held."""
        k = self.order
        A = np.zeros((k, k), bool)
        if self.tune_Tf:
            A[-1, -1] = True
        return {"A": A, "B": np.zeros((k, 1), bool), "C": np.ones((1, k), bool),
                "D": np.ones((1, 1), bool)}

    def gains(self, K):
        """``{"Kp", "Ki", "Kd", "Tf"}`` of a controller in this block's form (``None`` for a
        term the block leaves out)."""
        A, C, D = np.asarray(K.A), np.asarray(K.C).ravel(), float(np.asarray(K.D)[0, 0])
        if A.shape != (self.order, self.order):
            raise ArgumentError(f"K has {A.shape[0]} states; this PIDF has {self.order}")
        i = 0
        out = {"Kp": D, "Ki": None, "Kd": None, "Tf": self.Tf if self.Kd is not None else None}
        if self.Ki is not None:
            out["Ki"] = float(C[0])
            i = 1
        if self.Kd is not None:
            Tf = -1.0 / A[i, i]
            Kd = -C[i] * Tf ** 2
            out.update(Kd=float(Kd), Tf=float(Tf), Kp=D - Kd / Tf)
        out["Kp"] = float(out["Kp"])
        return out

    def __repr__(self):
        return (f"PIDF(Kp={self.Kp:g}, Ki={self.Ki!r}, Kd={self.Kd!r}, Tf={self.Tf:g}, "
                f"tune_Tf={self.tune_Tf})")
