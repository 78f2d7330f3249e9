"""Goals as types: a new goal type is its class and one registration per method.

The toy type ``TwicePeak`` (the value 2·‖T‖∞) touches exactly these places:

* ``h2hinf`` — the class itself: :meth:`Goal.norm` and :meth:`Goal.grid_curve`;
* ``nonsmooth._goals`` — ``goal_value``, ``goal_pieces``, ``level_decision``, ``proved_above``;
* ``lmi._goals`` — ``goal_lmi``.

Oracles: SLICOT AB13DD (slycot) on python-control's closed loop, and the same design with
the library's own ``Hinf`` goal.
"""

import control as ct
import numpy as np
import pytest
import slycot

import lmi
import lmi._goals as lmi_goals
import nonsmooth
import nonsmooth._goals as ns_goals
from h2hinf import Goal, GoalError, Hinf, Problem, hinfnorm
from nonsmooth._pieces import Piece


class TwicePeak(Goal):
    """Toy goal: twice the peak gain, ``2‖W_o T W_i‖∞ ≤ bound``."""

    kind = "TwicePeak"

    def norm(self, sys, tol=1e-10):
        return 2.0 * hinfnorm(sys, tol=tol)[0]

    def grid_curve(self, T):
        return 2.0 * np.linalg.svd(T, compute_uv=False)[:, 0], "2σ̄"


_HINF = Hinf()


@ns_goals.goal_value.register
def _(goal: TwicePeak, m, j, cl, tol=1e-8, level=None):
    return 2.0 * ns_goals.goal_value.dispatch(Hinf)(goal, m, j, cl, tol, level)


@ns_goals.goal_pieces.register
def _(goal: TwicePeak, m, j, cl, aux, active_rtol=1e-3, tol=1e-8, known=None):
    v, pcs = ns_goals.goal_pieces.dispatch(Hinf)(goal, m, j, cl, aux, active_rtol, tol, known)
    return 2.0 * v, [Piece(2.0 * p.value, 2.0 * p.grad, p.goal, p.omega) for p in pcs]


@ns_goals.level_decision.register
def _(goal: TwicePeak, m, j, cl, limit):
    return ns_goals.level_decision.dispatch(Hinf)(goal, m, j, cl, limit / 2.0)


@ns_goals.proved_above.register
def _(goal: TwicePeak, m, j, cl, omegas, limit):
    return ns_goals.proved_above.dispatch(Hinf)(goal, m, j, cl, omegas, limit / 2.0)


@lmi_goals.goal_lmi.register
def _(goal: TwicePeak, B1h, B2h, C1h, C2h, DD, XX, bound2, margin, j):
    # (2‖T‖)² ≤ b² ⇔ ‖T‖² ≤ b²/4: the bounded real lemma at a quarter of the squared bound
    return lmi_goals.goal_lmi.dispatch(Hinf)(goal, B1h, B2h, C1h, C2h, DD, XX, bound2 / 4.0,
                                            margin, j)


def _plant():
    G = ct.tf(1, [1, 0.4, 1])
    return ct.ss(ct.augw(G, ct.tf([0.5, 1], [1, 0.05]), ct.tf(0.2, 1)))


def _ab13dd(sys):
    A, B, C, D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return slycot.ab13dd("C", "I", "S", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B, C, D,
                         1e-10)[0]


def test_a_toy_goal_type_runs_through_evaluate_lmi_and_tune():
    P = _plant()
    toy, ref = Problem(P, 1, 1, objective=TwicePeak()), Problem(P, 1, 1, objective=Hinf())
    r, r0 = lmi.synthesize(toy), lmi.synthesize(ref)
    assert r.success and r0.success, (r.message, r0.message)
    # its value is twice AB13DD's H∞ norm of its own loop, and the LMI's optimum twice Hinf's
    assert r.values[0] == pytest.approx(2 * _ab13dd(toy.goal_channels(r.K)[0]), rel=1e-7)
    assert r.bounds[0] == pytest.approx(2 * r0.bounds[0], rel=1e-4)
    assert r.values[0] <= r.bounds[0]
    # the tuner: a constraint of the toy type is met, and the objective is Hinf's tune
    cons = Problem(P, 1, 1, objective=Hinf(0, 0),
                   constraints=[TwicePeak(0, 1, bound=2 * 1.2 * r0.values[0])])
    t = nonsmooth.tune(cons, order=2, starts=2, seed=0, start=None)
    assert t.success, t.message
    assert t.values[1] <= cons.goals[1].bound
    assert t.values[1] == pytest.approx(2 * _ab13dd(cons.goal_channels(t.K)[1]), rel=1e-6)


def test_a_goal_type_without_its_methods_is_a_clear_error():
    class Unregistered(Goal):
        kind = "Unregistered"

        def norm(self, sys, tol=1e-10):
            return hinfnorm(sys, tol=tol)[0]
    prob = Problem(_plant(), 1, 1, objective=Unregistered())
    with pytest.raises(GoalError, match="goal_lmi.register"):
        lmi.synthesize(prob)
    with pytest.raises(GoalError, match="goal_value.register"):
        nonsmooth.tune(prob, order=1, starts=1, seed=0)


def test_no_goal_kind_is_compared_as_a_string():
    """The goal types' behaviour lives in their methods and dispatch tables: no library module
    compares a goal's ``kind`` (an AST scan for ``.kind ==``/``!=``/``in`` on goals)."""
    import ast
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    hits = []
    for pkg in ("h2hinf", "lmi", "nonsmooth", "compare", "paper_figures"):
        for f in (root / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Compare):
                    parts = [node.left, *node.comparators]
                    strings = [p for p in parts if isinstance(p, ast.Constant)
                               and p.value in ("H2", "Hinf")]
                    if strings:
                        hits.append(f"{f.relative_to(root)}:{node.lineno}")
    assert hits == []
