"""Norms against independent oracles: SLICOT (slycot), Lyapunov, grids, analytic values."""

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from h2hinf import (NonFiniteError, DimensionError, UnsupportedSystemError, h2norm, hinf_peaks,
                    hinfnorm)
from h2hinf.kernels import h2_gramians

from h2hinf.models import random_stable

from oracles import grid_max, sigma_max_direct
from conftest import reference_case

slycot = pytest.importorskip("slycot")


def ab13dd(A, B, C, D, tol=1e-10):
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    jobd = "D" if np.any(D) else "Z"
    gpeak, fpeak = slycot.ab13dd("C", "I", "S", jobd, n, m, p, A, np.eye(n), B, C, D, tol)
    return gpeak, fpeak


# -- analytic cases ---------------------------------------------------------------

@pytest.mark.parametrize("a", [1e-3, 0.5, 2.0, 1e4])
def test_first_order_analytic(a):
    # 1/(s+a): H∞ = 1/a at ω = 0; H2² = 1/(2a)
    g, w = hinfnorm(ct.tf([1], [1, a]))
    assert g == pytest.approx(1 / a, rel=1e-12)
    assert w == 0.0
    assert h2norm(ct.tf([1], [1, a])) == pytest.approx(np.sqrt(1 / (2 * a)), rel=1e-12)


def test_underdamped_second_order_analytic():
    # 100/(s²+10s+100): ζ = 0.5, ωn = 10 → peak 1/(2ζ√(1-ζ²)) at ωn√(1-2ζ²)
    g, w = hinfnorm(ct.tf([100], [1, 10, 100]))
    assert g == pytest.approx(1 / (2 * 0.5 * np.sqrt(1 - 0.25)), rel=1e-10)
    assert w == pytest.approx(10 * np.sqrt(0.5), rel=1e-7)


# -- published reference values -----------------------------------------------------

@pytest.mark.parametrize("cid", ["slicot_ab13dd_example", "pyctl_underdamped_linf", "matlab_hinfnorm_doc"])
def test_reference_peak_cases(cid):
    c = reference_case(cid)
    g, w = hinfnorm((c["A"], c["B"], c["C"], c["D"]))
    exp = c["expected"]
    assert g == pytest.approx(exp["norm"], rel=max(c["rtol"], 1e-9))
    # MATLAB's flat peak (3.1623) is only defined to ~1e-4
    assert w == pytest.approx(exp["fpeak"], rel=1e-4 if cid == "matlab_hinfnorm_doc" else 1e-7)


@pytest.mark.parametrize("cid", ["pyctl_G4_hinf"])
def test_reference_hinf_values(cid):
    c = reference_case(cid)
    assert hinfnorm((c["A"], c["B"], c["C"], c["D"]))[0] == pytest.approx(c["expected"], rel=c["rtol"])


@pytest.mark.parametrize("cid", ["pyctl_G4_h2", "pyctl_1st_order_h2"])
def test_reference_h2_values(cid):
    c = reference_case(cid)
    assert h2norm((c["A"], c["B"], c["C"], c["D"])) == pytest.approx(c["expected"], rel=c["rtol"])


def test_unstable_is_inf():
    # MATLAB hinfnorm returns Inf here; python-control's L∞ convention gives 1.0
    c = reference_case("pyctl_unstable_1st_order")
    sys = (c["A"], c["B"], c["C"], c["D"])
    assert hinfnorm(sys)[0] == np.inf
    assert h2norm(sys) == np.inf
    c = reference_case("slicot_ab13bd_example")          # unstable, L2 = 7.93948
    assert h2norm((c["A"], c["B"], c["C"], c["D"])) == np.inf


def test_imaginary_axis_poles_are_inf():
    integ = ct.tf([1], [1, 0])
    osc = ct.tf([1], [1, 0, 4])
    for s in (integ, osc):
        assert hinfnorm(s)[0] == np.inf
        assert h2norm(s) == np.inf


def test_feedthrough_h2_inf_and_static_gains():
    s = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.5]])
    assert h2norm(s) == np.inf
    assert hinfnorm(s)[0] == pytest.approx(1.5)  # |1/(0+1) + 0.5| at ω = 0
    Dm = np.array([[3.0, 4.0], [0.0, 0.0]])
    assert hinfnorm(Dm) == (pytest.approx(5.0), 0.0)
    assert h2norm(Dm) == np.inf
    assert h2norm(np.zeros((2, 2))) == 0.0
    assert hinfnorm(ct.ss([], [], [], [[2.0]]))[0] == pytest.approx(2.0)


def test_feedthrough_dominates_at_infinity():
    # s/(s+1) + 0: sup is 1 at ω → ∞, never attained
    g, w = hinfnorm(ct.tf([1, 0], [1, 1]))
    assert g == pytest.approx(1.0, rel=1e-12)
    assert w == np.inf


