"""
A PIDF controller tuned against an H2 and an H∞ goal, on a plant built by signal names
========================================================================================

The plant ``G(s) = 1/(s + 1)³`` is wired with ``control.interconnect``: an
input disturbance ``d1``, a slow load ``1/(10 s + 1)`` (the H2 channel: the
variance of ``y_p`` and of ``0.1 u``, i.e. LQG-like regulation) and an output disturbance ``d2`` whose
transfer to the measurement is the sensitivity ``S`` (``‖S‖∞ ≤ 1.5``: a
modulus margin of at least 0.67).  Goals are given by signal name.

The PIDF ``C(s) = K_p + K_i/s + K_d s/(T_f s + 1)`` (parallel form, ``T_f``
fixed) is the state-space controller

.. math::

    A_K = \\begin{bmatrix} 0 & 0 \\\\ 0 & -1/T_f \\end{bmatrix},\\;
    B_K = \\begin{bmatrix} 1 \\\\ 1/T_f \\end{bmatrix},\\;
    C_K = \\begin{bmatrix} K_i & -K_d/T_f \\end{bmatrix},\\;
    D_K = K_p + K_d/T_f,

so tuning ``C_K`` and ``D_K`` with ``A_K``, ``B_K`` held (``structure``
masks of :func:`nonsmooth.tune`) tunes exactly ``(K_p, K_i, K_d)``.  The
library's feedback is ``u = K y``, so the gains come out negative for this
plant (``C(s) = -K(s)`` in the usual ``u = -C y`` convention).

The reference is a brute-force search: an 11³ grid over ``(K_p, K_i, K_d)``
in ``[-6, 0]³``, then SLSQP (finite differences) from the three best grid
points.  Run: ``python examples/pid_tuning.py``.
"""

import itertools

import control as ct
import numpy as np
from scipy.optimize import minimize

import nonsmooth
from h2hinf import H2, Hinf, Problem

TF = 0.1            # derivative filter time constant [s], fixed
S_MAX = 1.5         # ‖S‖∞ bound


def plant():
    """``[d1, d2, u] → [y_p, z_u, e, y]`` (``e = y``) by signal names (``control.interconnect``)."""
    G = ct.ss(ct.tf(1, [1, 3, 3, 1]), inputs="up", outputs="yp", name="G")
    Wd = ct.ss(ct.tf(1, [10, 1]), inputs="d1", outputs="dlow", name="Wd")   # a slow load
    u_in = ct.summing_junction(inputs=["u", "dlow"], output="up", name="input")
    y_out = ct.summing_junction(inputs=["yp", "d2"], output="y", name="sensor")
    Wu = ct.ss([], [], [], 0.1, inputs="u", outputs="zu", name="Wu")
    tap = ct.ss([], [], [], 1.0, inputs="y", outputs="e", name="tap")   # y as a goal output too
    return ct.interconnect([G, Wd, u_in, y_out, Wu, tap], inputs=["d1", "d2", "u"],
                           outputs=["yp", "zu", "e", "y"], name="P")


def problem():
    return Problem(plant(), nmeas=["y"], ncon=["u"],
                   objective=H2(["d1"], ["yp", "zu"], name="variance"),
                   constraints=[Hinf(["d2"], ["e"], bound=S_MAX, name="‖S‖∞")])


def pidf(kp, ki, kd, tf=TF):
    """The PIDF ``kp + ki/s + kd s/(tf s + 1)`` as the state-space block above."""
    return ct.ss([[0, 0], [0, -1 / tf]], [[1], [1 / tf]], [[ki, -kd / tf]], [[kp + kd / tf]])


def gains(K, tf=TF):
    """``(K_p, K_i, K_d)`` of a controller in the PIDF form above."""
    C, D = np.asarray(K.C)[0], float(np.asarray(K.D)[0, 0])
    kd = -C[1] * tf
    return D - kd / tf, C[0], kd


def brute_force(prob, n=11):
    """Best ``(K_p, K_i, K_d)`` on an ``n³`` grid, then SLSQP from the three best grid points.

    SLSQP minimises the variance subject to ``‖S‖∞ ≤ S_MAX`` with finite-difference
    gradients; the best end point feasible to 1e-9 (relative) is the reference.
    """
    def values(g):
        ev = prob.evaluate(pidf(*g))
        return ev["values"] if ev["stable"] else (np.inf, np.inf)

    def score(g):
        h2, hinf = values(g)
        return h2 + 1e3 * max(0.0, hinf - S_MAX)

    axis = -np.linspace(0.0, 6.0, n)
    grid = sorted(itertools.product(axis, axis, axis), key=score)[:3]
    best, best_v = None, (np.inf, np.inf)
    for g0 in grid:
        sol = minimize(lambda g: min(values(g)[0], 1e6), g0, method="SLSQP",
                       constraints=[{"type": "ineq", "fun": lambda g: S_MAX - min(values(g)[1], 1e6)}],
                       options={"ftol": 1e-12, "maxiter": 500})
        v = values(sol.x)
        if v[1] <= S_MAX * (1 + 1e-9) and v[0] < best_v[0]:      # SLSQP's feasibility tolerance
            best, best_v = sol.x, v
    return best, best_v


def main(n_grid=11, maxiter=200):
    prob = problem()
    masks = {"A": False, "B": False, "C": True, "D": True}       # A_K, B_K fixed: a PIDF
    start = pidf(-0.5, -0.2, -0.5)
    r = nonsmooth.tune(prob, order=2, start=start, structure=masks, maxiter=maxiter)
    kp, ki, kd = gains(r.K)
    g_ref, v_ref = brute_force(prob, n_grid)
    print(f"nonsmooth.tune: {r.status}, variance {r.values[0]:.6f}, ‖S‖∞ {r.values[1]:.4f}; "
          f"K_p {kp:.4f}, K_i {ki:.4f}, K_d {kd:.4f}")
    print(f"brute force   : variance {v_ref[0]:.6f}, ‖S‖∞ {v_ref[1]:.4f}; "
          f"K_p {g_ref[0]:.4f}, K_i {g_ref[1]:.4f}, K_d {g_ref[2]:.4f}")
    print(f"tune / brute force: {r.values[0] / v_ref[0]:.5f}")
    return r, (kp, ki, kd), g_ref, v_ref


def plot(r):
    """|S| and the response of ``y_p`` to a unit step of the load ``d1``, tuned PIDF."""
    import matplotlib.pyplot as plt
    cl = plant().lft(r.K, nu=1, ny=1)                     # [d1, d2] -> [yp, zu, e]
    w = np.logspace(-2, 2, 400)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
    a1.loglog(w, np.abs(np.squeeze(cl[2, 1](1j * w))))
    a1.axhline(S_MAX, ls="--", c="k", lw=0.8)
    a1.set(xlabel="ω [rad/s]", ylabel="|S|", title="sensitivity (bound dashed)")
    t, y = ct.step_response(cl[0, 0], np.linspace(0, 40, 800))
    a2.plot(t, y)
    a2.set(xlabel="t [s]", ylabel="y_p", title="step of the load d1")
    fig.tight_layout()


if __name__ == "__main__":
    plot(main()[0])
