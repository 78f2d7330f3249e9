"""Every script in examples/ runs, and its numbers are the ones it claims (small sizes),
each checked against an oracle the example did not compute with (SLICOT AB13DD/AB13BD on
python-control's own closed loops, published values, python-control's responses)."""

import runpy
from pathlib import Path

import control as ct
import numpy as np
import pytest

from conftest import ab13bd, ab13dd, data_file
from h2hinf import H2, Hinf, Problem
from h2hinf.models import scherer_ex7

slycot = pytest.importorskip("slycot")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == [
        "design_search.py", "etlf_design.py", "export_controller.py", "loop_analysis.py",
        "mixed_h2_hinf_tradeoff.py", "pid_tuning.py", "robust_mimo.py", "robust_siso.py"]


def test_robust_siso_example_reaches_hinfsyn():
    r, gam = _load("robust_siso.py")["main"]()
    assert r.success and r.values[0] <= 1.01 * gam


def test_robust_mimo_example_matches_the_book_and_hinfsyn():
    ex = _load("robust_mimo.py")
    for (wb1, wb2), book, gam, _, r in ex["main"]():
        P = ex["generalized_plant"](wb1, wb2)
        achieved = ab13dd(P.lft(r.K, nu=2, ny=2))         # SLICOT on python-control's LFT
        assert r.success and achieved <= r.bounds[0] * (1 + 1e-9)
        assert achieved <= gam * (1 + 1e-3)                # SB10AD's γ
        assert abs(achieved / book - 1) <= 2e-3            # Skogestad & Postlethwaite, Ex. 3.8


def test_design_search_example_runs_the_chain_on_scherer_ex7():
    r, s = _load("design_search.py")["main"]()
    assert r.success and s.success, s.message
    assert s.order <= s.k_min <= r.K.nstates
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    hinf = ab13dd(prob.goal_channels(s.K)[1])             # SLICOT on the returned loop
    assert hinf <= 15.0 * (1 + 1e-9)
    assert s.values[0] >= 7.748350599360575 * (1 - 1e-6)  # the unconstrained H2 optimum
    assert s.convergence in ("stationary", "relative_progress")


def test_mixed_tradeoff_example():
    rows = _load("mixed_h2_hinf_tradeoff.py")["main"](gammas=(15.0,), order=1, maxiter=30)
    g0, r, s = rows[0]
    assert r.success and r.values[1] <= g0
    assert s.success and s.values[1] <= g0
    # neither beats the unconstrained H2 optimum 7.748350599 (Riccati, published)
    assert min(r.values[0], s.values[0]) >= 7.748350599 * (1 - 1e-6)


def test_pid_example_matches_its_brute_force_reference_and_keeps_the_pidf_form():
    ex = _load("pid_tuning.py")
    r, (kp, ki, kd), g_ref, v_ref = ex["main"](n_grid=7)
    # within 0.5 % of the brute-force reference (issue 18), scored by SLICOT on python-control's LFT
    P = ex["plant"]()
    cl = P.lft(r.K, nu=1, ny=1)                           # [d1, d2] -> [yp, zu, e]
    h2 = ab13bd(cl[[0, 1], 0])
    hinf = ab13dd(cl[2, 1])
    cl_ref = P.lft(ex["pidf"](*g_ref), nu=1, ny=1)
    assert r.success and hinf <= ex["S_MAX"] * (1 + 1e-9)
    assert h2 <= ab13bd(cl_ref[[0, 1], 0]) * 1.005
    # the masks held: A_K, B_K are the PIDF's, and the gains read back give the same controller
    K0 = ex["pidf"](kp, ki, kd)
    np.testing.assert_array_equal(r.K.A, K0.A)
    np.testing.assert_array_equal(r.K.B, K0.B)
    s = ct.tf("s")
    C = kp + ki / s + kd * s / (ex["TF"] * s + 1)
    w = np.logspace(-2, 2, 9)
    np.testing.assert_allclose(np.squeeze(r.K(1j * w)), np.squeeze(C(1j * w)), rtol=1e-9)


def test_export_example_sections_and_sampled_loop():
    out = _load("export_controller.py")["main"]()
    T, Kd, Kc, g = out["T"], out["Kd"], out["K"], out["g"]
    from scipy.signal import sosfreqz
    w = np.logspace(-2, np.log10(0.9 * np.pi / T), 25)
    # the second-order sections are the discrete controller (python-control's response)
    _, h = sosfreqz(out["sos"], worN=w * T)
    np.testing.assert_allclose(h, np.squeeze(Kd(np.exp(1j * w * T))), rtol=1e-6)
    # prewarping: exact at the crossover, which is where |g K| = 1 (python-control's response)
    assert out["match"] < 1e-9
    assert abs(abs(np.squeeze((g * Kc)(1j * out["wc"]))) - 1) < 2e-3
    # the sampled loop is stable and its sensitivity peak stays near the continuous one
    gd = ct.c2d(ct.ss(g), T, method="zoh")
    poles = ct.feedback(gd * Kd, 1).poles()
    assert np.max(np.abs(poles)) < 1 and out["rho"] < 1
    assert abs(out["peak_sampled"] / out["peak_continuous"] - 1) < 0.05


@pytest.mark.slow
def test_etlf_example_state_space_and_grid_agree():
    data_file("compleib.json")           # the ET data beside it: fail under CI when missing
    d, v = _load("etlf_design.py")["main"]()      # at order 18 (k_min): no order search
    assert all(v["requirements"].values())
    # every goal by our state-space norms and by the independent frequency grid
    np.testing.assert_allclose(v["values_state_space"], v["values_grid"], rtol=2e-2)


def test_loop_analysis_example_margins_and_goals():
    import control as ct
    s, m, fig = _load("loop_analysis.py")["main"]()
    assert s.success, s.message
    # the margins of L = -K P_yu, P_yu read from the plant by python-control (an independent
    # construction of the loop)
    P, part = scherer_ex7()
    Pyu = ct.ss(P.A, P.B[:, [-1]], P.C[[-1], :], P.D[[-1]][:, [-1]])
    gm, pm, *_ = ct.stability_margins(-(s.K * Pyu))
    assert m["phase_margin"][0] == pytest.approx(pm, rel=1e-6)
    assert m["gain_margin"][0] == pytest.approx(gm, rel=1e-6)
    assert len(fig.axes) >= 3


def test_the_readme_first_design_runs_as_written():
    """issue 35: the README's example runs as it stands (its first python block), and what it
    prints is checked against independent oracles."""
    import re
    import control as ct
    text = (EXAMPLES.parent / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    ns = {}
    exec(compile(block, "README.md", "exec"), ns)
    r, s, m, prob = ns["r"], ns["s"], ns["m"], ns["prob"]
    assert r.success and s.success, (r.message, s.message)
    # SLICOT's AB13DD on the tuned loop's constrained channel: the bound holds
    assert ab13dd(prob.goal_channels(s.K)[1]) <= 2.0 * (1 + 1e-9)
    # the LMI's H2 certificate bounds its achieved value; the tune is no worse than it
    assert r.values[0] <= r.bounds[0] * (1 + 1e-9)
    # the margins of L = -K G as python-control computes them on its own product
    gm, pm, _, _, wgc, _ = ct.stability_margins(-(s.K * ns["G"]))
    assert m["phase_margin"][0] == pytest.approx(pm, rel=1e-6)
    assert m["gain_crossover"][0] == pytest.approx(wgc, rel=1e-6)
    assert ns["ex"].Kd.dt == pytest.approx(1e-3)
