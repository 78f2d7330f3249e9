"""Fixed modes (h2hinf.fixed_modes) and the pole constraints that exclude them.

Oracles: systems built with known uncontrollable / unobservable parts hidden by a
random similarity (the fixed modes are the eigenvalues of those parts); the PBH rank
test written out here; python-control's own LFT for the closed-loop poles.
"""

import control as ct
import numpy as np
import pytest

import lmi
import nonsmooth
from h2hinf import H2, NotStabilizableError, Problem, fixed_modes


def _hidden(rng, nco, nco_bar, nc_bar, m, p):
    """(A, B, C) with nco controllable and observable, nco_bar controllable but
    unobservable and nc_bar uncontrollable states, mixed by a random similarity; and
    the fixed modes (the eigenvalues of the last two parts)."""
    n = nco + nco_bar + nc_bar
    A = rng.standard_normal((n, n))
    A[nco + nco_bar:, :nco + nco_bar] = 0.0          # the uncontrollable part is not reached
    A[:nco, nco:nco + nco_bar] = 0.0                 # the unobservable part feeds nothing seen
    B = np.zeros((n, m))
    B[:nco + nco_bar] = rng.standard_normal((nco + nco_bar, m))
    C = rng.standard_normal((p, n))
    C[:, nco:nco + nco_bar] = 0.0
    fixed = np.concatenate([np.linalg.eigvals(A[nco:nco + nco_bar, nco:nco + nco_bar]),
                            np.linalg.eigvals(A[nco + nco_bar:, nco + nco_bar:])])
    T = rng.standard_normal((n, n))
    Ti = np.linalg.inv(T)
    return Ti @ A @ T, Ti @ B, C @ T, fixed


def _pbh_fails(A, B, lam):
    n = A.shape[0]
    s = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)[-1]
    return s <= 1e-8 * max(1.0, np.linalg.norm(A, 2))


def _match(a, b, tol):
    """Every element of a paired with a distinct element of b within tol (greedy)."""
    b = list(b)
    for z in a:
        i = int(np.argmin([abs(z - w) for w in b]))
        if abs(z - b[i]) > tol:
            return False
        b.pop(i)
    return not b


@pytest.mark.parametrize("seed", range(40))
def test_fixed_modes_are_the_hidden_parts_and_the_rest_is_what_feedback_moves(seed):
    rng = np.random.default_rng(seed)
    nco, ncb, nbar = rng.integers(1, 6), rng.integers(0, 3), rng.integers(0, 3)
    m, p = rng.integers(1, 3), rng.integers(1, 3)
    A, B, C, fixed = _hidden(rng, nco, ncb, nbar, m, p)
    fm = fixed_modes(A, B, C)
    assert _match(fm.poles, fixed, 1e-7 * max(1.0, np.abs(fixed).max(initial=0.0)))
    for z in fm.poles:                                  # each fails a PBH test (the oracle)
        assert _pbh_fails(A, B, z) or _pbh_fails(A.T, C.T, z)
    # eig(A + B K C) = eig(L (A + B K C) R) ∪ fixed, for any K
    for _ in range(3):
        Acl = A + B @ rng.standard_normal((m, p)) @ C
        movable = np.linalg.eigvals(fm.movable(Acl))
        assert movable.size == nco
        assert _match(np.r_[movable, fm.poles], np.linalg.eigvals(Acl),
                      1e-6 * max(1.0, np.abs(np.linalg.eigvals(Acl)).max()))
        # and feedback moves every one of them (none is within 1e-6 of an open-loop pole)
        ol = np.linalg.eigvals(A)
        assert all(np.min(np.abs(z - ol)) > 1e-6 for z in movable)


def test_minimal_and_empty_systems_have_no_fixed_modes():
    rng = np.random.default_rng(1)
    A, B, C = rng.standard_normal((5, 5)), rng.standard_normal((5, 1)), rng.standard_normal((1, 5))
    fm = fixed_modes(A, B, C)
    assert fm.poles.size == 0 and fm.R is None
    assert fixed_modes(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))).poles.size == 0


