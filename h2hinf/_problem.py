"""The synthesis problem: a plant, an objective and constraints."""

import control as ct
import numpy as np

from ._exceptions import DimensionError, GoalError
from ._goals import Goal
from ._norms import h2norm, hinfnorm, is_stable
from ._plant import Plant, lft_matrices
from ._statespace import as_abcd

__all__ = ["Problem", "controller_matrices"]


def controller_matrices(K, ncon, nmeas):
    """``(Ak, Bk, Ck, Dk)`` of a controller, checked against ``ncon × nmeas``."""
    Ak, Bk, Ck, Dk = as_abcd(K, "K")
    if Dk.shape != (ncon, nmeas):
        raise DimensionError(
            f"K has {Dk.shape[1]} inputs and {Dk.shape[0]} outputs; the plant needs "
            f"{nmeas} inputs (measurements y) and {ncon} outputs (controls u)")
    return Ak, Bk, Ck, Dk


class Problem:
    """A multi-objective synthesis problem.

    Parameters
    ----------
    P : control.StateSpace or (A, B, C, D)
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    objective : Goal
        The goal to minimise (:class:`H2` or :class:`Hinf`).
    constraints : sequence of Goal
        Goals with a ``bound`` that must hold.

    Attributes
    ----------
    plant : Plant
    goals : list of Goal
        ``[objective, *constraints]``; ``values`` and ``bounds`` of results
        follow this order.
    channels : list of tuple
        Per goal ``(iw, iz, wi, wo)``, resolved against the plant.

    Examples
    --------
    >>> import control as ct
    >>> from h2hinf import Problem, H2, Hinf
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> prob = Problem(P, nmeas=1, ncon=1, objective=Hinf(0, 0))
    >>> [round(v, 6) for v in prob.evaluate(ct.ss([], [], [], [[-1.0]]))["values"]]
    [0.5]
    """

    def __init__(self, P, nmeas, ncon, objective, constraints=()):
        self.plant = Plant(P, nmeas, ncon)
        if not isinstance(objective, Goal):
            raise GoalError(f"objective must be an H2 or Hinf goal; got {type(objective).__name__}")
        constraints = list(constraints)
        for i, c in enumerate(constraints):
            if not isinstance(c, Goal):
                raise GoalError(f"constraint {i} must be an H2 or Hinf goal; got {type(c).__name__}")
            if c.bound is None:
                raise GoalError(f"constraint {i} ({c.label()}) has no bound; give bound=...")
        self.objective = objective
        self.constraints = constraints
        self.goals = [objective] + constraints
        self.channels = [g.resolve(self.plant) for g in self.goals]

    @property
    def nmeas(self):
        return self.plant.ny

    @property
    def ncon(self):
        return self.plant.nu

    def check_assumptions(self):
        """Raise if (A, B2) is not stabilisable or (A, C2) not detectable."""
        self.plant.check_assumptions()

    def goal_label(self, i):
        g = self.goals[i]
        role = "objective" if i == 0 else f"constraint {i}"
        return f"{role} {g.label()}"

    # -- closed loop -------------------------------------------------------------
    def closed_loop(self, K):
        """The closed loop ``lft(P, K)`` (all of w → all of z), a ``control.StateSpace``."""
        Acl, Bcl, Ccl, Dcl = lft_matrices(self.plant, *controller_matrices(K, self.ncon, self.nmeas))
        return ct.StateSpace(Acl, Bcl, Ccl, Dcl, remove_useless_states=False)

    def channel_matrices(self, i, cl):
        """(A, B, C, D) of goal ``i``'s weighted channel from closed-loop matrices ``cl``."""
        Acl, Bcl, Ccl, Dcl = cl
        iw, iz, wi, wo = self.channels[i]
        return (Acl, Bcl[:, iw] * wi[None, :], wo[:, None] * Ccl[iz, :],
                wo[:, None] * Dcl[np.ix_(iz, iw)] * wi[None, :])

    def goal_channels(self, K):
        """Each goal's weighted closed-loop channel, as ``control.StateSpace``."""
        cl = lft_matrices(self.plant, *controller_matrices(K, self.ncon, self.nmeas))
        return [ct.StateSpace(*self.channel_matrices(i, cl), remove_useless_states=False)
                for i in range(len(self.goals))]

    def _h2_channel(self, i, sysm, cl, Dk):
        """Goal ``i``'s channel with a rounding-level feedthrough set to zero.

        ``D_cl = D11 + D12 Dk F D21`` computed in floating point is not exactly
        zero even when ``Dk`` cancels ``D11`` exactly; entries below
        ``100·eps`` times the magnitude of the terms that produced them are
        zero to working precision.  Anything larger is a real feedthrough and
        gives an infinite H2 norm.
        """
        A, B, C, D = sysm
        if not np.any(D):
            return sysm
        P = self.plant
        iw, iz, wi, wo = self.channels[i]
        mag = np.abs(P.D11) + np.abs(P.D12) @ np.abs(Dk) @ np.abs(P.D21)
        if np.any(P.D22):
            mag = mag + np.abs(P.D12) @ np.abs(Dk) @ np.abs(P.D22) @ np.abs(Dk) @ np.abs(P.D21)
        mag = np.abs(wo)[:, None] * mag[np.ix_(iz, iw)] * np.abs(wi)[None, :]
        if np.all(np.abs(D) <= 100 * np.finfo(float).eps * mag):
            return A, B, C, np.zeros_like(D)
        return sysm

    def evaluate(self, K, tol=1e-10):
        """Closed-loop stability and every goal's value, with the library's norms.

        Returns
        -------
        dict
            ``stable`` (bool), ``values`` (list, goal order; ``inf`` when unstable),
            ``feasible`` (stable and every constraint within its bound),
            ``violations`` (list of goal indices over their bound).
        """
        Ak, Bk, Ck, Dk = controller_matrices(K, self.ncon, self.nmeas)
        cl = lft_matrices(self.plant, Ak, Bk, Ck, Dk)
        stable = is_stable((cl[0], cl[1], cl[2], cl[3]))
        values = []
        for i, g in enumerate(self.goals):
            sysm = self.channel_matrices(i, cl)
            if not stable:
                values.append(np.inf)
            elif g.kind == "H2":
                values.append(h2norm(self._h2_channel(i, sysm, cl, Dk)))
            else:
                values.append(hinfnorm(sysm, tol=tol)[0])
        viol = [i for i, g in enumerate(self.goals) if i > 0 and not values[i] <= g.bound]
        return {"stable": stable, "values": values, "feasible": stable and not viol,
                "violations": viol}

    def __repr__(self):
        cons = ", ".join(repr(c) for c in self.constraints)
        return f"Problem({self.plant!r}, objective={self.objective!r}, constraints=[{cons}])"
