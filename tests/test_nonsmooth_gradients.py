"""Gradients of the non-smooth tuner's goals against finite differences."""

import control as ct
import numpy as np
import pytest

import lmi
from h2hinf import H2, Hinf, Problem, TunableGain
from nonsmooth._closedloop import ClosedLoopMap, Structure

from h2hinf.models import random_plant


def fd(f, x, d, h=1e-6):
    """Central difference of f along d."""
    return (f(x + h * d) - f(x - h * d)) / (2 * h)


def one_sided(f, x, d, h=1e-7):
    return (f(x + h * d) - f(x)) / h


def stabilised_problem(seed, order, kind, blocks=False, weighted=False):
    rng = np.random.default_rng(seed)
    P = random_plant(rng, 4, nw=2, nu=1, nz=2, ny=1)
    # goal weights enter the gradient map on both sides (dropping the input weight from the
    # H2 gradient left it off by a factor 4.2 while every unweighted test passed)
    wts = dict(input_weight=[2.0, 0.5], output_weight=[3.0, 0.7]) if weighted else {}
    goal = H2(**wts) if kind == "H2" else Hinf(**wts)
    prob = Problem(P, 1, 1, objective=goal)
    # any stabilising start will do; the H2-optimal one is robust to perturbation and
    # does not equalise H∞ peaks
    K = lmi.synthesize(Problem(P, 1, 1, objective=H2())).K
    return prob, K, rng


def full_order_map(prob, K, order, rng):
    from h2hinf import balred
    Kr = balred(K, order) if order < K.nstates else K
    Kr = ct.ss(Kr.A, Kr.B, Kr.C, Kr.D)
    free = None
    if prob.goals[0].kind == "H2":     # keep Dk = 0 so the H2 channel stays strictly proper
        free = {"D": np.zeros((prob.ncon, prob.nmeas), bool)}
    st = Structure(order, prob.ncon, prob.nmeas, free=free)
    return ClosedLoopMap(prob, st, (Kr.A, Kr.B, Kr.C, Kr.D))


@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("kind", ["H2", "Hinf"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_goal_gradient_matches_finite_differences(kind, seed, weighted):
    prob, K, rng = stabilised_problem(seed, 4, kind, weighted=weighted)
    m = full_order_map(prob, K, K.nstates, rng)
    # move off the optimum (where H∞ peaks equalise) to a stable point with a simple peak
    step = 0.02
    for _ in range(50):
        x = m.x0() * (1 + step * rng.standard_normal(m.dim))
        step /= 1.5
        cl, aux = m.closed_loop(x)
        if np.max(np.linalg.eigvals(cl[0]).real) < 0:
            break
    assert np.max(np.linalg.eigvals(cl[0]).real) < 0

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)

    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-9, tol=1e-13)
    assert val == pytest.approx(f(x), rel=1e-9)
    assert len(pieces) == 1 and pieces[0].goal == 0  # a simple peak here; goal 0's piece
    g = pieces[0].grad
    for _ in range(3):
        d = rng.standard_normal(x.size)
        d /= np.linalg.norm(d)
        assert g @ d == pytest.approx(fd(f, x, d), rel=2e-4, abs=1e-7 * np.linalg.norm(g))
    # and coordinate by coordinate: the feedthrough entries are scaled ~1e-3 of the rest
    # (x = entries / their scale), so a random direction hides an error in them (mutmut:
    # the output weight divided instead of multiplied in the D-part of the lift survived)
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = 1.0
        assert g[i] == pytest.approx(fd(f, x, e), rel=1e-4, abs=1e-6 * np.linalg.norm(g))


