"""The admissible start and the objective's target (issue 32).

- ``riccati_h2(decay=α)``: the H2 controller of the α-shifted plant on the movable modes.
  Oracle: the same shift written out on a plant built in Kalman's coordinates (the fixed
  mode known by construction) and solved by python-control's SLICOT-based ``h2syn``; then
  hidden by a random similarity before our function sees it.
- ``tune(target=...)``: stops at the first feasible point with ``f ≤ target``.  Oracle: the
  full-order H2 optimum (``h2syn``), a lower bound on every controller's value.
"""

import control as ct
import numpy as np
import pytest

import lmi
import nonsmooth
from h2hinf import H2, AssumptionError, Hinf, Problem, riccati_h2


def _plant(rng, alpha=0.0, hide=True):
    """A 4-state plant [w1 w2 | u] → [z1 z2 | y]: 3 movable states and a disturbance mode
    at −0.05 that no control reaches (fed by w1, seen by z1 and y); with ``alpha`` the
    movable block shifted by ``+α``; with ``hide`` a random similarity mixes the states."""
    Am = rng.standard_normal((3, 3)) - 1.5 * np.eye(3)
    A = np.zeros((4, 4))
    A[:3, :3] = Am + alpha * np.eye(3)
    A[:3, 3] = rng.standard_normal(3)
    A[3, 3] = -0.05
    B1 = np.zeros((4, 2))
    B1[:, 0] = rng.standard_normal(4)
    B1[3, 0] = 1.0
    B2 = np.zeros((4, 1))
    B2[:3, 0] = rng.standard_normal(3)
    C1 = np.zeros((2, 4))
    C1[0] = rng.standard_normal(4)
    C2 = rng.standard_normal((1, 4))
    D = np.zeros((3, 3))
    D[1, 2] = 1.0              # z2 = u   (D12 full column rank)
    D[2, 1] = 1.0              # y += w2  (D21 full row rank)
    if hide:
        T = rng.standard_normal((4, 4))
        Ti = np.linalg.inv(T)
        A, B1, B2, C1, C2 = Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_riccati_decay_without_fixed_modes_is_slicots_design_of_the_shifted_plant(seed):
    # every mode movable: the shift is A + αI, unique; h2syn (SLICOT) solves it independently
    alpha = 0.5
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((4, 4)) - 1.0 * np.eye(4)
    B = np.hstack([rng.standard_normal((4, 1)), np.zeros((4, 1)), rng.standard_normal((4, 1))])
    C = np.vstack([rng.standard_normal((1, 4)), np.zeros((1, 4)), rng.standard_normal((1, 4))])
    D = np.zeros((3, 3))
    D[1, 2] = D[2, 1] = 1.0
    prob = Problem(ct.ss(A, B, C, D), nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))
    assert prob.fixed_modes.poles.size == 0
    K = riccati_h2(prob.plant, decay=alpha).K
    Ko = ct.h2syn(ct.ss(A + alpha * np.eye(4), B, C, D), 1, 1)
    Ko = ct.ss(Ko.A - alpha * np.eye(Ko.nstates), Ko.B, Ko.C, Ko.D)
    w = np.logspace(-2, 2, 7)
    np.testing.assert_allclose(ct.frequency_response(K, w).complex,
                               ct.frequency_response(Ko, w).complex, rtol=1e-6)
    lam = np.linalg.eigvals(prob.closed_loop(K).A)
    assert np.max(lam.real) <= -alpha * (1 - 1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_riccati_decay_moves_every_movable_pole_and_leaves_the_fixed_mode(seed):
    # a disturbance mode at -0.05 that no control reaches: no design moves it, so a shift of
    # the whole loop is impossible; the movable ones all go to Re <= -alpha
    alpha = 0.5
    P = _plant(np.random.default_rng(seed))
    prob = Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))
    K = riccati_h2(prob.plant, decay=alpha).K
    ev = prob.evaluate(K)
    assert ev["stable"]
    lam = np.linalg.eigvals(prob.closed_loop(K).A)       # the loop, eigenvalues by numpy
    i = np.argmin(np.abs(lam + 0.05))
    assert abs(lam[i] + 0.05) < 1e-8
    assert np.max(np.delete(lam, i).real) <= -alpha * (1 - 1e-9)
    # the unshifted design is the H2 optimum (SLICOT's h2syn): the shifted one is no better
    J_opt = prob.evaluate(ct.h2syn(P, 1, 1))["values"][0]
    assert J_opt <= ev["values"][0] * (1 + 1e-9)
    assert prob.evaluate(riccati_h2(prob.plant).K)["values"][0] == pytest.approx(J_opt, rel=1e-6)