def test_fixed_modes_of_a_stiff_badly_scaled_plant():
    # states from 1e-14 m to volts: a disturbance filter at -0.005 rad/s that no input
    # reaches, beside a controllable chain whose B entry is 1e-12
    A = np.array([[-1.0, 1e-9, 0.0], [0.0, -1e3, 0.0], [0.0, 0.0, -0.005]])
    A[0, 2] = 1e-14
    B = np.array([[0.0], [1e-12], [0.0]])
    C = np.array([[1e12, 0.0, 0.0]])
    fm = fixed_modes(A, B, C)
    assert fm.poles.size == 1 and fm.poles[0] == pytest.approx(-0.005, rel=1e-9)


def _filtered_plant(pole):
    """A first-order plant 1/(s+1) driven through a disturbance filter 1/(s - pole):
    the filter's state is reached by w only, seen by y through the plant."""
    A = np.array([[-1.0, 1.0], [0.0, pole]])
    B = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])      # [w_d, n, u]
    C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])    # [z_x, z_u, y]
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], [0.0, 0.1, 0.0]])
    P = ct.ss(A, B, C, D)
    return P, Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]))


@pytest.mark.slow
def test_tune_does_not_ask_a_decay_floor_of_a_mode_no_controller_moves():
    # the disturbance filter's pole at -0.005 is slower than the floor 0.01: before, the floor
    # (on every closed-loop pole) was unattainable and tune reported a violated pole
    # constraint whatever the controller; now it holds on the poles the controller moves
    P, prob = _filtered_plant(-0.005)
    assert prob.fixed_modes.poles == pytest.approx([-0.005])
    r = nonsmooth.tune(prob, order=2, seed=0, min_decay=0.01)
    assert r.success, r.message
    # the floor costs nothing here: the H2 optimum (SLICOT's Riccati synthesis through
    # python-control) has its movable poles at -2.29 ± 2.18j and -3.48; with the floor on the
    # fixed pole too the tuner chased an unattainable constraint and ended at 8.95
    K2 = ct.h2syn(P, 1, 1)
    A, B, C, D = _channel(P.lft(K2, nu=1, ny=1))
    opt = float(np.sqrt(np.trace(B.T @ ct.gram(ct.ss(A, B, C, D), "o") @ B)))
    assert r.values[0] == pytest.approx(opt, rel=1e-4)
    poles = ct.poles(P.lft(r.K, nu=1, ny=1))               # python-control's LFT
    fixed = np.abs(poles + 0.005) < 1e-9
    assert fixed.sum() == 1
    assert poles[~fixed].real.max() <= -0.01 * (1 - 1e-9)
    assert r.abscissa == pytest.approx(poles[~fixed].real.max(), rel=1e-6)
    assert r.fixed_poles == pytest.approx([-0.005])
    ev = prob.evaluate(r.K)
    assert ev["abscissa"] == pytest.approx(r.abscissa) and ev["fixed_poles"].size == 1


def _channel(cl):
    """(A, B, C, D) of the closed loop's [w_d, n] → [z_x, z_u]."""
    return cl.A, cl.B[:, :2], cl.C[:2], cl.D[:2, :2]


def test_tune_refuses_a_fixed_unstable_mode_by_name():
    with pytest.raises(NotStabilizableError, match="0.02"):
        _, prob = _filtered_plant(0.02)
        nonsmooth.tune(prob, order=1, seed=0)


def test_lmi_decay_region_says_a_fixed_mode_is_outside_it():
    from h2hinf import GoalError, Poles
    P, _ = _filtered_plant(-0.005)
    prob = Problem(P, nmeas=1, ncon=1, objective=H2([0, 1], [0, 1]), poles=Poles(min_decay=0.01))
    with pytest.raises(GoalError, match="fixed"):
        lmi.synthesize(prob)