@pytest.mark.parametrize("log", [True, False])
def test_block_gradient_with_copies_and_log_parameter(log):
    # a gain block appearing twice (inside the loop and in an open-loop channel), tuned in
    # log10 θ or in θ itself (TunableGain(log=False))
    rng = np.random.default_rng(5)
    n = 3
    A = -np.diag([1.0, 2.0, 3.0]) + 0.3 * rng.standard_normal((n, n))
    # inputs [w, v1, v2, u]; outputs [z1, z2, r1, r2, y]
    B = np.column_stack([rng.standard_normal(n), rng.standard_normal(n), np.zeros(n), np.zeros(n)])
    C = np.vstack([rng.standard_normal(n), np.zeros(n), np.zeros(n), np.zeros(n), rng.standard_normal(n)])
    D = np.zeros((5, 4))
    D[1, 2] = 1.0      # z2 = v2 (open-loop copy of the gain acting on w)
    D[2, 3] = 1.0      # r1 = u  (the gain in series with the controller)
    D[3, 0] = 1.0      # r2 = w
    D[4, 0] = 0.1      # y = C x + 0.1 w
    P = ct.ss(A, B, C, D)
    Ka = TunableGain("Ka", size=1, initial=0.7, copies=2, log=log)
    prob = Problem(P, 1, 1, objective=Hinf(0, [0, 1]), blocks=[Ka])
    st = Structure(1, 1, 1)
    m = ClosedLoopMap(prob, st, ([[-1.0]], [[0.5]], [[0.3]], [[0.2]]))
    x = m.x0()
    assert x[-1] == pytest.approx(np.log10(0.7) if log else 0.7)
    assert m.unpack(x)[1][0] == pytest.approx([0.7])
    cl, aux = m.closed_loop(x)

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)

    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-9, tol=1e-13)
    g = pieces[0].grad
    e = np.zeros_like(x)
    e[-1] = 1.0
    assert g[-1] == pytest.approx(fd(f, x, e), rel=1e-4)
    for _ in range(3):
        d = rng.standard_normal(x.size)
        assert g @ d == pytest.approx(fd(f, x, d), rel=1e-4)
    # the closed loop with the block matches Problem.evaluate at the same values
    K, blocks = m.unpack(x)
    Kss = ct.ss(K["A"], K["B"], K["C"], K["D"])
    assert prob.evaluate(Kss, block_values=blocks)["values"][0] == pytest.approx(val, rel=1e-9)


def _static_gain_map(G, u_to, dk):
    """The map of a static gain D_K = dk on the plant w (2) → z (2) through the 2×2 ``G``,
    the control added to the outputs ``u_to``, y = G's first output (unit parameter scale)."""
    A, Bw, Cz = G.A, G.B, G.C
    n = A.shape[0]
    D = np.zeros((3, 3))
    D[list(u_to), 2] = 1.0
    P = ct.ss(A, np.hstack([Bw, np.zeros((n, 1))]), np.vstack([Cz, Cz[:1]]), D)
    one = {"A": np.ones((0, 0)), "B": np.ones((0, 1)), "C": np.ones((1, 0)), "D": np.ones((1, 1))}
    return ClosedLoopMap(Problem(P, 1, 1, objective=Hinf()), Structure(0, 1, 1),
                         (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[dk]]), scale=one)


def test_two_equal_peaks_directional_derivative():
    # G = diag(g1, g2) with equal resonance peaks: the H∞ norm is a max of two
    # smooth branches; its one-sided directional derivative is max_i g_i·d.
    z = 0.05
    g1 = ct.ss(ct.tf([1], [1, 2 * z, 1]))
    g2 = ct.ss(ct.tf([100], [1, 2 * z * 10, 100]))
    m = _static_gain_map(ct.append(g1, g2), u_to=(0, 1), dk=1e-9)
    x = np.zeros(1)
    cl, aux = m.closed_loop(x)
    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-6, tol=1e-13)
    assert len(pieces) == 2
    assert abs(pieces[0].omega - pieces[1].omega) > 1

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)

    for d in (np.array([1.0]), np.array([-1.0])):
        expected = max(p.grad @ d for p in pieces)
        assert one_sided(f, x, d, h=1e-6) == pytest.approx(expected, rel=1e-3, abs=1e-6)
    # the kink: the branches' slopes differ (≈ peak height vs 0)
    slopes = sorted(p.grad[0] for p in pieces)
    assert slopes[1] - slopes[0] > 1.0


