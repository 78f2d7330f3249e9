"""The public API, each function and option against an oracle the code under test did not produce
(python-control's own LFT, frequency response, DC gain and Hankel values; SLICOT AB13DD/AB13BD;
system-theory identities).  Issue 19's list of untested API."""

import control as ct
import numpy as np
import pytest

slycot = pytest.importorskip("slycot")

import h2hinf  # noqa: E402
import lmi  # noqa: E402
import nonsmooth  # noqa: E402
from h2hinf.models import random_plant
from h2hinf import H2, Hinf, Problem, TunableGain  # noqa: E402
from h2hinf.models import scherer_ex7  # noqa: E402

from conftest import ab13bd, ab13dd  # noqa: E402


def ct_response(sys, w):
    """python-control's frequency response, shape (len(w), p, m)."""
    r = ct.frequency_response(sys, w, squeeze=False).complex
    return np.moveaxis(r, -1, 0)


def stable_sys(seed, n=5, m=2, p=3, D=True):
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Q @ np.diag(rng.uniform(-3, -0.05, n)) @ Q.T + 0.3 * np.triu(rng.standard_normal((n, n)), 1)
    return ct.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                 rng.standard_normal((p, m)) if D else np.zeros((p, m)))


@pytest.mark.parametrize("seed", range(3))
def test_freqresp_matches_python_control(seed):
    G = stable_sys(seed)
    w = np.logspace(-2, 2, 40)
    assert np.allclose(h2hinf.freqresp(G, w), ct_response(G, w), rtol=1e-10, atol=1e-12)
    assert np.allclose(h2hinf.freqresp(G, np.inf)[0], G.D)          # ω = ∞: the feedthrough


@pytest.mark.parametrize("n", [1, 3, 24, 25, 60])
def test_freqresp_at_many_frequencies_is_the_per_frequency_solve(n):
    """freqresp's stacked Hessenberg elimination (every frequency in one array operation per
    step) against python-control's per-frequency solve and the library's own per-frequency
    LAPACK path, with the poles spread over six decades and a frequency at 0, on a pole's
    imaginary part and at ∞, in a random order."""
    from h2hinf._norms import PreparedSystem
    rng = np.random.default_rng(n)
    lam = -(10.0 ** rng.uniform(-3, 3, n))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Q @ np.diag(lam) @ Q.T + 0.1 * np.triu(rng.standard_normal((n, n)), 1)
    G = ct.ss(A, rng.standard_normal((n, 2)), rng.standard_normal((3, n)), rng.standard_normal((3, 2)))
    w = rng.permutation(np.r_[np.logspace(-4, 4, 700), 0.0, abs(lam[0]), np.inf])
    fin = np.isfinite(w)
    got = h2hinf.freqresp(G, w)
    ref = np.array([np.asarray(G(1j * x)).reshape(3, 2) for x in w[fin]])   # (in this order)
    scale = np.abs(ref).max(axis=(1, 2))[:, None, None]      # backward stable: per frequency
    assert np.all(np.abs(got[fin] - ref) <= 1e-11 * scale)
    assert np.array_equal(got[~fin][0], G.D)
    prep = PreparedSystem(*(np.asarray(M, float) for M in (G.A, G.B, G.C, G.D)))
    one = np.array([prep.G(x) for x in w])
    assert np.all(np.abs(got - one) <= 1e-12 * np.abs(one).max(axis=(1, 2))[:, None, None])
    # a chunk size that does not divide the grid
    assert np.allclose(prep.G_many(w, chunk=7), got, rtol=0, atol=1e-13 * np.abs(got).max())


@pytest.mark.parametrize("seed", range(3))
def test_balance_and_scale_states_keep_the_response(seed):
    G = stable_sys(seed)
    A = np.asarray(G.A) * np.logspace(-4, 4, 5)[None, :]             # badly scaled states
    G = ct.ss(A - 5 * np.eye(5), G.B, G.C, G.D)
    d = h2hinf.balance_states(np.asarray(G.A), np.asarray(G.B), np.asarray(G.C))
    assert np.all(np.log2(d) == np.round(np.log2(d)))                # powers of two: exact
    As, Bs, Cs = h2hinf.scale_states(d, np.asarray(G.A), np.asarray(G.B), np.asarray(G.C))
    w = np.logspace(-2, 2, 20)
    assert np.allclose(ct_response(ct.ss(As, Bs, Cs, G.D), w), ct_response(G, w), rtol=1e-9)