def test_riccati_decay_rejects_a_negative_rate():
    P = _plant(np.random.default_rng(0))
    prob = Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))
    with pytest.raises(AssumptionError, match="decay"):
        riccati_h2(prob.plant, decay=-1.0)


def _target_problem():
    P = _plant(np.random.default_rng(4))
    prob = Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))
    J_opt = prob.evaluate(ct.h2syn(P, 1, 1))["values"][0]       # SLICOT: the lower bound
    return prob, J_opt


def test_tune_stops_at_the_target_and_above_the_optimum():
    prob, J_opt = _target_problem()
    for target in (1.05 * J_opt, 1.3 * J_opt):
        r = nonsmooth.tune(prob, order=2, starts=3, seed=0, target=target, maxiter=300)
        assert r.success, r.message
        assert r.convergence == "target", r.message
        f = r.values[0]                                   # recomputed by Problem.evaluate
        assert J_opt * (1 - 1e-9) <= f <= target * (1 + 1e-9)


def test_tune_below_an_unreachable_target_minimises_as_without_it():
    prob, J_opt = _target_problem()
    r = nonsmooth.tune(prob, order=4, starts=2, seed=0, target=0.5 * J_opt, maxiter=300,
                       ftol=1e-6)
    assert r.success, r.message
    assert r.convergence in ("stationary", "relative_progress"), r.message
    assert J_opt * (1 - 1e-9) <= r.values[0] <= 1.01 * J_opt


def test_tune_target_is_validated():
    from h2hinf import ArgumentError
    prob, _ = _target_problem()
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ArgumentError, match="target"):
            nonsmooth.tune(prob, order=1, target=bad)


def test_balanced_truncation_survives_an_eigensolver_failure_and_names_a_bad_gramian(monkeypatch):
    # seen in the ET-LF search: numpy's eigh (LAPACK syevd) did not converge on a Gramian and a
    # raw LinAlgError ended the design; the square root is now taken by syevr instead
    from h2hinf import SolverError
    from h2hinf._reduce import _psd_sqrt
    rng = np.random.default_rng(0)
    X = rng.standard_normal((6, 4))
    M = X @ X.T                                           # PSD, rank 4
    eigh = np.linalg.eigh

    def failing(*a, **k):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    monkeypatch.setattr(np.linalg, "eigh", failing)
    L = _psd_sqrt(M)
    np.testing.assert_allclose(L @ L.T, M, atol=1e-12 * np.abs(M).max())
    monkeypatch.setattr(np.linalg, "eigh", eigh)
    with pytest.raises(SolverError, match="not finite"):
        _psd_sqrt(np.where(np.eye(6) > 0, np.nan, M))