def test_spectral_abscissa_gradient():
    prob, K, rng = stabilised_problem(3, 4, "Hinf")
    m = full_order_map(prob, K, K.nstates, rng)
    x = m.x0()
    cl, aux = m.closed_loop(x)
    a, pieces = m.abscissa_pieces(cl, aux)
    assert pieces and all(p.goal == -1 for p in pieces)      # the closed-loop poles' index

    def f(xx):
        return float(np.max(np.linalg.eigvals(m.closed_loop(xx)[0][0]).real))

    g = pieces[0].grad
    for _ in range(3):
        d = rng.standard_normal(x.size)
        d /= np.linalg.norm(d)
        # a complex pair gives two pieces with equal value and gradient
        assert g @ d == pytest.approx(fd(f, x, d, h=1e-7), rel=1e-4, abs=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_line_search_shortcuts_change_no_decision(seed):
    """The savings of the evaluator are exact: reusing the level set of a value-only
    call gives the same pieces as a fresh call, and the line search's early verdicts
    (σ_max at the last peaks, the Hamiltonian at the threshold) reject only points whose
    full evaluation is above the threshold and accept only points at or below it."""
    from h2hinf import hinf_peaks
    from nonsmooth._tune import _GoalEvaluator
    prob, K, rng = stabilised_problem(seed, 2, "Hinf")
    cmap = full_order_map(prob, K, 2, rng)
    x0 = cmap.x0()
    obj = _GoalEvaluator(cmap, 0.1, None)
    obj(x0, True)                                   # records the peaks of the current point
    fresh = _GoalEvaluator(cmap, 0.1, None)
    rejected = accepted = 0
    for k in range(30):
        y = x0 + 10.0 ** rng.uniform(-4, -0.5) * rng.standard_normal(x0.size)
        full = obj(y, False)
        if not full.ok:
            continue
        # reuse: the pieces after a value-only call equal those of a fresh evaluator
        a, b = obj(y, True), fresh(y, True)
        assert a.f == b.f
        assert [v for v, _ in a.f_pieces] == [v for v, _ in b.f_pieces]
        for (_, ga), (_, gb) in zip(a.f_pieces, b.f_pieces):
            np.testing.assert_array_equal(ga, gb)
        obj(x0, True)
        # early verdicts: rejection only where the full value is above the threshold,
        # acceptance (one Hamiltonian eigenproblem at f_max) only where it is at or below
        for f_max in (full.f * (1 - 1e-3), full.f * (1 - 1e-6), full.f * (1 + 1e-6),
                      full.f * (1 + 1e-3), full.f * 2):
            E = obj(y, False, reject=(f_max, np.inf))
            assert not (E.rejected and E.accepted)
            if E.rejected:
                rejected += 1
                assert full.f > f_max
            if E.accepted:
                accepted += 1
                assert full.f <= f_max
        # and the value-only path is the norm (tighter tolerance, fresh computation)
        gam = hinf_peaks(cmap.channel(0, cmap.closed_loop(y)[0]), tol=1e-10).gamma
        assert full.f == pytest.approx(gam, rel=1e-7)
    assert rejected > 0 and accepted > 0            # the shortcuts were exercised


@pytest.mark.parametrize("seed", range(4))
def test_tangent_qp_matches_an_interior_point_solver(seed):
    """The dual tangent program max_λ∈Δ λᵀv - ½λᵀMλ against Clarabel (via CVXPY).

    Piece sets like the optimiser's: more pieces than parameters (M singular),
    duplicated pieces, gradients over twelve decades, a zero linear term."""
    import cvxpy as cp

    from nonsmooth._optimizer import _simplex_qp
    rng = np.random.default_rng(seed)
    for trial in range(40):
        m, n = int(rng.integers(2, 30)), int(rng.integers(1, 10))
        G = rng.standard_normal((n, m)) * 10.0 ** rng.uniform(-6, 6)
        if trial % 4 == 0:
            G[:, : m // 2] = G[:, :1]
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        H = Q @ np.diag(10.0 ** rng.uniform(-8, 2, n)) @ Q.T
        M, v = G.T @ H @ G, rng.standard_normal(m) * 10.0 ** rng.uniform(-6, 3)
        if trial % 5 == 0:
            v[:] = 0.0
        lam = _simplex_qp(M, v)
        assert np.all(lam >= 0) and lam.sum() == pytest.approx(1.0, abs=1e-12)
        sc = max(np.max(np.abs(np.diag(M))), np.max(np.abs(v)))
        x = cp.Variable(m)
        ref = cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(M / sc)) - v / sc @ x),
                         [x >= 0, cp.sum(x) == 1])
        ref.solve(solver="CLARABEL")
        ours = 0.5 * lam @ (M / sc) @ lam - v / sc @ lam
        assert ours <= ref.value + 1e-7


