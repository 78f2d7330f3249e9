"""h2hinf.loop_transfer / loop_margins (issue 35) against python-control on three loops.

Oracles: the loop built independently as python-control's ``G * C`` (``u = K y`` means
``C = −K``); ``control.stability_margins`` and ``control.disk_margins`` on it; the modulus
margin as ``min σ_min(I + L(jω))`` on a dense grid; the loop-at-a-time phase margin of a
MIMO loop from ``[L (I + E L)^{-1}]_ii`` evaluated pointwise on the grid.
"""

import control as ct
import numpy as np
import pytest

from h2hinf import H2, Problem, loop_margins, loop_transfer

W = np.logspace(-4, 4, 40001)


def _problem(G):
    """P: [w; u] → [z; y] with y = G (u + w), z = y (the goal is irrelevant here)."""
    G = ct.ss(G)
    A, B, C, D = G.A, G.B, G.C, G.D
    m, p = B.shape[1], C.shape[0]
    P = ct.ss(A, np.hstack([B, B]), np.vstack([C, C]), np.block([[D, D], [D, D]]))
    return Problem(P, nmeas=p, ncon=m, objective=H2(list(range(m)), list(range(p))))


def _resp(sys, w):
    return np.asarray(ct.frequency_response(sys, w).complex).reshape(sys.noutputs, sys.ninputs,
                                                                      len(w))


def _siso_cases():
    G1 = ct.tf([200], [10, 1]) * ct.tf([1], [0.05, 1]) ** 2     # the first-hour trial's plant
    C1 = ct.tf([0.05, 0.08], [1, 0])                               # a PI
    G2 = ct.tf([1], [1, 0.2, 1]) * ct.tf([1], [0.1, 1])           # lightly damped
    C2 = ct.tf([2.0, 1.0], [0.2, 1.0]) * 0.4                       # a lead
    return [(G1, C1), (G2, C2)]


@pytest.mark.parametrize("case", [0, 1])
@pytest.mark.parametrize("at", ["u", "y"])
def test_siso_margins_match_python_control(case, at):
    G, C = _siso_cases()[case]
    p = _problem(G)
    K = -ct.ss(C)                                     # the library's u = K y
    L_ct = ct.ss(G) * ct.ss(C)
    np.testing.assert_allclose(_resp(loop_transfer(p, K, at), W[::400]), _resp(L_ct, W[::400]),
                               rtol=1e-9)
    m = loop_margins(p, K, at)
    assert m["stable"]
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(L_ct)
    assert m["gain_margin"][0] == pytest.approx(gm, rel=1e-6)
    assert m["phase_margin"][0] == pytest.approx(pm, rel=1e-6)
    assert m["gain_crossover"][0] == pytest.approx(wgc, rel=1e-6)
    # modulus margin: the exact H∞ value against the dense grid's minimum of |1 + L|
    grid = np.min(np.abs(1 + _resp(L_ct, W)[0, 0]))
    assert m["modulus_margin"] <= grid * (1 + 1e-9)
    assert m["modulus_margin"] == pytest.approx(grid, rel=1e-3)
    # disk margin: python-control's (a grid minimum) and its gain/phase ranges
    dm, dgm, dpm = ct.disk_margins(L_ct, W)
    assert m["disk_margin"] <= dm * (1 + 1e-9)
    assert m["disk_margin"] == pytest.approx(dm, rel=1e-3)
    assert m["disk_phase_margin"] == pytest.approx(dpm, rel=1e-3)
    assert 20 * np.log10(m["disk_gain_margin"][1]) == pytest.approx(dgm, rel=1e-3)   # (dB)


