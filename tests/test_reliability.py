"""Bad input gets a named library error; results carry the plant's signal names.

Each case here was a silent wrong answer or a raw traceback before (issue 15).
"""

import control as ct
import numpy as np
import pytest

import lmi
import nonsmooth
from h2hinf import (ArgumentError, BackendMissingError, GoalError, H2HinfError, Hinf, Problem,
                    TunableGain, UnsupportedSystemError, h2norm, hinfnorm)
from h2hinf.models import scherer_ex7


@pytest.fixture(scope="module")
def ex7():
    P, part = scherer_ex7()
    return Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))


@pytest.mark.parametrize("kw", [dict(margin=-1), dict(margin=float("nan")), dict(margin=(1e-6, -1)),
                                dict(obj_scale=-1), dict(obj_scale=0), dict(slack=-0.1),
                                dict(max_norm=-1), dict(regions=[1]), dict(solver_options=3),
                                dict(max_refine=1.5)])
def test_synthesize_rejects_bad_arguments(ex7, kw):
    with pytest.raises(ArgumentError):
        lmi.synthesize(ex7, **kw)


def test_synthesize_names_a_missing_solver(ex7):
    with pytest.raises(BackendMissingError, match="not an installed CVXPY solver"):
        lmi.synthesize(ex7, solver="NOPE")


def test_synthesize_on_a_static_plant_says_what_to_do():
    P = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(UnsupportedSystemError, match="order=0"):
        lmi.synthesize(Problem(P, 1, 1, objective=Hinf()))


@pytest.mark.parametrize("kw", [dict(maxiter=-5), dict(tol=float("nan")), dict(eps=-1),
                                dict(max_abscissa=1.0), dict(max_abscissa=0.0), dict(starts=-1),
                                dict(starts=1.5), dict(seed=-3), dict(n_jobs=0),
                                dict(structure={"Q": np.ones((1, 1))}), dict(structure=[1]),
                                dict(ftol=-1), dict(block_start=[[1.0]])])
def test_tune_rejects_bad_arguments(ex7, kw):
    with pytest.raises(H2HinfError):
        nonsmooth.tune(ex7, order=0, **kw)


def test_tune_rejects_a_fractional_order(ex7):
    with pytest.raises(H2HinfError, match="order must be an integer"):
        nonsmooth.tune(ex7, order=1.5)


def test_complex_data_is_refused_not_truncated():
    with pytest.raises(UnsupportedSystemError, match="complex"):
        hinfnorm((np.array([[-1.0]]), np.array([[1.0 + 1.0j]]), np.array([[1.0]]), np.zeros((1, 1))))
    with pytest.raises(UnsupportedSystemError, match="complex"):
        h2norm((np.array([[-1.0 + 0.5j]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))))
    with pytest.raises(ArgumentError):
        TunableGain("Ka", 1, 1.0 + 2.0j)


def test_complex_real_systems_still_work():
    assert h2norm(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])) == pytest.approx(np.sqrt(0.5))


@pytest.mark.parametrize("kw", [dict(copies=1.7), dict(lower=float("nan")), dict(size=0),
                                dict(initial=1000.0, upper=10.0), dict(name=""), dict(log="yes")])
def test_tunable_gain_validation(kw):
    args = dict(name="Ka", size=1, initial=1.0)
    args.update(kw)
    with pytest.raises(H2HinfError):
        TunableGain(**args)


def test_two_blocks_with_one_name_are_refused():
    P = ct.ss([[-1.0]], [[1.0, 1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 4)))
    a, b = TunableGain("Ka", 1, 1.0), TunableGain("Ka", 1, 2.0)
    with pytest.raises(GoalError, match="named 'Ka'"):
        Problem(P, 1, 1, objective=Hinf(), blocks=[a, b])


def test_constraints_given_as_one_goal():
    P, part = scherer_ex7()
    with pytest.raises(GoalError, match=r"constraints=\[goal\]"):
        Problem(P, 1, 1, objective=Hinf(), constraints=Hinf(bound=1.0))