def test_stable_unstable_split_is_a_similarity():
    rng = np.random.default_rng(5)
    A = np.diag([-1.0, -2.0, 0.5, 3.0]) + 0.2 * np.triu(rng.standard_normal((4, 4)), 1)
    B, C = rng.standard_normal((4, 2)), rng.standard_normal((2, 4))
    (As, Bs, Cs), (Au, Bu, Cu) = h2hinf.stable_unstable_split(A, B, C)
    assert np.all(np.linalg.eigvals(As).real < 0) and np.all(np.linalg.eigvals(Au).real > 0)
    w = np.logspace(-1, 1, 15)
    whole = ct_response(ct.ss(A, B, C, 0), w)
    parts = ct_response(ct.ss(As, Bs, Cs, 0), w) + ct_response(ct.ss(Au, Bu, Cu, 0), w)
    assert np.allclose(parts, whole, rtol=1e-9)


def test_hankel_singular_values_match_python_control():
    G = stable_sys(7, n=6, D=False)
    s, nunst = h2hinf.hankel_singular_values(G)
    assert nunst == 0
    assert np.allclose(s, ct.hsvd(G), rtol=1e-8)


@pytest.mark.parametrize("seed", [3, 8, 11])
def test_hankel_singular_values_and_balred_do_not_depend_on_the_state_scaling(seed):
    """A badly scaled realisation (states 10^±12 apart, as metres beside volts and a 1e12
    controller gain) of a well-scaled system: the Hankel singular values are invariant, so
    SLICOT's (python-control's ``hsvd``) of the well-scaled one is the reference, down to
    1e-10 of the largest; ``balred`` of either realisation is the same system.  (Computed in
    the given coordinates, the square-root method's σ were noise below ~1e-8 of the largest.)"""
    G = stable_sys(seed, n=8, D=False)
    d = 10.0 ** np.linspace(-12, 12, 8)
    A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
    Gbad = ct.ss(A * d[None, :] / d[:, None], B / d[:, None], C * d[None, :], 0)
    ref = ct.hsvd(G)
    s, _ = h2hinf.hankel_singular_values(Gbad)
    keep = ref > 1e-10 * ref[0]
    assert np.allclose(s[keep], ref[keep], rtol=1e-6)
    w = np.logspace(-2, 2, 200)
    for k in (3, 5):
        Gr, Gr_bad = h2hinf.balred(G, k), h2hinf.balred(Gbad, k)
        assert np.allclose(ct_response(Gr_bad, w), ct_response(Gr, w), rtol=1e-6,
                           atol=1e-9 * np.abs(ct_response(G, w)).max())


@pytest.mark.parametrize("order", [2, 3, 4])
def test_balred_truncation_bound_and_matchdc_gain(order):
    G = stable_sys(11, n=6, D=False)
    hsv = ct.hsvd(G)
    w = np.logspace(-3, 3, 2000)
    for method in ("truncate", "matchdc"):
        Gr = h2hinf.balred(G, order, method=method)
        assert Gr.nstates == order and np.all(np.linalg.eigvals(Gr.A).real < 0)
        err = np.max(np.linalg.norm(ct_response(G, w) - ct_response(Gr, w), ord=2, axis=(1, 2)))
        # the balanced-truncation error bound 2 Σ discarded σ_i (Glover 1984), both methods
        assert err <= 2 * hsv[order:].sum() * (1 + 1e-6)
        if method == "matchdc":
            assert np.allclose(ct.dcgain(Gr), ct.dcgain(G), rtol=1e-8, atol=1e-12)


def test_lft_matrices_and_controller_matrices_match_python_controls_lft():
    rng = np.random.default_rng(2)
    P = random_plant(rng, 4, nw=2, nu=1, nz=2, ny=1)
    P = ct.ss(P.A, P.B, P.C, np.asarray(P.D) + np.pad([[0.3]], ((2, 0), (2, 0))))    # D22 ≠ 0
    K = ct.ss([[-2.0, 1.0], [0.0, -3.0]], [[1.0], [0.5]], [[0.4, -0.2]], [[-0.1]])
    prob = Problem(P, 1, 1, objective=Hinf())
    Ak, Bk, Ck, Dk = h2hinf.controller_matrices(K, 1, 1)
    assert np.array_equal(Ak, K.A) and np.array_equal(Dk, K.D)
    cl = h2hinf.lft_matrices(prob.plant, Ak, Bk, Ck, Dk)
    ref = P.lft(K, nu=1, ny=1)                                       # python-control, u = K y
    w = np.logspace(-2, 2, 30)
    assert np.allclose(ct_response(ct.ss(*cl), w), ct_response(ref, w), rtol=1e-9)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(cl[0])), np.sort_complex(ct.poles(ref)))


def _block_plant(seed):
    """A plant with a gain block v = Δ r in series with the control (r = u, v into the plant)."""
    rng = np.random.default_rng(seed)
    G = random_plant(rng, 3, nw=1, nu=1, nz=2, ny=1)
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    # inputs [w, v, u], outputs [z1, z2, r, y]: the plant is driven by v; r = u
    B3 = np.hstack([B[:, :1], B[:, 1:], np.zeros((3, 1))])
    C3 = np.vstack([C[:2], np.zeros((1, 3)), C[2:]])
    D3 = np.zeros((4, 3))
    D3[:2, :2], D3[3, :2] = D[:2], D[2]
    D3[2, 2] = 1.0
    return ct.ss(A, B3, C3, D3), G