@pytest.mark.parametrize("scale", [2.0, 3.0])
def test_an_infeasible_start_gets_a_feasibility_phase_first(scale):
    # Scherer Ex. 7's LMI design, reduced and its gain scaled: stable, but the H∞ constraint
    # violated (by 1.5 % and 32 %); phase 1 minimises the worst violation until every
    # constraint holds with a margin, then the objective is minimised from there
    import lmi
    from h2hinf import Hinf, Poles, balred
    from h2hinf.models import scherer_ex7
    P, part = scherer_ex7()
    p = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)], poles=Poles(min_decay=0.05))
    K = balred(lmi.synthesize(p).K, 3)
    K = ct.ss(K.A, K.B, K.C * scale, K.D * scale)
    ev0 = p.evaluate(K)
    assert ev0["stable"] and ev0["violations"] == [1]
    r = nonsmooth.tune(p, order=3, start=K, maxiter=60)
    ph = r.starts[0]["feasibility_phase"]
    assert ph["cmax"] <= -1e-3 and ph["nit"] >= 1
    assert r.success, r.message
    assert "feasibility phase" in r.starts[0]["message"]
    # recomputed independently of the optimiser: the bound holds, by the dense-grid oracle too
    assert r.values[1] <= 15.0
    w = np.logspace(-3, 4, 4000)
    cl = p.closed_loop(r.K)
    iz, iw = part["hinf_outputs"], [0]
    G = ct.ss(cl.A, cl.B[:, iw], cl.C[iz], cl.D[np.ix_(iz, iw)])
    H = np.asarray(ct.frequency_response(G, w).complex).reshape(len(iz), 1, len(w))
    assert max(np.linalg.svd(H[:, :, i], compute_uv=False)[0] for i in range(len(w))) <= 15.0
    assert r.values[0] < ev0["values"][0]


def test_tune_verbose_prints_each_start_and_every_k_iterations(capsys):
    from h2hinf import ArgumentError, Hinf, Poles
    from h2hinf.models import scherer_ex7
    P, part = scherer_ex7()
    p = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)], poles=Poles(min_decay=0.05))
    r = nonsmooth.tune(p, order=2, starts=2, seed=0, maxiter=12, verbose=4)
    out = capsys.readouterr().out.splitlines()
    for s in r.starts:
        lines = [ln for ln in out if ln.startswith(f"[tune] start {s['start']}:")]
        assert len(lines) == 2                        # begin and end
        assert f"after {s['nit']} iterations" in lines[1]
        assert "(bound 15)" in lines[1] and "constraint 1 Hinf" in lines[1]
    its = [ln for ln in out if ln.lstrip().startswith("iteration")]
    assert its and all(int(ln.split()[1].rstrip(":")) % 4 == 0 for ln in its)
    # the end line of the winning start reports the objective the result recomputes
    best = [ln for ln in out if ln.startswith(f"[tune] start {r.best_start}:")][1]
    f = float(best.split("objective ")[1].split(",")[0])
    assert f == pytest.approx(r.values[0], rel=1e-5)
    nonsmooth.tune(p, order=2, starts=1, seed=0, maxiter=3)
    assert capsys.readouterr().out == ""              # silent by default
    with pytest.raises(ArgumentError, match="verbose"):
        nonsmooth.tune(p, order=2, verbose=-1)


# -- tune(margin=True): the centre of the requirements ------------------------------------

def _margin_problem(bound):
    # the README's plant: an H2 objective traded against an H∞ bound on the noise's gain
    G = ct.ss(ct.tf(200, [10, 1]) * ct.tf(1, [0.05, 1]) ** 2, inputs="u", outputs="yp")
    Wd = ct.ss(ct.tf(1, [1, 0.1]), inputs="w", outputs="d")
    Wu = ct.ss([], [], [], 0.01, inputs="u", outputs="zu")
    P = ct.interconnect([G, Wd, Wu, ct.summing_junction(["yp", "d"], "y"),
                         ct.summing_junction(["y", "n"], "ym")],
                        inplist=["w", "n", "u"], outlist=["y", "zu", "ym"],
                        inputs=["w", "n", "u"], outputs=["y", "zu", "ym"])
    return Problem(P, nmeas=["ym"], ncon=["u"], objective=H2(["w", "n"], ["y", "zu"]),
                   constraints=[Hinf(["n"], ["y"], bound=bound)])