def test_tangent_qp_is_scale_invariant_and_does_not_overflow():
    """Gradients near 1e170 (the spectral abscissa beside a defective eigenvalue, COMPleib
    ROC7's warm start): GᵀG would overflow; the program is invariant under (M, v) → (M, v)/c,
    so the multipliers are those of the same problem scaled to unit size."""
    from nonsmooth._optimizer import _simplex_qp, _tangent_qp
    rng = np.random.default_rng(5)
    G = rng.standard_normal((4, 3))
    v = np.array([0.0, -0.3, -0.1])
    H = np.diag([1.0, 2.0, 0.5, 1e-3])
    ref = _simplex_qp(G.T @ H @ G, v)
    with np.errstate(all="raise"):
        big = _tangent_qp(H, 1e170 * G, v * 1e300)     # v would scale as G², 1e340: overflow
    # v·1e300 against G·1e170 is the same program as v·1e-40 against G: ~ the v = 0 one
    np.testing.assert_allclose(big, _simplex_qp(G.T @ H @ G, 1e-40 * v), atol=1e-9)
    np.testing.assert_allclose(_tangent_qp(H, G, v), ref, atol=1e-9)


def test_tangent_qp_with_a_constant_piece_matches_an_interior_point_solver():
    """A piece whose gradient vanishes (a constraint the variables do not move, 7e-26
    against 9e3 on the ET-LF loop) beside informative ones: the dual optimum puts a small
    weight on the steep objective piece and predicts a decrease θ ≈ v_const (< 0).  Scaled
    by its own ‖g‖ the constant piece took all the weight (θ = 0: a false 'converged')."""
    import cvxpy as cp

    from nonsmooth._optimizer import _tangent_qp
    rng = np.random.default_rng(3)
    n = 12
    G = np.column_stack([9e3 * rng.standard_normal(n) / np.sqrt(n), rng.standard_normal(n),
                         600 * rng.standard_normal(n) / np.sqrt(n), 7e-26 * rng.standard_normal(n)])
    v = np.array([0.0, -0.02, -0.41, -0.49])
    H = 7.9 * np.eye(n)
    lam = _tangent_qp(H, G, v)
    d = -H @ G @ lam
    theta = np.max(v + G.T @ d)
    # the primal tangent program, min_d max_i(v_i + g_iᵀd) + ½dᵀBd, by Clarabel (epigraph form)
    dv, t = cp.Variable(n), cp.Variable()
    ref = cp.Problem(cp.Minimize(t + 0.5 / 7.9 * cp.sum_squares(dv)), [t >= v + G.T @ dv])
    ref.solve(solver="CLARABEL")
    ours = theta + 0.5 / 7.9 * d @ d
    assert ours == pytest.approx(ref.value, abs=1e-4)      # the optimum is -0.487
    assert theta < -0.01