def test_with_blocks_and_goal_responses_match_python_controls_lft():
    P3, G = _block_plant(4)
    gain = TunableGain("k", 1, 2.0, lower=0.1, upper=10.0)
    prob = Problem(P3, 1, 1, objective=Hinf(0, [0, 1], input_weight=3.0, output_weight=[1.0, 0.5]),
                   blocks=[gain])
    fixed = prob.with_blocks([np.array([2.5])])
    # oracle: the plant with its control scaled by the gain, closed by python-control
    ref_plant = ct.ss(G.A, np.hstack([G.B[:, :1], 2.5 * G.B[:, 1:]]), G.C,
                      np.hstack([G.D[:, :1], 2.5 * G.D[:, 1:]]))
    K = ct.ss([[-1.0]], [[1.0]], [[0.5]], [[0.1]])
    w = np.logspace(-2, 2, 25)
    cl = ref_plant.lft(K, nu=1, ny=1)
    assert np.all(ct.poles(cl).real < 0)                 # a stabilising K (AB13DD gives L∞ else)
    wanted = np.diag([1.0, 0.5]) @ ct_response(cl, w)[:, :2, :1] * 3.0
    got = fixed.goal_responses(K, w)[0]
    also = prob.goal_responses(K, w, block_values=[np.array([2.5])])[0]
    assert np.allclose(got, wanted, rtol=1e-9) and np.allclose(also, wanted, rtol=1e-9)
    # and the state-space value agrees with SLICOT on that channel
    assert fixed.evaluate(K)["values"][0] == pytest.approx(
        ab13dd(ct.ss(cl.A, cl.B[:, :1] * 3.0, np.diag([1.0, 0.5]) @ cl.C[:2],
                     np.diag([1.0, 0.5]) @ cl.D[:2, :1] * 3.0)), rel=1e-7)


def test_a_signed_gain_block_tunes_through_zero_and_its_gradient_matches_fd():
    # TunableGain(log=False): a gain that may change sign, tuned linearly
    from nonsmooth._closedloop import ClosedLoopMap, Structure
    P3, _ = _block_plant(6)
    gain = TunableGain("k", 1, 0.5, lower=-5.0, upper=5.0, log=False)
    prob = Problem(P3, 1, 1, objective=H2(0, [0, 1]), blocks=[gain])
    K0 = (np.array([[-1.0]]), np.array([[1.0]]), np.array([[-0.5]]), np.zeros((1, 1)))
    m = ClosedLoopMap(prob, Structure(1, 1, 1, free={"D": np.zeros((1, 1), bool)}), K0)
    x = m.x0()
    cl, aux = m.closed_loop(x)
    v, pieces = m.goal_pieces(0, cl, aux)
    g = pieces[0].grad
    h = 1e-6
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h
        fd = (m.goal_value(0, m.closed_loop(x + e)[0]) - m.goal_value(0, m.closed_loop(x - e)[0])) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-9)
    r = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=150)
    assert r.success and gain.lower <= r.blocks["k"][0] <= gain.upper
    # the value by SLICOT on the closed loop at the tuned gain
    val = ab13bd(prob.with_blocks([r.blocks["k"]]).goal_channels(r.K)[0])
    assert r.values[0] == pytest.approx(val, rel=1e-7)


def test_lmi_with_explicit_regions_disk_and_sector():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    with pytest.warns(DeprecationWarning, match="Sector"):     # Poles(min_damping=...) says it
        r = lmi.synthesize(prob, regions=[lmi.Disk(5.0, 4.9), lmi.Sector(np.pi / 4)])
    assert r.success
    lam = ct.poles(P.lft(r.K, nu=1, ny=1))
    assert np.all(np.abs(lam + 5.0) < 4.9) and np.all(np.abs(np.angle(-lam)) < np.pi / 4)
    assert r.values[0] <= r.bounds[0] and r.values[0] == pytest.approx(
        ab13dd(prob.goal_channels(r.K)[0]), rel=1e-6)


