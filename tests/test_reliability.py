"""Bad input gets a named library error; results carry the plant's signal names.

Each case here was a silent wrong answer or a raw traceback before (issue 15).
"""

import control as ct
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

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
                                dict(min_decay=-1.0), dict(min_decay=0.0), dict(starts=-1),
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
                                  lambda: Hinf(input_weight=1j), lambda: Hinf(outputs=[0.0]),
                                  lambda: Hinf(inputs=True), lambda: Hinf(name=3)])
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


# -- marginal poles and H2 feedthroughs in the tuner ------------------------------------------

def _pi_problem():
    """1/(s+1) with a disturbance at its input; z = [y, 0.1 u], y measured with noise.

    An integrator does not help this H2 objective: its infimum, 1/√2 = ‖1/(s+1)‖₂, is
    approached as the integral gain goes to zero, which pushes a closed-loop pole to s = 0.
    """
    P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
              [[0, 0, 0], [0, 0, 0.1], [0, 0.1, 0]])
    from h2hinf import H2
    return P, Problem(P, 1, 1, H2())


def _poles_by_python_control(P, K):
    """Closed-loop poles of u = K y from python-control's own LFT (StateSpace.lft, u = K y)."""
    return ct.poles(P.lft(K, nu=1, ny=1))


def test_tune_keeps_closed_loop_poles_off_the_axis_by_default():
    # an I controller K = ki/s (A fixed at 0): the integral gain went to ~1e-9 and a
    # closed-loop pole to -1.3e-9, reported success=True; now systune's default minimum
    # decay 1e-7 rad/s holds, and min_decay=None reproduces the marginal loop
    P, prob = _pi_problem()
    K0 = ct.ss([[0.0]], [[1.0]], [[-1.0]], [[0.0]])
    mask = {"A": np.array([[False]]), "D": np.array([[False]])}
    r = nonsmooth.tune(prob, start=K0, structure=mask, seed=0)
    poles = _poles_by_python_control(P, r.K)
    assert r.success and poles.real.max() <= -nonsmooth.DEFAULT_MIN_DECAY * (1 - 1e-6)
    assert r.abscissa == pytest.approx(poles.real.max(), rel=1e-6)
    assert r.values[0] == pytest.approx(2 ** -0.5, rel=1e-6)          # the infimum, 1/√2
    loose = nonsmooth.tune(prob, start=K0, structure=mask, seed=0, min_decay=None)
    assert _poles_by_python_control(P, loose.K).real.max() > -nonsmooth.DEFAULT_MIN_DECAY


def test_tune_holds_h2_feedthrough_entries_of_dk_at_zero_whatever_the_structure_and_start():
    # a structure freeing D (and a start with D = -1) on an H2 channel with D12 D_K D21 ≠ 0:
    # every step in D made the H2 norm infinite, the line search stalled at the start (0.714),
    # and the D = -1 start "succeeded" with an infinite objective
    P, prob = _pi_problem()
    for D0 in (0.0, -1.0):
        K0 = ct.ss([[0.0]], [[1.0]], [[-1.0]], [[D0]])
        r = nonsmooth.tune(prob, start=K0, structure={"A": np.array([[False]])}, seed=0)
        assert r.success and np.all(r.K.D == 0)
        cl = P.lft(r.K, nu=1, ny=1)                             # python-control's LFT
        Q = solve_continuous_lyapunov(cl.A.T, -cl.C.T @ cl.C)
        assert r.values[0] == pytest.approx(np.sqrt(np.trace(cl.B.T @ Q @ cl.B)), rel=1e-6)
        assert r.values[0] == pytest.approx(2 ** -0.5, rel=1e-5)


def test_tune_refuses_an_h2_goal_with_a_direct_term():
    P, _ = _pi_problem()
    from h2hinf import H2
    P2 = ct.ss(P.A, P.B, P.C, P.D + np.array([[0.1, 0, 0], [0, 0, 0], [0, 0, 0]]))
    with pytest.raises(GoalError, match="direct term D11"):
        nonsmooth.tune(Problem(P2, 1, 1, H2()), order=1, seed=0)


