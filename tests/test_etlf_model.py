"""The ET-LF model set: pendulum, weights, channel algebra (SEED_MODEL.md values)."""

import control as ct
import numpy as np
import pytest

from h2hinf import freqresp, h2norm, hinfnorm
from h2hinf.models import ETLFParams, etlf_problem, modes_hz, pendulum, wdac
from h2hinf.models._etlf import _stiffness

from conftest import data_file


def test_modes_and_static_compliances():
    assert modes_hz() == pytest.approx([0.237, 0.462, 0.775], abs=6e-4)
    G = pendulum()
    g0 = [ct.evalfr(G[2, i + 1], 0j).real for i in range(3)]
    assert g0 == pytest.approx([1.932e-4, 5.153e-4, 1.482e-3], rel=1e-3)
    # set K (SEED_MODEL): modes 0.279, 0.573, 1.001 Hz
    assert modes_hz(ETLFParams(suspension="K")) == pytest.approx([0.279, 0.573, 1.001], abs=1e-3)


def test_absolute_coordinates_match_the_angle_model():
    # the paper's model: M q'' + g q = xi (angles), x = l·q, forces through B_F;
    # ground input -b x0'' with x = x0 + l·q (SEED_MODEL.md), zero damping.
    p = ETLFParams(zeta=0.0)
    m, l = p.masses_lengths()
    Mq = np.array([[m.sum() * l[0] ** 2, m[1:].sum() * l[0] * l[1], m[2] * l[0] * l[2]],
                   [m[1:].sum() * l[0] * l[1], m[1:].sum() * l[1] ** 2, m[2] * l[1] * l[2]],
                   [m[2] * l[0] * l[2], m[2] * l[1] * l[2], m[2] * l[2] ** 2]])
    gq = 9.81 * np.diag([m.sum() * l[0], m[1:].sum() * l[1], m[2] * l[2]])
    BF = np.array([[l[0], l[0], l[0]], [0, l[1], l[1]], [0, 0, l[2]]])
    b = np.array([m.sum() * l[0], m[1:].sum() * l[1], m[2] * l[2]])
    G = pendulum(p)
    for f in (0.05, 0.3, 1.0, 3.0):
        s = 2j * np.pi * f
        Z = s ** 2 * Mq + gq
        theta_F = np.linalg.solve(Z, BF)              # per unit force at each stage
        x_F = l @ theta_F
        theta_x0 = np.linalg.solve(Z, -b * s ** 2)    # per unit platform motion
        x_x0 = 1.0 + l @ theta_x0
        Gj = ct.evalfr(G, s)
        assert Gj[2, 1:] == pytest.approx(x_F, rel=1e-10)
        assert Gj[2, 0] == pytest.approx(x_x0, rel=1e-10)


def test_stiffness_is_the_wire_chain():
    m, l = ETLFParams().masses_lengths()
    K, k = _stiffness(m, l)
    assert k == pytest.approx(9.81 * np.array([m.sum(), m[1:].sum(), m[2]]) / l)
    assert np.allclose(K @ np.ones(3), [k[0], 0, 0])


def test_wdac_fit_is_below_the_et_lf_curve():
    # the committed coefficients against the data file (not through the library's loader):
    # W_dac^-1 never above ET-D-LF·L/6 on 1–1000 Hz, within 25 % of it over 2–10 Hz
    dat = np.loadtxt(data_file("ET_D_strain_ASD_LF_HF_sum.txt"))
    f, h = dat[:, 0], dat[:, 1]
    sel = (f >= 1) & (f <= 1000)
    W = wdac()
    Wm = np.abs(np.squeeze(ct.frequency_response(W, 2 * np.pi * f[sel]).complex))
    ratio = (1 / Wm) / (h[sel] * 1e4 / 6)
    assert ratio.max() <= 0.995
    band = (f[sel] >= 2) & (f[sel] <= 10)
    assert ratio[band].min() >= 0.75