@pytest.mark.slow
def test_margin_mode_is_the_minmax_point_of_the_objective_and_the_constraint():
    prob = _margin_problem(0.8)
    s = nonsmooth.tune(prob, order=2, starts=3, seed=0, ftol=1e-6)
    assert s.success, s.message
    target = 1.2 * s.values[0]
    m = nonsmooth.tune(prob, order=2, start=s, ftol=1e-6, target=target, margin=True)
    assert m.success, m.message
    assert m.convergence in ("stationary", "relative_progress"), m.message
    share_f, share_c = m.values[0] / target, m.values[1] / 0.8     # recomputed values
    # the worst share of a bound, minimised: below the start's (there 1/1.2 and 1.0) ...
    assert max(share_f, share_c) < max(s.values[0] / target, s.values[1] / 0.8)
    assert m.starts[0]["worst_share"] == pytest.approx(max(share_f, share_c), rel=1e-9)
    # ... and at the trade-off's balance: the two are equal (they conflict)
    assert share_f == pytest.approx(share_c, rel=1e-3)
    # the oracle, by the other phase of the tuner: the objective minimised with the constraint
    # at that share of its bound is that share of the target (were the margin point not
    # min-max, a lower objective would exist there)
    k = Problem(prob.plant, nmeas=1, ncon=1, objective=prob.goals[0],
                constraints=[Hinf(["n"], ["y"], bound=share_c * 0.8)])
    o = nonsmooth.tune(k, order=2, start=m, ftol=1e-7, maxiter=500)
    assert o.success, o.message
    assert o.values[0] / target == pytest.approx(share_c, rel=2e-3)


@pytest.mark.slow
def test_margin_mode_reaches_one_point_from_different_starts():
    prob = _margin_problem(0.8)
    s = nonsmooth.tune(prob, order=2, starts=3, seed=0, ftol=1e-6)
    target = 1.2 * s.values[0]
    shares = [nonsmooth.tune(prob, order=2, start=st, seed=1, ftol=1e-6, target=target,
                             margin=True).starts[0]["worst_share"]
              # (the full-order LMI of a looser bound: a start that violates this one)
              for st in (s, lmi.synthesize(_margin_problem(1.0)))]
    assert shares[0] == pytest.approx(shares[1], rel=2e-3)


def test_margin_mode_needs_a_target():
    from h2hinf import ArgumentError, H2HinfError
    prob = _margin_problem(0.8)
    with pytest.raises(ArgumentError, match="target"):
        nonsmooth.tune(prob, order=1, margin=True)
    with pytest.raises(H2HinfError, match="target"):
        nonsmooth.design_search(prob, ct.ss([], [], [], [[0.0]]), margin=True)


def test_tune_says_where_it_holds_the_feedthrough_at_zero():
    """issue 35: D_K was pinned to 0 without a word where an H2 channel passes through it (a
    PIDF became a PI with a lag).  The message now names the entries and the goal; the
    controller's D is zero there; an H∞-only problem gets no such note."""
    from h2hinf import Hinf, Problem
    from h2hinf.models import robust_siso_design2, third_order_mixed
    prob, P = third_order_mixed()
    r = nonsmooth.tune(prob, start=nonsmooth.PIDF(Kp=1.0, Ki=1.0, Kd=0.1), maxiter=20)
    assert "D_K[0, 0] held at 0" in r.message and prob.goal_label(0) in r.message
    assert r.held_feedthrough.tolist() == [[True]]
    assert np.all(np.asarray(r.K.D) == 0.0)
    s = nonsmooth.tune(Problem(robust_siso_design2(), 1, 1, objective=Hinf()),
                       start=nonsmooth.PIDF(Kp=1.0, Ki=1.0, Kd=0.1), maxiter=20)
    assert "held at 0" not in s.message and "held_feedthrough" not in s


def test_among_starts_that_agree_the_converged_one_is_returned():
    """issue 35: `maxiter` with success=True confused when another start had reached the same
    point (to 1e-6) and stopped on its stationarity test: that start is now the result."""
    from h2hinf.models import third_order_mixed
    prob, P = third_order_mixed()
    r = nonsmooth.tune(prob, order=1, starts=3, seed=0, maxiter=40)
    feasible = [s for s in r.starts if s.get("cmax", 1) <= 0]
    best_f = min(s["f"] for s in feasible)
    assert any(s["convergence"] is None and s["f"] <= best_f * (1 + 1e-6) for s in feasible)
    assert r.convergence is not None and r.status == "converged" and r.success
    assert r.starts[[s["start"] for s in r.starts].index(r.best_start)]["f"] <= best_f * (1 + 1e-6)
