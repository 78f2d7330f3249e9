r"""Export of a controller to a real-time system: zeros/poles/gain, prewarped Tustin, sections.

Each SISO channel of ``K`` is written as zeros, poles and gain computed without
polynomials (:func:`zpkdata`: the poles are the eigenvalues of ``A``, the zeros the
finite generalised eigenvalues of the system pencil), mapped root by root by the
bilinear transform prewarped at ``ω_p``,

.. math::

    s = \frac{ω_p}{\tan(ω_p T/2)}\,\frac{z - 1}{z + 1},

so that the discrete response equals the continuous one exactly at ``ω_p``, and
grouped into second-order sections (``scipy.signal.zpk2sos``).  Going through the
characteristic polynomial (``scipy.signal.ss2zpk``) instead loses ~√ε in roots that
nearly coincide (a double pole at −1e-3 ± 5e-6j rad/s: 1.9 % at low frequency,
``examples/export_controller.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import System

import control as ct
import numpy as np
import scipy.linalg as sla
from scipy import signal as sig
from scipy.optimize import OptimizeResult

from ._exceptions import ArgumentError
from ._statespace import as_abcd, balance_states, scale_states
from ._validate import check_float

__all__ = ["zpkdata", "export_controller", "ExportResult"]


def zpkdata(sys: System) -> tuple[Any, Any, Any]:
    """``(zeros, poles, gain)`` of a SISO continuous-time system, without polynomials
    (MATLAB's ``zpkdata``; the constructor ``zpk`` of MATLAB and python-control builds a
    system from them).

    Poles: eigenvalues of ``A``; zeros: the finite generalised eigenvalues of
    ``([[A, B], [C, D]], [[I, 0], [0, 0]])``; gain: matched at one frequency, so that
    ``G(s) = k Π(s − z_i) / Π(s − p_i)``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A SISO continuous-time system.

    Returns
    -------
    zeros, poles : ndarray, complex
        The finite zeros and the poles.
    gain : float
        The gain ``k``.
    """
    A, B, C, D = as_abcd(sys, "sys")
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ArgumentError(f"zpkdata takes a SISO system; got {C.shape[0]}×{B.shape[1]}")
    n = A.shape[0]
    # the zeros are invariant under state, input and output scaling; the pencil's eigenvalues
    # are not accurate unless its blocks are of one size (gains decades away from A's scale
    # move the computed zeros by percents), so the states are balanced first
    if n:
        d = balance_states(A, B, C)
        A, B, C = scale_states(d, A, B, C)
    nb = np.linalg.norm(B) or 1.0
    nc = np.linalg.norm(C) or 1.0
    B, C, D = B / nb, C / nc, D / (nb * nc)
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    ev = sla.eigvals(M, N) if n else np.zeros(0, complex)
    scale = max(1.0, np.max(np.abs(A), initial=0.0))
    zeros = ev[np.isfinite(ev) & (np.abs(ev) < 1e10 * scale)]
    poles = sla.eigvals(A) if n else np.zeros(0, complex)
    s0 = 1j * (1.0 + np.max(np.abs(np.r_[zeros, poles]), initial=0.0))
    h = (C @ np.linalg.solve(s0 * np.eye(n) - A, B) + D)[0, 0] if n else D[0, 0]
    k = h * nb * nc * np.prod(s0 - poles) / np.prod(s0 - zeros)
    return zeros, poles, float(k.real)


class ExportResult(OptimizeResult):
    """The exported controller (a dict with attribute access).

    Attributes
    ----------
    Kd : control.StateSpace
        The discrete controller (``control.c2d``, Tustin prewarped at ``prewarp``).
    fs, prewarp : float
        Sample rate [Hz] and prewarping frequency [rad/s].
    channels : list of dict
        One per (output, input) pair of ``K``: ``zpk`` (continuous, rad/s), ``zpk_d``
        (discrete), ``sos`` (b0 b1 b2 a0 a1 a2 rows), ``foton``: ``zpk([f_z],[f_p],k)``
        with the roots in Hz as ``f = −s/2π`` (a stable root has a positive real part, the
        sign convention of Foton's frequency-plane zpk) and ``k`` the gain of
        ``K(s) = k Π(s − z)/Π(s − p)`` in rad/s — check the gain convention of the
        target tool before loading it.
    """


def _foton(zeros, poles, k):
    # roots in Hz with Foton's "f" sign convention (a stable pole at s = -2π f0 is written f0)
    def fmt(r):
        f = -r / (2 * np.pi)
        return f"{f.real:.10g}" if abs(f.imag) < 1e-12 * max(1.0, abs(f)) else \
            f"{f.real:.10g}{f.imag:+.10g}*i"
    return (f"zpk([{';'.join(fmt(z) for z in zeros)}],[{';'.join(fmt(p) for p in poles)}],"
            f"{k:.10g})")


def export_controller(K: System, fs: float, prewarp: float | None) -> ExportResult:
    """Discretise ``K`` for a real-time system at ``fs`` [Hz] and write it as sections.

    Parameters
    ----------
    K : control.StateSpace
        Continuous-time controller.
    fs : float
        Sample rate [Hz] (LIGO's real-time systems: 16384).
    prewarp : float
        Frequency [rad/s] where the discrete response equals the continuous one
        (typically the loop's crossover); below the Nyquist frequency.

    Returns
    -------
    ExportResult
    """
    fs = check_float(fs, "fs", low=0.0, low_open=True)
    prewarp = check_float(prewarp, "prewarp", low=0.0, low_open=True)
    T = 1.0 / fs
    if prewarp >= np.pi * fs:
        raise ArgumentError(f"prewarp = {prewarp:g} rad/s is not below the Nyquist frequency "
                            f"{np.pi * fs:g} rad/s")
    A, B, C, D = as_abcd(K, "K")
    Kc = ct.ss(A, B, C, D)
    Kd = ct.c2d(Kc, T, method="tustin", prewarp_frequency=prewarp)
    fw = prewarp / (2 * np.tan(prewarp * T / 2))          # scipy's bilinear: s = 2 fw (z-1)/(z+1)
    channels = []
    for i in range(C.shape[0]):
        for j in range(B.shape[1]):
            z, p, k = zpkdata(ct.ss(A, B[:, [j]], C[[i]], D[[i]][:, [j]]))
            zd, pd, kd = sig.bilinear_zpk(z, p, k, fw)
            channels.append({"output": i, "input": j, "zpk": (z, p, k), "zpk_d": (zd, pd, kd),
                             "sos": sig.zpk2sos(zd, pd, kd), "foton": _foton(z, p, k)})
    return ExportResult(Kd=Kd, fs=fs, prewarp=prewarp, channels=channels)