def test_bad_input_errors():
    with pytest.raises(UnsupportedSystemError, match="discrete-time"):
        hinfnorm(ct.tf([1], [1, 0.5], dt=0.1))
    with pytest.raises(UnsupportedSystemError, match="discrete-time"):
        h2norm(ct.ss([[0.5]], [[1]], [[1]], [[0]], 0.1))
    with pytest.raises(NonFiniteError, match="NaN or Inf"):
        hinfnorm(([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(DimensionError, match="do not fit"):
        h2norm(([[-1.0]], [[1.0, 2.0]], [[1.0]], [[0.0]]))
    with pytest.raises(UnsupportedSystemError, match="improper"):
        hinfnorm(ct.tf([1, 0, 0], [1, 1]))
    with pytest.raises(UnsupportedSystemError, match="StateSpace"):
        hinfnorm("not a system")
    # the builtin bases hold
    assert issubclass(UnsupportedSystemError, ValueError) and issubclass(NonFiniteError, ValueError)


# -- hypothesis: against SLICOT AB13DD / AB13BD ----------------------------------------

system_params = st.tuples(
    st.integers(0, 2**31 - 1),          # seed
    st.integers(1, 60),                 # n
    st.integers(1, 4), st.integers(1, 4),
    st.sampled_from([1e-6, 1e-4, 1e-2, 0.3]),  # smallest damping ratio
    st.sampled_from([1e-14, 1e-7, 1.0, 1e3]),  # magnitude
    st.booleans(),                      # feedthrough
)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(system_params)
def test_hinf_matches_ab13dd(params):
    seed, n, m, p, zmin, mag, ft = params
    _check_hinfnorm_against_ab13dd(*random_stable(np.random.default_rng(seed), n, m, p, zmin,
                                                  mag, ft))


def _check_hinfnorm_against_ab13dd(A, B, C, D):
    n = A.shape[0]
    ref, wref = ab13dd(A, B, C, D, tol=1e-10)
    g, w = hinfnorm((A, B, C, D), tol=1e-10)
    # 1e-8, or what the data allow near a lightly damped peak: evaluating G(jω) there has
    # condition cond(jωI - A) (5e8 for ζ = 1e-6 at 0.16 rad/s beside 100 rad/s modes,
    # where AB13DD, a dense solve and ours spread by 1.1e-8)
    kappa = np.linalg.cond(1j * wref * np.eye(n) - A) if np.isfinite(wref) else 1.0
    assert g == pytest.approx(ref, rel=max(1e-8, 10 * np.finfo(float).eps * kappa))
    # the returned frequency attains γ (independent dense evaluation, whose own
    # accuracy is limited by cond(jωI - A)·eps near a lightly damped pole)
    if np.isfinite(w):
        acc = 10 * np.finfo(float).eps * np.linalg.cond(1j * w * np.eye(n) - A)
        assert sigma_max_direct(A, B, C, D, w) == pytest.approx(g, rel=max(1e-9, acc))


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(system_params)
def test_level_decision_agrees_with_ab13dd(params):
    """The line search's one-eigenproblem test ‖G‖∞ < level: a verdict is never wrong.

    Levels from 1e-3 below to 1e-3 above the AB13DD norm (its accuracy band
    left out): -1 must mean below, +1 above.  Undecided (0, the caller then
    computes the norm) is allowed near the norm and near lightly damped poles
    (spurious near-imaginary Hamiltonian eigenvalues), not 1e-3 away from a
    norm on a plant with ζ ≥ 1e-2 (at 1.001·‖G‖ a ζ = 1e-4 peak leaves Hamiltonian
    eigenvalues 5e-6 off the axis, inside the crossing tolerance)."""
    from h2hinf.kernels import PreparedSystem, hinf_level_decision
    seed, n, m, p, zmin, mag, ft = params
    A, B, C, D = random_stable(np.random.default_rng(seed), n, m, p, zmin, mag, ft)
    ref, wref = ab13dd(A, B, C, D, tol=1e-10)
    kappa = np.linalg.cond(1j * wref * np.eye(n) - A) if np.isfinite(wref) else 1.0
    band = max(1e-9, 10 * np.finfo(float).eps * kappa)
    for r in (-1e-3, -1e-5, -1e-7, 1e-7, 1e-5, 1e-3):
        if abs(r) <= band:
            continue
        d = hinf_level_decision(PreparedSystem(A, B, C, D), ref * (1 + r))
        assert d != (-1 if r < 0 else 1), (r, d)               # never the wrong verdict
        if abs(r) >= 1e-3 and zmin >= 1e-2:
            assert d == (1 if r < 0 else -1), (r, d)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(system_params)
def test_h2_matches_lyapunov_and_ab13bd(params):
    seed, n, m, p, zmin, mag, _ = params
    A, B, C, D = random_stable(np.random.default_rng(seed), n, m, p, max(zmin, 1e-4), mag, False)
    nu = h2norm((A, B, C, D))
    # controllability Gramian with SciPy (a different route from ours)
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    assert nu == pytest.approx(np.sqrt(np.trace(C @ P @ C.T)), rel=1e-7)
    ref = slycot.ab13bd("C", "H", n, m, p, A, B, C, D)
    assert nu == pytest.approx(ref, rel=1e-8)


def test_hinf_against_dense_grid():
    rng = np.random.default_rng(7)
    for n in (3, 8, 15):
        A, B, C, D = random_stable(rng, n, 2, 3, 0.05, 1.0, True)
        g, w = hinfnorm((A, B, C, D))
        gm = grid_max(A, B, C, D, extra=[w])
        assert gm <= g * (1 + 1e-9)        # nothing on the grid above the norm
        assert gm >= g * (1 - 1e-3)        # and the grid sees the peak


@pytest.mark.parametrize("case", range(6))
def test_active_peaks_are_the_grid_local_maxima(case):
    """hinf_peaks(active_rtol) returns every local maximum of σ_max within active_rtol of
    the norm, as found on a dense grid (ω = 0 counts when σ falls from it).

    Cases 0-2: a/(s+1) + ωn²/(s² + 0.2 ωn s + ωn²), a DC peak and a resonance of nearly
    equal height with a dip between them above the level, so that both sit in one
    super-level interval starting at ω = 0 (as in COMPleib AC12 under static
    feedback, where the piece set held one of the two and the tuner stalled);
    cases 3-5 random."""
    from oracles import sigma_max_direct
    if case < 3:
        a, wn = (4.0, 4.2, 3.8)[case], 10.0
        A = np.array([[-1.0, 0, 0], [0, 0, 1], [0, -wn ** 2, -0.2 * wn]])
        B = np.array([[1.0], [0], [wn ** 2]])
        C = np.array([[a, 1.0, 0]])
        D = np.zeros((1, 1))
        rtol = 0.8
    else:
        A, B, C, D = random_stable(np.random.default_rng(case), 6, 2, 2, 0.05, 1.0, False)
        rtol = 0.5
    info = hinf_peaks((A, B, C, D), active_rtol=rtol)
    w = np.r_[0.0, np.geomspace(1e-4, 1e4, 40000)]
    s = np.array([sigma_max_direct(A, B, C, D, x) for x in w])
    loc = [i for i in range(1, w.size - 1) if s[i] >= s[i - 1] and s[i] > s[i + 1]]
    if s[0] >= s[1]:
        loc.insert(0, 0)
    if case < 3:
        assert len(loc) == 2 and min(s[loc]) >= (1 - rtol) * info.gamma     # the case
    got = [pk.omega for pk in info.peaks]
    for i in loc:
        if s[i] < (1 - rtol) * info.gamma * (1 + 1e-3):
            continue
        assert any(abs(wk - w[i]) <= max(2e-3 * w[i], 1e-6) for wk in got), (w[i], s[i], got)


def test_gramians_solve_their_equations():
    A, B, C, D = random_stable(np.random.default_rng(3), 9, 2, 3, 0.01, 1e-7)
    info = h2_gramians((A, B, C, D), gramians="PQ")
    rP = A @ info.P + info.P @ A.T + B @ B.T
    rQ = A.T @ info.Q + info.Q @ A + C.T @ C
    assert np.linalg.norm(rP) <= 1e-9 * np.linalg.norm(B @ B.T)
    assert np.linalg.norm(rQ) <= 1e-9 * np.linalg.norm(C.T @ C)
    assert info.value ** 2 == pytest.approx(np.trace(C @ info.P @ C.T), rel=1e-8)


def test_peaks_two_equal_peaks():
    # G = diag(g1, g2), two identical resonances at 1 and 10 rad/s scaled to equal height
    z = 0.01
    g1 = ct.tf([1], [1, 2 * z, 1])
    g2 = ct.tf([100], [1, 2 * z * 10, 100])
    G = ct.ss(ct.append(ct.ss(g1), ct.ss(g2)))
    info = hinf_peaks(G, active_rtol=1e-6)
    assert len(info.peaks) == 2
    ws = sorted(p.omega for p in info.peaks)
    assert ws[0] == pytest.approx(np.sqrt(1 - 2 * z * z), rel=1e-6)
    assert ws[1] == pytest.approx(10 * np.sqrt(1 - 2 * z * z), rel=1e-6)
    for pk in info.peaks:
        assert pk.sigma[0] == pytest.approx(info.gamma, rel=1e-6)
        G_w = ct.evalfr(G, 1j * pk.omega)
        # singular vectors reproduce G(jω) v = σ u
        assert np.allclose(G_w @ pk.V[:, 0], pk.sigma[0] * pk.U[:, 0], rtol=1e-8, atol=1e-8 * pk.sigma[0])


def test_peak_hidden_behind_the_feedthrough_bound():
    """A loop whose best initial candidate is σ_max(D) while an interior peak is higher.

    COMPleib AC4 with a static gain (a point the tuner visited): the level set
    starts at γ = (1 + 2 tol)·σ_max(D), where the Hamiltonian holds
    (I - DᵀD/γ²)⁻¹ ≈ 1e9 and its imaginary eigenvalues were lost: the norm
    came out as σ_max(D) = 0.92596, 2.2 % below the peak 0.94653 at 0.41 rad/s.
    """
    from conftest import data_file
    from h2hinf import Hinf, Problem
    from h2hinf.models import load_compleib
    P, info = load_compleib("AC4", path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    K = ct.ss([], [], [], [[-0.2971914392124486, -0.07287628560387002]])
    ch = prob.goal_channels(K)[0]
    A, B, C, D = (np.asarray(M) for M in (ch.A, ch.B, ch.C, ch.D))
    ref, wref = ab13dd(A, B, C, D, tol=1e-10)
    assert ref > 1.02 * np.linalg.norm(D, 2)        # the case: the peak is not at ω = ∞
    g, w = hinfnorm((A, B, C, D), tol=1e-10)
    assert g == pytest.approx(ref, rel=1e-8)
    assert grid_max(A, B, C, D, extra=[w]) <= g * (1 + 1e-9)
    assert prob.evaluate(K)["values"][0] == pytest.approx(ref, rel=1e-8)


def _generic_system(rng):
    """A generic non-normal stable system with D ≠ 0: peaks away from the poles, so that the
    level-set iteration (not the pole-frequency candidates) must find and certify them."""
    n = int(rng.integers(2, 16))
    m, p = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-1, 1)
    A -= (np.max(np.linalg.eigvals(A).real) + 10.0 ** rng.uniform(-2, 0.5)) * np.eye(n)
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * rng.choice([0.0, 0.3, 1.0])
    return A, B, C, D


@pytest.mark.parametrize("seed", range(40))
def test_generic_systems_against_ab13dd_and_a_40_digit_peak(seed):
    """Generic systems: our H∞ equals AB13DD to 1e-8 (a certification level loosened to
    (1 + 2e-3)·lb, or a Hamiltonian without D, leaves norms up to 1e-3 low here), and σ_max at
    the returned frequency, recomputed in 40-digit arithmetic, attains it."""
    A, B, C, D = _generic_system(np.random.default_rng([2026, seed]))
    ref, _ = ab13dd(A, B, C, D, tol=1e-12)
    g, w = hinfnorm((A, B, C, D), tol=1e-10)
    assert g == pytest.approx(ref, rel=1e-8)
    if np.isfinite(w):
        assert sigma_max_exact(A, B, C, D, w) == pytest.approx(g, rel=1e-9)


def sigma_max_exact(A, B, C, D, w, dps=40):
    """σ_max G(jω) of the binary data in ``dps``-digit arithmetic (mpmath)."""
    import mpmath
    ctx = mpmath.MPContext()
    ctx.dps = dps
    n = A.shape[0]
    M = ctx.matrix((1j * w * np.eye(n) - A).tolist())
    X = ctx.matrix(n, B.shape[1])
    for j in range(B.shape[1]):            # (jωI - A)⁻¹ B, column by column
        col = ctx.lu_solve(M, ctx.matrix(B[:, j].tolist()))
        for i in range(n):
            X[i, j] = col[i]
    G = ctx.matrix(C.tolist()) * X + ctx.matrix(D.tolist())
    lam = ctx.eighe(G.H * G, eigvals_only=True)      # σ_max² = λ_max(GᴴG)
    return float(ctx.sqrt(max(ctx.re(x) for x in lam)))


def test_four_hundred_generic_systems_against_ab13dd():
    """The level-set certification matters on a few percent of generic systems: certifying at
    (1 + 2e-3)·lb instead of (1 + 2 tol)·lb left 10 of 400 norms up to 1.06e-3 low."""
    low, unattained = 0.0, 0.0
    for seed in range(400):
        A, B, C, D = _generic_system(np.random.default_rng([7, seed]))
        ref, _ = ab13dd(A, B, C, D, tol=1e-12)
        g, w = hinfnorm((A, B, C, D), tol=1e-10)
        # never below AB13DD; above it only where our γ is attained at our ω (a dense solve):
        # AB13DD then missed the peak (seed 259: 2.0863843 at 369 rad/s, ours 2.0863849 at 523)
        low = max(low, (ref - g) / ref)
        unattained = max(unattained, abs(sigma_max_direct(A, B, C, D, w) - g) / g)
    assert low <= 1e-8
    assert unattained <= 1e-9


def test_riccati_h2_is_invariant_under_measurement_and_control_units():
    # a measurement in metres with a 1e-18 m/√Hz noise (R2 = 1e-36): SciPy's CARE alone
    # returned a non-stabilising filter on such a plant (the ET-LF model, issue 14); the
    # design must equal the one for the same plant in normalised units, and python-control's
    # SLICOT-based h2syn (an independent oracle) on the normalised plant
    import control as ct
    from h2hinf import H2, Problem, riccati_h2
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])        # [w1, w2 | u]
    C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])      # [z1, z2 | y]
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])

    def design(sy, su):
        Cs, Ds = C.copy(), D.copy()
        Cs[2] *= sy
        Ds[2] *= sy
        Bs, Ds2 = B.copy(), Ds.copy()
        Bs[:, 2] *= su
        Ds2[:, 2] *= su
        P = ct.ss(A, Bs, Cs, Ds2)
        prob = Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))
        K = riccati_h2(prob.plant).K
        return prob, K
    prob1, K1 = design(1.0, 1.0)
    prob2, K2 = design(1e-18, 1e6)
    v1 = prob1.evaluate(K1)["values"][0]
    v2 = prob2.evaluate(K2)["values"][0]
    assert prob2.evaluate(K2)["stable"]
    assert v2 == pytest.approx(v1, rel=1e-8)
    Kref = ct.h2syn(ct.ss(A, B, C, D), 1, 1)
    assert prob1.evaluate(Kref)["values"][0] == pytest.approx(v1, rel=1e-6)


