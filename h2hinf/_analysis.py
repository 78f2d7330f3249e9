r"""A design's loop, in the sign convention classical margins expect.

The library's feedback law is ``u = K y`` (positive feedback, as ``hinfsyn`` and ``systune``
return it): a stabilising ``K`` of a plant with positive DC gain usually has a negative one.
The classical loop is broken with negative feedback, :math:`1 + L`, so

.. math:: L_u = -K P_{yu} \;(\text{at the controls}), \qquad
          L_y = -P_{yu} K \;(\text{at the measurements}),

with :math:`P_{yu}` the plant from the controls to the measurements (tunable blocks closed at
their values).  :math:`S = (I + L)^{-1}` is the sensitivity at that point.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, System

import control as ct
import numpy as np

from ._exceptions import ArgumentError
from ._norms import hinfnorm
from ._problem import Problem, controller_matrices

__all__ = ["loop_transfer", "loop_margins", "plot_goals"]


def loop_transfer(problem: Problem, K: System, at: str | int = "u",
                  block_values: Sequence[ArrayLike] | None = None) -> System:
    r"""The open loop :math:`L` at the controls or the measurements (MATLAB's ``getLoopTransfer``).

    Parameters
    ----------
    problem : h2hinf.Problem
    K : control.StateSpace or (A, B, C, D)
        The controller, ``u = K y``.
    at : {"u", "y"}, str or list of str
        Break the loop at the plant input (``L_u = −K P_yu``, ``ncon × ncon``) or at the
        measurements (``L_y = −P_yu K``, ``nmeas × nmeas``); or at named control or
        measurement signals (the plant's signal names, as MATLAB's analysis points): the
        loop seen at those channels with every other loop closed,
        :math:`[L (I + E L)^{-1}]_{SS}` (``E`` the identity off the selected set ``S``).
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
    pl = problem._plant_at(block_values)
    side, sel = _loop_point(pl, at)
    P = ct.ss(pl.A, pl.B2, pl.C2, pl.D22)
    Kss = ct.ss(*controller_matrices(K, problem.ncon, problem.nmeas))
    L = -(Kss * P) if side == "u" else -(P * Kss)      # (K * P: P first, then K)
    L = ct.ss(L.A, L.B, L.C, L.D)
    if sel is None:
        return L
    m = L.ninputs
    E = np.eye(m)
    E[sel, sel] = 0.0                                  # the other loops closed
    Lc = ct.feedback(L, ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((m, 0)), E))
    return ct.ss(Lc.A, Lc.B[:, sel], Lc.C[sel, :], Lc.D[np.ix_(sel, sel)])


def _loop_point(pl, at):
    """``(side, indices)`` of a loop point: ``"u"``/``"y"`` (every channel: ``None``), or
    signal names of the controls or of the measurements (one side only)."""
    if isinstance(at, str) and at in ("u", "y"):
        return at, None
    names = [at] if isinstance(at, str) else list(at) if isinstance(at, (list, tuple)) else None
    u = list(getattr(pl, "u_labels", []) or [])
    y = list(getattr(pl, "y_labels", []) or [])
    if not names or not all(isinstance(n, str) for n in names):
        raise ArgumentError(f"at must be 'u' (the controls), 'y' (the measurements) or signal "
                            f"names of either; got {at!r}")
    for side, labels in (("u", u), ("y", y)):
        if all(n in labels for n in names):
            if len(set(names)) != len(names):
                raise ArgumentError(f"at names a signal twice: {names!r}")
            return side, [labels.index(n) for n in names]
    raise ArgumentError(f"at={at!r}: not all controls {u} nor all measurements {y} (a loop "
                        "point is a set of controls or a set of measurements)")


def loop_margins(problem: Problem, K: System, at: str | int = "u",
                 block_values: Sequence[ArrayLike] | None = None) -> dict[str, Any]:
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

    Examples
    --------
    >>> import lmi
    >>> from h2hinf import loop_margins
    >>> from h2hinf.models import third_order_mixed
    >>> problem, P = third_order_mixed()          # |S| <= 1.5: a modulus margin >= 1/1.5
    >>> m = loop_margins(problem, lmi.synthesize(problem).K, at="u")
    >>> m["stable"], bool(m["modulus_margin"] >= 1 / 1.5)
    (True, True)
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


