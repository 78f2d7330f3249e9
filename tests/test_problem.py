"""Plant partition, goals, LFT closed loop and front-door validation."""

import control as ct
import numpy as np
import pytest

from h2hinf import (H2, AssumptionError, DimensionError, GoalError, H2HinfError, Hinf,
                    IllPosedError, NotDetectableError, NotStabilizableError, Plant, Problem,
                    hinfnorm, h2norm)

from h2hinf.models import random_stable


def random_plant(seed, n=5, nw=2, nu=2, nz=3, ny=2, d22=True):
    rng = np.random.default_rng(seed)
    A, B, C, D = random_stable(rng, n, nw + nu, nz + ny, 0.05, 1.0, True)
    if not d22:
        D[nz:, nw:] = 0
    return ct.ss(A, B, C, D)


def freq_lft(P, K, w, nw, nz):
    """P11 + P12 K (I - P22 K)^{-1} P21 at s = jω, from frequency responses only."""
    Pj = ct.evalfr(P, 1j * w)
    Kj = np.atleast_2d(ct.evalfr(K, 1j * w))
    P11, P12, P21, P22 = Pj[:nz, :nw], Pj[:nz, nw:], Pj[nz:, :nw], Pj[nz:, nw:]
    return P11 + P12 @ Kj @ np.linalg.solve(np.eye(P22.shape[0]) - P22 @ Kj, P21)


@pytest.mark.parametrize("d22", [False, True])
@pytest.mark.parametrize("korder", [0, 3])
def test_closed_loop_matches_frequency_domain_lft(d22, korder):
    P = random_plant(1, d22=d22)
    rng = np.random.default_rng(2)
    K = ct.ss(*random_stable(rng, korder, 2, 2, 0.3, 0.1, True)) if korder else \
        ct.ss([], [], [], 0.1 * rng.standard_normal((2, 2)))
    prob = Problem(P, nmeas=2, ncon=2, objective=H2(None, None))
    cl = prob.closed_loop(K)
    assert cl.nstates == 5 + korder
    for w in (0.0, 0.3, 2.0, 50.0):
        assert np.allclose(ct.evalfr(cl, 1j * w), freq_lft(P, K, w, 2, 3), rtol=1e-10, atol=1e-12)


def test_goal_channels_select_and_weight_by_name():
    P = random_plant(3, d22=False)
    P = ct.ss(P.A, P.B, P.C, P.D, inputs=["d", "n", "u1", "u2"], outputs=["e", "v", "q", "y1", "y2"])
    K = ct.ss([], [], [], 0.01 * np.eye(2))
    g = Hinf(inputs=["n"], outputs=["e", "q"], output_weight=[2.0, 3.0], input_weight=0.5)
    prob = Problem(P, 2, 2, objective=g)
    ch = prob.goal_channels(K)[0]
    full = prob.closed_loop(K)
    for w in (0.1, 1.0):
        ref = np.diag([2.0, 3.0]) @ ct.evalfr(full, 1j * w)[np.ix_([0, 2], [1])] * 0.5
        assert np.allclose(ct.evalfr(ch, 1j * w), ref)
    # evaluate() uses our norms on that channel
    assert prob.evaluate(K)["values"][0] == pytest.approx(hinfnorm(ch)[0])


def test_evaluate_flags_violations_and_instability():
    P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])  # unstable open loop
    prob = Problem(P, 1, 1, objective=H2(0, 0), constraints=[Hinf(0, 0, bound=0.4)])
    ev = prob.evaluate(ct.ss([], [], [], [[-3.0]]))     # closed loop pole at -2: T = 1/(s+2)
    assert ev["stable"]
    assert ev["values"][0] == pytest.approx(h2norm(ct.tf([1], [1, 2])))
    assert ev["values"][1] == pytest.approx(0.5)
    assert ev["violations"] == [1] and not ev["feasible"]
    ev = prob.evaluate(ct.ss([], [], [], [[-0.5]]))     # pole at +0.5
    assert not ev["stable"] and ev["values"] == [np.inf, np.inf]


def test_assumption_checks_name_the_mode():
    # mode at +2 not reachable from u, mode at +3 not visible in y
    A = np.diag([2.0, -1.0])
    B = np.array([[1.0, 0.0], [0.0, 1.0]])   # columns: w, u
    C = np.array([[1.0, 1.0], [1.0, 1.0]])    # rows: z, y
    prob = Problem(ct.ss(A, B, C, np.zeros((2, 2))), 1, 1, objective=H2(0, 0))
    with pytest.raises(NotStabilizableError, match=r"\(A, B2\) is not stabilisable.*2"):
        prob.check_assumptions()
    B2 = np.array([[1.0, 1.0], [0.0, 1.0]])
    C2 = np.array([[1.0, 1.0], [0.0, 1.0]])
    prob = Problem(ct.ss(A, B2, C2, np.zeros((2, 2))), 1, 1, objective=H2(0, 0))
    with pytest.raises(NotDetectableError, match=r"\(A, C2\) is not detectable"):
        prob.check_assumptions()
    assert issubclass(NotStabilizableError, AssumptionError)
    assert issubclass(NotStabilizableError, ValueError) and issubclass(NotStabilizableError, H2HinfError)


def test_front_door_errors():
    P = random_plant(4)
    with pytest.raises(DimensionError, match="ncon = 5"):
        Plant(P, nmeas=1, ncon=5)
    with pytest.raises(DimensionError, match="nmeas must be an integer"):
        Plant(P, nmeas=1.5, ncon=1)
    with pytest.raises(DimensionError, match="out of range"):
        Problem(P, 2, 2, objective=H2(inputs=[2], outputs=[0]))
    with pytest.raises(DimensionError, match="no w signal named 'x'"):
        Problem(P, 2, 2, objective=H2(inputs=["x"], outputs=[0]))
    with pytest.raises(GoalError, match="has no bound"):
        Problem(P, 2, 2, objective=H2(0, 0), constraints=[Hinf(0, 0)])
    with pytest.raises(GoalError, match="bound must be finite"):
        Hinf(0, 0, bound=-1)
    with pytest.raises(GoalError, match="objective must be"):
        Problem(P, 2, 2, objective="H2")
    with pytest.raises(DimensionError, match="weight has 2 entries"):
        Problem(P, 2, 2, objective=H2(0, [0], output_weight=[1, 2]))
    prob = Problem(P, 2, 2, objective=H2(0, 0))
    with pytest.raises(DimensionError, match="K has 1 inputs and 1 outputs"):
        prob.closed_loop(ct.ss([], [], [], [[1.0]]))
    # I - D22 Dk singular
    Pd = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(IllPosedError, match="not well posed"):
        Problem(Pd, 1, 1, objective=H2(0, 0)).closed_loop(ct.ss([], [], [], [[1.0]]))


def test_regularity_flags():
    P = random_plant(5)
    r = Plant(P, 2, 2).regularity()
    assert r["D12_full_column_rank"] and r["D21_full_row_rank"] and not r["D11_zero"]


def test_constraints_are_numbered_alike_in_errors_and_results():
    # issue 35: GoalError said "constraint 0" where results and messages say "constraint 1"
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(GoalError, match=r"constraint 1 \(constraints\[0\]"):
        Problem(P, 1, 1, objective=H2(0, 0), constraints=[Hinf(0, 0)])
    p = Problem(P, 1, 1, objective=H2(0, 0), constraints=[Hinf(0, 0, bound=1.0)])
    assert p.goal_label(1).startswith("constraint 1 ")
