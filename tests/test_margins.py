"""``h2hinf.Margins`` goals at loop points and the ``nonsmooth.PIDF`` block.

Oracles: SLICOT AB13DD of sensitivities built by python-control's ``feedback``,
python-control's ``disk_margins`` on a dense grid, the brute-force PIDF reference of
``examples/pid_tuning.py`` (grid + SLSQP, norms by the library but on python-control's
closed loop of each candidate), python-control's ``tf`` of the gains read back.
"""

import sys
from pathlib import Path

import control as ct
import numpy as np
import pytest

import lmi
import nonsmooth
from h2hinf import H2, GoalError, Hinf, Margins, Problem
from conftest import ab13dd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import pid_tuning  # noqa: E402


def siso_plant():
    """G = 1/(s+1)³ with an input load: inputs [d, u], outputs [y_p, 0.1 u, y]."""
    G = ct.ss(ct.tf(1, [1, 3, 3, 1]))
    A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
    P = ct.ss(A, np.hstack([B, B]), np.vstack([C, np.zeros((1, 3)), C]),
              [[0, 0], [0, 0.1], [0, 0]], inputs=["d", "u"], outputs=["yp", "zu", "y"])
    return P, G


K_PID = nonsmooth.PIDF(Kp=-1.0, Ki=-0.5, Kd=-0.8, Tf=0.1).ss()


def test_modulus_and_disk_margins_match_python_control():
    P, G = siso_plant()
    prob = Problem(P, nmeas=["y"], ncon=["u"], objective=H2("d", ["yp", "zu"]),
                   constraints=[Margins("u", modulus=0.5), Margins("y", disk=0.5),
                                Margins("y", modulus=0.5)])
    v = prob.evaluate(K_PID)["values"]
    # u = K y: L = -K G, S = 1/(1 - K G) at either point (SISO)
    S = ct.feedback(ct.ss([], [], [], 1.0), K_PID * G, sign=+1)
    assert v[1] == pytest.approx(ab13dd(S), rel=1e-6)
    assert v[3] == pytest.approx(ab13dd(S), rel=1e-6)
    w = np.logspace(-3, 3, 20000)
    dm = ct.disk_margins(-G * K_PID, w)[0]
    assert 2.0 / v[2] == pytest.approx(dm, rel=1e-4)
    assert prob.goals[1].bound == 2.0 and prob.goals[2].bound == 4.0


def test_a_named_loop_point_breaks_one_loop_of_a_mimo_plant():
    rng = np.random.default_rng(4)
    A = -np.diag([0.5, 1.0, 2.0, 4.0]) + 0.3 * np.triu(rng.standard_normal((4, 4)), 1)
    B, C = rng.standard_normal((4, 2)), rng.standard_normal((2, 4))
    G = ct.ss(A, B, C, 0)
    P = ct.ss(A, np.hstack([B, B]), np.vstack([C, C]), np.zeros((4, 4)),
              inputs=["w1", "w2", "u1", "u2"], outputs=["z1", "z2", "y1", "y2"])
    K = ct.ss([], [], [], 0.3 * np.eye(2) - 0.05 * rng.standard_normal((2, 2)))
    prob = Problem(P, nmeas=["y1", "y2"], ncon=["u1", "u2"], objective=Hinf(),
                   constraints=[Margins(["u1"], modulus=0.3), Margins("u", modulus=0.3),
                                Margins(["y2"], disk=0.3)])
    ev = prob.evaluate(K)
    assert ev["stable"] and np.all(ct.poles(ct.feedback(G, K, sign=+1)).real < 0)
    Su = ct.feedback(ct.ss([], [], [], np.eye(2)), K * G, sign=+1)     # (I - K G)^-1
    Sy = ct.feedback(ct.ss([], [], [], np.eye(2)), G * K, sign=+1)     # (I - G K)^-1
    assert ev["values"][1] == pytest.approx(ab13dd(Su[0, 0]), rel=1e-6)
    assert ev["values"][2] == pytest.approx(ab13dd(Su), rel=1e-6)
    assert ev["values"][3] == pytest.approx(ab13dd(2 * Sy[1, 1] - 1), rel=1e-6)