def plot_goals(problem: Problem, K: System, block_values: Sequence[ArrayLike] | None = None,
               omega: ArrayLike | None = None, axes: Any = None) -> Any:
    r"""Each goal of a design against its bound, and the poles against their region
    (MATLAB's ``viewGoal``).

    * an H∞ goal: :math:`\bar\sigma(T_j(j\omega))` of its weighted closed-loop channel, with
      its bound and its exact value (:meth:`Problem.evaluate`) as a marker;
    * an H2 goal: the spectral density :math:`\operatorname{tr} T_j T_j^*(j\omega)`, whose
      integral :math:`\frac1\pi \int_0^\infty` is the squared H2 norm; the title gives the
      norm (and the bound);
    * the closed-loop poles in the complex plane, the fixed modes marked apart, with the
      decay floor of ``problem.poles``.

    The responses are the frequency-domain LFT (:meth:`Problem.goal_responses`).

    Parameters
    ----------
    problem : h2hinf.Problem
    K : control.StateSpace or (A, B, C, D)
        The controller, ``u = K y``.
    block_values : list of array_like, optional
    omega : array_like, optional
        Frequencies [rad/s]; default 600 points from a hundredth of the slowest closed-loop
        pole's modulus to a hundred times the fastest.
    axes : sequence of matplotlib Axes, optional
        One per goal and one for the poles (``len(problem.goals) + 1``); default a new
        figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    if not isinstance(problem, Problem):
        raise ArgumentError(f"plot_goals takes an h2hinf.Problem; got {type(problem).__name__}")
    ng = len(problem.goals)
    ev = problem.evaluate(K, block_values=block_values)
    lam = np.linalg.eigvals(problem.closed_loop(K, block_values=block_values).A)
    if omega is None:
        mag = np.abs(lam[np.abs(lam) > 0]) if lam.size else np.array([1.0])
        mag = mag if mag.size else np.array([1.0])
        omega = np.logspace(np.log10(mag.min()) - 2, np.log10(mag.max()) + 2, 600)
    omega = np.asarray(omega, float)
    if axes is None:
        ncol = min(ng + 1, 3)
        nrow = -(-(ng + 1) // ncol)
        fig, ax = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.3 * nrow), squeeze=False)
        axes = list(ax.ravel())
        for a in axes[ng + 1:]:
            a.set_visible(False)
    else:
        axes = list(axes)
        if len(axes) < ng + 1:
            raise ArgumentError(f"plot_goals needs {ng + 1} axes (one per goal and one for "
                                f"the poles); got {len(axes)}")
        fig = axes[0].figure
    resp = problem.goal_responses(K, omega, block_values=block_values)
    for j, g in enumerate(problem.goals):
        a, T, v = axes[j], resp[j], ev["values"][j]
        label = problem.goal_label(j)
        g.plot_response(a, omega, T, v)
        a.set_xlabel("ω [rad/s]")
        a.set_ylabel(label, fontsize=7)
        a.legend(fontsize=7)
        a.grid(True, which="both", alpha=0.3)
    a = axes[ng]
    fixed = np.asarray(problem.fixed_modes.poles)
    is_fixed = np.array([fixed.size > 0 and np.min(np.abs(fixed - x)) <= 1e-8 * max(1, abs(x))
                         for x in lam], bool)
    a.plot(lam[~is_fixed].real, lam[~is_fixed].imag, "x", label="closed-loop poles")
    if is_fixed.any():
        a.plot(lam[is_fixed].real, lam[is_fixed].imag, "s", mfc="none", label="fixed modes")
    if problem.poles is not None and problem.poles.min_decay > 0:
        a.axvline(-problem.poles.min_decay, color="r", ls="--",
                  label=f"Re λ = −{problem.poles.min_decay:g}")
    a.axvline(0.0, color="k", lw=0.5)
    a.set_xlabel("Re λ")
    a.set_ylabel("Im λ")
    a.legend(fontsize=7)
    a.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