def _sv_crossings(A, B, C, D, gamma, w):
    """Frequencies on the grid ``w`` where a singular value of G(jω) crosses γ (numpy's SVD of
    the dense C (jωI − A)⁻¹ B + D, bracketed and refined by bisection)."""
    n = A.shape[0]
    sv = lambda x: np.linalg.svd(C @ np.linalg.solve(1j * x * np.eye(n) - A, B) + D, compute_uv=False)
    s = np.array([sv(x) for x in w]) - gamma
    out = []
    for i in range(s.shape[1]):
        for k in np.nonzero(np.sign(s[:-1, i]) != np.sign(s[1:, i]))[0]:
            lo, hi = w[k], w[k + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if np.sign(sv(mid)[i] - gamma) == np.sign(s[k, i]):
                    lo = mid
                else:
                    hi = mid
            out.append(0.5 * (lo + hi))
    return np.sort(out)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("route", ["hamiltonian", "pencil"])
def test_imaginary_eigenvalues_are_the_singular_value_crossings(seed, route):
    """Both level-set eigenproblems (the Hamiltonian of G/γ, ZDG Lemma 4.7, and the extended
    pencil used where R = I − DᵀD/γ² is ill-conditioned): their imaginary eigenvalues jω are
    exactly the frequencies where a singular value of G(jω) equals γ — against numpy's SVD of
    the dense response on a grid, crossings refined by bisection."""
    from h2hinf.kernels import PreparedSystem
    A, B, C, D = random_stable(np.random.default_rng(500 + seed), 5, 2, 2, 0.05, 1.0, True)
    prep = PreparedSystem(A, B, C, D)
    w = np.logspace(-3, 3, 4000)
    smax = np.array([np.linalg.svd(C @ np.linalg.solve(1j * x * np.eye(5) - A, B) + D,
                                   compute_uv=False)[0] for x in w])
    gamma = 0.5 * (smax.max() + max(np.linalg.norm(D, 2), smax.min()))
    ref = _sv_crossings(A, B, C, D, gamma, w)
    assert ref.size >= 1
    ev = prep.hamiltonian_eigs(gamma) if route == "hamiltonian" else prep.pencil_eigs(gamma)
    im = np.sort(np.abs(ev[np.abs(ev.real) < 1e-8 * np.maximum(1, np.abs(ev))].imag))
    # each crossing appears as ±jω (the spectrum is symmetric about the imaginary axis)
    np.testing.assert_allclose(np.unique(np.round(im, 9)), ref, rtol=1e-7)
    # off the axis the spectrum pairs λ with −λ̄ (Hamiltonian symmetry), finite eigenvalues only
    assert np.all(np.isfinite(ev))
    for lam in ev[np.abs(ev.real) > 1e-6]:
        assert np.min(np.abs(ev + np.conj(lam))) < 1e-6 * max(1, abs(lam))


def test_level_decision_branches_against_direct_evaluations():
    """hinf_level_decision on the cases the random systems never reach, each verdict checked
    against an independent value: empty channels (‖G‖ = 0), an unstable system (‖G‖ = ∞ by
    its eigenvalues), static gains (σ_max(D) by numpy's SVD), levels ≤ 0; the verdict is
    exactly −1, 0 or +1."""
    from h2hinf.kernels import PreparedSystem, hinf_level_decision as dec
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    empty_in = PreparedSystem(A, np.zeros((2, 0)), np.ones((1, 2)), np.zeros((1, 0)))
    empty_out = PreparedSystem(A, np.ones((2, 1)), np.zeros((0, 2)), np.zeros((0, 1)))
    for prep in (empty_in, empty_out):
        assert dec(prep, 1.0) == -1 and dec(prep, 0.0) == 0
    Au = np.array([[0.5, 1.0], [0.0, -2.0]])
    assert np.max(np.linalg.eigvals(Au).real) > 0
    unstable = PreparedSystem(Au, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    for level in (1e-3, 1.0, 1e6):
        assert dec(unstable, level) == 1
    Dst = np.array([[1.0, 2.0], [0.5, -1.0]])
    smax = np.linalg.svd(Dst, compute_uv=False)[0]
    static = PreparedSystem(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), Dst)
    assert dec(static, 1.01 * smax) == -1 and dec(static, 0.99 * smax) == 1
    stable = PreparedSystem(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    g = hinfnorm((A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))[0]
    assert g == pytest.approx(ab13dd(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))[0],
                              rel=1e-9)
    assert dec(stable, 0.0) == 0 and dec(stable, -1.0) == 0
    assert dec(stable, 1.01 * g) == -1 and dec(stable, 0.99 * g) == 1
    for lv in (0.5 * g, 2 * g, 0.0):
        assert dec(stable, lv) in (-1, 0, 1) and type(dec(stable, lv)) is int


def test_empty_channels_aliases_and_infinite_frequency():
    """Cases the random systems never reach, each against a direct value: an empty channel
    (no input or no output) has ‖G‖ = 0 with zero n×n Gramians and no peaks; ``gramians="QP"``
    is ``"PQ"`` (both Gramians against SciPy's Lyapunov solver); σ_max at ω = ∞ is σ_max(D)
    (numpy's SVD), on the stacked small-n path too."""
    from h2hinf.kernels import PreparedSystem
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    for B, C, D in [(np.zeros((2, 0)), np.ones((1, 2)), np.zeros((1, 0))),
                    (np.ones((2, 1)), np.zeros((0, 2)), np.zeros((0, 1)))]:
        info = h2_gramians((A, B, C, D), gramians="PQ")
        assert info.value == 0.0
        for M in (info.P, info.Q):
            assert isinstance(M, np.ndarray) and M.shape == (2, 2) and not np.any(M)
        pk = hinf_peaks((A, B, C, D))
        assert pk.gamma == 0.0 and list(pk.peaks) == [] and pk.stable is True
    B, C = np.array([[1.0], [1.0]]), np.array([[1.0, 0.5]])
    a, b = h2_gramians((A, B, C, np.zeros((1, 1))), gramians="QP"), \
        h2_gramians((A, B, C, np.zeros((1, 1))), gramians="PQ")
    np.testing.assert_allclose(a.P, sla.solve_continuous_lyapunov(A, -B @ B.T), rtol=1e-12)
    np.testing.assert_allclose(a.Q, sla.solve_continuous_lyapunov(A.T, -C.T @ C), rtol=1e-12)
    np.testing.assert_allclose(a.P, b.P) and np.testing.assert_allclose(a.Q, b.Q)
    D = np.array([[0.3, -2.0], [1.0, 0.5]])
    Bm, Cm = np.ones((2, 2)), np.eye(2)
    prep = PreparedSystem(A, Bm, Cm, D)
    s = prep.smax_many([0.0, 1.0, np.inf])
    G0 = Cm @ np.linalg.solve(-A, Bm) + D
    G1 = Cm @ np.linalg.solve(1j * np.eye(2) - A, Bm) + D
    np.testing.assert_allclose(s, [np.linalg.svd(G0, compute_uv=False)[0],
                                   np.linalg.svd(G1, compute_uv=False)[0],
                                   np.linalg.svd(D, compute_uv=False)[0]], rtol=1e-12)


@pytest.mark.parametrize("spread", [1e3, 1e8])
def test_gramians_of_a_badly_scaled_realisation_transform_back(spread):
    """The Gramians are computed after a diagonal state scaling and returned in the caller's
    coordinates: for x = T x', P' = T⁻¹ P T⁻ᵀ and Q' = Tᵀ Q T, against SciPy's Lyapunov solver
    on the well-scaled realisation (the scaling is undone on each side with its own power)."""
    A, B, C, D = random_stable(np.random.default_rng(4), 6, 2, 2, 0.05, 1.0)
    t = np.logspace(-np.log10(spread), np.log10(spread), 6)
    As, Bs, Cs = A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :]
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Q = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    info = h2_gramians((As, Bs, Cs, np.zeros((2, 2))), gramians="PQ")
    assert info.stable is True
    np.testing.assert_allclose(info.P * t[:, None] * t[None, :], P, rtol=1e-8, atol=1e-10 * np.abs(P).max())
    np.testing.assert_allclose(info.Q / t[:, None] / t[None, :], Q, rtol=1e-8, atol=1e-10 * np.abs(Q).max())
    assert info.value == pytest.approx(np.sqrt(np.trace(B.T @ Q @ B)), rel=1e-10)


