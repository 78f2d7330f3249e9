"""Seeded benchmark plants and published examples, for tests, studies and users' own trials.

The generators take a ``numpy.random.Generator`` (no global seed) and use nothing of the
synthesis code, so that tests may check the methods on them.
"""

import numpy as np


def random_stable(rng, n, m, p, zeta_min=1e-3, mag=1.0, feedthrough=False):
    """A stable system with lightly damped modes, in a random orthogonal basis.

    Modes: ``n // 2`` complex pairs with damping ratios log-uniform in
    ``[zeta_min, 0.7]`` (the first exactly ``zeta_min``) and natural
    frequencies log-uniform in [0.1, 100] rad/s, plus a real pole when ``n`` is
    odd.  ``B`` and ``C`` are scaled so that entries are of size ``sqrt(mag)``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random source (``numpy.random.default_rng(seed)``).
    n, m, p : int
        States, inputs and outputs.
    zeta_min : float
        The smallest damping ratio.
    mag : float
        The size of the entries of ``B`` and ``C`` (their square).
    feedthrough : bool
        Add a random ``D`` (of size ``0.1·mag``); else ``D = 0``.

    Returns
    -------
    A, B, C, D : ndarray
        The matrices (``control.ss(A, B, C, D)`` makes the system).

    Examples
    --------
    >>> import numpy as np
    >>> from h2hinf import is_stable
    >>> from h2hinf.models import random_stable
    >>> A, B, C, D = random_stable(np.random.default_rng(0), 6, 2, 3)
    >>> A.shape, B.shape, C.shape, is_stable((A, B, C, D))
    ((6, 6), (6, 2), (3, 6), True)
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


def random_plant(rng, n, nw=2, nu=1, nz=2, ny=1):
    """A seeded random generalized plant with regular D12, D21 and D11 = 0.

    ``A`` is stable, eigenvalues in [-2, -0.1] in a random orthogonal basis
    (unstable random plants with one input and output have right-half-plane
    zeros near their unstable poles and optimal γ of 1e3–1e4, which measures
    the plant, not the method); ``B`` and ``C`` Gaussian; ``D12 = [0; I]`` and ``D21 = [0, I]`` padded so that the
    Riccati (SB10AD/SB10HD) assumptions hold.  Returns a ``control.StateSpace``
    with inputs ``[w; u]`` and outputs ``[z; y]``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random source (``numpy.random.default_rng(seed)``).
    n : int
        States.
    nw, nu, nz, ny : int
        Disturbances, controls, performance outputs and measurements (``nu ≤ nz``,
        ``ny ≤ nw``).

    Returns
    -------
    control.StateSpace
        The plant.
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


def _stable_modes(rng, n):
    """A stable ``A`` with real and complex poles spread over three decades, in a random basis."""
    import scipy.linalg as sla
    blocks, size = [], 0
    while size < n:
        if n - size >= 2 and rng.random() < 0.5:
            re, im = -10 ** rng.uniform(-2, 1), 10 ** rng.uniform(-1, 1.5)
            blocks.append(np.array([[re, im], [-im, re]]))
        else:
            blocks.append(np.array([[-10 ** rng.uniform(-2, 1.5)]]))
        size += blocks[-1].shape[0]
    V = rng.standard_normal((n, n))
    return V @ sla.block_diag(*blocks) @ np.linalg.inv(V)