def test_fit_wdac_refits_from_below_and_dac_gains_are_each_actuators_limit():
    from h2hinf.models import dac_limited_gains, fit_wdac
    coef, rmax, rmin = fit_wdac(path=data_file("ET_D_strain_ASD_LF_HF_sum.txt"))
    assert rmax <= 0.995 + 1e-6 and rmin > 0.7
    p = ETLFParams()
    kmax, kstart = dac_limited_gains(p)
    G = pendulum(p)[2, 1:]
    f = np.logspace(0, 2, 20000)
    Wm = np.abs(np.squeeze(ct.frequency_response(wdac(p), 2 * np.pi * f).complex))
    for i in range(3):          # each actuator alone at its limit touches the bound (grid)
        Gi = np.abs(np.squeeze(ct.frequency_response(G[0, i], 2 * np.pi * f).complex))
        assert np.max(Wm * Gi * kmax[i] * p.Vu) == pytest.approx(1.0, rel=1e-3)
    assert np.all(kstart < kmax)


def test_dac_channel_matches_self_check_and_ignores_K():
    E = etlf_problem(path=data_file("gwinc0.6.2_seismic_models.json"))
    prob = E.problem
    Ka = np.array(E.params.Ka_nominal)
    # the paper's sizing at V_u = 1e-8 V/√Hz: the peak is the top actuator's, near 1.7–1.9 Hz,
    # and above the fitted-from-below bound (1/0.919: SEED_MODEL's looser fit gave 0.81);
    # the state-space norm against a dense grid of the same channel
    sys_dac = E.Wdac * E.G * ct.ss([], [], [], np.diag(Ka * E.params.Vu))
    gamma, w = hinfnorm(sys_dac)
    f = np.logspace(0, 2, 20000)
    grid = np.sqrt(np.sum(np.abs(np.squeeze(ct.frequency_response(sys_dac, 2 * np.pi * f).complex)) ** 2,
                          axis=0))
    assert gamma == pytest.approx(grid.max(), rel=1e-4)
    assert w / (2 * np.pi) == pytest.approx(f[np.argmax(grid)], rel=0.01)
    assert 1.6 < w / (2 * np.pi) < 2.0
    assert gamma == pytest.approx(1.088, abs=0.01)
    # the DAC channel of the closed loop does not depend on K
    vals = []
    for k in (1e3, 1e5):
        K = ct.ss([[-10.0]], [[1.0]], [[k], [0.0], [0.0]], np.zeros((3, 1)))
        ch = prob.goal_channels(K, block_values=[Ka])[1]
        vals.append(hinfnorm(ch)[0] if np.max(np.linalg.eigvals(ch.A).real) < 0 else None)
    ch0 = prob.goal_channels(ct.ss([], [], [], np.zeros((3, 1))), block_values=[Ka])[1]
    ref = hinfnorm(ch0)[0]
    for v in vals:
        if v is not None:
            assert v == pytest.approx(ref, rel=1e-8)
    assert ref == pytest.approx(gamma, rel=1e-6)


def test_sensitivity_from_the_lft_on_a_grid():
    # S from the LFT (d → (x + d), scaled by W_rob) equals 1/(1 + G Ka K_paper) on a grid,
    # with the paper's negative feedback u = -K_paper y, i.e. K_paper = -K (ours: u = K y)
    E = etlf_problem(path=data_file("gwinc0.6.2_seismic_models.json"))
    prob = E.problem
    Ka = np.array(E.params.Ka_nominal)
    K = ct.ss([[-20.0]], [[20.0]], [[2e3], [1e2], [1e1]], np.zeros((3, 1)))   # any K
    ch = prob.goal_channels(K, block_values=[Ka])[2]
    for f in (0.05, 0.5, 2.0, 10.0):
        s = 2j * np.pi * f
        L = (ct.evalfr(E.G, s) @ np.diag(Ka) @ (-ct.evalfr(K, s))).item()
        S = 1.0 / (1.0 + L)
        assert ct.evalfr(ch, s).item() == pytest.approx(E.params.Wrob * S, rel=1e-8)