def test_iterations_count_the_hamiltonian_eigenproblems(monkeypatch):
    """``HinfInfo.iterations`` is documented as the number of Hamiltonian eigenvalue problems
    solved: counted here by wrapping the eigensolver (an empty channel solves none)."""
    from h2hinf.kernels import PreparedSystem
    calls = []
    orig = PreparedSystem.hamiltonian_eigs
    monkeypatch.setattr(PreparedSystem, "hamiltonian_eigs",
                        lambda self, g: calls.append(g) or orig(self, g))
    rng = np.random.default_rng(11)
    for _ in range(6):
        A, B, C, D = random_stable(rng, 6, 2, 2, 1e-2, 1.0, feedthrough=True)
        calls.clear()
        info = hinf_peaks((A, B, C, D), tol=1e-10)
        assert info.iterations == len(calls) >= 2       # the level set, then the active peaks
    calls.clear()
    info = hinf_peaks((np.eye(2) * -1.0, np.zeros((2, 0)), np.ones((1, 2)), np.zeros((1, 0))))
    assert info.iterations == 0 == len(calls)


def test_static_and_empty_systems_return_the_documented_shapes():
    """A static gain (n = 0) and an empty channel, against numpy's SVD of D: the Gramians of
    a static system are 0×0, an unrequested Gramian is None, an empty channel's norm is
    attained at ω = 0, and σ_max of a static gain is σ_max(D) at every frequency."""
    from h2hinf.kernels import PreparedSystem
    E = np.zeros((0, 0))
    D = np.array([[0.3, -2.0], [1.0, 0.5]])
    for Dk, value in [(np.zeros((2, 2)), 0.0), (D, np.inf)]:
        info = h2_gramians((E, np.zeros((0, 2)), np.zeros((2, 0)), Dk), gramians="PQ")
        assert info.value == value and info.stable is True
        assert info.P.shape == info.Q.shape == (0, 0)
    A, B, C = np.array([[-1.0, 2.0], [0.0, -3.0]]), np.ones((2, 2)), np.eye(2)
    only = {"Q": ("P",), "P": ("Q",), "": ("P", "Q")}
    for which, missing in only.items():
        info = h2_gramians((A, B, C, np.zeros((2, 2))), gramians=which)
        assert all(getattr(info, g) is None for g in missing)
    s = np.linalg.svd(D, compute_uv=False)
    pk = hinf_peaks((E, np.zeros((0, 2)), np.zeros((2, 0)), D))
    assert pk.gamma == pytest.approx(s[0], rel=1e-14) and len(pk.peaks) == 1
    np.testing.assert_allclose(pk.peaks[0].sigma, s, rtol=1e-14)
    prep = PreparedSystem(E, np.zeros((0, 2)), np.zeros((2, 0)), D)
    np.testing.assert_allclose(prep.smax_many([0.0, 1.0, 7.5]), s[0], rtol=1e-14)
    empty = (A, np.zeros((2, 0)), np.ones((1, 2)), np.zeros((1, 0)))
    assert hinf_peaks(empty).omega == 0.0 and hinfnorm(empty) == (0.0, 0.0)
    with pytest.raises(ValueError, match="active_rtol"):
        hinf_peaks((A, B, C, D), active_rtol=-0.1)


