"""nonsmooth.tune: published static-output-feedback values, mixed H2/H∞, bad input."""

import control as ct
import numpy as np
import pytest

import lmi
import nonsmooth
from h2hinf import (H2, UNSTABLE, DimensionError, Hinf, Problem, TunableGain)
from h2hinf.models import load_compleib, scherer_ex7

from conftest import data_file

slycot = pytest.importorskip("slycot")

# COMPleib static output feedback, min ||T_wz||∞ (HIFOO / hinfstruct published values)
PUBLISHED = {"AC15": 15.2919, "DLR2": 4006.6, "HF2D11": 77237, "HE4": 22.8382}
# per-plant tune options (default: 5 starts, seed 0).  HE4 needed 10 starts once; 5 now end at
# 22.83821 from start random4, as 10 do.  DLR2 and AC15 end at the same value from 2 starts as
# from 5 (4006.5606 from random0, 15.168709 from random1); HF2D11 needs random3.
SETTINGS = {"DLR2": dict(starts=2, seed=0), "AC15": dict(starts=2, seed=0)}


def ab13dd_value(sys):
    A, B, C, D = (np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return slycot.ab13dd("C", "I", "S", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B, C, D,
                         1e-10)[0]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PUBLISHED))
def test_compleib_static_output_feedback(name):
    P, info = load_compleib(name, path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    r = nonsmooth.tune(prob, order=0, **SETTINGS.get(name, dict(starts=5, seed=0)))
    assert r.success, r.message
    assert r.K.nstates == 0
    value = ab13dd_value(prob.goal_channels(r.K)[0])    # independent of our norm
    assert r.values[0] == pytest.approx(value, rel=1e-7)
    assert value <= PUBLISHED[name] * 1.005
    if info["nx"] <= 20:                                  # (the LMI at nx = 40 takes minutes)
        full = lmi.synthesize(prob)                      # full order can only do better …
        if full.status == "optimal":                     # … when the LMI solved accurately
            assert value >= full.values[0] * (1 - 1e-4)
        else:   # HF2D11 (badly scaled): 'optimal_inaccurate', 78463 > the SOF value 77247
            assert full.values[0] >= value * (1 - 0.05)


@pytest.mark.slow
@pytest.mark.parametrize("gamma0", [10, 15, 20])
@pytest.mark.parametrize("order", [3, 1])
def test_scherer_ex7_fixed_order_mixed(gamma0, order):
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=gamma0)])
    r0 = lmi.synthesize(prob)
    assert r0.success
    # H2 needs a strictly proper loop here (D12 Dk D21 ≠ 0 otherwise): keep Dk = 0
    r = nonsmooth.tune(prob, order=order, start=r0, seed=0, starts=2,
                       structure={"D": np.zeros((1, 1), bool)})
    assert r.success, r.message
    assert r.values[1] <= gamma0
    assert ab13dd_value(prob.goal_channels(r.K)[1]) <= gamma0 * (1 + 1e-8)
    if order == 3:                       # full order: the relaxation's conservatism removed
        assert r.values[0] <= r0.values[0] * (1 + 1e-6)
    assert r.values[0] >= 7.748350599 * (1 - 1e-6)      # never below the H2 optimum


def test_no_stabilising_static_gain_is_reported():
    # double integrator with position measurement: u = k y never stabilises it
    P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
              [[1.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]])
    prob = Problem(P, 1, 1, objective=Hinf())
    r = nonsmooth.tune(prob, order=0, starts=2, seed=0, maxiter=50)
    assert not r.success
    assert r.status == UNSTABLE
    assert "stabilis" in r.message


