"""Tuning one controller for a model set (``nonsmooth.tune([P_1, ..., P_M])``).

Oracles: SLICOT AB13BD/AB13DD on python-control's own ``P.lft(K)`` of each
model, and a brute-force min–max over the two gains of a static controller
(grid + Nelder–Mead on the worst model, norms by SLICOT) — nothing from the
tuner's evaluator.
"""

import itertools

import control as ct
import numpy as np
import pytest
from scipy.optimize import minimize

import nonsmooth
from h2hinf import H2, ArgumentError, DimensionError, GoalError, Hinf, Poles, Problem, TunableGain
from conftest import ab13bd, ab13dd

#: (mass, damping) of the model set: ±20 % mass, damping ×0.25 … ×1
MODELS = [(1.0, 0.2), (0.8, 0.2), (1.2, 0.2), (0.8, 0.05), (1.2, 0.05)]
HINF_BOUND = 1.5       # ‖w → x‖∞ (compliance) on every model
RU = 3.0               # weight of u in the H2 objective


def msd(m, c, k=1.0):
    """Mass–spring–damper, inputs ``[w (force), u (force)]``, outputs ``[x, RU·u, x, ẋ]``."""
    A = [[0.0, 1.0], [-k / m, -c / m]]
    B = [[0.0, 0.0], [1 / m, 1 / m]]
    C = [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    D = [[0.0, 0.0], [0.0, RU], [0.0, 0.0], [0.0, 0.0]]
    return ct.ss(A, B, C, D)


def problem(m, c, bound=HINF_BOUND):
    return Problem(msd(m, c), nmeas=2, ncon=1, objective=H2(0, [0, 1]),
                   constraints=[Hinf(0, 0, bound=bound)])


def oracle(m, c, K):
    """(H2 objective, H∞ constraint, stable) of ``K`` on model (m, c), by SLICOT on
    python-control's LFT of the full plant."""
    cl = msd(m, c).lft(K, 1, 2)
    if np.max(np.linalg.eigvals(cl.A).real) >= 0:
        return np.inf, np.inf, False
    return ab13bd(cl[[0, 1], 0]), ab13dd(cl[0, 0]), True


def worst(gains):
    K = ct.ss([], [], [], np.reshape(gains, (1, 2)))
    vals = [oracle(m, c, K) for m, c in MODELS]
    if not all(v[2] for v in vals):
        return np.inf, np.inf
    return max(v[0] for v in vals), max(v[1] for v in vals)


@pytest.fixture(scope="module")
def robust():
    return nonsmooth.tune([problem(m, c) for m, c in MODELS], order=0, seed=0, starts=4)


@pytest.fixture(scope="module")
def nominal():
    return nonsmooth.tune(problem(*MODELS[0]), order=0, seed=0, starts=4)


@pytest.mark.slow
def test_every_model_meets_its_goals_by_slycot(robust):
    assert robust.success, robust.message
    assert len(robust.models) == len(MODELS)
    for (m, c), rec in zip(MODELS, robust.models):
        h2, hinf, stable = oracle(m, c, robust.K)
        assert stable
        assert hinf <= HINF_BOUND * (1 + 1e-6)
        assert rec["values"][0] == pytest.approx(h2, rel=1e-6)
        assert rec["values"][1] == pytest.approx(hinf, rel=1e-6)
    assert robust.worst_objective == pytest.approx(worst(robust.K.D.ravel())[0], rel=1e-6)


@pytest.mark.slow
def test_worst_case_matches_brute_force_min_max(robust):
    """min over (k_p, k_d) of max_m ‖T_m‖₂ subject to max_m ‖w → x‖∞ ≤ bound: a 21×21 grid
    over the stabilising, feasible quadrant, then Nelder–Mead on a penalised worst case."""
    def penalised(g):
        f, h = worst(g)
        return f + 1e3 * max(h / HINF_BOUND - 1.0, 0.0) if np.isfinite(f) else 1e6
    grid = [(penalised(g), g) for g in itertools.product(np.linspace(-6, 0, 21), repeat=2)]
    best = min(
        (minimize(penalised, np.array(g), method="Nelder-Mead",
                  options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 2000}) for _, g in
         sorted(grid, key=lambda t: t[0])[:3]), key=lambda r: r.fun)
    f_ref, h_ref = worst(best.x)
    assert h_ref <= HINF_BOUND * (1 + 1e-3)
    assert robust.worst_objective <= f_ref * 1.005
    assert robust.worst_objective >= f_ref * 0.99       # and no better than a near-feasible optimum