def test_lmi_hinf_objective_with_h2_constraint_and_three_goals():
    P, part = scherer_ex7()
    hinf = Hinf(0, part["hinf_outputs"])
    h2 = H2(0, part["h2_outputs"])
    free = lmi.synthesize(Problem(P, 1, 1, objective=hinf)).values[0]
    h2_alone = lmi.synthesize(Problem(P, 1, 1, objective=h2)).values[0]
    # (z0 ≤ 2·free is met by controllers — 15.2 — but not certifiable with one shared
    # Lyapunov pair: the LMI needs z0 ≥ about 21 here, and Clarabel diverges below)
    prob = Problem(P, 1, 1, objective=hinf,
                   constraints=[H2(0, part["h2_outputs"], bound=1.2 * h2_alone),
                                Hinf(0, part["hinf_outputs"][:1], bound=2.5 * free)])
    r = lmi.synthesize(prob)
    assert r.success
    ch = prob.goal_channels(r.K)
    assert ab13dd(ch[0]) <= r.bounds[0] * (1 + 1e-7)
    assert ab13bd(ch[1]) <= 1.2 * h2_alone * (1 + 1e-7)
    assert ab13dd(ch[2]) <= 2.5 * free * (1 + 1e-7)
    assert r.values[0] >= free * (1 - 1e-6)          # a constrained optimum is no better


def test_lmi_condition_option_keeps_certificates_and_conditions_i_minus_xy():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    plain = lmi.synthesize(prob, retry=False)
    cond = lmi.synthesize(prob, retry=False, condition=True, slack=0.05)
    assert plain.success and cond.success
    # the conditioning solve trades at most the slack for a better-conditioned I - XY
    assert cond.bounds[0] <= plain.bounds[0] * 1.05 * (1 + 1e-6)
    c = np.linalg.cond(np.eye(cond.X.shape[0]) - cond.X @ cond.Y)
    assert c <= np.linalg.cond(np.eye(plain.X.shape[0]) - plain.X @ plain.Y) * (1 + 1e-6)
    assert ab13bd(prob.goal_channels(cond.K)[0]) <= cond.bounds[0] * (1 + 1e-7)


def test_tune_in_parallel_gives_the_serial_result():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    a = nonsmooth.tune(prob, order=1, seed=3, starts=2, maxiter=60, n_jobs=1)
    b = nonsmooth.tune(prob, order=1, seed=3, starts=2, maxiter=60, n_jobs=2)
    assert a.values == b.values and a.best_start == b.best_start
    # the default, n_jobs=None: as many forked processes as usable cores (on Linux)
    c = nonsmooth.tune(prob, order=1, seed=3, starts=2, maxiter=60)
    assert c.values == a.values and c.best_start == a.best_start


def _auto_jobs_in_a_worker(_):
    from nonsmooth._tune import auto_jobs
    return auto_jobs()


def test_the_default_n_jobs_uses_the_idle_cores_but_never_nests(monkeypatch):
    """n_jobs=None: the usable cores on Linux (os.sched_getaffinity) less those other
    processes keep busy (the load average, this process counted out), one process inside a
    worker process (a study's, a design search's): no pool inside a pool."""
    import multiprocessing
    import os
    import sys
    from nonsmooth._tune import auto_jobs
    if sys.platform.startswith("linux"):
        cores = len(os.sched_getaffinity(0))
        monkeypatch.setattr(os, "getloadavg", lambda: (0.3, 0.3, 0.3))    # idle
        assert auto_jobs() == cores
        monkeypatch.setattr(os, "getloadavg", lambda: (1.0 + cores, 0.0, 0.0))  # all busy
        assert auto_jobs() == 1
        monkeypatch.setattr(os, "getloadavg", lambda: (2.2, 0.0, 0.0))    # one busy
        assert auto_jobs() == max(1, cores - 1)
        monkeypatch.undo()
    else:
        assert auto_jobs() == 1
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        assert pool.map(_auto_jobs_in_a_worker, [0]) == [1]