def test_movable_pole_gradients_match_finite_differences():
    # the abscissa and damping pieces on eig(L A_cl R): G_A = Lᵀ G_M Rᵀ through the chain rule
    from nonsmooth._closedloop import ClosedLoopMap, Structure
    from nonsmooth._tune import _damping_phi
    rng = np.random.default_rng(3)
    A, B, C, _ = _hidden(rng, 4, 1, 2, 1, 1)
    A = A - (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(A.shape[0])   # a stable plant
    n = A.shape[0]
    P = ct.ss(A, np.hstack([rng.standard_normal((n, 1)), B]),
              np.vstack([rng.standard_normal((1, n)), C]), np.zeros((2, 2)))
    prob = Problem(P, 1, 1, objective=H2([0], [0]))
    assert prob.fixed_modes.poles.size == 3
    K0 = (-np.eye(2) - 0.2 * rng.standard_normal((2, 2)), 0.1 * rng.standard_normal((2, 1)),
          0.1 * rng.standard_normal((1, 2)), np.zeros((1, 1)))
    m = ClosedLoopMap(prob, Structure(2, 1, 1, free={"D": np.zeros((1, 1), bool)}), K0)
    x = m.x0()
    for phi in (None, _damping_phi(0.9)):
        def top(xx):
            lam = m.movable_poles(m.closed_loop(xx)[0][0])
            return float(np.max(lam.real if phi is None else phi(lam)[0]))
        cl, aux = m.closed_loop(x)
        val, pieces = m.abscissa_pieces(cl, aux) if phi is None else m.pole_pieces(cl, aux, phi)
        assert val == pytest.approx(top(x)) and len(pieces) >= 1
        assert val not in [pytest.approx(z.real) for z in prob.fixed_modes.poles]
        g = pieces[0].grad
        for _ in range(3):
            d = rng.standard_normal(x.size)
            d /= np.linalg.norm(d)
            ref = (top(x + 1e-7 * d) - top(x - 1e-7 * d)) / 2e-7
            # (a complex pair's two pieces share φ and its gradient)
            assert g @ d == pytest.approx(ref, rel=1e-4, abs=1e-8)


def test_etlf_fixed_modes_are_everything_but_the_suspension():
    # on the seed the controller and Ka move the suspension's 6 modes only: the other 34 states
    # are the disturbance and weight models' (the platform filter, the pendulum copy that
    # shapes x_m, the weights), with the suspension's own modes among them (the copy's)
    from conftest import data_file

    from h2hinf.models.etlf_design import _riccati_start
    from h2hinf.models import ETLFParams, etlf_problem
    p = ETLFParams()
    E = etlf_problem(p, path=data_file("gwinc0.6.2_seismic_models.json"))
    fm = E.problem.fixed_modes
    susp = ct.poles(ct.ss(E.G))                           # python-control, the model's own G
    pl = E.problem.block_plant
    assert fm.poles.size == pl.nx - susp.size == 34
    assert _match(np.linalg.eigvals(fm.movable(pl.A)), susp, 1e-9 * np.abs(susp).max())
    # an observer-based controller puts poles of its own on fixed modes; the split is still
    # eig(A_cl) = eig(L A_cl R) ∪ fixed
    Ka = np.array(p.Ka_nominal)
    Acl = E.problem.closed_loop(_riccati_start(E, Ka)[0], block_values=[Ka]).A
    lam = np.linalg.eigvals(Acl)
    # (with the earlier platform fit's 4-fold coincident poles — defective clusters, their
    # computed eigenvalues good to ~ε^(1/4)·|λ| only — this needed 1e-5 · max|λ|; the
    # distinct-pole fits match to 1e-8, "corners" to 1e-9)
    assert _match(np.r_[np.linalg.eigvals(fm.movable(Acl)), fm.poles], lam,
                  1e-8 * np.abs(lam).max())
