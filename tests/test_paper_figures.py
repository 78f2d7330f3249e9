"""The README's ET-LF command, run and verified independently: what its design guarantees."""

import json

import numpy as np
import pytest

from conftest import data_file


@pytest.mark.slow
def test_pipeline_smoke(tmp_path, monkeypatch):
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from paper_figures.__main__ import main
    rc = main(["--out", str(tmp_path)])              # the README's command
    res = json.loads((tmp_path / "results.json").read_text())
    assert rc == 0, res["requirements"]
    check_results(tmp_path)
    check_readme(res)


@pytest.mark.slow
def test_pipeline_reproduces_on_one_blas_thread_with_a_spec_moved_by_1e_3(tmp_path, monkeypatch):
    """Issue 32: the README's command on one BLAS thread, its modulus margin moved by 1e-3
    relative, gives the README's design to what a converged design guarantees."""
    from threadpoolctl import threadpool_limits
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from paper_figures.__main__ import main
    with threadpool_limits(limits=1, user_api="blas"):
        rc = main(["--out", str(tmp_path), "--modulus-margin", "0.25025", "--jobs", "1"])
    res = json.loads((tmp_path / "results.json").read_text())
    assert rc == 0, res["requirements"]
    assert res["modulus_margin"] >= 0.25025
    check_readme(res)


def check_readme(res):
    """The README's ET-LF table: written by paper_figures.readme (not by hand), and what this
    run of the same command gives, to what a converged design guarantees on another machine."""
    from pathlib import Path
    from paper_figures import readme
    text = (Path(__file__).parents[1] / "README.md").read_text()
    block = readme.current(text)
    order, x_rms, met = readme.values(block)
    # generated: the table's layout is the module's (its rows and columns), for its own values
    assert [line.split("|")[1] for line in block.splitlines()] == \
        [line.split("|")[1] for line in readme.table(res).splitlines()]
    assert met and all(res["requirements"].values())
    assert abs(order - res["controller_order"]) <= readme.ORDER_SPREAD, (order, res["controller_order"])
    ratio = max(x_rms, res["x_rms_m"]) / min(x_rms, res["x_rms_m"])
    assert ratio < readme.X_RMS_RATIO, (x_rms, res["x_rms_m"])
    assert res["tune"]["convergence"] in ("stationary", "relative_progress"), res["tune"]


def test_readme_table_is_written_between_its_markers_and_checked(tmp_path):
    import copy
    from paper_figures import readme
    res = {"controller_order": 7, "x_rms_m": 6.5e-14, "modulus_margin": 0.27, "gamma_dac": 0.85,
           "u_rms": [9.9, 9.9, 9.9], "requirements": {"a": True},
           "sampled": {"requirements": {"b": True}}, "parameters": {"Wrob": 0.25},
           "paper": {"x_rms_m": 9.88e-14, "gamma_dac": 1.07, "u_rms": [6.0, 1.5, 1.3]},
           "tune": {"status": "converged", "convergence": "stationary", "nit": 12},
           "stage_seconds": {"model": 1.0, "tune": 50.0, "total": 60.0}}
    (tmp_path / "r.json").write_text(json.dumps(res))
    md = tmp_path / "README.md"
    md.write_text(f"# x\n\n{readme.BEGIN}\nold\n{readme.END}\n\nrest\n")
    assert readme.main([str(tmp_path / "r.json"), str(md), "--check"]) == 1
    assert readme.main([str(tmp_path / "r.json"), str(md)]) == 0
    text = md.read_text()
    assert text.startswith("# x\n\n" + readme.BEGIN) and text.endswith(readme.END + "\n\nrest\n")
    assert readme.values(readme.current(text)) == (7, 6.5e-14, True)
    assert readme.main([str(tmp_path / "r.json"), str(md), "--check"]) == 0
    bad = copy.deepcopy(res)
    bad["sampled"]["requirements"]["b"] = False       # a failed requirement shows as NO
    assert readme.values(readme.table(bad))[2] is False
    md.write_text("no markers\n")
    with pytest.raises(SystemExit) as e:
        readme.main([str(tmp_path / "r.json"), str(md)])
    assert e.value.code == 2