def test_a_peak_at_infinite_frequency_is_an_active_peak():
    """(s + 1)/(s + 2) rises to its supremum 1 as ω → ∞ (analytic): the peak list holds
    ω = ∞ with σ = σ_max(D) = 1."""
    pk = hinf_peaks(ct.tf([1, 1], [1, 2]))
    assert pk.gamma == pytest.approx(1.0, rel=1e-12)
    assert any(p.omega == np.inf and p.sigma[0] == pytest.approx(1.0, rel=1e-14) for p in pk.peaks)


def test_modal_screen_matches_the_exact_response():
    """Above the dense size (n > 24) the first lower bound is screened through a modal form;
    on a well-conditioned system it is σ_max(G(jω)) itself (dense complex solves)."""
    from h2hinf.kernels import PreparedSystem
    A, B, C, D = random_stable(np.random.default_rng(5), 30, 2, 3, 1e-2, 1.0, feedthrough=True)
    prep = PreparedSystem(A, B, C, D)
    w = np.r_[0.0, np.logspace(-2, 3, 40)]
    approx = prep.screen(w)
    assert approx is not None
    np.testing.assert_allclose(approx, [sigma_max_direct(A, B, C, D, x) for x in w], rtol=1e-8)


@pytest.mark.parametrize("seed", range(12))
def test_large_and_non_normal_systems_against_ab13dd(seed):
    """Above 24 states the peaks are located on the modal form and then evaluated exactly;
    a non-normal realisation (a similarity T = I + c N, N strictly upper triangular, cond(T)
    up to ~1e5) makes the modal form inaccurate, and there the search falls back to exact
    evaluations: the norm is AB13DD's, attained at the returned frequency (issue 36)."""
    rng = np.random.default_rng([36, seed])
    n = int(rng.integers(25, 150))
    A, B, C, D = random_stable(rng, n, 3, 2, 10 ** rng.uniform(-4, -1), 1.0, bool(seed % 2))
    T = np.eye(n) + 10 ** rng.uniform(0, 0.6) * np.triu(rng.standard_normal((n, n)), 1) / np.sqrt(n)
    _check_hinfnorm_against_ab13dd(T @ A @ np.linalg.inv(T), T @ B, C @ np.linalg.inv(T), D)


