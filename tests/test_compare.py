"""Consistency checks of the conservatism study (checks that can fail)."""

import os

import numpy as np
import pytest

from compare.conservatism import conservatism, problem_by_name
from conftest import data_file
from h2hinf import H2, Hinf, Problem
from h2hinf.models import scherer_ex7


@pytest.mark.slow
def test_conservatism_rows_are_consistent():
    prob = problem_by_name("scherer-ex7")
    rows = conservatism(prob, orders=[1, 3], starts=1, seed=0, maxiter=200, progress=lambda *a: None)
    for r in rows:
        assert set(r) == {"method", "order", "goal", "value", "bound", "stable", "seconds"}
    obj = prob.goal_label(0)
    lower = min(r["value"] for r in rows if "lower" in r["method"] and r["goal"] == obj)
    # rows of designs that meet the constraint (value of goal 1 within its bound)
    by = {}
    for r in rows:
        by.setdefault((r["method"], r["order"]), {})[r["goal"]] = r
    cons = prob.goal_label(1)
    for (method, order), g in by.items():
        if "lower" in method or cons not in g or obj not in g:   # goal-alone rows: one goal
            continue
        feasible = g[cons]["value"] is not None and g[cons]["value"] <= 15.0 and g[obj]["stable"]
        if feasible:
            assert lower <= g[obj]["value"] * (1 + 1e-6), (method, order)
    for r in rows:
        if r["method"] == "lmi" and r["bound"] is not None:
            assert r["value"] <= r["bound"] * (1 + 1e-4)
    # the refinement removes the relaxation's conservatism at full order
    assert by[("nonsmooth-warm", 3)][obj]["value"] <= by[("lmi", 3)][obj]["value"] * (1 + 1e-6)
    # the Riccati H2 optimum is the published 7.748350599
    ric = [r for r in rows if r["method"] == "lower-riccati-h2"][0]
    assert ric["value"] == pytest.approx(7.748350599360575, rel=1e-8)


def test_reported_stability_is_real():
    import lmi
    from h2hinf import balred
    prob = problem_by_name("scherer-ex7")
    r = lmi.synthesize(prob)
    for k in (1, 2, 3):
        Kr = balred(r.K, k)
        ev = prob.evaluate(Kr)
        poles = np.linalg.eigvals(prob.closed_loop(Kr).A)
        assert ev["stable"] == bool(np.all(poles.real < 0))


@pytest.mark.slow
def test_sweep_parallel_and_resume(tmp_path, monkeypatch):
    from conftest import data_file
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from compare.sweep import sweep
    # two orders above the lowest reduced start (each point one short tune, not the whole
    # order search): the sweep's machinery — two processes, files per point, resume — is
    # what is tested here; that the designs meet the requirements is test_paper_figures'
    first = sweep("order", ["17", "18"], tmp_path, jobs=2, maxiter=2,
                  progress=lambda *a: None)
    assert [r["cached"] for r in first] == [False, False]
    files = sorted((tmp_path / "points").glob("*.json"))
    mtimes = [f.stat().st_mtime_ns for f in files]
    again = sweep("order", ["17", "18"], tmp_path, jobs=1, maxiter=2,
                  progress=lambda *a: None)
    assert [r["cached"] for r in again] == [True, True]          # nothing recomputed
    assert [f.stat().st_mtime_ns for f in files] == mtimes
    for a, b in zip(first, again):
        assert a["x_rms_m"] == b["x_rms_m"] and a["feasible"] == b["feasible"]
    assert [r["value"] for r in first] == [17, 18]
    # (the lowest reduced start is 16 on the default model; where two iterations leave it short
    # of a requirement the points are not padded: design() returns that order-16 design, as
    # documented)
    assert all(isinstance(r["feasible"], bool) and r["x_rms_m"] > 0 and 16 <= r["order"] <= 18
               for r in first)
    # the lower-bound curve: no design beats the unconstrained Riccati optimum of its own cost
    assert all(r["J"] >= r["J_lower_riccati"] * (1 - 1e-9) for r in first)


