r"""Design goals on closed-loop channels ``w[inputs] → z[outputs]``.

A goal's channel is

.. math:: T_j(s) = W_o \, T_{zw}(s)[\text{outputs}, \text{inputs}] \, W_i ,

with optional diagonal weights :math:`W_o` (output side) and :math:`W_i`
(input side).  :class:`H2` measures :math:`\|T_j\|_2`, :class:`Hinf`
:math:`\|T_j\|_\infty`.  As an objective a goal's ``bound`` is ignored
(or, in :mod:`lmi`, used as a start); as a constraint it is required.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, Signals

import numbers

import control as ct
import numpy as np

from ._exceptions import DimensionError, GoalError

__all__ = ["Goal", "H2", "Hinf", "Poles", "Margins"]


def _as_index_list(sel, labels, what):
    n = len(labels)
    if sel is None:
        return np.arange(n)
    if isinstance(sel, (str, numbers.Integral)) and not isinstance(sel, bool):
        sel = [sel]
    if isinstance(sel, slice):
        return np.arange(n)[sel]
    try:
        sel = list(sel)
    except TypeError:
        raise DimensionError(f"{what} selection must be an int, a signal name, a sequence of "
                             f"them, a slice or None; got {sel!r}") from None
    out = []
    for s in sel:
        if isinstance(s, str):
            if s not in labels:
                raise DimensionError(
                    f"no {what} signal named {s!r}; the plant's {what} signals are {labels}")
            out.append(labels.index(s))
        elif isinstance(s, numbers.Integral) and not isinstance(s, bool):
            if not -n <= s < n:
                raise DimensionError(
                    f"{what} index {s} is out of range: the plant has {n} {what} signals "
                    f"(indices 0..{n - 1} count within {what} only, not the full input/output list)")
            out.append(int(s) % n)
        else:
            raise DimensionError(f"{what} selections are ints or names; got {s!r}")
    if len(set(out)) != len(out):
        raise DimensionError(f"{what} selection {list(sel)} repeats a signal")
    if not out:
        raise DimensionError(f"empty {what} selection")
    return np.array(out, dtype=int)


def _is_index(s):
    return isinstance(s, str) or (isinstance(s, numbers.Integral) and not isinstance(s, (bool, np.bool_)))


def _check_selection(sel, what):
    """The types of a channel selection, before any plant is known (ranges: at resolve)."""
    if sel is None or isinstance(sel, slice) or _is_index(sel):
        return
    try:
        items = list(sel)
    except TypeError:
        items = None
    if items is None or not all(_is_index(s) for s in items):
        raise DimensionError(f"{what} must be an int, a signal name, a sequence of them, a slice "
                             f"or None; got {sel!r}")


def _weight(wt, size, what):
    if wt is None:
        return np.ones(size)
    if isinstance(wt, ct.LTI) or callable(wt):
        raise GoalError(f"{what} weight must be static (a scalar, a vector or a diagonal matrix); "
                        f"got a {type(wt).__name__}. A dynamic weight belongs in the plant: "
                        "append it to the channel (e.g. with control.series/append) before "
                        "building the Problem")
    if isinstance(wt, complex) or (isinstance(wt, np.ndarray) and np.iscomplexobj(wt)):
        raise GoalError(f"{what} weight must be real; got {wt!r}")
    try:
        wt = np.asarray(wt, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GoalError(f"{what} weight must be numeric; got {wt!r}") from exc
    if wt.ndim == 0:
        wt = np.full(size, float(wt))
    elif wt.ndim == 2:
        if wt.shape != (size, size) or np.any(wt - np.diag(np.diag(wt))):
            raise DimensionError(f"{what} weight must be a scalar, a length-{size} vector or "
                                 f"a diagonal {size}×{size} matrix; got shape {wt.shape}")
        wt = np.diag(wt).copy()
    if wt.shape != (size,):
        raise DimensionError(f"{what} weight has {wt.size} entries; the channel has {size}")
    if not np.all(np.isfinite(wt)):
        raise GoalError(f"{what} weight contains NaN or Inf")
    return wt


class Goal:
    """A norm goal on a closed-loop channel (base class of :class:`H2`, :class:`Hinf`).

    Parameters
    ----------
    inputs : int, str, sequence of int/str or None
        Exogenous inputs ``w`` of the channel: indices into ``w`` (not into
        the full input vector) or signal names.  ``None``: all of ``w``.
    outputs : int, str, sequence or None
        Performance outputs ``z``: indices into ``z`` or names.
    bound : float, optional
        Required upper bound of the norm (needed for a constraint).
    input_weight, output_weight : float or array_like, optional
        Diagonal weights ``W_i`` and ``W_o`` (scalar, vector or diagonal matrix).
    name : str, optional
        Used in messages and tables.
    """

    #: the goal's name in labels and reprs (``"H2"``, ``"Hinf"``); never compared: what a
    #: goal type does is in its methods here and in the dispatch tables of the methods,
    #: :mod:`lmi._goals` and :mod:`nonsmooth._goals`
    kind: str | None = None
    #: the norm is finite only where the channel's feedthrough vanishes (H2)
    needs_zero_feedthrough = False

    def norm(self, sys, tol=1e-10):
        """The goal's norm of the stable closed-loop channel ``sys`` (library norms)."""
        raise NotImplementedError(f"{type(self).__name__} does not define norm()")

    def grid_curve(self, T):
        r"""``(curve, label)``: the quantity whose peak or integral over ω is the norm, from
        responses ``T`` of shape ``(len(ω), p, m)`` (for plots and grid cross-checks)."""
        raise NotImplementedError(f"{type(self).__name__} does not define grid_curve()")

    def plot_response(self, ax, omega, T, value):
        """Draw :meth:`grid_curve` of the responses ``T`` on ``ax`` (:func:`plot_goals`)."""
        curve, label = self.grid_curve(T)
        ax.loglog(omega, curve, label=label)
        ax.set_title(f"{self.kind} = {value:.4g}"
                     + (f" (bound {self.bound:.4g})" if self.bound else ""), fontsize=8)

    def __init__(self, inputs: Signals = None, outputs: Signals = None, bound: float | None = None,
                 *, input_weight: ArrayLike | None = None, output_weight: ArrayLike | None = None,
                 name: str | None = None) -> None:
        if bound is not None:
            if isinstance(bound, (bool, str, complex)) or not isinstance(bound, numbers.Real):
                raise GoalError(f"{type(self).__name__} bound must be a positive real number; "
                                f"got {bound!r}")
            bound = float(bound)
            if not np.isfinite(bound) or bound <= 0:
                raise GoalError(f"{type(self).__name__} bound must be finite and > 0; got {bound}")
        for sel, what in ((inputs, "inputs (w)"), (outputs, "outputs (z)")):
            _check_selection(sel, what)
        if name is not None and not isinstance(name, str):
            raise GoalError(f"goal name must be a string; got {name!r}")
        self.inputs, self.outputs, self.bound = inputs, outputs, bound
        self.input_weight, self.output_weight = input_weight, output_weight
        self.name = name

    def resolve(self, plant):
        """Index arrays and weights of the channel in ``plant``.

        Returns ``(iw, iz, wi, wo)``.
        """
        iw = _as_index_list(self.inputs, plant.w_labels, "w")
        iz = _as_index_list(self.outputs, plant.z_labels, "z")
        return iw, iz, _weight(self.input_weight, iw.size, "input"), \
            _weight(self.output_weight, iz.size, "output")

    def label(self, index=None):
        if self.name:
            return self.name
        return f"{self.kind}(w{_short(self.inputs)} -> z{_short(self.outputs)})"

    def __repr__(self):
        b = "" if self.bound is None else f", bound={self.bound:g}"
        return f"{type(self).__name__}(inputs={self.inputs!r}, outputs={self.outputs!r}{b})"