def test_tune_stops_once_three_starts_agree_whatever_n_jobs():
    """issue 36: the default call stops the random starts once three reached the best point;
    the runs it made are the first ones of the full set, so the answer is the full set's
    whenever they contain its best point, and n_jobs does not change it."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    full = nonsmooth.tune(prob, order=1, seed=3, maxiter=60, agree=None)
    a = nonsmooth.tune(prob, order=1, seed=3, maxiter=60, n_jobs=1)
    b = nonsmooth.tune(prob, order=1, seed=3, maxiter=60, n_jobs=2)
    c = nonsmooth.tune(prob, order=1, seed=3, maxiter=60)         # n_jobs=None
    k = len(a.starts)
    assert len(full.starts) == 8 and 3 <= k < 8
    assert f"the other {8 - k} were not run (agree=3)" in a.message
    assert [s["f"] for s in a.starts] == [s["f"] for s in full.starts[:k]]
    best = min(s["f"] for s in a.starts)
    assert sum(s["f"] <= best * (1 + 1e-4) for s in a.starts) == 3
    # the full set's best is the same point (1e-4), scored by SLICOT for both controllers
    assert ab13dd(prob.goal_channels(a.K)[0]) <= ab13dd(prob.goal_channels(full.K)[0]) * (1 + 1e-4)
    assert b.values == a.values and len(b.starts) == k and b.best_start == a.best_start
    assert c.values == a.values and len(c.starts) == k and c.best_start == a.best_start


def test_tune_pads_a_statespace_start_to_a_higher_order():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    K1 = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=100).K   # any order-1 start
    r = nonsmooth.tune(prob, order=3, start=K1, maxiter=100)
    assert r.K.nstates == 3 and r.success
    # never worse than its start (both scored by SLICOT)
    assert ab13dd(prob.goal_channels(r.K)[0]) <= ab13dd(prob.goal_channels(K1)[0]) * (1 + 1e-6)


def test_a_block_on_the_measurement_path_matches_python_controls_lft():
    # r = y_raw = C2 x + D21 w (the block sees the states), y = v: closing v = Δ r scales the
    # measurement; every product of the block closing is exercised (a block in series with
    # the control, r = u, leaves its C-side terms at zero)
    rng = np.random.default_rng(8)
    G = random_plant(rng, 3, nw=2, nu=1, nz=2, ny=1)
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    # inputs [w1, w2, v, u], outputs [z1, z2, r, y]
    B4 = np.hstack([B[:, :2], np.zeros((3, 1)), B[:, 2:]])
    C4 = np.vstack([C[:2], C[2:], np.zeros((1, 3))])
    D4 = np.zeros((4, 4))
    D4[:2, :2], D4[:2, 3] = D[:2, :2], D[:2, 2]
    D4[2, :2], D4[2, 3] = D[2, :2], D[2, 2]
    D4[3, 2] = 1.0
    gain = TunableGain("s", 1, 1.0, lower=0.1, upper=10.0)
    prob = Problem(ct.ss(A, B4, C4, D4), 1, 1, objective=Hinf(), blocks=[gain])
    k = 1.7
    ref_plant = ct.ss(A, B, np.vstack([C[:2], k * C[2:]]), np.vstack([D[:2], k * D[2:]]))
    K = ct.ss([[-1.0]], [[1.0]], [[0.3]], [[0.05]])
    w = np.logspace(-2, 2, 25)
    cl = ref_plant.lft(K, nu=1, ny=1)
    got = prob.goal_responses(K, w, block_values=[np.array([k])])[0]
    assert np.allclose(got, ct_response(cl, w), rtol=1e-9, atol=1e-12)
    fixed = prob.with_blocks([np.array([k])]).plant
    assert np.allclose(ct_response(ct.ss(fixed.A, fixed.B, fixed.C, fixed.D), w),
                       ct_response(ref_plant, w), rtol=1e-9, atol=1e-12)


def test_lft_with_d22_and_more_controls_than_measurements_matches_python_control():
    rng = np.random.default_rng(9)
    P = random_plant(rng, 4, nw=2, nu=2, nz=3, ny=1)
    D = np.asarray(P.D).copy()
    D[3:, 2:] = [[0.2, -0.4]]                                        # D22 ≠ 0, 1×2
    P = ct.ss(P.A, P.B, P.C, D)
    K = ct.ss([[-2.0]], [[1.0]], [[0.3], [-0.2]], [[0.1], [0.05]])   # 2 controls, 1 measurement
    prob = Problem(P, 1, 2, objective=Hinf())
    cl = h2hinf.lft_matrices(prob.plant, *h2hinf.controller_matrices(K, 2, 1))
    w = np.logspace(-2, 2, 30)
    assert np.allclose(ct_response(ct.ss(*cl), w), ct_response(P.lft(K, nu=2, ny=1), w), rtol=1e-9)


@pytest.mark.parametrize("d11, d22", [(0.3, 0.7), (0.7, 0.3), (2.9, 1.7), (0.61, 0.13)])
def test_an_exactly_cancelled_h2_feedthrough_is_zero_not_rounding(d11, d22):
    # Dk = -d11/(1 - d11 d22) cancels D_cl = d11 + Dk/(1 - d22 Dk) exactly; computed through
    # the loop inverse it leaves ~1e-16, which would make the H2 norm infinite: the closed
    # loop's one rounding rule (clean_feedthrough) zeroes it.  Oracle: AB13BD on
    # python-control's LFT with that residue removed.
    dk = -d11 / (1 - d11 * d22)
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[d11, 1.0], [1.0, d22]])
    K = ct.ss([[-2.0]], [[1.0]], [[0.5]], [[dk]])
    ref = P.lft(K, nu=1, ny=1)
    assert abs(float(np.asarray(ref.D)[0, 0])) < 1e-15
    value = Problem(P, 1, 1, objective=H2()).evaluate(K)["values"][0]
    assert value == pytest.approx(ab13bd(ct.ss(ref.A, ref.B, ref.C, 0.0)), rel=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_reduce_controller_obeys_the_small_gain_theorem_and_keeps_the_minimal_loop(seed):
    """reduce_controller: wherever SLICOT's ‖(K_r − K)(I − G K)⁻¹ G‖∞ < 1, python-control's
    closed loop with K_r is stable (Anderson–Liu); at K's own order the loop is K's; the
    weighted truncation never keeps more states than asked."""
    rng = np.random.default_rng(100 + seed)
    P = random_plant(rng, 8, nw=2, nu=1, nz=2, ny=1)
    prob = Problem(P, 1, 1, objective=H2())
    K = h2hinf.riccati_h2(prob.plant, [0, 1], [0, 1]).K              # LQG, 8 states
    G = P[2, 2]
    W = ct.feedback(G, K, sign=1)                                    # (I - G K)^-1 G, u = K y
    full = h2hinf.reduce_controller(prob, K, 8)
    w = np.logspace(-2, 2, 7)
    np.testing.assert_allclose(ct_response(full, w), ct_response(K, w), rtol=1e-9)
    checked = 0
    for k in range(1, 8):
        Kr = h2hinf.reduce_controller(prob, K, k)
        assert Kr.nstates <= k
        if ab13dd((Kr - K) * W) < 1:
            checked += 1
            assert np.max(P.lft(Kr, nu=1, ny=1).poles().real) < 0
    assert checked >= 1


@pytest.mark.parametrize("seed", range(3))
def test_reduce_controller_is_enns_weighted_truncation(seed):
    """Against an independent Enns truncation: the weight by python-control's feedback, the
    Gramians by SLICOT (control.gram), square-root balancing; same transfer function."""
    rng = np.random.default_rng(200 + seed)
    P = random_plant(rng, 6, nw=2, nu=1, nz=2, ny=1)
    prob = Problem(P, 1, 1, objective=H2())
    K = h2hinf.riccati_h2(prob.plant, [0, 1], [0, 1]).K
    if np.max(K.poles().real) >= 0:
        pytest.skip("unstable LQG controller: the reference below handles stable ones")
    W = ct.feedback(P[2, 2], K, sign=1)
    Ak, Bk, Ck, Dk = (np.asarray(M) for M in (K.A, K.B, K.C, K.D))
    Aw, Bw, Cw, Dw = (np.asarray(M) for M in (W.A, W.B, W.C, W.D))
    nk, nw = Ak.shape[0], Aw.shape[0]
    cascade = ct.ss(np.block([[Ak, Bk @ Cw], [np.zeros((nw, nk)), Aw]]), np.vstack([Bk @ Dw, Bw]),
                    np.hstack([Ck, Dk @ Cw]), Dk @ Dw)
    Pg = np.asarray(ct.gram(cascade, "c"))[:nk, :nk]
    Qg = np.asarray(ct.gram(K, "o"))
    Lp, Lq = np.linalg.cholesky(Pg), np.linalg.cholesky(Qg)
    U, s, Vt = np.linalg.svd(Lq.T @ Lp)
    w = np.logspace(-2, 2, 9)
    for k in (2, 4):
        if s[k - 1] < 1.5 * s[k]:
            continue                              # a near tie: the truncation is not unique
        sk = s[:k] ** -0.5
        Tl, Tr = (sk[:, None] * U[:, :k].T) @ Lq.T, Lp @ Vt[:k].T * sk[None, :]
        ref = ct.ss(Tl @ Ak @ Tr, Tl @ Bk, Ck @ Tr, Dk)
        Kr = h2hinf.reduce_controller(prob, K, k)
        np.testing.assert_allclose(ct_response(Kr, w), ct_response(ref, w), rtol=1e-6, atol=1e-9)


def test_lmi_scale_options_change_coordinates_not_the_answer():
    """obj_scale, max_norm and a (goals, coupling) margin pair: each a change of the SDP's
    coordinates or a tightening, so the verified H∞ optimum of Scherer Ex. 7 (9.508, SB10AD on
    python-control's hinfsyn) is met within 0.1 % by each, every certificate ≥ SLICOT's value,
    and a tightening never certifies below the default."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    ch = P[part["hinf_outputs"] + [P.noutputs - 1], [0, P.ninputs - 1]]
    gam = ct.hinfsyn(ch, 1, 1)[2]                       # SB10AD's γ on the same channel
    base = lmi.synthesize(prob)
    runs = {"obj_scale x10": lmi.synthesize(prob, obj_scale=10 * gam),
            "obj_scale /10": lmi.synthesize(prob, obj_scale=gam / 10),
            "max_norm 1e4": lmi.synthesize(prob, max_norm=1e4),
            "margin pair": lmi.synthesize(prob, margin=(1e-6, 1e-3))}
    for name, r in {"default": base, **runs}.items():
        value = ab13dd(prob.goal_channels(r.K)[0])
        assert r.success, name
        assert value <= r.bounds[0] * (1 + 1e-9), name
        assert value <= gam * 1.001, name
    assert runs["margin pair"].bounds[0] >= base.bounds[0] * (1 - 1e-3)
    assert runs["max_norm 1e4"].bounds[0] >= base.bounds[0] * (1 - 1e-3)


def test_tune_tol_and_eps_options():
    """A tighter stationarity tolerance and a larger activity threshold eps still end verified,
    each value the one SLICOT computes on python-control's closed loop.  (Not asserted: that
    tol=1e-10 ends at or below the default -- it stalls at 9.603 where tol=1e-7 reaches 9.5136,
    because the default's stationarity test also restarts the quasi-Newton model; see the
    session-8 note.)"""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    a = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=100)
    b = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=150, tol=1e-10)
    c = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=100, eps=0.3)
    for r in (a, b, c):
        assert r.success
        assert ab13dd(P.lft(r.K, nu=1, ny=1)[part["hinf_outputs"], 0]) == \
            pytest.approx(r.values[0], rel=1e-6)
    assert c.values[0] <= a.values[0] * 1.01


