"""The README's ET-LF command, run and verified independently; its table pinned."""

import json

import numpy as np
import pytest

from conftest import data_file


@pytest.mark.slow
def test_pipeline_smoke(tmp_path, monkeypatch):
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from paper_figures.__main__ import main
    rc = main(["--out", str(tmp_path)])              # the README's command (about 20 s)
    res = json.loads((tmp_path / "results.json").read_text())
    assert rc == 0, res["requirements"]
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
    # the README's table, pinned at tolerances a regression would break; the refinement's
    # path differs at the rounding level between environments (a fresh venv: x_rms +0.7 %,
    # middle sizing -19 %), so the quantities that path moves most are pinned loosest
    assert res["x_rms_m"] == pytest.approx(2.94e-17, rel=0.02)
    assert res["x_rms_model"] == pytest.approx(1.006e-16, rel=0.02)
    assert res["gamma_dac"] == pytest.approx(0.989, abs=3e-3)
    assert res["gamma_dac_curve"] == pytest.approx(0.881, abs=3e-3)
    assert res["gamma_rob"] == pytest.approx(0.354, abs=5e-3)
    assert res["modulus_margin"] == pytest.approx(0.707, abs=6e-3)
    assert res["u_rms"] == pytest.approx([9.26, 0.11, 0.01], abs=0.05)
    assert res["sizing"][0] == pytest.approx(9.10e-8, rel=0.01)
    assert res["sizing"][1:] == pytest.approx([9.5e-10, 6.3e-11], rel=0.25)
    # the lowest order whose truncation meets every requirement (18 here; borderline by a
    # state between builds, as the previous model's 18/19 was)
    assert res["controller_order"] in (17, 18, 19)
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
    for name in ("fig3_cumulative_rms", "fig4_dac_noise", "fig5_nyquist", "figA1_bode"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        assert (tmp_path / f"{name}.pdf").exists()
    assert (tmp_path / "tableA3_sizing.csv").exists()
    assert "| K(s) | controller | 18 states |" in (tmp_path / "tableA2_systems.md").read_text() or \
        res["controller_order"] != 18
    for name in ("tableA1_signals.md", "tableA2_systems.md"):
        assert (tmp_path / name).read_text().count("\n") >= 12