def _second_order(wr, zeta):
    """ω_n²/(s² + 2ζω_n s + ω_n²) with its |G| peak at ω_r = ω_n √(1 − 2ζ²) (analytic)."""
    wn = wr / np.sqrt(1 - 2 * zeta ** 2)
    return ct.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2]), 1 / (2 * zeta * np.sqrt(1 - zeta ** 2))


@pytest.mark.parametrize("case", ["from_dc", "peak_on_a_sample"])
def test_local_peaks_finds_every_maximum_of_an_interval(case):
    """The peak search inside one super-level interval, against analytic resonance peaks:
    an interval from ω = 0 whose σ(0) is above the level but rises to an interior peak, and a
    sub-decade interval with two peaks, one exactly on the search grid's second sample
    (linspace(1, 4, 16)[1] = 1.2)."""
    from h2hinf.kernels import PreparedSystem
    from h2hinf._norms import _local_peaks
    if case == "from_dc":
        G, h = _second_order(0.45, 0.3)
        lo, hi, expected = 0.0, 0.8, [(h, 0.45)]
    else:
        (g1, h), (g2, _) = _second_order(1.2, 0.05), _second_order(3.0, 0.05)
        G = ct.append(ct.ss(g1), ct.ss(g2))           # σ_max = max(|g1|, |g2|)
        lo, hi, expected = 1.0, 4.0, [(h, 1.2), (h, 3.0)]
    S = ct.ss(G)
    prep = PreparedSystem(*(np.asarray(M, float) for M in (S.A, S.B, S.C, S.D)))
    found = sorted(_local_peaks(prep, lo, hi), key=lambda p: p[1])
    assert len(found) == len(expected)
    for (f, w), (fe, we) in zip(found, expected):
        assert f == pytest.approx(fe, rel=1e-9) and w == pytest.approx(we, rel=1e-4)


