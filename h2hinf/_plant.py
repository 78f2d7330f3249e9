r"""The partitioned generalized plant and its feedback interconnection.

::

            ┌─────────┐
      w ───►│         ├───► z        ẋ = A x + B1 w + B2 u
            │    P    │              z = C1 x + D11 w + D12 u
      u ───►│         ├───► y        y = C2 x + D21 w + D22 u
        ▲   └─────────┘   │
        │   ┌─────────┐   │          u = K y  (python-control's hinfsyn
        └───┤    K    │◄──┘                    and COMPleib's convention)
            └─────────┘

The last ``ncon`` inputs are the controls u, the last ``nmeas`` outputs the
measurements y.  The closed loop is the lower LFT ``F_l(P, K)``
(Skogestad & Postlethwaite, App. A.7; Zhou, Doyle & Glover, Sec. 10.1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import System

import numbers

import control as ct
import numpy as np

from ._exceptions import DimensionError, NotDetectableError, NotStabilizableError
from ._fixed import pbh_smin
from ._statespace import as_abcd
from ._validate import check_float

__all__ = ["Plant"]


def _count(value, name, upper, what):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise DimensionError(f"{name} must be an integer; got {value!r}")
    value = int(value)
    if not 1 <= value <= upper:
        raise DimensionError(
            f"{name} = {value} does not fit a plant with {upper} {what}; "
            f"expected 1 <= {name} <= {upper}")
    return value


class Plant:
    """A generalized plant partitioned ``[w; u] → [z; y]``.

    Parameters
    ----------
    P : control.StateSpace or (A, B, C, D)
        Continuous-time plant.  Signal names of a StateSpace are kept and may
        be used to select goal channels.
    nmeas : int or sequence of str
        Number of measurements ``y`` (the last outputs), or their names (the
        plant is then reordered so that they come last, in that order).
    ncon : int or sequence of str
        Number of controls ``u`` (the last inputs), or their names.

    Attributes
    ----------
    A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
        The blocks of the partition.
    nx, nw, nu, nz, ny : int
        Dimensions.
    w_labels, z_labels : list of str
        Names of the exogenous inputs and performance outputs.
    """

    def __init__(self, P: System, nmeas: int, ncon: int) -> None:
        if _is_names(nmeas) or _is_names(ncon):
            P, nmeas, ncon = _partition_by_names(P, nmeas, ncon)
        A, B, C, D = as_abcd(P, "P")
        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        self.ncon = _count(ncon, "ncon", m, "inputs")
        self.nmeas = _count(nmeas, "nmeas", p, "outputs")
        self.nx, self.nu, self.ny = n, self.ncon, self.nmeas
        self.nw, self.nz = m - self.nu, p - self.ny
        self.A = A
        self.B1, self.B2 = B[:, :self.nw], B[:, self.nw:]
        self.C1, self.C2 = C[:self.nz], C[self.nz:]
        self.D11, self.D12 = D[:self.nz, :self.nw], D[:self.nz, self.nw:]
        self.D21, self.D22 = D[self.nz:, :self.nw], D[self.nz:, self.nw:]
        if isinstance(P, ct.StateSpace):
            self.w_labels = list(P.input_labels[:self.nw])
            self.z_labels = list(P.output_labels[:self.nz])
            self.u_labels = list(P.input_labels[self.nw:])
            self.y_labels = list(P.output_labels[self.nz:])
        else:
            self.w_labels = [f"w[{i}]" for i in range(self.nw)]
            self.z_labels = [f"z[{i}]" for i in range(self.nz)]
            self.u_labels = [f"u[{i}]" for i in range(self.nu)]
            self.y_labels = [f"y[{i}]" for i in range(self.ny)]
        self.B, self.C, self.D = B, C, D

    @property
    def sys(self):
        """The plant as a ``control.StateSpace`` (w and z keep their signal names)."""
        return ct.StateSpace(self.A, self.B, self.C, self.D, remove_useless_states=False,
                             inputs=list(self.w_labels) + list(self.u_labels),
                             outputs=list(self.z_labels) + list(self.y_labels))

    def controller(self, Ak, Bk, Ck, Dk, name="K"):
        """A controller as a ``control.StateSpace`` named for this plant.

        Its inputs are the plant's measurement names and its outputs the
        plant's control names, so that ``control.interconnect`` connects it
        by name (``u = K y``).
        """
        Ak, Bk, Ck, Dk = as_abcd((Ak, Bk, Ck, Dk), name)
        if Dk.shape != (self.nu, self.ny):
            raise DimensionError(f"{name} must be {self.nu}×{self.ny} (ncon × nmeas); "
                                 f"got {Dk.shape[0]}×{Dk.shape[1]}")
        return ct.StateSpace(Ak, Bk, Ck, Dk, remove_useless_states=False, name=name,
                             inputs=list(self.y_labels), outputs=list(self.u_labels))

    # -- standard assumptions --------------------------------------------------
    def _uncontrollable_modes(self, A, B, tol):
        """Eigenvalues with Re ≥ 0 that fail the PBH rank test of (A, B)."""
        n = A.shape[0]
        bad = []
        if n == 0:
            return bad
        scale = max(np.linalg.norm(A, 2), np.linalg.norm(B, 2) if B.size else 0.0, 1e-300)
        for lam in np.linalg.eigvals(A):
            if lam.real < -tol * max(1.0, abs(lam)):
                continue
            if pbh_smin(A, B, lam) <= tol * scale:
                bad.append(complex(lam))
        return bad

    def check_assumptions(self, tol=1e-9):
        """Check that (A, B2) is stabilisable and (A, C2) detectable.

        Raises
        ------
        NotStabilizableError, NotDetectableError
            Naming the unstable modes that the controls cannot reach or the
            measurements cannot see.
        """
        tol = check_float(tol, "tol", low=0.0, low_open=True, high=1.0)
        bad = self._uncontrollable_modes(self.A, self.B2, tol)
        if bad:
            raise NotStabilizableError(
                f"(A, B2) is not stabilisable: the mode(s) {_fmt(bad)} are unstable and "
                "cannot be moved by the controls u (PBH rank test of [A - λI, B2]). "
                "No controller stabilises this plant; add or relocate actuators, or "
                "check the ncon partition.")
        bad = self._uncontrollable_modes(self.A.T, self.C2.T, tol)
        if bad:
            raise NotDetectableError(
                f"(A, C2) is not detectable: the mode(s) {_fmt(bad)} are unstable and "
                "invisible in the measurements y (PBH rank test of [A - λI; C2]). "
                "No controller stabilises this plant; add sensors or check the nmeas partition.")

    def regularity(self, tol=1e-10):
        """Ranks that decide which Riccati/LMI theory applies.

        Returns a dict: ``D12_full_column_rank``, ``D21_full_row_rank``,
        ``D11_zero``.
        """
        def rank(M):
            if M.size == 0:
                return 0
            s = np.linalg.svd(M, compute_uv=False)
            return int(np.sum(s > tol * max(1.0, s[0])))
        return {
            "D12_full_column_rank": rank(self.D12) == self.nu,
            "D21_full_row_rank": rank(self.D21) == self.ny,
            "D11_zero": not np.any(self.D11),
        }

    def __repr__(self):
        return (f"Plant(nx={self.nx}, nw={self.nw}, nu={self.nu}, "
                f"nz={self.nz}, ny={self.ny})")


def _is_names(sel):
    return isinstance(sel, str) or (isinstance(sel, (list, tuple)) and len(sel) > 0
                                    and all(isinstance(x, str) for x in sel))


def _partition_by_names(P, nmeas, ncon):
    """Reorder a named plant so that the named controls/measurements come last.

    ``ncon=["force"]``, ``nmeas=["sensor"]`` (names of the StateSpace's
    inputs/outputs, in the order K should use them); an integer keeps the last
    that many signals, as without names.
    """
    if not isinstance(P, ct.StateSpace):
        raise DimensionError("nmeas/ncon given by name need a control.StateSpace with named "
                             "signals")

    def order(labels, sel, what):
        if not _is_names(sel):
            return list(range(len(labels))), sel
        sel = [sel] if isinstance(sel, str) else list(sel)
        missing = [x for x in sel if x not in labels]
        if missing or len(set(sel)) != len(sel):
            raise DimensionError(f"{what} by name: {missing or sel} not among the plant's "
                                 f"{what} signals {list(labels)} (or repeated)")
        idx = [labels.index(x) for x in sel]
        return [i for i in range(len(labels)) if i not in idx] + idx, len(sel)

    ins, ncon = order(list(P.input_labels), ncon, "input")
    outs, nmeas = order(list(P.output_labels), nmeas, "output")
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    P2 = ct.StateSpace(A, B[:, ins], C[outs], D[np.ix_(outs, ins)], remove_useless_states=False,
                       inputs=[P.input_labels[i] for i in ins],
                       outputs=[P.output_labels[i] for i in outs])
    return P2, nmeas, ncon


def _fmt(lams):
    return ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in lams)