def test_h2_objective_gradient_on_the_etlf_loop_matches_finite_differences():
    """The seed's H2 objective (mirror motion, ~1e-20 of the upper stages' variance in the
    Gramian) at the Riccati controller balanced to its minimal 15 states (every truncation
    below is unstable; on the earlier platform fit: 18 of 23 states): without refinement of the Lyapunov
    solutions its value jittered by 1e-4 relative between neighbouring points and its
    gradient was off by 2× against central differences (|g| 44 against 4.75).  Checked
    against finite differences and against a dense frequency grid of the same channel."""
    from conftest import data_file

    from h2hinf.models.etlf_design import _riccati_start
    from h2hinf import balred, freqresp
    from h2hinf.models import ETLFParams, etlf_problem
    p = ETLFParams(eps=1e-15, platform_model="corners")
    E = etlf_problem(p, path=data_file("gwinc0.6.2_seismic_models.json"))
    Ka = np.array(p.Ka_nominal) * 0.905
    K = balred(_riccati_start(E, Ka)[0], 15)
    st = Structure(15, 3, 1, free={"D": np.zeros((3, 1), bool)})
    m = ClosedLoopMap(E.problem, st, (K.A, K.B, K.C, K.D), block0=[Ka])
    x = m.x0()
    cl, aux = m.closed_loop(x)
    assert np.max(np.linalg.eigvals(cl[0]).real) < 0
    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-9, tol=1e-13)
    A, B, C, D = m.channel(0, cl)
    f = np.unique(np.r_[np.logspace(-5, 4, 60000), np.logspace(-2, 1, 60000)])
    S = np.sum(np.abs(freqresp(ct.ss(A, B, C, D), 2 * np.pi * f)) ** 2, axis=(1, 2))
    assert val == pytest.approx(np.sqrt(2 * np.trapezoid(S, f)), rel=1e-5)
    g = pieces[0].grad
    # the value is rounding-noisy at ~6e-9 relative and strongly curved (the Riccati
    # controller's slow poles at the disturbance filter's zeros, −0.0028 ± 0.0067j, sit near
    # the axis: along a random direction a step of 1e-4 already crosses it, and that slope,
    # ~1e-4·|g|, drowns in the noise).  The reference slopes are least-squares quartics
    # through 33 points on ±4e-6, not one difference quotient, along g itself (a slope of
    # |g|: a wrong block of g shows there) and along g's three largest coordinates
    ts = np.linspace(-4e-6, 4e-6, 33)
    for d in [g / np.linalg.norm(g)] + [np.eye(x.size)[i] for i in np.argsort(-np.abs(g))[:3]]:
        v = [m.goal_value(0, m.closed_loop(x + t * d)[0], tol=1e-13) for t in ts]
        ref = np.polyfit(ts, v, 4)[-2]
        assert g @ d == pytest.approx(ref, rel=0.03, abs=1e-3 * np.linalg.norm(g))


@pytest.mark.parametrize("which", ["damping", "frequency"])
@pytest.mark.parametrize("seed", [3, 4])
def test_pole_region_gradients_match_finite_differences(which, seed):
    # the damping (ζ_min − ζ) and frequency (|λ|/ω_max − 1) constraints of h2hinf.Poles
    from nonsmooth._tune import _damping_phi, _frequency_phi
    prob, K, rng = stabilised_problem(seed, 4, "Hinf")
    m = full_order_map(prob, K, K.nstates, rng)
    x = m.x0()
    phi = _damping_phi(0.6) if which == "damping" else _frequency_phi(5.0)
    cl, aux = m.closed_loop(x)
    top, pieces = m.pole_pieces(cl, aux, phi)

    def f(xx):
        lam = np.linalg.eigvals(m.closed_loop(xx)[0][0])
        return float(np.max(phi(lam)[0]))

    assert top == pytest.approx(f(x), rel=1e-9, abs=1e-12)
    g = pieces[0].grad
    for _ in range(3):
        d = rng.standard_normal(x.size)
        d /= np.linalg.norm(d)
        assert g @ d == pytest.approx(fd(f, x, d, h=1e-7), rel=1e-4, abs=1e-8)


@pytest.mark.parametrize("which", ["decay", "damping", "frequency"])
@pytest.mark.parametrize("seed", [3, 5])
def test_controller_pole_gradients_match_finite_differences(which, seed):
    # h2hinf.Problem(controller_poles=...): φ over eig(A_K), gradient in the free A_K entries
    # only (a mask fixes some; B, C, D and the other entries get zero)
    from nonsmooth._tune import _damping_phi, _decay_phi, _frequency_phi
    prob, K, rng = stabilised_problem(seed, 4, "Hinf")
    k = K.nstates
    maskA = rng.random((k, k)) < 0.7
    st = Structure(k, prob.ncon, prob.nmeas, free={"A": maskA})
    m = ClosedLoopMap(prob, st, (K.A, K.B, K.C, K.D))
    x = m.x0()
    phi = {"decay": _decay_phi(0.3), "damping": _damping_phi(0.6),
           "frequency": _frequency_phi(5.0)}[which]

    def f(xx):
        return float(np.max(phi(np.linalg.eigvals(m.unpack(xx)[0]["A"]))[0]))

    top, pieces = m.controller_pole_pieces(m.unpack(x)[0]["A"], phi)
    assert top == pytest.approx(f(x), rel=1e-9, abs=1e-12)
    g = pieces[0].grad
    assert np.all(g[int(maskA.sum()):] == 0)
    for _ in range(3):
        d = rng.standard_normal(x.size)
        d /= np.linalg.norm(d)
        assert g @ d == pytest.approx(fd(f, x, d, h=1e-7), rel=1e-4, abs=1e-8)