@pytest.mark.parametrize("seed", range(3))
def test_export_controller_matches_python_controls_tustin_and_zeros(seed):
    """zpk against python-control's zeros/poles/DC gain; the sections of each channel against
    python-control's prewarped Tustin discretisation (its own frequency response); exact at the
    prewarping frequency."""
    K = ct.ss(stable_sys(300 + seed, n=4, m=1, p=2, D=True))
    fs, wp = 1000.0, 7.0
    ex = h2hinf.export_controller(K, fs, prewarp=wp)
    ref = ct.c2d(K, 1 / fs, method="tustin", prewarp_frequency=wp)
    w = np.logspace(-2, np.log10(0.9 * np.pi * fs), 30)
    from scipy.signal import sosfreqz
    assert len(ex.channels) == 2
    for c in ex.channels:
        i = c["output"]
        z, p, k = c["zpk"]
        for mine, theirs, tol in ((p, ct.poles(K[i, 0]), 1e-9), (z, ct.zeros(K[i, 0]), 1e-7)):
            assert len(mine) == len(theirs)
            # each root has its partner (conjugate pairs sort in either order)
            dist = np.abs(np.asarray(mine)[:, None] - np.asarray(theirs)[None, :]).min(axis=1)
            assert np.all(dist <= tol * np.maximum(1.0, np.abs(mine)))
        dc = k * np.prod(-z) / np.prod(-p)
        assert dc.real == pytest.approx(ct.dcgain(K[i, 0]), rel=1e-9)
        _, h = sosfreqz(c["sos"], worN=w / fs)
        np.testing.assert_allclose(h, np.squeeze(ref[i, 0](np.exp(1j * w / fs))), rtol=1e-8)
        _, hp = sosfreqz(c["sos"], worN=[wp / fs])
        assert hp[0] == pytest.approx(np.squeeze(K[i, 0](1j * wp)), rel=1e-10)
    with pytest.raises(h2hinf.ArgumentError):
        h2hinf.export_controller(K, fs, prewarp=4 * fs)


