"""
Export a controller for a real-time system: zpk, Tustin with prewarping, second-order sections
================================================================================================

The controller is the full-order H∞ design of ``examples/robust_siso.py``
(python-control's mixed-sensitivity example, design 2:
``g = 200/((10s + 1)(0.05s + 1)²)``).  It is

1. written as zeros, poles and gain (continuous time, rad/s);
2. discretised by the bilinear (Tustin) map prewarped at the loop's
   crossover ``ω_c``, so that ``K_d(e^{jω_c T}) = K(jω_c)`` exactly there
   (``control.c2d(K, T, method="tustin", prewarp_frequency=ω_c)``);
3. checked in the sampled loop: the plant discretised with a zero-order
   hold at the same rate, the discrete closed loop's poles inside the unit
   circle, and the sensitivity peak beside the continuous one;
4. written as second-order sections (``scipy.signal.zpk2sos``), the form a
   real-time filter bank (LIGO's Foton, for one) takes, from zeros and poles
   computed without polynomials (:func:`h2hinf.zpkdata`) and mapped one by one
   (:func:`h2hinf.export_controller`, which also gives a Foton-style string).

Run: ``python examples/export_controller.py``.
"""

import warnings

import control as ct
import numpy as np
from scipy import signal as sig

import lmi
from h2hinf import Hinf, Problem, export_controller, zpkdata

FS = 1000.0         # sample rate [Hz]


def design():
    """``(g, K)``: the plant and the LMI controller of robust_siso design 2.

    ``augw``'s measurement is the error ``e = r - g u``, so ``u = K e`` is the usual
    negative feedback ``u = -K y`` with the loop gain ``L = g K``.
    """
    s = ct.tf("s")
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    M, wb, A = 1.5, 10, 1e-4
    ws = (s / M ** 0.5 + wb) ** 2 / (s + wb * A) ** 2
    with warnings.catch_warnings():      # augw calls python-control's deprecated connect()
        warnings.simplefilter("ignore", FutureWarning)
        P = ct.ss(ct.augw(g, ws, ct.tf(1, 1)))
    r = lmi.synthesize(Problem(P, nmeas=1, ncon=1, objective=Hinf()))
    return g, r.K


def crossover(L, w=np.logspace(-3, 4, 20000)):
    """Lowest frequency [rad/s] where ``|L(jω)|`` falls through 1."""
    mag = np.abs(np.squeeze(ct.frequency_response(L, w).complex))
    i = np.flatnonzero((mag[:-1] >= 1) & (mag[1:] < 1))[0]
    return float(w[i])


def main(fs=FS):
    g, K = design()
    T = 1 / fs
    Kc = K                                    # u = -Kc y (augw's error convention)
    wc = crossover(g * Kc)
    z, p, k = zpkdata(Kc)
    print(f"K(s) (u = -K y): {len(z)} zeros, {len(p)} poles, gain {k:.6g}; crossover {wc:.4f} rad/s")
    for name, v in (("zeros", z), ("poles", p)):
        print(f"  {name} [rad/s]: " + ", ".join(f"{x.real:.5g}{x.imag:+.5g}j" for x in np.sort_complex(v)))
    Kd = ct.c2d(ct.ss(Kc), T, method="tustin", prewarp_frequency=wc)
    gd = ct.c2d(ct.ss(g), T, method="zoh")
    # the prewarped map matches the continuous controller exactly at ω_c
    match = abs(np.squeeze(Kd(np.exp(1j * wc * T))) / np.squeeze(Kc(1j * wc)) - 1)
    Sd = ct.feedback(ct.ss([], [], [], 1.0, dt=T), gd * Kd)
    Sc = ct.feedback(1, g * Kc)
    rho = float(np.max(np.abs(Sd.poles())))
    w = np.logspace(-3, np.log10(np.pi * fs) - 1e-9, 4000)
    peak_d = float(np.max(np.abs(np.squeeze(Sd(np.exp(1j * w * T))))))
    peak_c = float(np.max(np.abs(np.squeeze(Sc(1j * w)))))
    print(f"Tustin at {fs:g} Hz, prewarped at ω_c: |K_d/K - 1| at ω_c = {match:.1e}")
    print(f"sampled loop (ZOH plant): spectral radius {rho:.6f} (< 1: stable); "
          f"peak |S| {peak_d:.4f} (continuous {peak_c:.4f})")
    ex = export_controller(Kc, fs, prewarp=wc)           # the same map, root by root
    sos = ex.channels[0]["sos"]
    print(f"second-order sections ({len(sos)}; b0 b1 b2 a0 a1 a2):")
    for row in sos:
        print("  " + " ".join(f"{c: .10e}" for c in row))
    print("Foton-style zpk [Hz]:", ex.channels[0]["foton"])
    return {"K": Kc, "Kd": Kd, "sos": sos, "wc": wc, "match": match, "rho": rho,
            "peak_sampled": peak_d, "peak_continuous": peak_c, "g": g, "T": T}


def plot(out):
    """|K| continuous, |K_d| discrete and the second-order sections' response, to Nyquist."""
    import matplotlib.pyplot as plt
    T = out["T"]
    w = np.logspace(-4, np.log10(np.pi / T), 500)
    _, h = sig.sosfreqz(out["sos"], worN=w * T)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.loglog(w, np.abs(np.squeeze(out["K"](1j * w))), label="K(jω)")
    ax.loglog(w, np.abs(np.squeeze(out["Kd"](np.exp(1j * w * T)))), "--", label="Tustin, prewarped")
    ax.loglog(w, np.abs(h), ":", label="second-order sections")
    ax.axvline(out["wc"], c="k", lw=0.6)
    ax.set(xlabel="ω [rad/s]", ylabel="|K|", title="controller: continuous vs sampled (ω_c marked)")
    ax.legend(fontsize=8)
    fig.tight_layout()


if __name__ == "__main__":
    plot(main())