def test_structure_masks_accept_flags_and_0_1_and_name_bad_shapes():
    """Structure: a 0/1 integer mask is the boolean one, a scalar flag covers its matrix, a
    mask of the wrong shape is a DimensionError that names the matrix and both shapes, other
    values an ArgumentError; the free count is the number of True entries."""
    from h2hinf import ArgumentError, DimensionError
    a = Structure(2, 1, 3, free={"A": np.array([[1, 0], [0, 1]]), "D": False})
    b = Structure(2, 1, 3, free={"A": np.eye(2, dtype=bool), "D": np.zeros((1, 3), bool)})
    for key in "ABCD":
        assert a.masks[key].dtype == bool and np.array_equal(a.masks[key], b.masks[key])
    assert a.nfree == 2 + 2 * 3 + 1 * 2 + 0 == b.nfree
    with pytest.raises(DimensionError, match=r"mask B has shape \(3, 2\); expected \(2, 3\)"):
        Structure(2, 1, 3, free={"B": np.ones((3, 2), bool)})
    with pytest.raises(ArgumentError, match="mask C must be boolean"):
        Structure(2, 1, 3, free={"C": np.array([[0.5, 1.0]])})


@pytest.mark.parametrize("block", ["real+", "real-", "imag+", "imag-", "diag"])
def test_repeated_singular_value_directions_give_the_one_sided_derivative(block):
    """At a repeated σ_max the directions of ``_directions`` (the octahedron's vertices) reach
    the one-sided directional derivative λ_max(Herm(U₁* dG V₁)) for these perturbations, whose
    maximising multiplier is a vertex — against a forward difference of numpy's σ_max."""
    from nonsmooth._pieces import _directions
    rng = np.random.default_rng(3)
    U, _ = np.linalg.qr(rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)))
    V, _ = np.linalg.qr(rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)))
    sig = np.array([2.0, 2.0, 0.7])
    G = U @ np.diag(sig) @ V.conj().T
    M = {"real+": [[0, 1], [1, 0]], "real-": [[0, -1], [-1, 0]], "imag+": [[0, -1j], [1j, 0]],
         "imag-": [[0, 1j], [-1j, 0]], "diag": [[0.3, 0], [0, -0.5]]}[block]
    Mfull = np.zeros((3, 3), complex)
    Mfull[:2, :2] = M
    dG = U @ Mfull @ V.conj().T
    dirs = _directions(sig, 1e-8)
    assert all(abs(np.linalg.norm(y) - 1) < 1e-12 for y, _ in dirs)
    assert all(v == pytest.approx(2.0) for y, v in dirs if np.count_nonzero(y[:2]) == 2)
    best = max(np.real(np.vdot(y, Mfull @ y)) for y, _ in dirs)
    t = 1e-7
    fd = (np.linalg.svd(G + t * dG, compute_uv=False)[0] - 2.0) / t
    assert best == pytest.approx(fd, abs=1e-5)
    assert best == pytest.approx(np.linalg.eigvalsh(0.5 * (np.array(M) + np.array(M).conj().T))[-1],
                                 abs=1e-12)


