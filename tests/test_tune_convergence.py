"""The tuner as an optimiser: monotone on feasible iterates, the best admissible point, starts
that exist for every plant, convergence reported; the chain (design_search) on a second
problem; the H2 norm of stiff, badly scaled systems against an independent reference."""

import warnings

import control as ct
import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

import lmi
import nonsmooth
from h2hinf import H2, Hinf, Poles, Problem, h2norm, hinfnorm
from h2hinf.models import scherer_ex7

from conftest import ab13dd


def _random_mixed_problem(seed):
    """A random stable 3-4 state plant: H∞ objective on w0 -> z0 and an H2 constraint."""
    rng = np.random.default_rng(seed)
    n = 3 + seed % 2
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.2 + rng.random()) * np.eye(n)
    B = rng.standard_normal((n, 3))
    C = rng.standard_normal((3, n))
    D = np.zeros((3, 3))
    D[0, 2] = 1.0                                # z0 sees u directly (H∞ objective)
    D[2, 1] = 0.5                                # y has a noise of its own
    P = ct.ss(A, B, C, D)
    return Problem(P, 1, 1, objective=Hinf([0, 1], [0]))


@pytest.mark.parametrize("seed", range(12))
def test_feasible_iterates_never_raise_the_objective(seed):
    prob = _random_mixed_problem(seed)
    r = nonsmooth.tune(prob, order=1, starts=2, seed=seed, maxiter=60)
    raised = 0
    for s in r.starts:
        h = s["history"]
        for (f0, c0), (f1, c1) in zip(h[:-1], h[1:]):
            if c0 <= 0 and c1 <= 0 and f1 > f0:
                raised += 1
    assert raised == 0


@pytest.mark.parametrize("seed", range(6))
def test_the_result_is_never_worse_than_an_admissible_lmi_start(seed):
    prob = _random_mixed_problem(seed)
    r0 = lmi.synthesize(prob)
    assert r0.success, r0.message
    n = r0.K.nstates
    r = nonsmooth.tune(prob, order=n, start=r0, seed=seed, maxiter=40)
    assert r.success, r.message
    # the full-order start is kept exactly where it is the best point met
    assert r.values[0] <= r0.values[0] * (1 + 1e-9)
    # the value recomputed independently on the returned loop
    assert ab13dd(prob.goal_channels(r.K)[0]) == pytest.approx(r.values[0], rel=1e-7)


@pytest.mark.slow
@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 2 ** 31 - 1), st.sampled_from([None, 1]))
def test_never_worse_than_an_admissible_start_over_random_plants(seed, order):
    """Issue 33, as a property: over random plants, from the verified LMI controller (full
    order) or its reduction to one state, the result is never worse than an admissible start,
    and no accepted step raises the objective of a feasible iterate; the values are scored by
    SLICOT's AB13DD on the returned loop."""
    prob = _random_mixed_problem(seed)
    r0 = lmi.synthesize(prob)
    assume(r0.success)
    k = r0.K.nstates if order is None else order
    r = nonsmooth.tune(prob, order=k, start=r0, seed=0, maxiter=40)
    start = r.starts[0]
    f0 = start["history"][0][0]               # the start as the tuner saw it (reduced or not)
    assert r.values[0] <= f0 * (1 + 1e-9) or not np.isfinite(f0)
    if order is None:
        assert r.values[0] <= r0.values[0] * (1 + 1e-9)
    for (fa, ca), (fb, cb) in zip(start["history"][:-1], start["history"][1:]):
        assert not (ca <= 0 and cb <= 0 and fb > fa)
    if r.stable:
        assert ab13dd(prob.goal_channels(r.K)[0]) == pytest.approx(r.values[0], rel=1e-7)