def test_pidf_with_variance_and_margins_matches_brute_force_and_keeps_its_structure():
    """The issue's PID: variance (H2) subject to a modulus margin of 1/1.5 at the output,
    as a Margins goal instead of a hand-built tap; the reference is the example's brute
    force on its hand-built ‖S‖∞ problem (the same constraint)."""
    P = pid_tuning.plant()[[0, 1, 3], [0, 2]]            # [d1, u] → [y_p, z_u, y], no d2 tap
    prob = Problem(P, nmeas=["y"], ncon=["u"], objective=H2(["d1"], ["yp", "zu"]),
                   constraints=[Margins("y", modulus=1 / pid_tuning.S_MAX)])
    pid = nonsmooth.PIDF(Kp=-0.5, Ki=-0.2, Kd=-0.5, Tf=pid_tuning.TF)
    r = nonsmooth.tune(prob, start=pid, starts=3, seed=1, maxiter=200, agree=None)  # every start
    assert r.success, r.message
    _, v_ref = pid_tuning.brute_force(pid_tuning.problem(), n=7)
    assert r.values[0] <= v_ref[0] * 1.005
    assert r.values[0] >= v_ref[0] * 0.995
    # the margin by python-control's loop, the gains read back as the controller itself
    g = r.gains
    C = ct.tf([g["Kd"] + g["Kp"] * g["Tf"], g["Kp"] + g["Ki"] * g["Tf"], g["Ki"]],
              [g["Tf"], 1, 0])
    w = np.logspace(-3, 3, 400)
    np.testing.assert_allclose(C(1j * w), np.squeeze(r.K(1j * w)), rtol=1e-9)
    Gp = pid_tuning.plant()[3, 2]
    S = ct.feedback(ct.ss([], [], [], 1.0), Gp * r.K, sign=+1)
    assert ab13dd(S) <= pid_tuning.S_MAX * (1 + 1e-6)
    # every start (the warm one and three random ones) kept A_K and B_K: the winner too
    ref = pid.ss()
    assert np.array_equal(r.K.A, ref.A) and np.array_equal(r.K.B, ref.B)
    assert all(s["status"] for s in r.starts) and len(r.starts) == 4


def test_random_starts_keep_a_structure_fixed_entries():
    """Each start's fixed entries are the warm start's: tuned from random starts only,
    a PIDF stays a PIDF (A_K, B_K bit-identical) whichever start wins."""
    P, _ = siso_plant()
    prob = Problem(P, nmeas=["y"], ncon=["u"], objective=H2("d", ["yp", "zu"]),
                   constraints=[Margins("y", modulus=0.6)])
    pid = nonsmooth.PIDF(Kp=-0.3, Ki=-0.1, Kd=-0.2, Tf=0.2, tune_Tf=True)
    for seed in (0, 1, 2):
        r = nonsmooth.tune(prob, start=pid, starts=2, seed=seed, maxiter=60)
        A, B = np.asarray(r.K.A), np.asarray(r.K.B)
        assert A[0, 0] == 0.0 and A[0, 1] == 0.0 and A[1, 0] == 0.0
        assert np.array_equal(B, np.ones((2, 1)))
        assert r.gains["Tf"] == pytest.approx(-1.0 / A[1, 1], rel=1e-12) and r.gains["Tf"] > 0


def test_lmi_reads_margins_goals():
    P, G = siso_plant()
    prob = Problem(P, nmeas=["y"], ncon=["u"], objective=H2("d", ["yp", "zu"]),
                   constraints=[Margins("u", modulus=0.6)])
    r = lmi.synthesize(prob)
    assert r.success, r.message
    S = ct.feedback(ct.ss([], [], [], 1.0), r.K * G, sign=+1)
    assert ab13dd(S) <= 1 / 0.6 * (1 + 1e-6)
    assert r.bounds[1] == pytest.approx(1 / 0.6)


def test_margins_errors():
    P, _ = siso_plant()
    with pytest.raises(GoalError, match="one of"):
        Margins("u", modulus=0.5, disk=0.5)
    with pytest.raises(GoalError, match="one of"):
        Margins("u")
    with pytest.raises(GoalError, match="constraint"):
        Problem(P, nmeas=["y"], ncon=["u"], objective=Margins("u", modulus=0.5))
    with pytest.raises(GoalError, match="loop point"):
        Problem(P, nmeas=["y"], ncon=["u"], objective=H2("d", "yp"),
                constraints=[Margins(["u", "y"], modulus=0.5)])
    with pytest.raises(Exception, match="disk"):
        Margins("y", disk=2.5)