def test_hinf_gradient_with_the_peak_at_infinite_frequency():
    """A static controller on a plant whose closed-loop H∞ norm is its feedthrough
    σ_max(D11 + D12 D_K D21) (ω = ∞): the piece is at ω = ∞, names its goal, and its
    gradient matches central differences of the goal value."""
    A = np.array([[-1.0, 0.2], [0.0, -2.0]])
    # the dynamics lower |G| below |D_cl| at every finite ω (DC term of the opposite sign), and
    # the controller enters through the feedthrough alone (B2 = 0, C2 = 0; A is Hurwitz)
    B1, B2 = -0.05 * np.ones((2, 1)), np.zeros((2, 1))
    C1, C2 = 0.05 * np.ones((1, 2)), np.zeros((1, 2))
    P = ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.array([[1.0, 0.8], [0.6, 0.0]]))
    prob = Problem(P, 1, 1, objective=Hinf())
    m = ClosedLoopMap(prob, Structure(0, 1, 1), (np.zeros((0, 0)), np.zeros((0, 1)),
                                                 np.zeros((1, 0)), np.array([[0.3]])))
    x = m.x0()
    cl, aux = m.closed_loop(x)
    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-9, tol=1e-13)
    Dcl = 1.0 + 0.8 * 0.3 * 0.6
    assert val == pytest.approx(abs(Dcl), rel=1e-12)
    assert len(pieces) == 1 and np.isinf(pieces[0].omega) and pieces[0].goal == 0

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)
    d = np.ones(x.size)
    assert pieces[0].grad @ d == pytest.approx(fd(f, x, d), rel=1e-6)
    # every plant mode is fixed (B2 = 0, C2 = 0) and the controller is static: no pole to
    # place, so the pole constraint is empty (it raised a ValueError in the tuner before)
    top, poles = m.pole_pieces(cl, aux, lambda lam: (lam.real, np.ones(lam.size), np.zeros(lam.size)))
    assert top == -np.inf and poles == []
    import nonsmooth
    r = nonsmooth.tune(prob, order=0, start=ct.ss([], [], [], [[0.3]]), maxiter=20)
    assert r.success and r.values[0] < abs(Dcl)


def test_movable_pole_gradient_with_a_fixed_mode_matches_finite_differences():
    """A disturbance-filter state (pole −0.5, driven by w, uncontrollable from u) is a fixed
    mode: the abscissa is over the movable poles eig(L A_cl R) and its gradient, mapped back
    through the projection (G_A = Lᵀ G_M Rᵀ), matches central differences of the movable
    poles' abscissa (numpy's eigenvalues), and the fixed pole stays put."""
    rng = np.random.default_rng(11)
    G = random_plant(rng, 3, nw=1, nu=1, nz=1, ny=1)
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    # states [x (3), x_f]: ẋ_f = −0.5 x_f + w, ẋ = A x + b_f x_f + B2 u; inputs [w, u], outputs [z, y]
    bf = rng.standard_normal((3, 1))
    Af = np.block([[A, bf], [np.zeros((1, 3)), -0.5 * np.ones((1, 1))]])
    Bf = np.vstack([np.hstack([np.zeros((3, 1)), B[:, 1:]]), [[1.0, 0.0]]])
    Cf = np.hstack([C, np.zeros((2, 1))])
    prob = Problem(ct.ss(Af, Bf, Cf, D), 1, 1, objective=H2())
    K = lmi.synthesize(Problem(G, 1, 1, objective=H2())).K
    st = Structure(K.nstates, 1, 1, free={"D": np.zeros((1, 1), bool)})
    m = ClosedLoopMap(prob, st, (K.A, K.B, K.C, K.D))
    assert m.movable_projection is not None
    x = m.x0() * (1 + 0.01 * rng.standard_normal(m.dim))
    cl, aux = m.closed_loop(x)
    lam_all = np.linalg.eigvals(cl[0])
    assert np.min(np.abs(lam_all + 0.5)) < 1e-9                      # the fixed pole
    mov = m.movable_poles(cl[0])
    assert mov.size == lam_all.size - 1 and np.min(np.abs(mov + 0.5)) > 1e-6
    top, pieces = m.abscissa_pieces(cl, aux)
    assert top == pytest.approx(np.max(mov.real), rel=1e-12)
    assert len(pieces) == 1 and pieces[0].value == pytest.approx(top, rel=1e-12)

    def f(xx):
        return float(np.max(m.movable_poles(m.closed_loop(xx)[0][0]).real))
    for _ in range(3):
        d = rng.standard_normal(x.size)
        d /= np.linalg.norm(d)
        assert pieces[0].grad @ d == pytest.approx(fd(f, x, d), rel=1e-4, abs=1e-8)