@pytest.mark.parametrize("size", [1.0, 0.4])
def test_model_set_varies_masses_and_damping_on_one_platform(monkeypatch, size):
    """h2hinf.models.etlf_design.model_set: each model's pendulum from its masses and damping
    (modes from the wire chain written out here, k_i = g Σ_{j≥i} m_j / l_i; every mode's
    damping ratio ζ by python-control's ``damp``), the platform filter the nominal one;
    ``size`` (the continuation's stages) scales every variation: f -> 1 + size (f - 1)."""
    monkeypatch.setenv("H2HINF_DATA", str(data_file("gwinc0.6.2_seismic_models.json").parent))
    from h2hinf.models.etlf_design import MODEL_SET, model_set
    from h2hinf.models import SUSPENSION_SETS
    models = model_set(size=size)
    assert len(models) == len(MODEL_SET) >= 5
    V0 = models[0][1].V0
    m0, l = np.array(SUSPENSION_SETS["R"]["m"]), np.array(SUSPENSION_SETS["R"]["l"])
    for (label, ms, zs), (lab, E) in zip(MODEL_SET, models):
        assert lab == label
        np.testing.assert_array_equal(E.V0.A, V0.A)
        np.testing.assert_array_equal(E.V0.C, V0.C)
        m = m0 * (1 + size * (np.array(ms) - 1))
        k = 9.81 * np.cumsum(m[::-1])[::-1] / l
        K = np.diag(k + np.r_[k[1:], 0]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
        f = np.sort(np.sqrt(np.linalg.eigvals(np.diag(1 / m) @ K).real)) / (2 * np.pi)
        np.testing.assert_allclose(modes_hz(E.params), f, rtol=1e-12)
        wn, zeta, _ = ct.damp(pendulum(E.params), doprint=False)
        np.testing.assert_allclose(zeta, 0.01 * (1 + size * (zs - 1)), rtol=1e-9)
        np.testing.assert_allclose(np.unique(np.round(wn / (2 * np.pi), 9)), np.round(f, 9))


@pytest.mark.slow
def test_balance_actuators_keeps_the_loop_and_spends_each_dac_range():
    """(Ka_i, K_i) → (Ka_i/α_i, α_i K_i) leaves L = Σ G_i Ka_i K_i and so S, the margins and
    the seismic motion unchanged (python-control's responses), scales u_i to 99 % of its
    bound; here the combined DAC goal falls (top gain up by 1/0.76, middle and bottom down 5×
    and 59×).  (python-control's H2 norm returns inf and its
    frequency response 1e-9 on these 40-state channels; the u_rms are checked by our
    Gramian h2norm, itself tested against SLICOT, and by a grid of our freqresp.)"""
    from h2hinf.models.etlf_design import U_GOALS, balance_actuators
    from h2hinf import riccati_h2
    E = etlf_problem(path=data_file("gwinc0.6.2_seismic_models.json"))
    prob = E.problem
    Ka0 = np.array(E.Ka.initial)                   # the neutral start: u_top above its bound
    pl = prob.with_blocks([Ka0]).plant
    K0 = riccati_h2(pl, *E.riccati_channel(pl)).K
    K1, Ka1, alpha = balance_actuators(E, K0, Ka0)
    np.testing.assert_allclose(Ka1 * alpha, Ka0, rtol=1e-12)
    for f in (0.01, 0.1, 0.5, 1.0, 3.0, 30.0):
        s = 2j * np.pi * f
        L0 = (ct.evalfr(E.G, s) @ np.diag(Ka0) @ ct.evalfr(K0, s)).item()
        L1 = (ct.evalfr(E.G, s) @ np.diag(Ka1) @ ct.evalfr(K1, s)).item()
        assert L1 == pytest.approx(L0, rel=1e-10)
    before = prob.goal_channels(K0, block_values=[Ka0])
    after = prob.goal_channels(K1, block_values=[Ka1])
    assert h2norm(before[U_GOALS[0]]) > 1.0          # the start drives the top DAC past 10 V
    f = np.logspace(-4, 3, 40000)
    for i, j in enumerate(U_GOALS):
        target = 0.99 * prob.goals[j].bound
        u1 = h2norm(after[j])
        assert u1 == pytest.approx(target, rel=1e-6) or (Ka1[i] <= E.Ka.lower[i] * (1 + 1e-12)
                                                         and u1 < target)
        # ‖·‖₂² = 2 ∫₀^∞ ‖G(j2πf)‖_F² df on the grid
        G = freqresp(after[j], 2 * np.pi * f)
        grid = np.sqrt(2 * np.trapezoid(np.sum(np.abs(G) ** 2, axis=(1, 2)), f))
        assert grid == pytest.approx(u1, rel=0.02)
    # each actuator's DAC noise ∝ Ka_i; the objective's seismic part is the loop's
    assert alpha[0] < 1 < alpha[1] and alpha[2] > 1
    assert hinfnorm(after[1])[0] < hinfnorm(before[1])[0]
    v0, v1 = (prob.evaluate(K, block_values=[k])["values"][0] for K, k in ((K0, Ka0), (K1, Ka1)))
    # the objective's inputs are independent: v² = (seismic + sensing)² + (DAC)², and only the
    # DAC part may move (the loop is unchanged); the sum-of-squares identity checks each part
    obj0, obj1 = before[0], after[0]
    dac, rest = [1, 2, 3], [0, 4]
    part = {k: [h2norm(G[:, idx]) for idx in (rest, dac)] for k, G in (("0", obj0), ("1", obj1))}
    for k, v in (("0", v0), ("1", v1)):
        assert np.hypot(*part[k]) == pytest.approx(v, rel=1e-8)
    # (the same transfer function in two realisations: their Gramian H2 norms differ by
    # 2.2e-5 relative on this machine's OpenBLAS, the norm's accuracy on these stiff 40-state
    # channels; the DAC share is ~1e-8 of v², far below it)
    assert part["1"][0] == pytest.approx(part["0"][0], rel=1e-4)
    assert abs(v1 ** 2 - v0 ** 2) <= part["0"][1] ** 2 + part["1"][1] ** 2 + 2e-4 * v0 ** 2


def test_corners_platform_fit_is_minimal_and_well_conditioned():
    """The ``"corners"`` V0 (issue 14: the earlier real-corner fit had 7 coincident zeros,
    4 + 4 coincident poles and Hankel singular values down to 7.6e-9 of the largest):
    distinct corners at least 1.3× apart; the realisation's poles are the corners and
    SciPy's Butterworth-4 high-pass poles, its eigenvectors well conditioned, its Hankel
    singular values (SciPy's Lyapunov solutions) above 1e-4 of the largest; the realised
    filter's shape (python-control's response) against the ISI_6D data."""
    import scipy.linalg as sla
    import scipy.signal as sig
    from h2hinf.models import fit_platform_filter, platform_asd
    from h2hinf.models._etlf import PLATFORM_HP_HZ, PLATFORM_HP_LEAK
    path = data_file("gwinc0.6.2_seismic_models.json")
    params = ETLFParams(platform_model="corners")
    k, fz, fp, worst, rms = fit_platform_filter(params, path)
    assert fz.size == fp.size == 5
    assert np.all(fz[1:] / fz[:-1] >= 1.3 * (1 - 1e-9)) and np.all(fp[1:] / fp[:-1] >= 1.3 * (1 - 1e-9))
    assert np.all((fp >= 0.01 * (1 - 1e-9)) & (fp <= 30)) and np.all((fz >= 0.01 * (1 - 1e-9)) & (fz <= 30))
    E = etlf_problem(params, path=path)
    V0 = E.V0
    assert V0.nstates == 9 and E.plant.nstates == 37
    A, B, C = (np.asarray(M) for M in (V0.A, V0.B, V0.C))
    wc = 2 * np.pi * PLATFORM_HP_HZ
    hp = sig.butter(4, wc, btype="high", analog=True, output="zpk")[1]
    expected = np.r_[-2 * np.pi * fp, hp]
    lam = np.linalg.eigvals(A)

    def matched(got, want, rtol):          # every wanted root has its own computed one
        d = np.abs(got[:, None] - want[None, :]) / np.abs(want)[None, :]
        return got.size == want.size and np.all(d.min(axis=0) < rtol) and \
            len(set(np.argmin(d, axis=0))) == want.size

    assert matched(lam, expected, 1e-9)
    # the high-pass's zeros: the same Butterworth roots at the leak
    zeros = ct.zeros(ct.ss(A, B, C, np.asarray(V0.D)))
    hz = sig.butter(4, wc * PLATFORM_HP_LEAK, btype="high", analog=True, output="zpk")[1]
    assert matched(zeros, np.r_[-2 * np.pi * fz, hz], 1e-5)
    sep = min(abs(a - b) / abs(a) for i, a in enumerate(lam) for b in lam[i + 1:])
    assert sep >= 0.1
    assert np.linalg.cond(np.linalg.eig(A)[1]) < 1e4
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Q = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    hsv = np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]
    assert hsv[-1] / hsv[0] > 1e-4
    # the fit's reported error is the realised filter's shape error (the RMS scaling moves the
    # level: the spread of the error is its worst twice at most), on a grid of its own
    f = np.logspace(np.log10(0.0116), np.log10(3.0), 3000)
    ratio_db = 20 * np.log10(np.abs(np.squeeze(ct.frequency_response(V0, 2 * np.pi * f).complex))
                             / (np.sqrt(0.5) * platform_asd(f, path)))
    assert worst <= 17.0 and rms <= 6.5
    assert np.ptp(ratio_db) <= 2 * worst + 1e-6