@pytest.mark.slow
def test_sweep_on_a_dask_local_cluster_matches_processes(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from conftest import data_file
    monkeypatch.setenv("H2HINF_DATA", str(data_file("compleib.json").parent))
    from compare.sweep import sweep
    values = ["17"]
    local = sweep("order", values, tmp_path / "jobs", jobs=1, maxiter=2,
                  progress=lambda *a: None)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = sweep("order", values, tmp_path / "dask", scheduler=cluster.scheduler_address,
                       maxiter=2, progress=lambda *a: None)
    assert [r["cached"] for r in remote] == [False] and len(local) == 1
    for a, b in zip(local, remote):
        assert a["x_rms_m"] == b["x_rms_m"] and a["gamma_dac"] == b["gamma_dac"]
        assert a["u_rms"] == b["u_rms"] and a["feasible"] == b["feasible"]


def test_performance_profile_against_hand_computed_ratios():
    from compare.perf_profiles import performance_profile, performance_ratios
    costs = [[1.0, 2.0, None],      # A best, B twice as costly, C failed
             [3.0, 3.0, 6.0],       # tie: both ratio 1
             [4.0, 1.0, 8.0],       # B best, A ×4, C ×8
             [None, None, None]]    # solved by nobody: left out
    r = performance_ratios(costs)
    np.testing.assert_array_equal(r, [[1, 2, np.inf], [1, 1, 2], [4, 1, 8]])
    taus, rho = performance_profile(costs, taus=[1, 2, 4, 8, 100])
    np.testing.assert_array_equal(rho[:, 0], [2 / 3, 2 / 3, 1, 1, 1])
    np.testing.assert_array_equal(rho[:, 1], [2 / 3, 1, 1, 1, 1])
    np.testing.assert_array_equal(rho[:, 2], [0, 1 / 3, 1 / 3, 2 / 3, 2 / 3])


def test_growth_exponent_recovers_a_power_law():
    from compare.cost_growth import growth_exponent
    n = np.array([4, 8, 16, 32, 64])
    assert growth_exponent(n, 3.0 * n ** 2.5) == pytest.approx(2.5, rel=1e-12)
    # points below n_min and failed runs are left out
    t = 3.0 * n.astype(float) ** 1.5
    t[0], t[-1] = 1e6, np.nan
    assert growth_exponent(n, t) == pytest.approx(1.5, rel=1e-12)


def test_every_study_has_a_module_with_main():
    import importlib

    from compare.__main__ import MODULES, build_parser
    subs = build_parser()._subparsers._group_actions[0].choices
    assert sorted(subs) == sorted(MODULES)
    for study, mod in MODULES.items():
        assert callable(importlib.import_module(f"compare.{mod}").main), study


@pytest.mark.parametrize("module", ["compare", "paper_figures"])
def test_every_help_text_renders(module, capsys):
    """``--help`` of each CLI and each study: argparse formats a help string only when asked,
    so a stray ``%`` (it expands ``%(default)s``) fails there and nowhere else."""
    import importlib
    main = importlib.import_module(f"{module}.__main__").main
    subs = [[]]
    if module == "compare":
        from compare.__main__ import MODULES
        subs += [[s] for s in MODULES]
    for sub in subs:
        with pytest.raises(SystemExit) as exc:
            main(sub + ["--help"])
        assert exc.value.code == 0, sub
        assert "usage:" in capsys.readouterr().out, sub


def test_compleib_study_rows_check_the_lower_bound():
    """compare compleib: a usable bound is checked against the fixed-order value; an
    unreliable one (ROC4: the full-control SDP ends optimal_inaccurate above the LMI
    controller's value) is dropped with a note, not used."""
    from compare.compleib_study import run
    rows = run(order=0, names=["AC2", "ROC4"], starts=1, seed=0,
               path=data_file("compleib.json"), progress=lambda *a: None)
    ac2, roc4 = rows
    assert ac2["full_order_lower"] is not None and ac2["above_lower_bound"] is True
    assert ac2["full_order_lower"] <= ac2["full_order_lmi"] * (1 + 1e-6)
    assert roc4["full_order_lower"] is None and "optimal_inaccurate" in roc4["full_order_lower_note"]
    assert "above_lower_bound" not in roc4


def _fake_pipeline(monkeypatch, calls):
    """Stand-ins for the ET-LF pipeline: deterministic records in microseconds."""
    import h2hinf.models.etlf_design as pp

    def design(params, order=None, seed=0, maxiter=40, progress=None, **kw):
        calls.append((params.Wrob, seed, maxiter))
        if params.Wrob > 0.7:
            raise ValueError("no controller meets the modulus margin")
        # the x_rms this point "achieves" rides in K, which the stand-in verify reads
        return pp.Design(E=None, K=params.Wrob * 1e-15 * (1 + seed) / maxiter, Ka=None, order=10,
                         controller_source="fake", min_decay=0.0)

    def verify(E, K, Ka, **kw):
        return {"x_rms_m": K, "x_rms_model": K, "gamma_dac": 0.5, "modulus_margin": 0.5,
                "u_rms": [1.0, 2.0, 3.0], "requirements": {"x": True}, "stable": True}

    monkeypatch.setattr(pp, "design", design)
    monkeypatch.setattr(pp, "verify", verify)
    monkeypatch.setattr(pp, "riccati_bound", lambda E, K, Ka: (1.0, 0.5))


def test_sweep_cache_is_keyed_atomic_and_survives_corruption(tmp_path, monkeypatch):
    from compare.sweep import sweep
    calls = []
    _fake_pipeline(monkeypatch, calls)
    quiet = dict(jobs=1, progress=None)
    # "0.25" and "0.250" are one point
    first = sweep("modulus-margin", ["0.25", "0.250", "0.3"], tmp_path, maxiter=5, **quiet)
    assert [r["value"] for r in first] == [0.25, 0.3] and len(calls) == 2
    # another --maxiter (or --seed) is another point, not a stale cache hit
    other = sweep("modulus-margin", ["0.25"], tmp_path, maxiter=6, **quiet)
    assert not other[0]["cached"] and other[0]["x_rms_m"] != first[0]["x_rms_m"]
    assert other[0]["options"]["maxiter"] == 6
    # a truncated, an empty and a '{}' point file are recomputed, the rest read
    files = sorted((tmp_path / "points").glob("modulus-margin=0.3__*.json"))
    assert len(files) == 1
    for text in ('{"param": "modulus-margin", "va', "", "{}"):
        files[0].write_text(text)
        again = sweep("modulus-margin", ["0.25", "0.3"], tmp_path, maxiter=5, **quiet)
        assert [r["cached"] for r in again] == [True, False]
        assert again[1]["x_rms_m"] == first[1]["x_rms_m"]
    assert not list((tmp_path / "points").glob("*.tmp"))      # no partial files left
    # a point whose design fails is recorded with its reason; the sweep goes on
    mixed = sweep("modulus-margin", ["0.8", "0.25"], tmp_path, maxiter=5, **quiet)
    assert mixed[0]["feasible"] is False and "modulus margin" in mixed[0]["error"]
    assert mixed[1]["feasible"] is True
    # interrupted after the first point, then resumed: the same records as one full run
    part = sweep("modulus-margin", ["0.25"], tmp_path / "b", maxiter=5, **quiet)
    resumed = sweep("modulus-margin", ["0.25", "0.3"], tmp_path / "b", maxiter=5, **quiet)
    full = sweep("modulus-margin", ["0.25", "0.3"], tmp_path / "c", maxiter=5, **quiet)
    strip = lambda rs: [{k: v for k, v in r.items() if k not in ("cached", "seconds")} for r in rs]
    assert strip(resumed) == strip(full) and part[0]["x_rms_m"] == full[0]["x_rms_m"]


def test_package_layers_have_no_cycle_and_nothing_imports_paper_figures():
    """DESIGN.md: lmi, nonsmooth and compare import h2hinf; compare and paper_figures import
    the others; nothing imports paper_figures (compare imported its pipeline, and
    paper_figures compare's plotting: a cycle).  h2hinf.models.etlf_design, the seed
    problem's chain, uses lmi and nonsmooth, and no other module of h2hinf imports it."""
    import ast
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    allowed = {"h2hinf": set(), "lmi": {"h2hinf"}, "nonsmooth": {"h2hinf"},
               "compare": {"h2hinf", "lmi", "nonsmooth"},
               "paper_figures": {"h2hinf", "lmi", "nonsmooth", "compare"}}
    chain = root / "h2hinf" / "models" / "etlf_design.py"
    bad = []
    for pkg, ok in allowed.items():
        for f in (root / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                mods = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                        [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                        and node.module else [])
                for m in mods:
                    top = m.split(".")[0]
                    # the seed problem's chain on the methods (issue 34) is the one module of
                    # h2hinf above lmi and nonsmooth; no other h2hinf module imports it
                    if f == chain and top in ("lmi", "nonsmooth"):
                        continue
                    if top in allowed and top != pkg and top not in ok:
                        bad.append(f"{f.relative_to(root)} imports {m}")
                    if m.endswith("etlf_design") and pkg == "h2hinf":
                        bad.append(f"{f.relative_to(root)} imports {m}")
            if pkg == "h2hinf" and f != chain and "etlf_design import" in f.read_text():
                bad.append(f"{f.relative_to(root)} imports the ET-LF chain")
    assert not bad, bad


def test_packages_use_each_other_only_through_public_names():
    """No library package imports an underscore module or name of another package (issue 16:
    17 such imports in 11 files, e.g. h2hinf._riccati.h2syn, h2hinf._norms._Prepared)."""
    import ast
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    pkgs = {"h2hinf", "lmi", "nonsmooth", "compare", "paper_figures"}
    bad = []
    for pkg in pkgs:
        for f in (root / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if not (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module):
                    continue
                parts = node.module.split(".")
                if parts[0] not in pkgs or parts[0] == pkg:
                    continue
                private = [p for p in parts[1:] if p.startswith("_") and p != "__main__"]
                private += [a.name for a in node.names if a.name.startswith("_")
                            and a.name != "__version__"]
                if private:
                    bad.append(f"{f.relative_to(root)}: from {node.module} import {private}")
    assert not bad, bad


def test_mutation_second_pass_switches_the_mutant_on_and_names_the_failing_test(tmp_path):
    """The second pass runs pytest in mutmut's ``mutants`` folder with the mutant switched on
    (``MUTANT_UNDER_TEST``, what mutmut's trampolines read): a test that fails only for that
    mutant kills it and is named; another mutant survives."""
    from compare import mutation
    tests = tmp_path / "mutants" / "tests"
    tests.mkdir(parents=True)
    (tests / "test_fake.py").write_text(
        "import os\n\ndef test_ok():\n    pass\n\n"
        "def test_catches():\n    assert os.environ.get('MUTANT_UNDER_TEST') != 'm.x_f__mutmut_1'\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"}
    assert mutation.second_pass(tmp_path, "m.x_f__mutmut_1", ["tests/test_fake.py"], env) == \
        (True, "tests/test_fake.py::test_catches")
    assert mutation.second_pass(tmp_path, "m.x_f__mutmut_2", ["tests/test_fake.py"], env) == (False, None)
    # the LMI's second pass: tests that call it, directly or through a helper of their file
    ids = mutation.second_pass_tests("lmi")
    assert "tests/test_reliability.py::test_synthesize_rejects_bad_arguments" in ids
    assert "tests/test_reliability.py::test_bad_arguments_get_named_library_errors" in ids
    assert "tests/test_api.py::test_freqresp_matches_python_control" not in ids


def test_mutation_study_interval_sorting_and_parsing(monkeypatch):
    """compare mutation: the Wilson interval against SciPy's, the survivors' first sorting
    on hand-made diffs, and the parser on mutmut's result lines (no mutmut run here)."""
    from scipy.stats import binomtest
    from compare import mutation
    for k, n in [(0, 10), (7, 10), (163, 200), (200, 200)]:
        ci = binomtest(k, n).proportion_ci(method="wilson")
        np.testing.assert_allclose(mutation.wilson(k, n), (ci.low, ci.high), rtol=1e-12, atol=1e-15)
    head = "--- h2hinf/_norms.py\n+++ h2hinf/_norms.py\n@@ -1,2 +1,2 @@\n"
    assert mutation.kind(head + '-    check(x, "gramians")\n+    check(x, "XXgramiansXX")\n') == "string"
    assert mutation.kind(head + "-    tol = 1e-10\n+    tol = 1.0000000001e-10\n") == "number"
    assert mutation.kind(head + "-    if a < b:\n+    if a <= b:\n") == "code"
    out = ("    h2hinf._norms.x_h2norm__mutmut_5: survived\n"
           "    h2hinf._norms.xǁPreparedSystemǁpencil_eigs__mutmut_11: killed\n"
           "    lmi._synthesis.x__lift__mutmut_2: no tests\nnot a result line\n")
    monkeypatch.setattr(mutation, "_mutmut", lambda *a, **k: out)
    assert mutation.results(".") == {"h2hinf._norms.x_h2norm__mutmut_5": "survived",
                                     "h2hinf._norms.xǁPreparedSystemǁpencil_eigs__mutmut_11": "killed",
                                     "lmi._synthesis.x__lift__mutmut_2": "no tests"}
    # the per-module mutmut section: valid TOML naming files that exist
    import tomllib
    from pathlib import Path
    root = Path(mutation.__file__).resolve().parent.parent
    for m, (path, prefix, tests) in mutation.MODULES.items():
        cfg = tomllib.loads(mutation._config(m))["tool"]["mutmut"]
        assert cfg["only_mutate"] == [path] and cfg["pytest_add_cli_args_test_selection"] == tests
        files = [t for t in tests if t.startswith("tests/")]     # the rest: pytest options
        assert (root / path).exists() and files and all((root / t).exists() for t in files)
        assert prefix == path[:-3].replace("/", ".") + "."


@pytest.mark.parametrize("frac", [0.9, 0.95])
def test_h2_dual_lower_bound_meets_the_lmi_optimum_of_h2_constraints_on_the_same_inputs(frac):
    """Scherer Ex. 7, H2 of w → z_2 s.t. H2 of w → z_∞ ≤ b (b between that goal's own optimum and
    its value at the objective's optimum, so the constraint is active): the goals share their
    input, so the SGC97 LMI is exact (one controllability Gramian certifies both) and the
    Lagrangian bound (Riccati, compare.conservatism.h2_dual_lower_bound) meets it — weak
    duality below the LMI's verified value, strong duality within 1e-4."""
    from compare.conservatism import h2_dual_lower_bound
    import lmi
    S, part = scherer_ex7()
    alone = lmi.synthesize(Problem(S, 1, 1, objective=H2(0, part["hinf_outputs"])))
    free = lmi.synthesize(Problem(S, 1, 1, objective=H2(0, part["h2_outputs"])))
    at_free = Problem(S, 1, 1, objective=H2(0, part["hinf_outputs"])).evaluate(free.K)["values"][0]
    b = alone.values[0] + frac * (at_free - alone.values[0])
    prob = Problem(S, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[H2(0, part["hinf_outputs"], bound=b)])
    r = lmi.synthesize(prob)
    assert r.success, r.message
    lb, lam = h2_dual_lower_bound(prob)
    assert lam[0] > 0                                   # the constraint is active
    assert lb <= r.values[0] * (1 + 1e-7)
    assert lb >= r.values[0] * (1 - 1e-4)
    assert lb > free.values[0] * (1 + 1e-6)             # above the unconstrained optimum
    # an H∞ constraint, or H2 constraints on other inputs: no such bound
    assert h2_dual_lower_bound(Problem(S, 1, 1, objective=H2(0, part["h2_outputs"]),
                                       constraints=[Hinf(0, part["hinf_outputs"], bound=20)])) is None


@pytest.mark.slow
def test_etlf_mixed_lmi_with_clarabel_is_verified_and_within_two_of_the_dual_bound():
    """ET-LF (x_rms s.t. ‖W_rob S‖∞ ≤ 1 and u_rms ≤ 10 V each), Clarabel: with the constraints'
    inputs as given, every route ended in a solver error; W_rob S's d, matched to the sensing
    noise (ε/√2), gives a verified controller.  Its constraints hold on a frequency grid
    (no closed-loop state-space matrix), and its bound is within 2× of the Lagrangian lower
    bound of the u constraints (the conservatism study's :func:`h2_dual_lower_bound`, a Riccati
    problem: no controller meeting them does better)."""
    from compare.conservatism import h2_dual_lower_bound
    import lmi
    from test_lmi import _etlf_start_problem
    from h2hinf.models.etlf_design import verify
    E, Ka, prob, K0 = _etlf_start_problem()
    assert lmi.matched_input_scales(prob)[1] == pytest.approx(1e-13 / np.sqrt(2), rel=1e-12)
    r = lmi.synthesize(prob)
    assert r.success, r.message
    assert any(a["route"] == "matched-inputs" and a["success"] for a in r.attempts)
    assert all(v <= b for v, b in zip(r.values, r.bounds))
    v = verify(E, r.K, Ka)
    # the problem's goals [x_rms, W_rob S, u1..3] are E's goals [0, 2, 3, 4, 5]
    grid = np.array(v["values_grid"])[[0, 2, 3, 4, 5]]
    assert np.all(grid[1:] <= np.array(r.bounds[1:]) * (1 + 1e-3))
    assert grid[0] == pytest.approx(r.values[0], rel=1e-2)
    assert v["modulus_margin"] >= 0.25 * (1 - 1e-3)
    lb, lam = h2_dual_lower_bound(prob)
    assert lb <= prob.evaluate(K0)["values"][0] * (1 + 1e-9)   # K0 meets the u constraints
    assert lb <= r.values[0] <= r.bounds[0] <= 2 * lb


def test_the_studies_tables_in_the_docs_are_what_their_json_gives():
    """issue 35: no number of docs/studies.rst's measurement tables is typed by hand; each is
    generated from a study's JSON in docs/measurements (python -m compare docs-tables), and
    every marked table is there and current."""
    from pathlib import Path
    from compare import docs_tables
    text = docs_tables.STUDIES_RST.read_text()
    for name, (stem, _) in docs_tables.STUDIES.items():
        assert f".. begin-measurements: {name}" in text, name
        assert (docs_tables.MEASUREMENTS / stem).exists(), stem
        assert name in docs_tables.json.loads(
            (docs_tables.MEASUREMENTS / "provenance.json").read_text())
    assert docs_tables.rewrite(text, list(docs_tables.STUDIES)) == text
    assert Path(docs_tables.MEASUREMENTS / "bench_norms.png").exists()


def test_bench_norms_rows_at_each_thread_count_quiet_and_busy():
    """issue 36: bench-norms times each order at 1 and 2 BLAS threads, quiet and beside a busy
    second process; every value agrees with SLICOT's (AB13DD, AB13BD, run here too)."""
    from compare import bench_norms
    rows = bench_norms.run(orders=(8, 30), repeats=1, threads=(1, 2), progress=lambda s: None)
    assert [(r["n"], r["threads"], r["busy"]) for r in rows] == [
        (n, t, b) for b in (False, True) for t in (1, 2) for n in (8, 30)]
    for r in rows:
        assert r["hinf_rel_diff"] <= 1e-8 and r["h2_rel_diff"] <= 1e-8, r
        assert ("t_hinf_ctrl_scipy" in r) == (not r["busy"] and r["threads"] == 2)
    # the busy process was there and is gone
    import subprocess
    with bench_norms.busy_process() as proc:
        assert proc.poll() is None
    assert proc.poll() is not None and proc.returncode != 0


def test_versus_summary_counts_and_medians():
    """The summary of ``compare versus`` from rows whose counts and medians are known."""
    from compare.versus import summary
    rows = [{"plant": "a", "baseline": {"success": True, "value": 1.0, "seconds": 4.0, "nit": 10},
             "current": {"success": True, "value": 1.0 + 1e-6, "seconds": 1.0, "nit": 5}},
            {"plant": "b", "baseline": {"success": True, "value": 2.0, "seconds": 2.0, "nit": 30},
             "current": {"success": True, "value": 1.9, "seconds": 3.0, "nit": 20}},
            {"plant": "c", "baseline": {"success": False, "value": 5.0, "seconds": 9.0, "nit": 1},
             "current": {"success": True, "value": 3.0, "seconds": 1.0, "nit": 1}}]
    s = summary(rows, "abc1234", {"seed": 0}, 1e-4)
    assert (s["plants"], s["solved_baseline"], s["solved_current"], s["solved_both"]) == (3, 2, 3, 2)
    assert s["median_seconds_baseline"] == 3.0 and s["median_seconds_current"] == 2.0
    assert (s["same_value"], s["better"], s["worse"]) == (1, 1, 0)
    assert s["worst_rel_diff"] == pytest.approx(1e-6)


@pytest.mark.slow
def test_versus_runs_both_trees_in_subprocesses(tmp_path):
    """``compare versus`` against this very commit: each tree's tune in its own process gives
    the same value (the same code), and the worktree is removed afterwards."""
    import subprocess
    from compare import versus
    rows = versus.run("HEAD", ["AC7"], {"seed": 0, "starts": 1, "n_jobs": 1},
                      progress=lambda s: None)
    b, c = rows[0]["baseline"], rows[0]["current"]
    assert "error" not in b and "error" not in c, (b, c)
    assert b["starts_run"] == c["starts_run"] == 1 and b["nx"] == 9
    assert rows[-1]["summary"] and rows[-1]["plants"] == 1
    wt = subprocess.run(["git", "-C", str(versus.ROOT), "worktree", "list"], capture_output=True,
                        text=True).stdout
    assert "baseline" not in wt


@pytest.mark.slow
def test_profiles_give_per_call_stages_below_the_total():
    """``compare profiles`` (this tree): each stage's time per call or iteration is at most
    the total, and the tune profile ran its iterations."""
    from compare import profiles
    res = profiles.run(None, calls=3, iterations=2, rounds=2, progress=lambda s: None)
    for which in ("hinfnorm", "tune"):
        r = res[which]["current"]
        assert "error" not in r, r
        assert set(r["stages"]) == set(profiles.STAGES[which])
        assert all(0 <= v <= r["seconds_per_unit"] * 1.01 for v in r["stages"].values())
        # the kept round is the fastest of the rounds, which are all recorded
        rounds = r["seconds_per_unit_rounds"]
        assert len(rounds) == 2 and rounds == sorted(rounds)
        assert r["seconds_per_unit"] == rounds[0]
    assert res["tune"]["current"]["units"] >= 1
