"""The synthesis problem: a plant, an objective and constraints."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from .typing import ArrayLike, FloatArray, System

import numbers

import control as ct
import numpy as np

from ._exceptions import DimensionError, GoalError
from ._fixed import fixed_modes
from ._blocks import TunableGain
from ._goals import Goal, Hinf, Margins, Poles
from ._norms import is_stable
from ._lft import channel_matrices, check_well_posed, lft_matrices, static_lft
from ._plant import Plant
from ._statespace import as_abcd
from ._validate import check_float, check_int

__all__ = ["Problem", "controller_matrices"]


def _with_loop_point(pl, m, nbl):
    """``(Plant, Hinf goal)``: ``pl`` with the input ``d`` and output ``e`` of a
    :class:`Margins` goal ``m`` (``e = a·s + d`` with ``s`` the loop signal without ``d``;
    ``a = 1``: ``T_{d→e} = S``, ``a = 2``: ``2S − I``), and the goal on that channel.

    ``nbl`` controls and measurements of ``pl`` are tunable-block channels (not loop points)."""
    u_names, y_names = pl.u_labels[nbl:], pl.y_labels[nbl:]
    if isinstance(m.at, str):
        side, J = m.at, list(range(len(u_names if m.at == "u" else y_names)))
    else:
        in_u = [a in u_names for a in m.at]
        in_y = [a in y_names for a in m.at]
        if all(in_u):
            side, J = "u", [u_names.index(a) for a in m.at]
        elif all(in_y):
            side, J = "y", [y_names.index(a) for a in m.at]
        else:
            raise GoalError(f"{m!r}: the loop point must name controls {u_names} or measurements "
                            f"{y_names}, all on one side")
    J = np.asarray(J, int) + nbl
    k, a = J.size, (1.0 if m.kind == "modulus" else 2.0)
    sel = np.zeros((k, pl.nu if side == "u" else pl.ny))
    sel[np.arange(k), J] = 1.0
    names = [(pl.u_labels if side == "u" else pl.y_labels)[j] for j in J]
    tag = "S" if m.kind == "modulus" else "2S-I"
    q = sum(lab.startswith("d@") for lab in pl.w_labels)    # loop points already added
    dn = [f"d@{n}[{m.kind} {q + i}]" for i, n in enumerate(names)]
    en = [f"e@{n}[{m.kind} {q + i}]" for i, n in enumerate(names)]
    nw, nz = pl.nw, pl.nz
    if side == "u":        # d enters with u_J; e = a·u_J + d
        B1 = np.hstack([pl.B1, pl.B2 @ sel.T])
        D11 = np.block([[pl.D11, pl.D12 @ sel.T], [np.zeros((k, nw)), np.eye(k)]])
        D21 = np.hstack([pl.D21, pl.D22 @ sel.T])
        C1 = np.vstack([pl.C1, np.zeros((k, pl.nx))])
        D12 = np.vstack([pl.D12, a * sel])
    else:                  # d adds to y_J; e = a·(y_J without d) + d
        B1 = np.hstack([pl.B1, np.zeros((pl.nx, k))])
        D21 = np.hstack([pl.D21, sel.T])
        D11 = np.block([[pl.D11, np.zeros((nz, k))], [a * sel @ pl.D21, np.eye(k)]])
        C1 = np.vstack([pl.C1, a * sel @ pl.C2])
        D12 = np.vstack([pl.D12, a * sel @ pl.D22])
    sys = ct.StateSpace(pl.A, np.hstack([B1, pl.B2]), np.vstack([C1, pl.C2]),
                        np.block([[D11, D12], [D21, pl.D22]]), remove_useless_states=False,
                        inputs=list(pl.w_labels) + dn + list(pl.u_labels),
                        outputs=list(pl.z_labels) + en + list(pl.y_labels))
    goal = Hinf(dn, en, bound=m.bound, name=f"{m.label()} (‖{tag}‖∞ ≤ {m.bound:.4g})")
    return Plant(sys, pl.ny, pl.nu), goal


def controller_matrices(K: System | ArrayLike, ncon: int,
                        nmeas: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(Ak, Bk, Ck, Dk)`` of a controller, checked against ``ncon × nmeas``.

    Parameters
    ----------
    K : control.StateSpace, control.TransferFunction, (Ak, Bk, Ck, Dk) or array_like
        The controller, ``u = K y`` (an array is a static gain).
    ncon, nmeas : int
        The plant's numbers of controls ``u`` (the controller's outputs) and measurements
        ``y`` (its inputs).

    Returns
    -------
    Ak, Bk, Ck, Dk : ndarray
        Float arrays; ``Dk`` has shape ``(ncon, nmeas)``.

    Raises
    ------
    DimensionError
        When the controller's inputs or outputs do not fit the plant.
    """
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
    P : control.StateSpace, (A, B, C, D) or Plant
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]`` (a :class:`Plant` is
        used as it is: ``nmeas``/``ncon`` must be its own).
    nmeas, ncon : int or sequence of str
        Number of measurements (last outputs) and controls (last inputs), or
        their signal names (the plant is reordered so that they come last).
    objective : Goal
        The goal to minimise (:class:`H2` or :class:`Hinf`).
    constraints : sequence of Goal or Margins
        Goals with a ``bound`` that must hold; a :class:`Margins` goal adds its loop
        point's channel to the plant and becomes an :class:`Hinf` constraint on it.
    blocks : sequence of TunableGain
        Tunable static plant blocks.  With blocks, ``P``'s inputs are
        ``[w, v, u]`` and outputs ``[z, r, y]``, closed by ``v = Δ r`` (see
        :mod:`h2hinf._blocks`); ``nmeas``/``ncon`` still count y and u only.
    poles : Poles, optional
        A region for every closed-loop pole, read by :func:`lmi.synthesize` and
        :func:`nonsmooth.tune` alike.
    controller_poles : Poles, optional
        A region for the controller's own poles (systune's ``TuningGoal.ControllerPoles``):
        e.g. ``Poles(max_frequency=0.5 * np.pi * fs)`` keeps them well below the Nyquist
        frequency of a real-time system sampled at ``fs``; a small ``min_decay > 0`` makes the
        controller stable (``0``, the default, leaves integrators and unstable controller
        poles allowed).  :func:`nonsmooth.tune` imposes it as hard constraints on
        ``eig(A_K)``; :func:`lmi.synthesize` cannot (not convex in its variables) and reports a
        controller outside it as ``constraints_violated``; :meth:`evaluate` checks it.

    Attributes
    ----------
    plant : Plant
        The plant ``[w, u] → [z, y]`` (with tunable blocks: closed at their initial values).
    block_plant : Plant or None
        With tunable blocks, the plant ``[w, v, u] → [z, r, y]`` with the blocks' channels
        open (controls ``[v; u]``, measurements ``[r; y]``); ``None`` without blocks.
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

    def __init__(self, P: System, nmeas: int, ncon: int, objective: Goal,
                 constraints: Sequence[Goal] = (), blocks: Sequence[TunableGain] = (),
                 poles: Poles | None = None, controller_poles: Poles | None = None) -> None:
        self.blocks = [blocks] if isinstance(blocks, TunableGain) else list(blocks)
        for b in self.blocks:
            if not isinstance(b, TunableGain):
                raise GoalError(f"blocks must be TunableGain objects; got {type(b).__name__}")
        names = [b.name for b in self.blocks]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise GoalError(f"two tunable blocks are named {dup[0]!r}; block names must be unique "
                            "(results report each block by name)")
        nbl = sum(b.nchannels for b in self.blocks)
        self.nblock = nbl
        if nbl and not all(isinstance(x, numbers.Integral) for x in (nmeas, ncon)):
            raise DimensionError("with tunable blocks give nmeas and ncon as counts (the plant's "
                                 "inputs are [w, v, u] and outputs [z, r, y] by position)")
        if isinstance(P, Plant):
            # an already partitioned plant (derived problems): used as it is, no round trip
            if nbl:
                raise DimensionError("tunable blocks need the plant as a system with the block "
                                     "channels [w, v, u] → [z, r, y], not a Plant")
            if (nmeas, ncon) != (P.ny, P.nu):
                raise DimensionError(f"nmeas, ncon = {nmeas}, {ncon} do not match the Plant's "
                                     f"{P.ny}, {P.nu}")
            self.block_plant, self.plant = None, P
        elif nbl:
            # the full feedback partition: controls [v; u], measurements [r; y]
            self.block_plant = Plant(P, nmeas + nbl, ncon + nbl)
            self.plant = self._closed_blocks_plant([b.initial for b in self.blocks])
        else:
            self.block_plant = None
            self.plant = Plant(P, nmeas, ncon)
        if isinstance(objective, Margins):
            raise GoalError("a Margins goal is a constraint (constraints=[...]), not an objective")
        if not isinstance(objective, Goal):
            raise GoalError(f"objective must be an H2 or Hinf goal; got {type(objective).__name__}")
        if isinstance(constraints, (Goal, Margins)):
            raise GoalError("constraints must be a sequence of goals; got one goal — "
                            "write constraints=[goal]")
        constraints = list(constraints)
        margins = [i for i, c in enumerate(constraints) if isinstance(c, Margins)]
        for i in margins:
            # a loop point: its channel is added to the plant, the goal is an Hinf on it
            if nbl:
                self.block_plant, constraints[i] = _with_loop_point(self.block_plant,
                                                                    constraints[i], nbl)
            else:
                self.plant, constraints[i] = _with_loop_point(self.plant, constraints[i], 0)
        if margins and nbl:        # the blocks closed once, on the plant with every loop point
            self.plant = self._closed_blocks_plant([b.initial for b in self.blocks])
        for i, c in enumerate(constraints):
            if not isinstance(c, Goal):
                # (numbered as everywhere else: goal i + 1, the objective being goal 0)
                raise GoalError(f"constraint {i + 1} (constraints[{i}]) must be an H2 or Hinf "
                                f"goal; got {type(c).__name__}")
            if c.bound is None:
                raise GoalError(f"constraint {i + 1} (constraints[{i}], {c.label()}) has no "
                                "bound; give bound=...")
        if poles is not None and not isinstance(poles, Poles):
            raise GoalError(f"poles must be an h2hinf.Poles region; got {type(poles).__name__}")
        if controller_poles is not None and not isinstance(controller_poles, Poles):
            raise GoalError(f"controller_poles must be an h2hinf.Poles region; got "
                            f"{type(controller_poles).__name__}")
        self.poles = poles
        self.controller_poles = controller_poles
        self.objective = objective
        self.constraints = constraints
        self.goals = [objective] + constraints
        self.channels = [g.resolve(self.plant) for g in self.goals]
        for j, (g, ch) in enumerate(zip(self.goals, self.channels)):
            iw, iz = ch[0], ch[1]
            if np.size(iw) == 0 or np.size(iz) == 0:
                which = "inputs" if np.size(iw) == 0 else "outputs"
                raise GoalError(
                    f"{'objective' if j == 0 else f'constraint {j}'} ({g.label()}) has no "
                    f"{which}: the plant has {self.plant.nw} exogenous inputs w and "
                    f"{self.plant.nz} performance outputs z, so its norm is 0 for every "
                    "controller; give the plant w and z channels (P: [w; u] -> [z; y]) and "
                    "name them in the goal")

    # -- tunable blocks ----------------------------------------------------------
    def block_matrix(self, values):
        """``Δ = diag(Δ_1, Δ_2, …)`` for block values (one array per block)."""
        if len(values) != len(self.blocks):
            raise DimensionError(f"block values: {len(values)} given, the problem has "
                                 f"{len(self.blocks)} blocks ({[b.name for b in self.blocks]})")
        values = [b._vec(v, "block value") for b, v in zip(self.blocks, values)]
        mats = [b.matrix(v) for b, v in zip(self.blocks, values)]
        n = sum(m.shape[0] for m in mats)
        out = np.zeros((n, n))
        i = 0
        for m in mats:
            out[i:i + m.shape[0], i:i + m.shape[0]] = m
            i += m.shape[0]
        return out

    def _closed_blocks_plant(self, values):
        """The plant ``[w, u] → [z, y]`` with every block closed at ``values``."""
        pb = self.block_plant
        nw, nb, nu = pb.nw, self.nblock, pb.nu - self.nblock
        nz, ny = pb.nz, pb.ny - self.nblock
        Delta = self.block_matrix(values)
        # the block loop v = Δ r as a lower LFT, (w, u) → (z, y) left open
        B, C, Dm = pb.B, pb.C, pb.D
        iv, ir = slice(nw, nw + nb), slice(nz, nz + nb)
        keep_in = np.r_[0:nw, nw + nb:nw + nb + nu]
        keep_out = np.r_[0:nz, nz + nb:nz + nb + ny]
        Drv = Dm[ir, iv]
        what = "v = Δ r (the block loop) at these block values"
        check_well_posed(Drv, Delta, what)
        (A2, B2, C2, D2), _ = static_lft(
            pb.A, B[:, keep_in], B[:, iv], C[keep_out], C[ir], Dm[np.ix_(keep_out, keep_in)],
            Dm[keep_out][:, iv], Dm[ir][:, keep_in], Drv, Delta, what=what, gain_first=True)
        P2 = Plant((A2, B2, C2, D2), ny, nu)
        P2.w_labels, P2.z_labels = pb.w_labels, pb.z_labels
        P2.u_labels, P2.y_labels = pb.u_labels[nb:], pb.y_labels[nb:]
        return P2

    def with_blocks(self, values):
        """A plain :class:`Problem` (no tunable blocks) with the blocks fixed at ``values``."""
        if not self.blocks:
            if values is not None and len(values):
                raise DimensionError(f"block values: {len(values)} given, the problem has no "
                                     "tunable blocks")
            return self
        pl = self._closed_blocks_plant(values)
        return Problem(pl, pl.ny, pl.nu, self.objective, self.constraints, poles=self.poles,
                       controller_poles=self.controller_poles)

    def goal_alone(self, j):
        """The problem with goal ``j`` as its only goal (objective, no constraints).

        Tunable blocks are fixed at their initial values; the channel is goal
        ``j``'s, weights included.
        """
        j = check_int(j, "goal index j", low=0, high=len(self.goals) - 1, exc=DimensionError)
        g = self.goals[j]
        solo_goal = type(g)(g.inputs, g.outputs, input_weight=g.input_weight,
                            output_weight=g.output_weight, name=g.name)
        pl = self.plant
        return Problem(pl, pl.ny, pl.nu, objective=solo_goal)

    @property
    def nmeas(self):
        return self.plant.ny

    @property
    def ncon(self):
        return self.plant.nu

    def check_assumptions(self):
        """Raise if (A, B2) is not stabilisable or (A, C2) not detectable."""
        self.plant.check_assumptions()

    @property
    def fixed_modes(self):
        """The closed-loop poles no controller and no block value moves (:func:`fixed_modes`
        of the plant with every tunable channel as an input/output), computed once.

        Pole constraints (``poles``, the tuner's ``min_decay``) apply to the other
        poles; a fixed mode must only be stable.
        """
        if getattr(self, "_fixed", None) is None:
            pl = self.block_plant if self.blocks else self.plant
            self._fixed = fixed_modes(pl.A, pl.B2, pl.C2)
        return self._fixed

    def goal_label(self, i):
        g = self.goals[i]
        role = "objective" if i == 0 else f"constraint {i}"
        return f"{role} {g.label()}"

    # -- closed loop -------------------------------------------------------------
    def _plant_at(self, block_values):
        if block_values is None or not self.blocks:
            return self.plant
        return self._closed_blocks_plant(block_values)

    def closed_loop(self, K, block_values=None):
        """The closed loop ``lft(P, K)`` (all of w → all of z), a ``control.StateSpace``.

        ``block_values`` (one array per tunable block) default to the blocks'
        initial values.
        """
        pl = self._plant_at(block_values)
        Acl, Bcl, Ccl, Dcl = lft_matrices(pl, *controller_matrices(K, self.ncon, self.nmeas))
        return ct.StateSpace(Acl, Bcl, Ccl, Dcl, remove_useless_states=False,
                             inputs=list(pl.w_labels), outputs=list(pl.z_labels))

    def channel_matrices(self, i, cl):
        """(A, B, C, D) of goal ``i``'s weighted channel from closed-loop matrices ``cl``."""
        return channel_matrices(cl, self.channels[i])

    def goal_channels(self, K, block_values=None):
        """Each goal's weighted closed-loop channel, as ``control.StateSpace``."""
        cl = lft_matrices(self._plant_at(block_values),
                          *controller_matrices(K, self.ncon, self.nmeas))
        return [ct.StateSpace(*self.channel_matrices(i, cl), remove_useless_states=False)
                for i in range(len(self.goals))]

    def goal_responses(self, K, omega, block_values=None):
        r"""Each goal's frequency response by the frequency-domain LFT.

        :math:`T(j\omega) = P_{11} + P_{12} K (I - P_{22} K)^{-1} P_{21}` with the
        plant's and the controller's responses evaluated separately: no
        closed-loop state-space matrix is formed, so cancellations between
        plant and controller states (observer-based, high-gain loops) do not
        enter.  This is the grid oracle for state-space norms of such loops.

        Returns a list (one per goal) of arrays of shape ``(len(omega), nz_j, nw_j)``.
        """
        from ._norms import as_frequencies, freqresp
        omega = as_frequencies(omega)
        pl = self._plant_at(block_values)
        Ak, Bk, Ck, Dk = controller_matrices(K, self.ncon, self.nmeas)
        Pj = freqresp((pl.A, pl.B, pl.C, pl.D), omega)
        Kj = freqresp((Ak, Bk, Ck, Dk), omega)
        nw, nz = pl.nw, pl.nz
        # every frequency at once (stacked products and solves)
        P11, P12 = Pj[:, :nz, :nw], Pj[:, :nz, nw:]
        P21, P22 = Pj[:, nz:, :nw], Pj[:, nz:, nw:]
        T = P11 + P12 @ Kj @ np.linalg.solve(np.eye(pl.ny) - P22 @ Kj, P21)
        return [wo[None, :, None] * T[:, iz][:, :, iw] * wi[None, None, :]
                for iw, iz, wi, wo in self.channels]

    def evaluate(self, K, tol=1e-10, block_values=None):
        """Closed-loop stability and every goal's value, with the library's norms.

        Returns
        -------
        dict
            ``stable`` (bool), ``values`` (list, goal order; ``inf`` when unstable),
            ``feasible`` (stable and every constraint within its bound),
            ``violations`` (list of goal indices over their bound),
            ``abscissa`` (the spectral abscissa max Re λ of the poles the tunable elements
            move, ``-inf`` without any), ``fixed_poles`` (the others, :attr:`fixed_modes`),
            ``poles_ok`` (every movable pole in ``poles``; True without a region; part of
            ``feasible``),
            ``controller_poles_ok`` (every pole of ``K`` in ``controller_poles``; likewise).
        """
        tol = check_float(tol, "tol", low=0.0, low_open=True, high=0.1)
        Ak, Bk, Ck, Dk = controller_matrices(K, self.ncon, self.nmeas)
        plant = self._plant_at(block_values)
        cl = lft_matrices(plant, Ak, Bk, Ck, Dk)
        stable = is_stable((cl[0], cl[1], cl[2], cl[3]))
        values = []
        for i, g in enumerate(self.goals):
            sysm = self.channel_matrices(i, cl)
            values.append(g.norm(sysm, tol=tol) if stable else np.inf)
        viol = [i for i, g in enumerate(self.goals) if i > 0 and not values[i] <= g.bound]
        Am = self.fixed_modes.movable(cl[0])
        lam = np.linalg.eigvals(Am) if Am.size else np.zeros(0, complex)
        abscissa = float(np.max(lam.real)) if lam.size else -np.inf
        poles_ok = self.poles is None or self.poles.contains(lam)
        k_ok = self.controller_poles is None or not Ak.size or \
            self.controller_poles.contains(np.linalg.eigvals(Ak))
        return {"stable": stable, "values": values,
                "feasible": stable and not viol and poles_ok and k_ok,
                "violations": viol, "abscissa": abscissa, "poles_ok": poles_ok,
                "fixed_poles": self.fixed_modes.poles,
                "controller_poles_ok": k_ok}

    def __repr__(self):
        cons = ", ".join(repr(c) for c in self.constraints)
        return f"Problem({self.plant!r}, objective={self.objective!r}, constraints=[{cons}])"