def test_controllers_carry_the_plants_signal_names_and_reconnect_by_name():
    """r.K and s.K had python-control's default names: reconnecting by name gave the open loop."""
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
              inputs=["d", "force"], outputs=["z_x", "z_u", "sensor"])
    prob = Problem(P, 1, 1, objective=Hinf())
    r = lmi.synthesize(prob)
    s = nonsmooth.tune(prob, order=1, start=r, maxiter=20, seed=0)
    for K in (r.K, s.K):
        assert list(K.input_labels) == ["sensor"] and list(K.output_labels) == ["force"]
        cl = ct.ss(ct.interconnect([P, K], inplist=["d"], outlist=["z_x", "z_u"]))
        ours = prob.closed_loop(K)
        assert list(ours.input_labels) == ["d"] and list(ours.output_labels) == ["z_x", "z_u"]
        w = np.logspace(-2, 2, 7)
        assert np.allclose(cl.frequency_response(w).frdata, ours.frequency_response(w).frdata,
                           rtol=1e-9, atol=1e-12)
        assert hinfnorm(cl)[0] == pytest.approx(prob.evaluate(K)["values"][0], rel=1e-8)


@pytest.mark.parametrize("goal", [lambda: Hinf(inputs=0.0), lambda: Hinf(output_weight=ct.tf([1], [1, 1])),
                                  lambda: Hinf(input_weight="a"), lambda: Hinf(bound="x"),
                                  lambda: Hinf(input_weight=1j)])
def test_goal_arguments_get_named_errors(goal):
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(H2HinfError):
        Problem(P, 1, 1, objective=goal())


def test_singular_block_loop_and_wrong_block_values():
    A, B = np.array([[-1.0]]), np.array([[1.0, 1.0, 1.0]])
    C = np.array([[1.0], [0.0], [1.0]])
    D = np.array([[0.0, 0.0, 0.1], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])     # r = v: I - Δ singular at 1
    blk = TunableGain("Ka", 1, 1.0, log=False, lower=-10, upper=10)
    from h2hinf import DimensionError, IllPosedError
    with pytest.raises(IllPosedError, match="block loop"):
        Problem(ct.ss(A, B, C, D), 1, 1, objective=Hinf(), blocks=[blk])
    D[1, 1] = 0.5
    prob = Problem(ct.ss(A, B, C, D), 1, 1, objective=Hinf(), blocks=[blk])
    with pytest.raises(DimensionError):
        prob.evaluate(ct.ss([], [], [], [[-1.0]]), block_values=[[1.0, 2.0]])
    with pytest.raises(IllPosedError):
        prob.evaluate(ct.ss([], [], [], [[-1.0]]), block_values=[[2.0]])


def test_partition_by_names_reorders_a_plant_whose_controls_are_not_last():
    """Inputs [force, d] (the control first): by position the partition would take d as the
    control; by name it is right, and equals the hand-reordered plant."""
    A, B = [[-1.0]], [[1.0, 1.0]]
    C, D = [[1.0], [0.0], [1.0]], [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    P = ct.ss(A, B, C, D, inputs=["force", "d"], outputs=["z_x", "z_u", "sensor"])
    ref = ct.ss(A, [[1.0, 1.0]], C, [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
                inputs=["d", "force"], outputs=["z_x", "z_u", "sensor"])
    by_name = Problem(P, nmeas=["sensor"], ncon=["force"], objective=Hinf())
    by_hand = Problem(ref, 1, 1, objective=Hinf())
    K = ct.ss([], [], [], [[-2.0]])
    assert by_name.evaluate(K)["values"] == pytest.approx(by_hand.evaluate(K)["values"], rel=1e-12)
    assert by_name.plant.u_labels == ["force"] and by_name.plant.w_labels == ["d"]
    from h2hinf import DimensionError
    with pytest.raises(DimensionError, match="not among"):
        Problem(P, nmeas=["nope"], ncon=["force"], objective=Hinf())