def _short(sel):
    if sel is None:
        return "[:]"
    return str(list(sel) if not isinstance(sel, (str, int)) else [sel])


class H2(Goal):
    r"""H2 goal: :math:`\|W_o T_{zw} W_i\|_2 \le` ``bound`` (two-sided norm).

    Parameters
    ----------
    inputs : int, str, sequence of int/str or None
        Exogenous inputs ``w`` of the channel: indices into ``w`` or signal names
        (``None``: all of ``w``).
    outputs : int, str, sequence of int/str or None
        Performance outputs ``z``: indices into ``z`` or signal names (``None``: all).
    bound : float, optional
        Required upper bound of the norm (needed for a constraint; ignored on the objective).
    input_weight, output_weight : float or array_like, optional
        Diagonal weights ``W_i`` and ``W_o`` (scalar, vector or diagonal matrix).
    name : str, optional
        Used in messages and tables (default: the kind and the channel).

    Notes
    -----
    The norm is :math:`\|T\|_2^2 = \frac{1}{2\pi}\int \operatorname{tr} T T^*(j\omega)\,d\omega`,
    finite only without a direct term: the tuner holds the controller's feedthrough where it
    would give this channel one, and the LMI requires it to vanish.

    Examples
    --------
    >>> from h2hinf import H2
    >>> H2(["d", "n"], "y", bound=2.0).bound
    2.0
    """

    kind = "H2"
    needs_zero_feedthrough = True

    def norm(self, sys, tol=1e-10):
        from ._norms import h2norm
        return h2norm(sys)

    def grid_curve(self, T):
        r""":math:`\operatorname{tr} T T^*(j\omega)`, whose integral over ω is π ‖T‖₂²."""
        return np.sum(np.abs(T) ** 2, axis=(1, 2)), r"tr $T T^*(j\omega)$"