def test_evaluate_reports_the_spectral_abscissa():
    P, prob = _pi_problem()
    K = ct.ss([[0.0]], [[1.0]], [[-0.5]], [[0.0]])
    assert prob.evaluate(K)["abscissa"] == pytest.approx(
        _poles_by_python_control(P, K).real.max(), rel=1e-9)


# -- every public argument: a named library error -------------------------------------------

def _bad_calls():
    import h2hinf
    from h2hinf import models
    P, p1 = _pi_problem()
    K1 = ct.ss([[-2.0]], [[1.0]], [[-1.0]], [[0.0]])
    G = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    return {
        "hinfnorm tol str": lambda: hinfnorm(G, tol="a"),
        "hinfnorm tol -1": lambda: hinfnorm(G, tol=-1),
        "hinfnorm tol nan": lambda: hinfnorm(G, tol=np.nan),
        "hinf_peaks tol str": lambda: h2hinf.hinf_peaks(G, tol="x"),
        "hinf_peaks active_rtol -1": lambda: h2hinf.hinf_peaks(G, active_rtol=-1),
        "h2_gramians gramians Z": lambda: h2hinf.kernels.h2_gramians(G, gramians="Z"),
        "freqresp omega str": lambda: h2hinf.freqresp(G, "abc"),
        "freqresp omega 2-D": lambda: h2hinf.freqresp(G, np.ones((2, 2))),
        "freqresp omega nan": lambda: h2hinf.freqresp(G, [np.nan]),
        "is_hurwitz non-square": lambda: h2hinf.kernels.is_hurwitz(np.ones((2, 3))),
        "is_hurwitz nan": lambda: h2hinf.kernels.is_hurwitz(np.array([[np.nan]])),
        "balred method": lambda: h2hinf.balred(ct.rss(4, 1, 1), 2, method="foo"),
        "balance_states str": lambda: h2hinf.balance_states("x", None, None),
        "stable_unstable_split non-square": lambda: h2hinf.stable_unstable_split(
            np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2))),
        "goal_responses omega str": lambda: p1.goal_responses(K1, "x"),
        "goal_alone 5": lambda: p1.goal_alone(5),
        "goal_alone str": lambda: p1.goal_alone("a"),
        "evaluate tol -1": lambda: p1.evaluate(K1, tol=-1),
        "with_blocks without blocks": lambda: p1.with_blocks([1.0]),
        "check_assumptions tol str": lambda: p1.plant.check_assumptions(tol="x"),
        "Plant.controller shapes": lambda: p1.plant.controller(np.eye(2), np.ones((1, 1)),
                                                               np.ones((1, 1)), np.ones((1, 1))),
        "lft_matrices shapes": lambda: h2hinf.lft_matrices(p1.plant, np.eye(2), np.ones((1, 1)),
                                                           np.ones((1, 1)), np.ones((1, 1))),
        "synthesize a str": lambda: lmi.synthesize("x"),
        "synthesize solver_options key": lambda: lmi.synthesize(p1, solver_options={"nope": 1}),
        "DecayRate -1": lambda: lmi.DecayRate(-1),
        "DecayRate str": lambda: lmi.DecayRate("a"),
        "Disk radius -1": lambda: lmi.Disk(1, -1),
        "Disk nan": lambda: lmi.Disk(np.nan, 1),
        "Sector str": lambda: lmi.Sector("a"),
        "hinf_lower_bound str": lambda: lmi.hinf_lower_bound("x"),
        "riccati_state_scaling str": lambda: lmi.riccati_state_scaling("x", 0, 0),
        "tune a str": lambda: nonsmooth.tune("x", order=1),
        "tune order given a StateSpace": lambda: nonsmooth.tune(p1, K1),
        "tune structure mask 0.5": lambda: nonsmooth.tune(p1, order=1,
                                                          structure={"A": np.array([[0.5]])}),
        "Structure unknown key": lambda: nonsmooth.Structure(1, 1, 1, free={"Q": 1}),
        "load_compleib int": lambda: models.load_compleib(3),
        "ETLFParams suspension": lambda: models.ETLFParams(suspension="Z"),
        "ETLFParams eps -1": lambda: models.ETLFParams(eps=-1),
        "ETLFParams band": lambda: models.ETLFParams(band=(10.0, 1.0)),
        "ETLFParams Ka_start": lambda: models.ETLFParams(Ka_start=(1.0, -1.0, 1.0)),
        "etlf_problem str": lambda: models.etlf_problem("x"),
        "pendulum int": lambda: models.pendulum(-1),
        "wdac str": lambda: models.wdac("x"),
        "platform_asd f str": lambda: models.platform_asd("x"),
        "dac_limited_gains str": lambda: models.dac_limited_gains("x"),
        "modes_hz str": lambda: models.modes_hz("x"),
        "fit_wdac str": lambda: models.fit_wdac("x"),
        "fit_platform_filter str": lambda: models.fit_platform_filter("x"),
    }