def ill_conditioned_plant(rng, n_range=(2, 12), gamma_decades=(0.0, 2.0)):
    """A seeded regular generalized plant whose optimal γ is large and whose realisation is poor.

    Dimensions ``nw, nz ∈ 1..3``, ``nu ≤ min(nz, 2)``, ``ny ≤ min(nw, 2)``;
    ``A`` stable with poles from 0.01 to 30 rad/s (damping down to 1e-3) in a
    random non-orthogonal basis, then a diagonal similarity of ±2 decades and
    a time scaling of ±1 decade; ``D12``, ``D21`` Gaussian of size 10^U(-1, 1)
    (full rank: regular), ``D11 ≠ 0`` on 30 % of the plants; disturbance and
    performance blocks scaled by 10^a, 10^b, a, b uniform in
    ``gamma_decades`` — optimal γ from about 1 to 1e6.  Returns
    ``(P, nmeas, ncon)`` with ``P`` a ``control.StateSpace`` of inputs ``[w; u]``
    and outputs ``[z; y]``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random source (``numpy.random.default_rng(seed)``).
    n_range : tuple of 2 int
        The range of the number of states.
    gamma_decades : tuple of 2 float
        The range of the exponents ``a, b`` of the input and output block scalings.

    Returns
    -------
    P : control.StateSpace
        The plant.
    nmeas, ncon : int
        Its numbers of measurements and controls.
    """
    import control as ct
    n = int(rng.integers(n_range[0], n_range[1] + 1))
    nw, nz = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    nu, ny = int(rng.integers(1, min(nz, 2) + 1)), int(rng.integers(1, min(nw, 2) + 1))
    A = _stable_modes(rng, n)
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    T = np.diag(10.0 ** rng.uniform(-2, 2, n))
    A = np.linalg.solve(T, A @ T) * 10.0 ** rng.uniform(-1, 1)
    B, C = np.linalg.solve(T, B), C @ T
    D = np.zeros((nz + ny, nw + nu))
    D[:nz, nw:] = rng.standard_normal((nz, nu)) * 10.0 ** rng.uniform(-1, 1)
    D[nz:, :nw] = rng.standard_normal((ny, nw)) * 10.0 ** rng.uniform(-1, 1)
    if rng.random() < 0.3:
        D[:nz, :nw] = 0.3 * rng.standard_normal((nz, nw))
    a, b = rng.uniform(*gamma_decades, 2)
    B[:, :nw] *= 10 ** a
    D[:, :nw] *= 10 ** a
    C[:nz] *= 10 ** b
    D[:nz] *= 10 ** b
    return ct.ss(A, B, C, D), ny, nu


def robust_siso_design2():
    """python-control's ``examples/robust_siso.py``, design 2 (Skogestad & Postlethwaite Ex. 2.11).

    ``g = 200 / ((10 s + 1)(0.05 s + 1)²)``, ``w_S = (s/√M + ω_b)² / (s + ω_b A)²``
    with ``M = 1.5, ω_b = 10, A = 1e-4`` (a double pole at -1e-3, DC gain 1e8),
    ``w_u = 1``; the generalized plant of ``control.augw`` (mixed sensitivity,
    ``[w] → [w_S S; w_u K S]``, one measurement, one control).  The optimum
    found by ``control.hinfsyn`` (SB10AD) is about 2.2085.

    Returns
    -------
    control.StateSpace
        The generalized plant (inputs ``[w, u]``, outputs ``[z1, z2, y]``).
    """
    import control as ct
    s = ct.tf([1, 0], 1)
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    M, wb, A = 1.5, 10, 1e-4
    ws = (s / M ** 0.5 + wb) ** 2 / (s + wb * A) ** 2
    return ct.ss(ct.augw(g, ws, ct.tf(1, 1)))


def third_order_mixed():
    """``1/(s+1)³``: H2 of ``[d, n] → [y, 0.1 u]`` s.t. ``‖S‖∞ ≤ 1.5``, ``‖KS‖∞ ≤ 5`` (from r).

    Returns
    -------
    problem : h2hinf.Problem
        The mixed problem.
    P : control.StateSpace
        Its plant: inputs ``[d, n, r, u]``, outputs ``[y, zu, e, uks, em]``.
    """
    import control as ct
    from h2hinf import H2, Hinf, Problem
    G = ct.ss(ct.tf(1, [1, 3, 3, 1]))
    A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
    n = A.shape[0]
    # inputs [d, n, r, u], outputs [y, 0.1u, e, u, e_meas]; e = r - y, measured e - 0.1 n
    Bf = np.hstack([B, np.zeros((n, 2)), B])
    Cf = np.vstack([C, np.zeros((1, n)), -C, np.zeros((1, n)), -C])
    Df = np.array([[0, 0, 0, 0], [0, 0, 0, 0.1], [0, 0, 1, 0], [0, 0, 0, 1], [0, -0.1, 1, 0]], float)
    P = ct.ss(A, Bf, Cf, Df, inputs=["d", "n", "r", "u"], outputs=["y", "zu", "e", "uks", "em"])
    return Problem(P, 1, 1, objective=H2(["d", "n"], ["y", "zu"]),
                   constraints=[Hinf("r", "e", bound=1.5, name="|S| <= 1.5"),
                                Hinf("r", "uks", bound=5.0, name="|KS| <= 5")]), P

