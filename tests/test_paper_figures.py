"""A quick low-order smoke run of the ET-LF pipeline, verified independently."""

import json

import numpy as np
import pytest

from conftest import data_file


@pytest.mark.slow
def test_pipeline_smoke(tmp_path, monkeypatch):
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from paper_figures.__main__ import main
    rc = main(["--out", str(tmp_path), "--maxiter", "3"])
    res = json.loads((tmp_path / "results.json").read_text())
    assert rc == 0, res["requirements"]
    for key in ("x_rms_m", "x_rms_model", "gamma_dac", "gamma_rob", "modulus_margin", "gain_margin",
                "phase_margin", "u_rms", "Ka", "sizing", "controller", "suspension",
                "generalized_plant", "stage_seconds", "paper"):
        assert key in res
    # requirements, as the issue states them
    assert res["x_rms_m"] <= 1e-13
    assert res["modulus_margin"] >= 0.25
    assert res["gamma_dac"] <= 1.0
    assert all(u <= 10.0 for u in res["u_rms"])
    # the README's table, pinned at tolerances a regression would break (x_rms differs by 0.5 %
    # between numpy/scipy builds: 6.061e-16 here, 6.089e-16 in a fresh venv)
    assert res["x_rms_m"] == pytest.approx(6.08e-16, rel=0.01)
    assert res["x_rms_model"] == pytest.approx(5.23e-15, rel=0.01)
    assert res["gamma_dac"] == pytest.approx(0.808, abs=2e-3)
    assert res["gamma_rob"] == pytest.approx(0.354, abs=2e-3)
    assert res["modulus_margin"] == pytest.approx(0.706, abs=2e-3)
    assert res["u_rms"] == pytest.approx([8.38, 0.10, 0.17], abs=0.01)
    assert res["sizing"] == pytest.approx([1.0e-7, 1.19e-9, 7.26e-11], rel=0.01)
    # the lowest order whose truncation meets every requirement is borderline between 18 and 19:
    # 19 in the development venv, 18 in a fresh one (same package versions); the values above agree
    assert res["controller_order"] in (18, 19)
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