@pytest.mark.parametrize("case", sorted(_bad_calls()))
def test_bad_arguments_get_named_library_errors(case):
    # each was a raw TypeError/ValueError/AttributeError/LinAlgError from deep inside, or
    # was accepted (issue 15's hostile pass, re-run): now a library error that says what is wrong
    from h2hinf import DataMissingError
    with pytest.raises(H2HinfError) as exc:
        _bad_calls()[case]()
    assert len(str(exc.value)) > 15
    assert not isinstance(exc.value, DataMissingError)     # the argument, not missing data


@pytest.mark.parametrize("argv", [["--safety", "-1"], ["--modulus-margin", "2"],
                                  ["--dac-noise", "-1e-8"], ["--seed", "-1"]])
def test_paper_figures_cli_says_what_is_wrong_as_argparse_does(argv, tmp_path, capsys):
    from paper_figures.__main__ import main
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path)] + argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "python -m paper_figures: error:" in err and "Traceback" not in err


def test_compare_cli_says_what_is_wrong_as_argparse_does(tmp_path, capsys):
    from compare.__main__ import main
    with pytest.raises(SystemExit) as exc:
        main(["compleib", "--plants", "NOPE", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "python -m compare: error: no COMPleib plant 'NOPE'" in capsys.readouterr().err


# -- pole regions as goals of the Problem, read by both methods (issues 16 and 18) -----------

@pytest.mark.parametrize("spec", [dict(min_decay=1.0), dict(min_damping=0.8),
                                  dict(max_frequency=20.0),
                                  dict(min_decay=0.5, min_damping=0.7, max_frequency=30.0)])
def test_a_problem_pole_region_holds_for_the_lmi_and_the_tuner(ex7, spec):
    from h2hinf import Poles
    P, part = scherer_ex7()
    region = Poles(**spec)
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]), poles=region)
    for r in (lmi.synthesize(prob), nonsmooth.tune(prob, order=2, seed=0, starts=3, maxiter=200)):
        assert r.success
        # independent: the poles of python-control's own LFT of the plant and the controller
        lam = ct.poles(P.lft(r.K, nu=1, ny=1))
        zeta, mag = -lam.real / np.abs(lam), np.abs(lam)
        assert np.all(lam.real <= -region.min_decay)
        assert np.all(zeta >= region.min_damping - 1e-9)
        assert np.all(mag <= region.max_frequency * (1 + 1e-9))
        assert prob.evaluate(r.K)["poles_ok"]


def test_a_pole_region_that_is_violated_is_not_success(ex7):
    from h2hinf import Poles
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]), poles=Poles(min_damping=0.99))
    K = nonsmooth.tune(Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"])), order=1,
                       seed=0, starts=2, maxiter=100).K
    ev = prob.evaluate(K)
    lam = ct.poles(P.lft(K, nu=1, ny=1))
    assert not np.all(-lam.real / np.abs(lam) >= 0.99)          # a pair at ζ ≈ 0.41
    assert ev["stable"] and not ev["poles_ok"] and not ev["feasible"]
    r = nonsmooth.tune(prob, order=1, start=K, maxiter=0)
    assert not r.success and "pole constraint" in r.message


@pytest.mark.parametrize("kw", [dict(min_damping=1.0), dict(min_decay=-1), dict(max_frequency=0),
                                dict(min_damping="a")])
def test_poles_arguments_are_checked(kw):
    from h2hinf import Poles
    with pytest.raises(H2HinfError):
        Poles(**kw)


def test_problem_poles_must_be_a_region(ex7):
    P, part = scherer_ex7()
    with pytest.raises(GoalError, match="Poles"):
        Problem(P, 1, 1, objective=Hinf(), poles=lmi.DecayRate(1.0))