def test_warm_start_at_a_defective_eigenvalue_is_reported_not_raised():
    """COMPleib ROC7 from the truncated LMI controller: the stabilisation phase meets
    spectral-abscissa gradients near 1e170 (a nearly defective eigenvalue); GᵀG overflowed
    and the tangent QP raised LinAlgError from numpy.  Now the failure is a result."""
    P, info = load_compleib("ROC7", path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    full = lmi.synthesize(prob)
    with np.errstate(over="raise", invalid="raise"):
        r = nonsmooth.tune(prob, order=0, start=full, seed=0)
    assert r.success or (r.status == UNSTABLE and "stabilis" in r.message)


def test_bad_order_and_structure():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    with pytest.raises(DimensionError, match="order"):
        nonsmooth.tune(prob, order=-1)
    with pytest.raises(DimensionError, match="structure mask D"):
        nonsmooth.tune(prob, order=1, structure={"D": np.ones((2, 2), bool)})
    with pytest.raises(DimensionError, match="order"):
        nonsmooth.tune(prob)


def test_blocks_are_tuned_within_bounds_and_start_projected():
    # plant: x' = -x + w + Ka u ... with Ka in the loop (inputs [w, v, u], outputs [z, r, y])
    A = np.array([[0.5]])            # unstable: Ka and K must stabilise together
    B = np.array([[1.0, 1.0, 0.0]])
    C = np.array([[1.0], [0.0], [1.0]])
    D = np.array([[0.0, 0.0, 0.1],   # z = x + 0.1 u
                  [0.0, 0.0, 1.0],   # r = u
                  [0.1, 0.0, 0.0]])  # y = x + 0.1 w
    P = ct.ss(A, B, C, D)
    Ka = TunableGain("Ka", size=1, initial=1.0, lower=0.1, upper=2.0)
    prob = Problem(P, 1, 1, objective=Hinf(0, 0), blocks=[Ka])
    r = nonsmooth.tune(prob, order=0, starts=2, seed=0, block_start=[[5.0]])   # 5 > upper
    assert r.success, r.message
    ka = r.blocks["Ka"]
    assert 0.1 <= ka[0] <= 2.0
    ev = prob.evaluate(r.K, block_values=[ka])
    assert ev["stable"] and ev["values"][0] == pytest.approx(r.values[0])
    # the optimum pushes Ka to its upper bound (more actuator authority, same noise)
    assert ka[0] == pytest.approx(2.0, rel=1e-6)


def test_relative_progress_stop_truncates_the_same_run():
    """ftol > 0 only cuts each start's iterate sequence short: the run without it is the oracle."""
    P, info = load_compleib("AC4", path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    full = nonsmooth.tune(prob, order=0, starts=2, seed=0, maxiter=300)
    cut = nonsmooth.tune(prob, order=0, starts=2, seed=0, maxiter=300, ftol=1e-3)
    stopped = 0
    for a, b in zip(full.starts, cut.starts):
        assert b["nit"] <= a["nit"]
        assert b["history"] == a["history"][:len(b["history"])]     # a prefix of the same run
        if "relative decrease" in b["message"]:
            stopped += 1
            f_old = b["history"][-11][0]
            assert f_old - b["history"][-1][0] <= 1e-3 * b["history"][-1][0]
    assert stopped >= 1
    assert cut.values[0] >= full.values[0] * (1 - 1e-12)          # truncation cannot do better


def test_accuracy_stop_truncates_the_same_run(monkeypatch):
    """An H∞ objective's values are certain to 2·HINF_TOL (the level set's γ ≤ ‖G‖∞ ≤
    (1 + 2 tol)γ): a start whose objective fell by less than that
    over 30 steps stops ("accuracy").  The run without the test (the oracle) has the same
    iterates up to there, and its 350 iterations improve on the cut one by less than 1e-6
    (COMPleib AC6, whose first start creeps along a kink: a step in four shorter than 2⁻²⁰)."""
    P, info = load_compleib("AC6", path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    cut = nonsmooth.tune(prob, order=0, starts=1, seed=0, maxiter=350)
    monkeypatch.setattr(nonsmooth._tune, "_value_accuracy", lambda problems: 0.0)
    full = nonsmooth.tune(prob, order=0, starts=1, seed=0, maxiter=350)
    a, b = full.starts[0], cut.starts[0]
    assert b["convergence"] == "accuracy" and "accuracy of its values" in b["message"]
    assert b["nit"] < a["nit"] and a["convergence"] != "accuracy"
    h = b["history"]
    assert h == a["history"][:len(h)]                          # a prefix of the same run
    vtol, w = 2 * nonsmooth._goals.HINF_TOL, 30
    assert h[-1 - w][0] - h[-1][0] <= vtol * h[-1][0]
    # no earlier window met the test (it stopped at the first)
    assert all(h[k - w][0] - h[k][0] > vtol * h[k][0]
               for k in range(w, len(h) - 1) if h[k][1] <= 0 and h[k - w][1] <= 0)
    assert cut.values[0] >= full.values[0] * (1 - 1e-12)     # truncation cannot do better
    assert cut.values[0] <= full.values[0] * (1 + 1e-6)


@pytest.mark.parametrize("name,best", [pytest.param("AC4", 0.93547, marks=pytest.mark.slow),
                                       ("AC2", 0.11149)])
def test_default_tune_makes_several_starts(name, best):
    """tune(prob, order=0) with defaults: one random start gave 14× the optimum on AC4 and an
    unstable loop on AC2; the default several starts reach the best known static gains (the
    5-start COMPleib study's values, within 0.5 %) and say which start won.  They stop once
    three reached the best point (``agree=3``), and the message says how many were run."""
    from conftest import data_file
    P, info = load_compleib(name, path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    s = nonsmooth.tune(prob, order=0, seed=0)
    k = len(s.starts)
    assert 3 <= k <= nonsmooth._tune.DEFAULT_STARTS and s.best_start.startswith("random")
    assert k == nonsmooth._tune.DEFAULT_STARTS or f"the other {8 - k} were not run" in s.message
    assert s.success and s.values[0] <= best * 1.005


def test_success_needs_the_pole_constraint():
    # a start whose slowest closed-loop pole violates the decay floor, with no iteration to fix
    # it: the result must not say success (it did: success was stability and the goals only)
    import control as ct

    P = ct.ss([[-0.001]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
              [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    prob = Problem(P, nmeas=1, ncon=1, objective=Hinf([0, 1], [0, 1]))
    K0 = ct.ss([], [], [], [[-1e-4]])                     # closed-loop pole at -0.0011
    r = nonsmooth.tune(prob, order=0, start=K0, maxiter=0, min_decay=0.5)
    pole = np.linalg.eigvals(prob.closed_loop(r.K).A).real.max()
    assert pole > -0.5
    assert not r.success and r.abscissa == pytest.approx(pole)
    assert "pole constraint" in r.message
    ok = nonsmooth.tune(prob, order=0, start=ct.ss([], [], [], [[-1.0]]), maxiter=0,
                        min_decay=0.5)                # pole at -1.001: within the floor
    assert ok.success and ok.abscissa == pytest.approx(-1.001)


def test_max_abscissa_is_a_deprecated_spelling_of_min_decay():
    """One spelling of the decay floor: ``min_decay`` (as ``Poles(min_decay=...)``);
    ``max_abscissa = -min_decay`` still works, with a DeprecationWarning, and gives the same
    design (tune and design_search)."""
    import control as ct

    P = ct.ss([[-0.001]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
              [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    prob = Problem(P, nmeas=1, ncon=1, objective=Hinf([0, 1], [0, 1]))
    K0 = ct.ss([], [], [], [[-0.3]])                     # a pole at -0.301: repaired
    new = nonsmooth.tune(prob, order=0, start=K0, min_decay=0.5, maxiter=50)
    with pytest.warns(DeprecationWarning, match="min_decay"):
        old = nonsmooth.tune(prob, order=0, start=K0, max_abscissa=-0.5, maxiter=50)
    assert new.success and old.success
    assert np.array_equal(old.K.D, new.K.D) and new.abscissa <= -0.5
    with pytest.warns(DeprecationWarning, match="min_decay"):
        s_old = nonsmooth.design_search(prob, ct.ss([], [], [], [[-1.0]]), max_abscissa=-0.5,
                                        maxiter=30)
    s_new = nonsmooth.design_search(prob, ct.ss([], [], [], [[-1.0]]), min_decay=0.5,
                                    maxiter=30)
    assert s_old.order == s_new.order and np.array_equal(s_old.K.D, s_new.K.D)
