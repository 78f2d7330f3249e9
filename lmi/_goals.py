r"""What each goal type contributes to the SGC97 LMIs: the one place per goal type in ``lmi``.

A new goal type registers its implementation of each function here
(``@goal_lmi.register``); nothing else in the package looks at a goal's type.

In the variables :math:`v = (X, Y, \hat K, \hat L, \hat M, \hat N)` of Scherer, Gahinet &
Chilali (1997), goal *j* of channel :math:`w_j \to z_j` has (SGC97, eq. (29))

.. math::
    \mathbf{B}_j(v) = \begin{bmatrix} B_j + B_2 \hat N F_j \\ X B_j + \hat L F_j
    \end{bmatrix},\quad
    \mathbf{C}_j(v) = \begin{bmatrix} C_j Y + E_j \hat M & C_j + E_j \hat N C_2
    \end{bmatrix},\quad
    \mathbf{D}_j(v) = D_j + E_j \hat N F_j,

and its LMI is :math:`\begin{bmatrix} \mathbf{A}(v) + \mathbf{A}(v)^T & M_r \\ M_r^T &
M_{rr}\end{bmatrix} \prec 0` with a goal-specific border :math:`(M_r, M_{rr})`, plus, for
some goals, further constraints.
"""

from functools import singledispatch

import control as ct
import cvxpy as cp
import numpy as np

from h2hinf import H2, Goal, GoalError, Hinf


@singledispatch
def goal_lmi(goal, B1h, B2h, C1h, C2h, DD, XX, bound2, margin, j):
    r"""The border and the extra constraints of one goal's LMI.

    Parameters
    ----------
    goal : h2hinf.Goal
    B1h, B2h : cvxpy expressions
        The ξ1 (``Y``) and ξ2 (``X``) rows of :math:`\mathbf{B}_j(v)`.
    C1h, C2h : cvxpy expressions
        The ξ1 and ξ2 columns of :math:`\mathbf{C}_j(v)`.
    DD : cvxpy expression
        :math:`\mathbf{D}_j(v)`.
    XX : cvxpy expression
        :math:`\mathbf{X}(v) = [[Y, J], [J, X]]`.
    bound2 : cvxpy expression or float
        The squared normalised bound (the objective's variable ``t``, or 1).
    margin : float
        Strictness of the extra LMIs.
    j : int
        The goal's index (variable names).

    Returns
    -------
    (M1r, M2r, Mrr, extra)
        The border's ξ1 and ξ2 rows, its corner, and a list of further constraints.
    """
    raise GoalError(f"lmi.synthesize has no LMI for goal type {type(goal).__name__}; register "
                    "one with @lmi._goals.goal_lmi.register (and its lower bound, if any)")


@goal_lmi.register
def _(goal: Hinf, B1h, B2h, C1h, C2h, DD, XX, bound2, margin, j):
    # bounded real lemma: r = (w, z), [[-I, Dᵀ], [D, -γ² I]] (SGC97, eq. (30))
    nwj, nzj = B1h.shape[1], C1h.shape[0]
    M1r, M2r = cp.hstack([B1h, C1h.T]), cp.hstack([B2h, C2h.T])
    Mrr = cp.bmat([[-np.eye(nwj), DD.T], [DD, -bound2 * np.eye(nzj)]])
    return M1r, M2r, Mrr, []


@goal_lmi.register
def _(goal: H2, B1h, B2h, C1h, C2h, DD, XX, bound2, margin, j):
    # r = w, corner -I; [[X(v), C_j(v)ᵀ], [C_j(v), Q]] ≻ 0, tr Q < ν² (SGC97, eq. (31));
    # D_j(v) = 0 is imposed on N̂ (feedthrough subspace), not here
    nwj, nzj = B1h.shape[1], C1h.shape[0]
    n2 = XX.shape[0]
    Q = cp.Variable((nzj, nzj), symmetric=True, name=f"Q{j}")
    CC = cp.hstack([C1h, C2h])
    blk = cp.bmat([[XX, CC.T], [CC, Q]])
    extra = [(blk + blk.T) / 2 >> margin * np.eye(n2 + nzj), cp.trace(Q) <= bound2]
    return B1h, B2h, cp.Constant(-np.eye(nwj)), extra


@singledispatch
def goal_lower_bound(goal, solo):
    """A proven lower bound on the goal's norm for every controller, or ``None``.

    ``solo`` is the problem with this goal alone as its objective
    (:meth:`h2hinf.Problem.goal_alone`).  Returns ``None`` or the dict of
    :func:`lmi.hinf_lower_bound` (``bound``, ``reliable``).
    """
    if not isinstance(goal, Goal):
        raise GoalError(f"not a goal: {goal!r}")
    return None


@goal_lower_bound.register
def _(goal: Hinf, solo):
    # the goal's own weighted channel w_j -> z_j with every control and measurement, not
    # the whole plant's w -> z
    from ._bounds import hinf_lower_bound
    return hinf_lower_bound(_channel_plant(solo.plant, solo.channels[0]))


def _channel_plant(pl, channel):
    """The generalized plant of one goal's weighted channel: ``[w_j; u] -> [z_j; y]`` with the
    goal's input and output weights (an :class:`h2hinf.Plant`)."""
    from h2hinf import Plant
    iw, iz, wi, wo = channel
    B = np.hstack([pl.B1[:, iw] * wi[None, :], pl.B2])
    C = np.vstack([wo[:, None] * pl.C1[iz], pl.C2])
    D = np.block([[wo[:, None] * pl.D11[np.ix_(iz, iw)] * wi[None, :], wo[:, None] * pl.D12[iz]],
                  [pl.D21[:, iw] * wi[None, :], pl.D22]])
    return Plant(ct.ss(pl.A, B, C, D), pl.ny, pl.nu)