def _stiff_lmi_loop(name="ROC4"):
    """COMPleib ROC4 closed by its full-order LMI controller (poles from −5.9e3 to −1.2e-2):
    the Hamiltonian's crossings come out far off the imaginary axis (``_level_set``'s notes);
    NN6's: σ_max within 2e-6 of its peak over two decades, crossings at Re/|λ| = 1.6e-2."""
    import lmi
    from conftest import data_file
    from h2hinf import Hinf, Problem
    from h2hinf.models import load_compleib
    P, info = load_compleib(name, path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    return prob.goal_channels(lmi.synthesize(prob).K)[0]


@pytest.mark.parametrize("case", ["flat_peak_and_a_light_mode", "stiff_lmi_loop",
                                  "flat_band_lmi_loop"])
def test_level_set_checks_nearly_imaginary_crossings(case):
    """Where no Hamiltonian eigenvalue passes the strict on-axis test, the level set evaluates
    between the nearly imaginary ones (Re/|λ| ≤ 0.1) before it certifies: a flat peak
    (ζ = 0.5) beside a lightly damped mode (ζ = 1e-3, small gain) gives four of them; on
    the stiff ROC4 loop a crossing sits at Re/|λ| ≈ 4e-4 and skipping the check certifies a
    value 0.4 % low.  Oracle: SLICOT AB13DD."""
    if case.endswith("lmi_loop"):
        S = _stiff_lmi_loop("ROC4" if case == "stiff_lmi_loop" else "NN6")
    else:
        so = lambda wn, z, k: ct.tf([k * wn ** 2], [1, 2 * z * wn, wn ** 2])
        S = ct.ss(so(1.0, 0.5, 1.0) + so(10.0, 1e-3, 1e-4))
    A, B, C, D = (np.asarray(M, float) for M in (S.A, S.B, S.C, S.D))
    g, w = hinfnorm((A, B, C, D), tol=1e-10)
    ref = ab13dd(A, B, C, D, tol=1e-12)[0]
    assert g == pytest.approx(ref, rel=1e-7)
    # attained at w: the 40-digit value (a double-precision solve of the stiff loop is 2e-9 off)
    assert sigma_max_exact(A, B, C, D, w) == pytest.approx(g, rel=1e-9)


def test_hinf_peaks_reusing_gives_what_hinf_peaks_and_hinfnorm_give():
    """The tuner's entry point: its level-set result passed back as ``known`` gives the peaks
    :func:`hinf_peaks` computes from scratch, and ``value_only`` the norm (AB13DD) with no
    peaks and ``stable`` True; an unstable system is infinite and not stable."""
    from h2hinf.kernels import hinf_peaks_reusing
    rng = np.random.default_rng(17)
    for _ in range(4):
        A, B, C, D = random_stable(rng, 6, 2, 2, 1e-2, 1.0, feedthrough=True)
        val, known = hinf_peaks_reusing((A, B, C, D), 1e-10, 0.0, value_only=True)
        assert val.gamma == pytest.approx(ab13dd(A, B, C, D, tol=1e-12)[0], rel=1e-8)
        assert val.peaks == [] and val.stable is True and val.iterations == known[2]
        again, _ = hinf_peaks_reusing((A, B, C, D), 1e-10, 1e-6, known=known)
        fresh = hinf_peaks((A, B, C, D), tol=1e-10, active_rtol=1e-6)
        assert again.gamma == fresh.gamma and again.omega == fresh.omega
        assert [p.omega for p in again.peaks] == [p.omega for p in fresh.peaks]
    unstable = (np.array([[0.5]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))
    info, known = hinf_peaks_reusing(unstable, 1e-10, 0.0, value_only=True)
    assert info.gamma == np.inf and info.stable is False and known is None


def test_h2norm_of_an_exactly_cancelled_channel_is_zero_without_a_warning():
    # G ≡ 0 (C sees only a mode that B does not reach), hidden by random similarities: the
    # trace rounds to either sign around 0; that is a consistent Gramian, not a stiff system
    # to integrate (the quadrature then warned about its relative error on a zero value)
    import warnings
    from h2hinf import NumericalWarning, h2norm
    rng = np.random.default_rng(5)
    for _ in range(20):
        A = np.diag([-1.0, -2.0, -3.0, -0.5])
        B = np.array([[1.0], [0.5], [0.0], [0.0]])
        C = np.array([[0.0, 0.0, 1.0, -2.0]])
        T = rng.standard_normal((4, 4))
        Ti = np.linalg.inv(T)
        sys = (Ti @ A @ T, Ti @ B, C @ T, np.zeros((1, 1)))
        # the oracle: the response on a grid is rounding only
        w = np.logspace(-3, 3, 61)
        g = max(abs((sys[2] @ np.linalg.solve(1j * x * np.eye(4) - sys[0], sys[1]))[0, 0])
                for x in w)
        scale = np.linalg.norm(sys[1]) * np.linalg.norm(sys[2])
        assert g <= 1e-12 * scale
        with warnings.catch_warnings():
            warnings.simplefilter("error", NumericalWarning)
            assert h2norm(sys) <= 1e-6 * scale