class Hinf(Goal):
    r"""H∞ goal: :math:`\|W_o T_{zw} W_i\|_\infty \le` ``bound``.

    Parameters
    ----------
    inputs : int, str, sequence of int/str or None
        Exogenous inputs ``w`` of the channel: indices into ``w`` or signal names
        (``None``: all of ``w``).
    outputs : int, str, sequence of int/str or None
        Performance outputs ``z``: indices into ``z`` or signal names (``None``: all).
    bound : float, optional
        Required upper bound of the norm (needed for a constraint; ignored on the objective).
    input_weight, output_weight : float or array_like, optional
        Diagonal weights ``W_i`` and ``W_o`` (scalar, vector or diagonal matrix).
    name : str, optional
        Used in messages and tables (default: the kind and the channel).

    Examples
    --------
    >>> from h2hinf import Hinf
    >>> Hinf("r", "e", bound=1.5, name="|S| <= 1.5").name
    '|S| <= 1.5'
    """

    kind = "Hinf"

    def norm(self, sys, tol=1e-10):
        from ._norms import hinfnorm
        return hinfnorm(sys, tol=tol)[0]

    def grid_curve(self, T):
        r""":math:`\bar\sigma(T(j\omega))`, whose peak over ω is ‖T‖∞."""
        return np.linalg.svd(T, compute_uv=False)[:, 0], r"$\bar\sigma(T(j\omega))$"

    def plot_response(self, ax, omega, T, value):
        """σ̄(T(jω)), its peak marked with the norm, and the bound."""
        sv, label = self.grid_curve(T)
        ax.loglog(omega, sv, label=label)
        k = int(np.argmax(sv))
        ax.plot(omega[k], value, "o", label=f"‖·‖∞ = {value:.4g}")
        if self.bound is not None:
            ax.axhline(self.bound, color="r", ls="--", label=f"bound {self.bound:.4g}")


class Poles:
    r"""A region for every closed-loop pole (systune's ``TuningGoal.Poles``).

    .. math:: \operatorname{Re}\lambda \le -\alpha,\qquad
              -\operatorname{Re}\lambda \ge \zeta_{\min} |\lambda|,\qquad
              |\lambda| \le \omega_{\max}

    Given to :class:`Problem` (``poles=``), it is read by both methods:
    :func:`lmi.synthesize` imposes it as LMI regions (Chilali & Gahinet 1996:
    a decay rate, a sector of half-angle ``arccos ζ_min``, a disk of radius
    ``ω_max`` at the origin) and :func:`nonsmooth.tune` as hard constraints on
    the closed-loop spectrum; :meth:`Problem.evaluate` checks it.

    Parameters
    ----------
    min_decay : float
        ``α ≥ 0`` [rad/s] (0: stability only).
    min_damping : float
        ``ζ_min`` in ``[0, 1)`` (0: none).
    max_frequency : float
        ``ω_max > 0`` [rad/s] (``inf``: none).
    """

    def __init__(self, min_decay: float = 0.0, min_damping: float = 0.0,
                 max_frequency: float = np.inf) -> None:
        from ._validate import check_float
        self.min_decay = check_float(min_decay, "min_decay", low=0.0)
        self.min_damping = check_float(min_damping, "min_damping", low=0.0, high=1.0,
                                       high_open=True)
        self.max_frequency = check_float(max_frequency, "max_frequency", low=0.0, low_open=True,
                                         allow_inf=True)

    def margins(self, poles):
        """Per requirement, the largest normalised violation over ``poles`` (≤ 0: met).

        ``{"decay": (max Re λ + α)/max(α, 1e-300)`` if α > 0, ``"damping": max(ζ_min − ζ(λ))``,
        ``"frequency": max |λ|/ω_max − 1}``; a requirement not asked is absent.
        """
        poles = np.asarray(poles, complex)
        out = {}
        if not poles.size:
            return out
        if self.min_decay > 0:
            out["decay"] = float((np.max(poles.real) + self.min_decay) / self.min_decay)
        if self.min_damping > 0:
            mag = np.abs(poles)
            zeta = np.where(mag > 0, -poles.real / np.where(mag > 0, mag, 1.0), 1.0)
            out["damping"] = float(np.max(self.min_damping - zeta))
        if np.isfinite(self.max_frequency):
            out["frequency"] = float(np.max(np.abs(poles)) / self.max_frequency - 1.0)
        return out

    def contains(self, poles):
        """True when every pole is in the region (without tolerance)."""
        return all(v <= 0 for v in self.margins(poles).values())

    def __repr__(self):
        parts = [f"min_decay={self.min_decay:g}"] if self.min_decay else []
        parts += [f"min_damping={self.min_damping:g}"] if self.min_damping else []
        parts += [f"max_frequency={self.max_frequency:g}"] if np.isfinite(self.max_frequency) else []
        return f"Poles({', '.join(parts)})"


