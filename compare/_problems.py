"""Seeded problem generators for tests and comparison studies.

They use ``numpy.random.Generator`` only (no global seed) and nothing of the
code under test.
"""

import numpy as np


def random_stable(rng, n, m, p, zeta_min=1e-3, mag=1.0, feedthrough=False):
    """A stable system with lightly damped modes, in a random orthogonal basis.

    Modes: ``n // 2`` complex pairs with damping ratios log-uniform in
    ``[zeta_min, 0.7]`` (the first exactly ``zeta_min``) and natural
    frequencies log-uniform in [0.1, 100] rad/s, plus a real pole when ``n`` is
    odd.  ``B`` and ``C`` are scaled so that entries are of size ``sqrt(mag)``.
    """
    npair = n // 2
    zetas = np.exp(rng.uniform(np.log(zeta_min), np.log(0.7), npair))
    if npair:
        zetas[0] = zeta_min
    wns = np.exp(rng.uniform(np.log(0.1), np.log(100.0), npair))
    A = np.zeros((n, n))
    for k, (z, wn) in enumerate(zip(zetas, wns)):
        s, w = -z * wn, wn * np.sqrt(1 - z * z)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[s, w], [-w, s]]
    if n % 2:
        A[-1, -1] = -np.exp(rng.uniform(np.log(0.1), np.log(100.0)))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Q @ A @ Q.T
    sq = np.sqrt(mag)
    B = sq * rng.standard_normal((n, m))
    C = sq * rng.standard_normal((p, n))
    D = mag * rng.standard_normal((p, m)) * 0.1 if feedthrough else np.zeros((p, m))
    return A, B, C, D


def sigma_max_direct(A, B, C, D, w):
    """σ_max(C (jωI - A)^{-1} B + D) by a dense complex solve."""
    n = A.shape[0]
    if not np.isfinite(w):
        return np.linalg.norm(D, 2)
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return np.linalg.norm(G, 2)


def grid_max(A, B, C, D, wmin=1e-3, wmax=1e4, npts=20000, extra=()):
    w = np.concatenate([np.logspace(np.log10(wmin), np.log10(wmax), npts), np.asarray(extra, float)])
    return max(sigma_max_direct(A, B, C, D, x) for x in w)


def random_plant(rng, n, nw=2, nu=1, nz=2, ny=1):
    """A seeded random generalized plant with regular D12, D21 and D11 = 0.

    ``A`` is stable, eigenvalues in [-2, -0.1] in a random orthogonal basis
    (unstable random plants with one input and output have right-half-plane
    zeros near their unstable poles and optimal γ of 1e3–1e4, which measures
    the plant, not the method); ``B`` and ``C`` Gaussian; ``D12 = [0; I]`` and ``D21 = [0, I]`` padded so that the
    Riccati (SB10AD/SB10HD) assumptions hold.  Returns a ``control.StateSpace``
    with inputs ``[w; u]`` and outputs ``[z; y]``.
    """
    import control as ct
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = rng.uniform(-2.0, -0.1, n)
    A = Q @ np.diag(lam) @ Q.T
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz - nu:nz, nw:] = np.eye(nu)          # D12 = [0; I]
    D[nz:, nw - ny:nw] = np.eye(ny)          # D21 = [0, I]
    return ct.ss(A, B, C, D)