@pytest.mark.slow
def test_nominal_design_fails_on_the_set_and_robust_is_never_worse(robust, nominal):
    assert nominal.success
    f_nom, h_nom = worst(nominal.K.D.ravel())
    # the nominal design sits on the nominal bound; the lightly damped models exceed it
    assert h_nom > HINF_BOUND * 1.01
    assert robust.worst_objective >= nominal.values[0] * (1 - 1e-6)


def test_identical_models_give_the_single_model_result(nominal):
    twice = nonsmooth.tune([problem(*MODELS[0])] * 3, order=0, seed=0, starts=4)
    assert twice.success
    np.testing.assert_allclose(twice.K.D, nominal.K.D, rtol=1e-6, atol=1e-9)
    assert twice.worst_objective == pytest.approx(nominal.values[0], rel=1e-9)


def test_model_set_with_dynamic_controller_pole_region_and_shared_block():
    """An order-1 controller and a shared actuator gain over the set, a damping region on
    every model: each model's poles checked from python-control's closed loop."""
    region = Poles(min_decay=0.05, min_damping=0.3)

    def with_block(m, c):
        # actuator gain ka between u and the force: inputs [w, v, u], outputs [x, RU·u, r, x, ẋ]
        P = msd(m, c)
        A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
        Bb = np.column_stack([B[:, 0], B[:, 1], np.zeros(2)])
        Cb = np.vstack([C[0], C[1], np.zeros(2), C[2], C[3]])
        Db = np.zeros((5, 3))
        Db[1, 2] = RU
        Db[2, 2] = 1.0                          # r = u, v = ka r drives the force
        return Problem(ct.ss(A, Bb, Cb, Db), nmeas=2, ncon=1, objective=H2(0, [0, 1]),
                       constraints=[Hinf(0, 0, bound=2.5)],
                       blocks=[TunableGain("ka", 1, 1.0, lower=0.5, upper=2.0)], poles=region)
    models = [with_block(m, c) for m, c in MODELS]
    r = nonsmooth.tune(models, order=1, seed=1, starts=2, maxiter=200)
    assert r.success, r.message
    ka = r.blocks["ka"][0]
    assert 0.5 <= ka <= 2.0
    for m, c in MODELS:
        P = msd(m, c) * ct.ss([], [], [], np.diag([1.0, ka]))     # the gain on the u input
        cl = P.lft(r.K, 1, 2)
        lam = np.linalg.eigvals(cl.A)
        assert np.max(lam.real) <= -0.05 * (1 - 1e-9)
        assert np.min(-lam.real / np.abs(lam)) >= 0.3 * (1 - 1e-9)
        assert ab13dd(cl[0, 0]) <= 2.5 * (1 + 1e-6)


def test_model_set_input_errors():
    p = problem(1.0, 0.2)
    with pytest.raises(ArgumentError, match="non-empty list"):
        nonsmooth.tune([], order=0)
    with pytest.raises(ArgumentError, match="model 1"):
        nonsmooth.tune([p, "plant"], order=0)
    P3 = ct.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 3)))
    with pytest.raises(DimensionError, match="model 1 has 2 controls"):
        nonsmooth.tune([p, Problem(P3, nmeas=1, ncon=2, objective=H2(0, 0))], order=0)
    blk = TunableGain("g", 1, 1.0, lower=0.5, upper=2.0)
    P4 = ct.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)))
    q = Problem(P4, nmeas=1, ncon=1, objective=H2(0, 0), blocks=[blk])
    with pytest.raises(GoalError, match="blocks"):
        P5 = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))
        nonsmooth.tune([q, Problem(P5, nmeas=1, ncon=1, objective=H2(0, 0))], order=0)