def check_results(tmp_path):
    """What a run of the README's command guarantees, read from its folder."""
    res = json.loads((tmp_path / "results.json").read_text())
    for key in ("x_rms_m", "x_rms_model", "gamma_dac", "gamma_rob", "modulus_margin", "gain_margin",
                "phase_margin", "u_rms", "Ka", "sizing", "controller", "suspension",
                "generalized_plant", "stage_seconds", "paper", "x_rms_by_source",
                "x_rms_lower_edges", "gamma_dac_curve", "active_constraints"):
        assert key in res
    # requirements, as the issue states them
    assert res["x_rms_m"] <= 1e-13
    assert res["modulus_margin"] >= 0.25
    assert res["gamma_dac"] <= 1.0
    assert all(u <= 10.0 for u in res["u_rms"])
    # the headline is the whole motion: the sources add in quadrature to it, the seismic
    # term dominates (issue 14), and x_rms grows as the band's lower edge moves down
    src = res["x_rms_by_source"]
    assert np.sqrt(sum(x ** 2 for x in src.values())) == pytest.approx(res["x_rms_m"], rel=1e-6)
    assert src["seismic"] == max(src.values())
    edges = [res["x_rms_lower_edges"][k] for k in ("1 mHz", "2 mHz", "5 mHz", "10 mHz")]
    assert all(a >= b for a, b in zip(edges, edges[1:])) and edges[-1] >= res["x_rms_m"] * (1 - 1e-9)
    assert res["gamma_dac_curve"] <= 1.0
    # what a design of the search guarantees, not the bits of one path: every requirement
    # met (above), the order under a bound, the DAC requirement against the curve and its
    # fit moving together (both set by Ka alone)
    assert 1 <= res["controller_order"] <= res["lowest_order_reduced_start"] + 3
    assert res["lowest_order_reduced_start"] <= 20
    assert res["gamma_dac_curve"] / res["gamma_dac"] == pytest.approx(0.890, abs=3e-3)
    # the platform filter is the well-conditioned one (issue 14), its error reported
    pf = res["platform_filter"]
    assert pf["form"] == "sections" and pf["states"] == 12
    assert pf["min_relative_pole_separation"] >= 0.1 and pf["hankel_sv_smallest_ratio"] > 1e-6
    assert pf["fit_error_db"]["worst"] <= 1.5
    assert -1.5 <= pf["realised_vs_data_db"]["min"] and pf["realised_vs_data_db"]["max"] <= 1.5
    # Ka is a result: each actuator's gain and controller row rescaled together (the loop
    # unchanged) so that every DAC's range is spent (h2hinf.models.etlf_design.balance_actuators)
    assert res["start"]["balanced"]["alpha"][0] < 1
    assert res["start"]["source"] == "riccati"
    # every closed-loop pole at Re <= -0.01 rad/s
    assert res["closed_loop_max_real_pole"] <= -0.01
    # the search's records (nonsmooth.design_search): each tune says how it stopped; the
    # returned design met every requirement, and the final tune's stop is recorded
    assert res["orders"] and all({"order", "start", "status", "convergence", "nit",
                                  "requirements_met"} <= set(o) for o in res["orders"])
    assert any(o["requirements_met"] and o["order"] == res["controller_order"]
               for o in res["orders"])
    assert "convergence" in res["tune"] and "stationarity" in res["tune"]
    # the final tune stopped on a convergence test (the x_rms target, stationarity or relative
    # progress), not on its iteration budget
    assert res["tune"]["convergence"] in ("target", "stationary", "relative_progress")
    # state-space norms agree with the frequency-domain LFT grid (ratio form)
    ss, grid = np.array(res["values_state_space"]), np.array(res["values_grid"])
    assert np.all(np.abs(ss / grid - 1) < 0.02)
    # the reported controller and suspension rebuild the modulus margin: S = 1/(1 + G Ka K)
    import control as ct
    G = ct.ss(*(np.array(res["suspension"][k]) for k in "ABCD"))
    K = ct.ss(*(np.array(res["controller"][k]) for k in "ABCD"))
    Ka = np.diag(res["Ka"])
    f = np.logspace(-2, 2, 3000)
    L = np.array([(ct.evalfr(G, 2j * np.pi * x) @ Ka @ ct.evalfr(K, 2j * np.pi * x)).item() for x in f])
    assert np.min(np.abs(1 + L)) == pytest.approx(res["modulus_margin"], rel=0.02)
    # issue 18: the controller exported at 16384 Hz meets every requirement in the sampled loop,
    # and its sections are python-control's prewarped Tustin map of the reported controller
    smp = res["sampled"]
    assert all(smp["requirements"].values()) and smp["spectral_radius"] < 1
    assert smp["x_rms_m"] == pytest.approx(res["x_rms_m"], rel=1e-4)
    from scipy.signal import sosfreqz
    fs, wp = smp["fs"], 2 * np.pi * smp["prewarp_hz"]
    Kd = ct.c2d(K, 1 / fs, method="tustin", prewarp_frequency=wp)
    w = 2 * np.pi * np.logspace(-2, 2, 40)
    for ch in smp["controller"]:
        _, h = sosfreqz(np.array(ch["sos"]), worN=w / fs)
        # poles at z = 1 - 1e-6: sections and python-control's state space agree to ~3e-6
        np.testing.assert_allclose(h, np.squeeze(Kd[ch["output"], 0](np.exp(1j * w / fs))),
                                   rtol=1e-4)
    for name in ("fig3_cumulative_rms", "fig4_dac_noise", "fig5_nyquist", "figA1_bode"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        assert (tmp_path / f"{name}.pdf").exists()
    assert (tmp_path / "tableA3_sizing.csv").exists()
    assert f"| K(s) | controller | {res['controller_order']} states |" in \
        (tmp_path / "tableA2_systems.md").read_text()
    for name in ("tableA1_signals.md", "tableA2_systems.md"):
        assert (tmp_path / name).read_text().count("\n") >= 12