@pytest.mark.slow
def test_mimo_margins_match_python_control():
    # python-control's disk_margins example: a spinning body and a static controller
    P = ct.ss([[0, 10], [-10, 0]], np.eye(2), [[1, 10], [-10, 1]], 0)
    Kct = ct.ss([], [], [], [[1, -2], [0, 1]])
    p = _problem(P)
    Wm = W * (1 + 1e-6)                              # (the plant's poles at ±10j: off the grid)
    m = loop_margins(p, -Kct, at="y")                 # L_y = -P K = P Kct
    L_ct = P * Kct
    np.testing.assert_allclose(_resp(m["L"], Wm[::400]), _resp(L_ct, Wm[::400]), rtol=1e-9,
                               atol=1e-12)
    assert m["stable"]
    # ours is the full-block (unstructured) disk margin 2/‖S − T‖∞, a lower bound of the
    # multiloop one python-control bounds with μ and D-scalings (SLICOT AB13MD)
    dm, _, dpm = ct.disk_margins(L_ct, Wm)
    assert m["disk_margin"] <= dm * (1 + 1e-9)
    Lw = _resp(L_ct, Wm)
    Sw = [np.linalg.inv(np.eye(2) + Lw[:, :, k]) for k in range(len(Wm))]
    grid = 2.0 / max(np.linalg.svd(2 * Sk - np.eye(2), compute_uv=False)[0] for Sk in Sw)
    assert m["disk_margin"] <= grid * (1 + 1e-9)
    assert m["disk_margin"] == pytest.approx(grid, rel=1e-3)
    # multivariable modulus margin: min over the grid of the smallest singular value of I + L
    grid = min(np.linalg.svd(np.eye(2) + Lw[:, :, k], compute_uv=False)[-1] for k in range(len(Wm)))
    assert m["modulus_margin"] == pytest.approx(grid, rel=1e-3)


def test_mimo_loop_at_a_time_margins_on_the_grid():
    # a coupled 2x2 plant under a diagonal PI; channel i's loop with the other closed,
    # [L (I + E L)^-1]_ii, evaluated pointwise on the grid
    s = ct.tf("s")
    G = ct.ss(ct.tf([[[1.0], [0.5]], [[0.2], [2.0]]],
                    [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 1.0]]]) * ct.tf([1], [0.1, 1]))
    C = ct.ss(ct.append(ct.tf([2.0, 1.0], [1.0, 0.0]), ct.tf([1.0, 0.5], [1.0, 0.0])))
    p = _problem(G)
    m = loop_margins(p, -C, at="u")                  # L_u = -K G = C G
    assert m["stable"]
    Lw = _resp(ct.ss(C) * G, W)
    np.testing.assert_allclose(_resp(m["L"], W[::400]), Lw[:, :, ::400], rtol=1e-9, atol=1e-12)
    for i in range(2):
        E = np.eye(2)
        E[i, i] = 0.0
        Li = np.array([(Lw[:, :, k] @ np.linalg.inv(np.eye(2) + E @ Lw[:, :, k]))[i, i]
                       for k in range(len(W))])
        k = np.argmin(np.abs(np.abs(Li) - 1.0))        # the gain crossover on the grid
        pm_grid = (180.0 + np.degrees(np.angle(Li[k])) + 180.0) % 360.0 - 180.0
        assert m["gain_crossover"][i] == pytest.approx(W[k], rel=2e-3)
        assert m["phase_margin"][i] == pytest.approx(pm_grid, abs=0.5)
    del s


def test_an_unstable_loop_has_no_margin():
    G, C = _siso_cases()[0]
    p = _problem(G)
    m = loop_margins(p, -ct.ss(C) * 50.0)           # far too much gain: unstable
    assert not m["stable"]
    assert m["modulus_margin"] == 0.0 and m["disk_margin"] == 0.0