def test_lmi_refuses_a_model_set_and_its_nominal_start_warm_starts_the_set():
    import lmi
    models = [problem(m, c) for m, c in MODELS]
    with pytest.raises(ArgumentError, match="not convex"):
        lmi.synthesize(models)
    r0 = lmi.synthesize(models[0])
    assert r0.success
    r = nonsmooth.tune(models, order=1, start=r0, maxiter=200)
    assert r.success, r.message
    for (m, c), rec in zip(MODELS, r.models):
        h2, hinf, stable = oracle(m, c, r.K)
        assert stable and hinf <= HINF_BOUND * (1 + 1e-6)
        assert rec["values"][0] == pytest.approx(h2, rel=1e-6)


def test_controller_pole_region_holds_on_the_tuned_controller_and_lmi_reports_it():
    """``Problem(controller_poles=...)``: the LMI controller (poles ≈ −2.69 ± 0.63j) is outside
    |λ| ≤ 1, Re λ ≤ −0.3, ζ ≥ 0.5 and is reported so; the tune from it meets the region
    (python-control's poles of the returned controller) and every goal (SLICOT)."""
    import lmi
    region = Poles(min_decay=0.3, min_damping=0.5, max_frequency=1.0)
    p = Problem(msd(1.0, 0.2), nmeas=2, ncon=1, objective=H2(0, [0, 1]),
                constraints=[Hinf(0, 0, bound=HINF_BOUND)], controller_poles=region)
    r0 = lmi.synthesize(p)
    assert not r0.success and r0.status == "constraints_violated"
    assert not r0.controller_poles_ok and "controller pole" in r0.message
    assert not region.contains(ct.poles(r0.K))
    r = nonsmooth.tune(p, start=r0, maxiter=300)
    assert r.success, r.message
    lam = ct.poles(r.K)
    assert np.all(lam.real <= -0.3 * (1 - 1e-9))
    assert np.all(np.abs(lam) <= 1.0 * (1 + 1e-9))
    assert np.all(-lam.real >= 0.5 * np.abs(lam) * (1 - 1e-9))
    h2, hinf, stable = oracle(1.0, 0.2, r.K)
    assert stable and hinf <= HINF_BOUND * (1 + 1e-6)
    assert r.values[0] == pytest.approx(h2, rel=1e-6)
    assert p.evaluate(r.K)["controller_poles_ok"]
    # the region costs nothing on this plant (measured: 1.48771 with and without it)
    # and can never make the objective better than the free tune's
    free = nonsmooth.tune(Problem(msd(1.0, 0.2), nmeas=2, ncon=1, objective=H2(0, [0, 1]),
                                  constraints=[Hinf(0, 0, bound=HINF_BOUND)]), start=r0, maxiter=300)
    assert r.values[0] >= free.values[0] * (1 - 1e-4)


def test_controller_pole_region_that_cannot_be_met_is_reported():
    # A_K fixed (structure) with a pole outside the region: the tune cannot move it
    p = Problem(msd(1.0, 0.2), nmeas=2, ncon=1, objective=H2(0, [0, 1]),
                controller_poles=Poles(max_frequency=1.0))
    K0 = ct.ss([[-5.0]], [[1.0, 0.0]], [[0.1]], [[-1.0, -1.0]])
    r = nonsmooth.tune(p, start=K0, structure={"A": False}, maxiter=50)
    assert not r.success and r.status == "constraints_violated"
    assert "controller poles outside" in r.message
    assert r.K.A[0, 0] == -5.0