def test_hinf_gradient_of_a_goal_on_some_of_the_inputs_matches_finite_differences():
    """An H∞ goal on one of two disturbance inputs, with the controller's feedthrough free
    (D_cl = D12 D_K D21 ≠ 0 enters the peak): the feedthrough partial is lifted into the
    goal's input column only — coordinate by coordinate against central differences."""
    rng = np.random.default_rng(21)
    P = random_plant(rng, 4, nw=2, nu=1, nz=2, ny=1)
    D = np.array(P.D)
    D[2, 0] = 0.8                        # D21 = [0.8, 1]: both inputs reach the measurement
    P = ct.ss(P.A, P.B, P.C, D)
    K = lmi.synthesize(Problem(P, 1, 1, objective=H2())).K
    prob = Problem(P, 1, 1, objective=Hinf(inputs=[0], outputs=[0, 1], input_weight=[1.7]))
    m = ClosedLoopMap(prob, Structure(K.nstates, 1, 1), (K.A, K.B, K.C, K.D + 0.3))
    x = m.x0()
    cl, aux = m.closed_loop(x)
    assert np.max(np.linalg.eigvals(cl[0]).real) < 0

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)
    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-9, tol=1e-13)
    assert len(pieces) == 1 and pieces[0].goal == 0
    g = pieces[0].grad
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = 1.0
        assert g[i] == pytest.approx(fd(f, x, e), rel=1e-4, abs=1e-7 * np.linalg.norm(g))


def test_a_repeated_peak_gives_the_octahedron_pieces_and_the_one_sided_derivative():
    """G = diag(g, g) (the same resonance twice): σ_max is repeated at the peak, so the H∞
    goal has the two singular-vector pieces and the four combinations of ``_directions``;
    the control acts on the first output only, so the one-sided directional derivative (a
    forward difference) is the largest piece's slope.  (Each crossing of the level counted
    as a peak of its own before: 18 pieces for one peak.)"""
    g = ct.ss(ct.tf([1], [1, 0.1, 1]))
    m = _static_gain_map(ct.append(g, g), u_to=(0,), dk=0.0)
    x = np.zeros(1)
    cl, aux = m.closed_loop(x)
    val, pieces = m.goal_pieces(0, cl, aux, active_rtol=1e-6, tol=1e-13)
    assert len(pieces) == 2 + 4 and all(p.goal == 0 for p in pieces)

    def f(xx):
        return m.goal_value(0, m.closed_loop(xx)[0], tol=1e-13)
    for d in (np.array([1.0]), np.array([-1.0])):
        assert one_sided(f, x, d, h=1e-7) == pytest.approx(max(p.grad @ d for p in pieces),
                                                           rel=1e-4, abs=1e-6)


def test_directions_use_a_gap_relative_to_the_largest_singular_value():
    """Two singular values coalesce when σ_a − σ_b ≤ gap·σ_1: the same relative spacing gives
    the same directions at any scale of G."""
    from nonsmooth._pieces import _directions
    for scale in (1e-3, 1.0, 1e3):
        assert len(_directions(scale * np.array([1.0, 1 - 5e-9]), 1e-8)) == 2 + 4
        assert len(_directions(scale * np.array([1.0, 1 - 2e-8]), 1e-8)) == 2


def test_structure_names_unknown_keys_negative_orders_and_non_numeric_masks():
    from h2hinf import ArgumentError, DimensionError
    with pytest.raises(ArgumentError, match=r"unknown key\(s\) \['E'\]; the masks are keyed "
                                            r"'A', 'B', 'C', 'D'$"):
        Structure(1, 1, 1, free={"E": True})
    with pytest.raises(ArgumentError, match=r"got float64 values \[0.5 1.5 2.5 3.5\]$"):
        Structure(5, 1, 1, free={"B": np.array([[0.5], [1.5], [2.5], [3.5], [4.5]])})
    with pytest.raises(DimensionError, match="non-negative integer; got -1"):
        Structure(-1, 1, 1)
    with pytest.raises(ArgumentError, match="mask A must be boolean"):
        Structure(1, 1, 1, free={"A": np.array([[1]], dtype=object)})