class Margins:
    r"""Stability margins at a loop point (systune's ``TuningGoal.Margins``), a constraint.

    The loop is broken at the controls (``at="u"``, the plant input) or the measurements
    (``at="y"``), all of them or the named channels (the other loops stay closed), and
    with :math:`S` the sensitivity there (``u = K y``: :math:`S_u = (I - K G)^{-1}`,
    :math:`S_y = (I - G K)^{-1}`):

    * ``modulus=m``: :math:`\min_\omega |1 + L| \ge m \Leftrightarrow \|S\|_\infty \le 1/m`
      (SISO; the distance of the Nyquist curve to -1);
    * ``disk=α``: the balanced disk margin :math:`\ge α \Leftrightarrow
      \|S - T\|_\infty = \|2S - I\|_\infty \le 2/α` (Seiler, Packard & Gahinet 2020):
      gain margin :math:`[(2-α)/(2+α), (2+α)/(2-α)]` and phase margin
      :math:`\pm 2\arctan(α/2)` at once, for MIMO loops a multiloop disk margin.

    :class:`Problem` turns it into an :class:`Hinf` constraint on a channel it adds to the
    plant (an input ``d`` at the loop point and an output ``e``), so both methods read it;
    its ``values`` entry is that norm (the margin is ``1/value``, resp. ``2/value``).

    Parameters
    ----------
    at : {"u", "y"} or str or sequence of str
        The loop point: all controls, all measurements, or the named control or
        measurement signals (all on one side).
    modulus : float, optional
        Minimum modulus margin ``m`` in ``(0, 1]``.
    disk : float, optional
        Minimum disk margin ``α`` in ``(0, 2)``.
    name : str, optional
    """

    def __init__(self, at: str | Sequence[str] = "u", modulus: float | None = None,
                 disk: float | None = None, name: str | None = None) -> None:
        from ._validate import check_float
        if (modulus is None) == (disk is None):
            raise GoalError("Margins takes one of modulus=m or disk=alpha")
        if modulus is not None:
            self.kind, self.value = "modulus", check_float(modulus, "modulus", low=0.0,
                                                           low_open=True, high=1.0)
            self.bound = 1.0 / self.value
        else:
            self.kind, self.value = "disk", check_float(disk, "disk", low=0.0, low_open=True,
                                                        high=2.0, high_open=True)
            self.bound = 2.0 / self.value
        if isinstance(at, str):
            at = [at] if at not in ("u", "y") else at
        elif not (isinstance(at, (list, tuple)) and at and all(isinstance(a, str) for a in at)):
            raise GoalError(f"Margins at= must be 'u', 'y' or signal names; got {at!r}")
        if name is not None and not isinstance(name, str):
            raise GoalError(f"goal name must be a string; got {name!r}")
        self.at, self.name = at, name

    def label(self, index=None):
        if self.name:
            return self.name
        return f"{self.kind} margin >= {self.value:g} at {self.at if isinstance(self.at, str) else list(self.at)}"

    def __repr__(self):
        return f"Margins(at={self.at!r}, {self.kind}={self.value:g})"