def test_a_static_plant_from_random_starts_reaches_its_exact_optimum():
    # z = [w + u; u], y = w: |z|^2 = (1 + k)^2 + k^2, minimised at k = -1/2: 1/sqrt(2)
    P = ct.ss([], [], [], [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    prob = Problem(P, 1, 1, objective=Hinf([0], [0, 1]))
    r = nonsmooth.tune(prob, order=0, seed=0)
    assert r.success, r.message
    assert r.values[0] == pytest.approx(1 / np.sqrt(2), rel=1e-6)
    assert float(r.K.D[0, 0]) == pytest.approx(-0.5, abs=1e-4)
    for s in r.starts:                           # no start far off the plant's scale
        assert np.isfinite(s["f"]) and s["f"] < 10


@pytest.mark.parametrize("form", ["B2 = 0", "C2 = 0"])
def test_a_feedforward_without_a_loop_reaches_its_exact_optimum(form):
    # B2 = 0: x' = -x + w, z = x + u, y = w: u = -w/(s + 1) cancels z exactly (an order-1 K)
    # C2 = 0: x1' = -x1 + u, x2' = -x2 + w, z = x1 + x2, y = w: u = -w cancels z exactly
    if form == "B2 = 0":
        P = ct.ss([[-1.0]], [[1.0, 0.0]], [[1.0], [0.0]], [[0.0, 1.0], [1.0, 0.0]])
    else:
        P = ct.ss(-np.eye(2), [[0.0, 1.0], [1.0, 0.0]], [[1.0, 1.0], [0.0, 0.0]],
                  [[0.0, 0.0], [1.0, 0.0]])
    prob = Problem(P, 1, 1, objective=Hinf([0], [0]))
    r = nonsmooth.tune(prob, order=1, seed=0)
    assert r.success, r.message
    assert r.values[0] < 1e-4                    # the exact optimum is 0
    for s in r.starts:
        assert np.isfinite(s["f"])


def test_tune_reports_how_it_stopped():
    prob = _random_mixed_problem(1)
    r = nonsmooth.tune(prob, order=1, starts=1, seed=0, maxiter=500, ftol=1e-6)
    assert r.convergence in ("stationary", "relative_progress")
    assert r.status == "converged"
    assert np.isfinite(r.stationarity) and r.stationarity >= 0
    r2 = nonsmooth.tune(prob, order=1, starts=1, seed=0, maxiter=2)
    assert r2.status == "maxiter" and r2.convergence is None


def test_design_search_on_scherer_ex7_with_a_pole_region():
    """The chain a user calls: LMI full order, weighted reduction, converged tunes, the order
    search; every design it returns is verified here again with an independent norm."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)],
                   poles=Poles(min_decay=0.05))
    s = nonsmooth.design_search(prob, lmi.synthesize(prob), maxiter=200, ftol=1e-4)
    assert s.success, s.message
    assert s.start_source == "lmi"
    assert 1 <= s.order <= s.k_min
    assert s.K.nstates == s.order
    ev = prob.evaluate(s.K)
    assert ev["feasible"]
    # the closed-loop poles from the plant's matrices (D22 = 0 here), u = K y
    A, B2, C2 = P.A, P.B[:, -1:], P.C[-1:, :]
    assert not np.any(P.D[-1:, -1:])
    Ak, Bk, Ck, Dk = (np.asarray(M) for M in (s.K.A, s.K.B, s.K.C, s.K.D))
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    assert np.max(np.linalg.eigvals(Acl).real) <= -0.05 * (1 - 1e-6)
    hinf = ab13dd(prob.goal_channels(s.K)[1])
    assert hinf <= 15.0 * (1 + 1e-9)
    # the final tune stopped on a convergence test, not on its budget
    assert s.convergence in ("stationary", "relative_progress") or s.status == "stalled"
    assert s.orders and all("requirements_met" in rec for rec in s.orders)
    # the H2-optimal full-order value bounds any order from below (SGC97 Ex. 7: 7.748)
    assert s.values[0] >= 7.748350599360575 * (1 - 1e-6)


# --- the H2 norm of stiff, badly scaled, nearly non-minimal systems ------------------------

def _modal_h2_reference(lam, b, c):
    """‖C (sI − Λ)⁻¹ B‖₂ for a diagonal Λ in 50 digits: Q_ij = −c_i^H c_j / (λ̄_i + λ_j)."""
    mp.mp.dps = 50
    n = len(lam)
    tot = mp.mpf(0)
    for i in range(n):
        for j in range(n):
            q = -sum(mp.conj(mp.mpc(c[k, i])) * mp.mpc(c[k, j]) for k in range(c.shape[0])) / \
                (mp.conj(mp.mpc(lam[i])) + mp.mpc(lam[j]))
            tot += sum(mp.conj(mp.mpc(b[i, k])) * q * mp.mpc(b[j, k]) for k in range(b.shape[1]))
    return float(mp.sqrt(mp.re(tot)))


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from(["stiff", "scaled", "near-nonminimal"]))
def test_h2norm_of_stiff_and_badly_scaled_systems_against_50_digits(seed, kind):
    rng = np.random.default_rng(seed)
    n = 4
    lam = -10.0 ** rng.uniform(-6, 6, n)
    b = rng.standard_normal((n, 1))
    c = rng.standard_normal((1, n))
    if kind == "near-nonminimal":
        b[0, 0] *= 1e-9                          # a mode barely reached
    ref = _modal_h2_reference(lam, b, c)
    # real realisation: the modes, then a diagonal state scaling over up to 16 decades
    d = 10.0 ** rng.uniform(-8, 8, n) if kind != "stiff" else np.ones(n)
    A = np.diag(lam) * d[:, None] / d[None, :]
    B, C = b * d[:, None], c / d[None, :]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        val = h2norm((A, B, C, np.zeros((1, 1))))
    assert val == pytest.approx(ref, rel=1e-6)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.integers(0, 2 ** 32 - 1))
def test_hinfnorm_of_badly_scaled_systems_against_the_modal_form(seed):
    rng = np.random.default_rng(seed)
    n = 4
    wn = 10.0 ** rng.uniform(-3, 3, 2)
    z = 10.0 ** rng.uniform(-3, -0.5, 2)
    blocks = [np.array([[0.0, 1.0], [-w * w, -2 * zz * w]]) for w, zz in zip(wn, z)]
    A0 = np.block([[blocks[0], np.zeros((2, 2))], [np.zeros((2, 2)), blocks[1]]])
    B0 = rng.standard_normal((n, 1))
    C0 = rng.standard_normal((1, n))
    d = 10.0 ** rng.uniform(-8, 8, n)
    A, B, C = A0 * d[:, None] / d[None, :], B0 * d[:, None], C0 / d[None, :]
    D = np.zeros((1, 1))
    g_ref = ab13dd(ct.ss(A0, B0, C0, D))
    g, _ = hinfnorm((A, B, C, D))
    assert g == pytest.approx(g_ref, rel=1e-6)


def test_design_search_gives_the_same_design_under_perturbations():
    """Another seed, one BLAS thread, a specification moved by 1e-3 relative: the same order,
    every requirement met, the objective within 1 %, the final tune stationary or at relative
    progress (not its budget)."""
    from threadpoolctl import threadpool_limits
    P, part = scherer_ex7()

    def problem(bound):
        return Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                       constraints=[Hinf(0, part["hinf_outputs"], bound=bound)],
                       poles=Poles(min_decay=0.05))

    def chain(bound, seed=0):
        p = problem(bound)
        return nonsmooth.design_search(p, lmi.synthesize(p), maxiter=300, ftol=1e-4, seed=seed)

    runs = [chain(15.0), chain(15.0, seed=1), chain(15.0 * (1 + 1e-3))]
    with threadpool_limits(limits=1, user_api="blas"):
        runs.append(chain(15.0))
    for s in runs:
        assert s.success, s.message
        assert s.convergence in ("stationary", "relative_progress"), s.message
    assert len({s.order for s in runs}) == 1
    f = np.array([s.values[0] for s in runs])
    assert f.max() <= f.min() * 1.01


def test_the_modal_realization_keeps_the_controller_and_is_block_diagonal():
    import scipy.linalg as sla
    from nonsmooth._tune import _modal_realization
    rng = np.random.default_rng(3)        # seeded here: ct.rss draws from numpy's global state
    w = np.logspace(-2, 2, 9)

    def G(a, b, c, d):
        return np.array([c @ np.linalg.solve(1j * x * np.eye(a.shape[0]) - a, b) + d for x in w])
    for _ in range(20):
        # a 7-state controller: two complex pairs and three real poles in a random basis ...
        blocks = [np.array([[-s, f], [-f, -s]]) for s, f in 10.0 ** rng.uniform(-1, 1, (2, 2))]
        Ad = sla.block_diag(*blocks, np.diag(-(10.0 ** rng.uniform(-1, 1, 3))))
        V = rng.standard_normal((7, 7))
        # ... and then in a balanced-truncation-like badly scaled one
        T = np.diag(10.0 ** rng.uniform(-1, 1, 7)) @ V
        A, B = np.linalg.solve(T, np.linalg.solve(V, Ad @ V) @ T), rng.standard_normal((7, 3))
        C, D = rng.standard_normal((2, 7)), rng.standard_normal((2, 3))
        Am, Bm, Cm, Dm = _modal_realization(A, B, C, D)
        # the oracle: what a backward-stable (orthogonal, real Schur) change of basis of the
        # same A, B, C keeps; a change to the modal basis cannot be more exact than the
        # eigenvalues of A are, so it is held to that error (x100) and to 1e-10 of the gain
        g = G(A, B, C, D)
        S, Z = sla.schur(A, output="real")
        schur_err = np.abs(G(S, Z.T @ B, C @ Z, D) - g).max()
        np.testing.assert_allclose(G(Am, Bm, Cm, Dm), g, rtol=0,
                                   atol=1e-10 * np.abs(g).max() + 100 * schur_err)
        # block diagonal: nothing outside the 1x1 / 2x2 blocks of the real modal form
        off = np.abs(Am) * (np.abs(np.subtract.outer(range(7), range(7))) > 1)
        assert off.max() <= 1e-12 * np.abs(Am).max()
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Am)),
                                   np.sort_complex(np.linalg.eigvals(Ad)), rtol=1e-6)
        # each mode's rows of B and columns of C have one norm (the docstring's scaling);
        # the modes are the 1x1 and 2x2 blocks of Am
        i = 0
        while i < 7:
            j = i + (2 if i < 6 and Am[i, i + 1] != 0 else 1)
            nb, nc = np.linalg.norm(Bm[i:j]), np.linalg.norm(Cm[:, i:j])
            np.testing.assert_allclose(nb, nc, rtol=1e-9)
            i = j
        # a controller whose input and output scales are decades apart (a plant in metres
        # and volts: B ~ 1e30, C ~ 1e-18): the balanced entries are ~ sqrt(1e12) each
        Am, Bm, Cm, Dm = _modal_realization(A, 1e30 * B, 1e-18 * C, D)
        assert 1e3 < np.abs(Bm).max() < 1e9 and 1e3 < np.abs(Cm).max() < 1e9
    # a Jordan block (defective): returned as given
    J = np.array([[-1.0, 1.0], [0.0, -1.0]])
    out = _modal_realization(J, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    assert out[0] is J


# -- the tangent program on the face of the box ---------------------------------------------

def test_the_step_at_an_active_bound_is_the_tangent_programs_on_the_face():
    """``_box_direction``: a variable at a bound that the step would leave is held, and the
    program solved on the others.  Oracle: CVXPY (Clarabel) on the same face,
    ``min_d max_i (v_i + g_iᵀd) + ½ dᵀB d`` with the held variables fixed at zero."""
    import cvxpy as cp
    from nonsmooth._optimizer import _box_direction, _tangent_qp
    rng = np.random.default_rng(11)
    clipped_increase = 0
    for _ in range(40):
        n, m = 6, 3
        G = rng.standard_normal((n, m))
        v = np.r_[0.0, -rng.uniform(0, 0.1, m - 1)]
        R = rng.standard_normal((n, n))
        Hinv = R @ R.T / n + 0.1 * np.eye(n)
        x, lower, upper = np.zeros(n), -np.ones(n), np.ones(n)
        at = rng.random(n) < 0.5
        lower[at] = 0.0                              # half the variables at their lower bound
        lam = _tangent_qp(Hinv, G, v)
        d_clip = -Hinv @ (G @ lam)
        d_clip[(x <= lower) & (d_clip < 0)] = 0.0
        clipped_increase += np.max(v + G.T @ d_clip) > 1e-9
        d, lam = _box_direction(Hinv, G, v, lam, x, lower, upper)
        theta = np.max(v + G.T @ d)
        assert theta <= 1e-12                         # a decrease, or stationary
        assert not np.any((x <= lower) & (d < 0))     # the box is kept
        free = d != 0
        if not free.any():
            continue
        # the oracle on the face the step chose (the held variables at zero)
        z = cp.Variable(int(free.sum()))
        B = np.linalg.inv(Hinv[np.ix_(free, free)])
        B = 0.5 * (B + B.T)
        prob = cp.Problem(cp.Minimize(cp.max(v + G[free].T @ z) + 0.5 * cp.quad_form(z, B)))
        prob.solve(solver=cp.CLARABEL)
        np.testing.assert_allclose(d[free], z.value, atol=1e-6 * (1 + np.abs(z.value).max()))
    # the case the method is for: clipping the unconstrained step predicts an increase
    assert clipped_increase >= 3


def test_a_step_that_predicts_an_increase_is_reported_stalled_not_stationary(monkeypatch):
    # a failed tangent program (simulated: the step reversed) is no proof of stationarity
    import nonsmooth._optimizer as O
    orig = O._box_direction

    def uphill(*args):
        d, lam = orig(*args)
        return -d, lam
    monkeypatch.setattr(O, "_box_direction", uphill)

    def ev(x, pieces, eps=None, reject=None):
        return O.Evaluation(True, float(x @ x + 1.0), [], [(float(x @ x + 1.0), 2 * x)] if pieces else [])
    out = O.progress_descent(ev, np.ones(3), -10 * np.ones(3), 10 * np.ones(3), maxiter=50)
    assert out["status"] == "stalled" and out["convergence"] is None
    assert "predicts an increase" in out["message"]
