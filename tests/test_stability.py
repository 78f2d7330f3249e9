"""The one stability test (h2hinf.is_stable / is_hurwitz) and what depends on it.

Oracles: exact rational Routh–Hurwitz on the characteristic polynomial of the
(floating-point, hence rational) matrix, computed by Faddeev–LeVerrier in
``fractions.Fraction``; analytic norms of stiff systems.
"""

from fractions import Fraction

import control as ct
import numpy as np
import pytest

from h2hinf import Hinf, Problem, balred, h2norm, hinfnorm, is_stable


def _charpoly_exact(A):
    """Coefficients ``[1, c1, …, cn]`` of det(sI - A), exactly (Faddeev–LeVerrier)."""
    n = A.shape[0]
    M = [[Fraction(float(x)) for x in row] for row in A]

    def mul(X, Y):
        return [[sum(X[i][k] * Y[k][j] for k in range(n)) for j in range(n)] for i in range(n)]

    c, Mk = [Fraction(1)], [[Fraction(0)] * n for _ in range(n)]
    for k in range(1, n + 1):
        AM = mul(M, Mk)
        Mk = [[AM[i][j] + (c[-1] if i == j else 0) for j in range(n)] for i in range(n)]
        c.append(-sum(mul(M, Mk)[i][i] for i in range(n)) / k)
    return c


def _routh_hurwitz_exact(c):
    """All roots of the polynomial with coefficients ``c`` (leading first) in Re s < 0."""
    if any(x <= 0 for x in c):
        return False
    rows = [c[0::2], c[1::2]]
    for _ in range(len(c) - 2):
        a, b = rows[-2], rows[-1]
        new = [(b[0] * (a[j + 1] if j + 1 < len(a) else 0) - a[0] * (b[j + 1] if j + 1 < len(b) else 0))
               / b[0] for j in range(max(len(a) - 1, 1))]
        if new[0] <= 0:
            return False
        rows.append(new)
    return True


def test_exact_oracle_sanity():
    assert _routh_hurwitz_exact(_charpoly_exact(np.diag([-1.0, -2.0, -3.0])))
    assert not _routh_hurwitz_exact(_charpoly_exact(np.array([[0.0, 1.0], [-1.0, 0.0]])))
    assert not _routh_hurwitz_exact(_charpoly_exact(np.array([[0.1, 1.0], [-1.0, 0.1]])))


def test_stiff_stable_systems_have_finite_norms():
    """A margin relative to ‖A‖ called these unstable (norm inf)."""
    A, B, C, D = np.diag([-1e-10, -1e6]), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))
    assert is_stable((A, B, C, D))
    assert hinfnorm((A, B, C, D))[0] == pytest.approx(1e10 + 1e-6, rel=1e-9)
    # H2² = 1/(2e-10) + 2/(1e6 + 1e-10) + 1/(2e6)
    assert h2norm((A, B, C, D)) == pytest.approx(np.sqrt(5e9 + 2 / (1e6 + 1e-10) + 5e-7), rel=1e-9)
    # a 0.0116 Hz pendulum with Q = 1e6 beside a 1e8 rad/s pole
    w0, zeta = 2 * np.pi * 0.0116, 1 / 2e6
    A = np.zeros((3, 3))
    A[:2, :2] = [[0.0, 1.0], [-w0 * w0, -2 * zeta * w0]]
    A[2, 2] = -1e8
    B, C = np.array([[0.0], [1.0], [1.0]]), np.array([[1.0, 0.0, 1.0]])
    assert is_stable((A, B, C, np.zeros((1, 1))))
    g, w = hinfnorm((A, B, C, np.zeros((1, 1))))
    # peak of the resonance 1/(w0² 2ζ) at ≈ w0, plus 1e-8 from the fast pole
    assert g == pytest.approx(1 / (w0 ** 2 * 2 * zeta * np.sqrt(1 - zeta ** 2)), rel=1e-6)