def test_transfer_functions_are_realised_the_same_with_or_without_slycot():
    # ct.ss(tf) takes SLICOT's TD04AD when slycot is installed (as in the test extra) and SciPy
    # otherwise; the two realisations' rounding moved the ET-LF design by one order between the
    # README's figures command and the tests. The library's realisation is SciPy's, always.
    import scipy.signal as sig

    from h2hinf import as_abcd
    from h2hinf.models import ETLFParams, wdac
    num, den = [2.0, 3.0, 1.0], [1.0, 4.0, 6.0, 4.0]
    A, B, C, D = as_abcd(ct.tf(num, den))
    ref = sig.tf2ss(num, den)
    for M, R in zip((A, B, C, D), ref):
        assert np.array_equal(M, R)
    # the ET-LF DAC weight: a cascade of SciPy realisations (its A is exactly the same)
    W = wdac(ETLFParams())
    notch = sig.tf2ss([1, 0, 0], [1, np.sqrt(2) * 2 * np.pi * ETLFParams().wdac["f0"],
                                  (2 * np.pi * ETLFParams().wdac["f0"]) ** 2])
    assert np.array_equal(W.A[:2, :2], notch[0])


def test_tune_strictly_proper_holds_dk_at_zero_as_the_equivalent_mask_does():
    """``strictly_proper=True`` is the mask ``{"D": False}`` from the start with D zeroed:
    the same run, to the bit; D_K is exactly zero; the achieved norm is SLICOT's."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    K1 = nonsmooth.tune(prob, order=1, seed=0, starts=2, maxiter=60).K
    assert np.abs(K1.D).max() > 0                    # a start with a feedthrough
    r = nonsmooth.tune(prob, order=1, start=K1, maxiter=60, strictly_proper=True)
    K0 = ct.ss(K1.A, K1.B, K1.C, np.zeros_like(K1.D))
    m = nonsmooth.tune(prob, order=1, start=K0, maxiter=60, structure={"D": False})
    assert np.all(np.asarray(r.K.D) == 0.0) and r.values == m.values
    assert r.values[0] == pytest.approx(ab13dd(prob.goal_channels(r.K)[0]), rel=1e-6)
    with pytest.raises(h2hinf.ArgumentError, match="PIDF"):
        nonsmooth.tune(prob, start=nonsmooth.PIDF(Kp=1.0), strictly_proper=True)


def test_every_public_name_is_in_the_reference():
    """issue 35: 41 public names were missing from docs/api.rst (Goal, the statuses,
    UnsupportedSystemError, lmi.regions_of, ...): each name of each package's __all__ is an
    autosummary entry or named as a literal there."""
    import re
    from pathlib import Path
    import h2hinf.models
    import h2hinf.models.etlf_design
    import h2hinf.typing
    import lmi
    import nonsmooth
    txt = (Path(__file__).resolve().parents[1] / "docs" / "api.rst").read_text()
    entries = set(re.findall(r"^\s+([A-Za-z_][\w.]*)\s*$", txt, re.M))
    literals = set(re.findall(r"``(?:[\w.]*\.)?([A-Za-z_]\w*)``", txt))
    missing = [f"{m.__name__}.{n}" for m in (h2hinf, lmi, nonsmooth, h2hinf.models,
                                              h2hinf.kernels, h2hinf.models.etlf_design,
                                              h2hinf.typing)
               for n in m.__all__ if n not in entries and n not in literals]
    assert not missing, missing


def test_the_user_namespace_holds_no_building_block_and_the_old_names_warn():
    """issue 34: h2hinf's namespace is the user API; the building blocks the method packages
    share are h2hinf.kernels (documented apart), and the 0.2 names still resolve, warning."""
    import ast
    from pathlib import Path
    import h2hinf.kernels as kernels
    assert not set(kernels.__all__) & set(h2hinf.__all__)
    assert "zpk" not in h2hinf.__all__ and "zpkdata" in h2hinf.__all__
    for name in kernels.__all__ + ["zpk"]:
        with pytest.warns(DeprecationWarning, match="deprecated"):
            obj = getattr(h2hinf, name)
        assert obj is (h2hinf.zpkdata if name == "zpk" else getattr(kernels, name))
    # no library module reaches a building block through the user namespace (or a warning
    # would fire in every user's session)
    root = Path(__file__).resolve().parents[1]
    for pkg in ("h2hinf", "lmi", "nonsmooth", "compare", "paper_figures"):
        for f in (root / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module == "h2hinf":
                    bad = {a.name for a in node.names} & (set(kernels.__all__) | {"zpk"})
                    assert not bad, (str(f), bad)


def _imported_modules(path):
    """The top-level names of every module that ``path`` imports (at any depth of the file)."""
    import ast
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_the_import_graph_keeps_studies_oracles_and_gpl_code_out_of_the_library():
    """issue 34: no library module imports the studies (compare) or slycot (GPL, a test
    oracle); of the tests, only the studies' own test modules import compare, and the
    oracles the tests use live in tests/oracles.py."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    for pkg in ("h2hinf", "lmi", "nonsmooth"):
        for f in (root / pkg).rglob("*.py"):
            bad = _imported_modules(f) & {"compare", "paper_figures", "slycot", "oracles", "tests"}
            assert not bad, (str(f.relative_to(root)), bad)
    assert not _imported_modules(root / "paper_figures" / "__main__.py") & {"slycot"}
    studies_tests = {"test_compare.py", "test_reliability.py", "test_reliability_round3.py"}
    users = {f.name for f in (root / "tests").glob("*.py") if "compare" in _imported_modules(f)}
    assert users <= studies_tests, users - studies_tests


def test_the_public_api_is_annotated():
    """issue 34: every parameter and the return of each public function (and class
    constructor) of h2hinf, lmi and nonsmooth carries a type annotation; `python -m mypy`
    (in .ci/run) checks them against the bodies."""
    import inspect
    import lmi
    import nonsmooth
    missing = []
    for m in (h2hinf, lmi, nonsmooth):
        for n in m.__all__:
            o = getattr(m, n)
            if inspect.isclass(o):
                if issubclass(o, (Exception, Warning)) or "__init__" not in vars(o):
                    continue        # exceptions, dict-based results: no constructor of their own
                f, label = o.__init__, f"{m.__name__}.{n}.__init__"
            elif inspect.isfunction(o):
                f, label = o, f"{m.__name__}.{n}"
            else:
                continue
            sig = inspect.signature(f)
            missing += [f"{label}({p})" for p in sig.parameters
                        if p != "self" and sig.parameters[p].annotation is inspect.Parameter.empty]
            if sig.return_annotation is inspect.Signature.empty:
                missing.append(f"{label} -> ?")
    assert not missing, missing