def test_sections_platform_fit_is_close_minimal_and_not_degenerate():
    """``platform_model="sections"``: the realised V0 (python-control's response of the
    cascade) against the ISI_6D data, not the fit's own residual; distinct sections (the
    earlier real-corner fit had 7 coincident zeros and 4 + 4 coincident poles)."""
    from h2hinf.models import fit_platform_filter, platform_asd
    path = data_file("gwinc0.6.2_seismic_models.json")
    params = ETLFParams(platform_model="sections")
    k, zeros, poles, worst, rms = fit_platform_filter(params, path)
    assert worst <= 1.5 and rms <= 0.5
    E = etlf_problem(params, path=path)
    assert E.V0.nstates == 12 and E.plant.nstates == 40
    f = np.logspace(np.log10(0.0116), np.log10(3.0), 3000)
    ratio_db = 20 * np.log10(np.abs(np.squeeze(ct.frequency_response(E.V0, 2 * np.pi * f).complex))
                             / (np.sqrt(0.5) * platform_asd(f, path)))
    # the RMS scaling moves the level, not the shape: the error's spread is twice the worst
    assert np.ptp(ratio_db) <= 2 * worst + 1e-6
    assert abs(np.median(ratio_db)) <= 1.0
    # no two sections alike: corners at least 5 % apart or damping differing by 10 %
    for sec in (zeros, poles):
        for i in range(len(sec)):
            for j in range(i):
                far = abs(np.log(sec[i, 0] / sec[j, 0])) > 0.05
                assert far or abs(np.log(sec[i, 1] / sec[j, 1])) > 0.1
    with pytest.raises(ValueError, match="platform_model"):
        ETLFParams(platform_model="poles")