def test_integrator_and_marginal_modes_are_unstable():
    assert not is_stable((np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))))
    A = np.array([[0.0, 1.0], [-1e-6, 0.0]])                    # undamped, slow
    assert not is_stable((A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))
    assert hinfnorm((A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))[0] == np.inf


def test_ill_conditioned_loop_against_exact_routh_hurwitz():
    """python-control's hinfsyn controller for robust_siso design 2 (a pole at -1.9e9): double
    precision eig puts a closed-loop pole at +3.7; the exact Routh–Hurwitz test says stable."""
    from h2hinf.models import robust_siso_design2
    P = robust_siso_design2()
    K, _, _, _ = ct.hinfsyn(P, 1, 1)
    Acl = np.asarray(Problem(P, 1, 1, objective=Hinf()).closed_loop(K).A)
    exact = _routh_hurwitz_exact(_charpoly_exact(Acl))
    assert exact
    assert is_stable((Acl, np.zeros((Acl.shape[0], 1)), np.zeros((1, Acl.shape[0])), np.zeros((1, 1))))


@pytest.mark.parametrize("seed", range(6))
def test_random_matrices_agree_with_exact_routh_hurwitz(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    # eigenvalues near the axis and a spread of scales
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 3, (n, 1))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.choice([-1e-6, 1e-6])) * np.eye(n)
    assert is_stable((A, np.zeros((n, 1)), np.zeros((1, n)), np.zeros((1, 1)))) == \
        _routh_hurwitz_exact(_charpoly_exact(A))


@pytest.mark.parametrize("seed", range(12))
def test_the_h2_norms_schur_certificate_against_exact_routh_hurwitz(seed):
    """Issue 36: h2norm decides stability by a Lyapunov certificate on the Schur form its
    Gramian solves on (h2hinf._stability.schur_lyapunov_certificate), before any
    eigendecomposition: True only where the exact test says stable, and the norm finite
    exactly where it is (poles 1e-6 and 1e-9 of the axis, scales 1e-3 to 1e3)."""
    import scipy.linalg as sla
    from h2hinf._stability import schur_lyapunov_certificate
    rng = np.random.default_rng([36, seed])
    n = int(rng.integers(2, 7))
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 3, (n, 1))
    shift = rng.choice([-1e-6, 1e-6, -1e-9, 1e-9, -1.0])
    A -= (np.max(np.linalg.eigvals(A).real) + shift) * np.eye(n)
    exact = _routh_hurwitz_exact(_charpoly_exact(A))
    cert = schur_lyapunov_certificate(A, sla.schur(A.T, output="real"))
    assert exact or not cert
    B, C = rng.standard_normal((n, 2)), rng.standard_normal((2, n))
    assert np.isfinite(h2norm((A, B, C, np.zeros((2, 2))))) == exact


@pytest.mark.parametrize("seed", range(10))
def test_balred_keeps_stable_systems_stable_at_every_order(seed):
    """Orders above the minimal one kept rounding-level Hankel singular values and returned
    unstable models (the ET-LF Riccati controller, orders 21–40)."""
    rng = np.random.default_rng(seed)
    from h2hinf.models import random_stable
    n = int(rng.integers(3, 10))
    A, B, C, D = random_stable(rng, n, 1, 2)
    # three uncontrollable modes make the realisation non-minimal
    A2 = np.block([[A, np.zeros((n, 3))], [np.zeros((3, n)), -np.diag(rng.uniform(0.1, 10, 3))]])
    B2, C2 = np.vstack([B, np.zeros((3, 1))]), np.hstack([C, rng.standard_normal((2, 3))])
    w = np.logspace(-2, 3, 200)
    full = ct.ss(A2, B2, C2, D).frequency_response(w).frdata
    for k in range(1, n + 4):
        r = balred((A2, B2, C2, D), k)
        assert r.nstates <= k
        assert is_stable(r)
        assert _routh_hurwitz_exact(_charpoly_exact(np.asarray(r.A)))
        if k >= n:      # the minimal order: the same system
            red = r.frequency_response(w).frdata
            assert np.max(np.abs(red - full)) <= 1e-6 * np.max(np.abs(full))