def test_plot_goals_draws_each_goal_as_its_norm_measures_it():
    import matplotlib
    matplotlib.use("Agg")
    import lmi
    from h2hinf import Hinf, Poles, hinfnorm, plot_goals
    from h2hinf.models import scherer_ex7
    P, part = scherer_ex7()
    p = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)], poles=Poles(min_decay=0.05))
    K = lmi.synthesize(p).K
    w = np.logspace(-4, 5, 20001)
    fig = plot_goals(p, K, omega=w)
    axes = fig.axes
    ev = p.evaluate(K)
    # the H2 goal's density integrates (1/π ∫_0^∞) to the squared norm (our state-space value)
    dens = axes[0].lines[0].get_ydata()
    assert np.trapezoid(dens, w) / np.pi == pytest.approx(ev["values"][0] ** 2, rel=1e-3)
    # the Hinf goal's σ̄ curve peaks at the exact norm (AB13DD-checked elsewhere), below it
    sv = axes[1].lines[0].get_ydata()
    g = hinfnorm(p.goal_channels(K)[1])[0]
    assert sv.max() <= g * (1 + 1e-9) and sv.max() == pytest.approx(g, rel=1e-3)
    assert axes[1].lines[2].get_ydata()[0] == 15.0                  # the bound line
    # the poles: every closed-loop eigenvalue drawn, the floor at -0.05
    x = np.concatenate([ln.get_xdata() for ln in axes[2].lines[:-2]])
    lam = np.linalg.eigvals(p.closed_loop(K).A)
    np.testing.assert_allclose(np.sort(x), np.sort(lam.real))
    assert axes[2].lines[-2].get_xdata()[0] == -0.05
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_named_loop_points_are_the_loops_at_those_channels_with_the_others_closed():
    """loop_transfer(at="u1") is MATLAB's getLoopTransfer at an analysis point: the loop at
    that control with every other loop closed. Oracle: python-control's interconnect of the
    plant and the controller, broken at u1 (injected at the plant's input u1, read at the
    controller's output u1), and at the measurement y2 likewise."""
    G = ct.ss([[-1.0, 2.0], [-2.0, -1.0]], [[1.0, 0.3], [0.2, 1.0]], [[1.0, 0.0], [0.4, 1.0]],
              [[0.0, 0.0], [0.0, 0.0]], inputs=["u1", "u2"], outputs=["y1", "y2"])
    Kc = ct.ss([[-3.0]], [[1.0, 0.5]], [[-2.0], [-0.7]], [[-1.0, 0.2], [0.1, -0.8]],
               inputs=["y1", "y2"], outputs=["u1", "u2"])          # u = K y
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    P = ct.ss(A, np.hstack([B, B]), np.vstack([C, C]), np.block([[D, D], [D, D]]),
              inputs=["w1", "w2", "u1", "u2"], outputs=["z1", "z2", "y1", "y2"])
    prob = Problem(P, nmeas=["y1", "y2"], ncon=["u1", "u2"], objective=H2(["w1"], ["z1"]))
    w = np.logspace(-2, 2, 60)
    # broken at u1: the plant sees u1 = d (injected), the controller's u1 is read out
    Gp = ct.ss(G.A, G.B, G.C, G.D, inputs=["d", "u2"], outputs=["y1", "y2"])
    Kp = ct.ss(Kc.A, Kc.B, Kc.C, Kc.D, inputs=["y1", "y2"], outputs=["k1", "u2"])
    T = ct.interconnect([Gp, Kp], inplist=["d"], outlist=["k1"], inputs=["d"], outputs=["k1"])
    L1 = loop_transfer(prob, Kc, at="u1")
    np.testing.assert_allclose(_resp(L1, w), -_resp(T, w), rtol=1e-9, atol=1e-12)
    # broken at y2: the controller sees y2 = d, the plant's y2 is read out
    Gq = ct.ss(G.A, G.B, G.C, G.D, inputs=["u1", "u2"], outputs=["y1", "g2"])
    Kq = ct.ss(Kc.A, Kc.B, Kc.C, Kc.D, inputs=["y1", "d"], outputs=["u1", "u2"])
    T2 = ct.interconnect([Gq, Kq], inplist=["d"], outlist=["g2"], inputs=["d"], outputs=["g2"])
    L2 = loop_transfer(prob, Kc, at=["y2"])
    np.testing.assert_allclose(_resp(L2, w), -_resp(T2, w), rtol=1e-9, atol=1e-12)
    # both controls: the full loop at u; margins at a named point are that loop's
    np.testing.assert_allclose(_resp(loop_transfer(prob, Kc, at=["u1", "u2"]), w),
                               _resp(loop_transfer(prob, Kc, at="u"), w), rtol=1e-12)
    m = loop_margins(prob, Kc, at="u1")
    gm, pm, *_ = ct.stability_margins(ct.ss(L1.A, L1.B, L1.C, L1.D))
    assert m["phase_margin"][0] == pytest.approx(pm, rel=1e-9)
    from h2hinf import ArgumentError
    for bad in ("u3", ["u1", "y1"], ["u1", "u1"], 3, []):
        with pytest.raises(ArgumentError):
            loop_transfer(prob, Kc, at=bad)
