"""No silent wrong answer, round 3: degenerate problems, the LMI's diagnosis, the studies'
arguments and files, bad data files."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import control as ct
import numpy as np
import pytest

import lmi
from h2hinf import DataFormatError, GoalError, H2HinfError, Hinf, H2, Problem
from h2hinf.models import scherer_ex7

from conftest import ab13dd, data_file


# -- degenerate problems ---------------------------------------------------------------------

@pytest.mark.parametrize("shape", ["nw = nz = 0", "nz = 0", "nw = 0"])
def test_a_goal_without_inputs_or_outputs_is_a_goal_error(shape):
    nw, nz = {"nw = nz = 0": (0, 0), "nz = 0": (1, 0), "nw = 0": (0, 1)}[shape]
    B = np.ones((1, nw + 1))
    C = np.ones((nz + 1, 1))
    P = ct.ss([[-1.0]], B, C, np.zeros((nz + 1, nw + 1)))
    with pytest.raises(GoalError, match="has no (inputs|outputs)"):
        Problem(P, 1, 1, objective=Hinf())


def test_a_goal_no_controller_moves_is_solved_at_its_constant_value():
    """z2 = w2 directly (no path from u): every controller gives exactly 1; the LMI and the
    tuner both end verified with that value."""
    import nonsmooth
    P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
              [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    prob = Problem(P, 1, 1, objective=H2([0], [0]), constraints=[Hinf([1], [1], bound=1.5)])
    r = lmi.synthesize(prob)
    assert r.success, r.message
    assert r.values[1] == pytest.approx(1.0, rel=1e-9)
    s = nonsmooth.tune(prob, order=1, start=r, seed=0)
    assert s.success and s.values[1] == pytest.approx(1.0, rel=1e-9)


# -- the LMI's infeasibility diagnosis -------------------------------------------------------

def _scherer_with_a_constant_channel():
    """Scherer Ex. 7 with one more input w2 and output z2 = w2 (1.0 for every controller)."""
    P, part = scherer_ex7()
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]          # the last input u, the last output y
    B2 = np.hstack([B[:, :-1], np.zeros((n, 1)), B[:, -1:]])
    C2 = np.vstack([C[:-1], np.zeros((1, n)), C[-1:]])
    D2 = np.zeros((p + 1, m + 1))
    D2[:p - 1, :m - 1] = D[:-1, :-1]
    D2[:p - 1, -1] = D[:-1, -1]
    D2[-1, :m - 1] = D[-1, :-1]
    D2[-1, -1] = D[-1, -1]
    D2[p - 1, m - 1] = 1.0                                # z2 = w2
    return ct.ss(A, B2, C2, D2), part, m - 1, p - 1


def test_the_diagnosis_bounds_each_goal_on_its_own_channel():
    """A constraint that is 1.0 for every controller (bound 1.5) beside an impossible one
    (Scherer's H∞ channel below its optimum 9.51): only the second is called impossible, and
    a controller meets the first — the whole plant's bound (≥ 9.5) said both before."""
    P, part, iw2, iz2 = _scherer_with_a_constant_channel()
    prob = Problem(P, 1, 1, objective=H2([0], part["h2_outputs"]),
                   constraints=[Hinf([iw2], [iz2], bound=1.5),
                                Hinf([0], part["hinf_outputs"], bound=5.0)])
    r = lmi.synthesize(prob)
    assert not r.success
    assert r.get("infeasible_goals") == [2], r.message
    # a controller that meets what the diagnosis did not call impossible: the H2 goal alone
    free = lmi.synthesize(prob.goal_alone(0))
    assert free.success
    chan = prob.goal_channels(free.K)[1]
    assert ab13dd(chan) == pytest.approx(1.0, rel=1e-9) and 1.0 <= 1.5


def test_a_numerical_failure_stays_a_numerical_failure(monkeypatch):
    """The diagnosis explains, it does not certify: with the solver failing numerically, the
    status is not turned into 'infeasible' even where a goal is proven impossible."""
    import lmi._synthesis as syn
    from h2hinf import INFEASIBLE
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=5.0)])
    res = syn.SynthesisResult(status="numerical_error", message="the solver failed")
    base = dict(regions=[], margin=1e-6, solver="CLARABEL", options={})
    syn._explain_infeasibility(prob, res, base)
    assert res.status == "numerical_error" != INFEASIBLE
    assert res.infeasible_goals == [1] and "proven lower bound" in res.message


# -- studies and CLIs: every argument checked before any computation ------------------------

@pytest.mark.parametrize("argv,needle", [
    (["sweep", "--param", "order", "--values", "8.5"], "must be ints"),
    (["sweep", "--param", "modulus-margin", "--values", "nan"], "must be finite"),
    (["sweep", "--param", "modulus-margin", "--values", "2"], "Wrob"),
    (["sweep", "--param", "suspension", "--values", "../x"], "not a known set"),
    (["sweep", "--param", "order", "--values", "8", "--jobs", "0"], "at least 1"),
])
def test_compare_sweep_rejects_bad_values_before_computing(argv, needle, tmp_path, capsys):
    from compare.__main__ import main
    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "o" / "points").exists()        # nothing computed


@pytest.mark.parametrize("what", ["a file", "unwritable"])
def test_clis_reject_an_output_folder_they_cannot_write(what, tmp_path, capsys):
    from compare.__main__ import main as compare_main
    from paper_figures.__main__ import main as figures_main
    if what == "a file":
        out = tmp_path / "f"
        out.write_text("x")
    else:
        if os.geteuid() == 0:
            out = Path("/proc/no-such-folder/out")              # root writes anywhere else
        else:
            ro = tmp_path / "ro"
            ro.mkdir()
            ro.chmod(0o500)
            out = ro / "out"
    for main, argv in ((figures_main, []), (compare_main, ["sweep", "--param", "order",
                                                           "--values", "8"])):
        with pytest.raises(SystemExit) as exc:
            main(argv + ["--out", str(out)])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert "--out" in err and "Traceback" not in err


def test_a_sweep_value_cannot_write_outside_its_folder(tmp_path):
    from compare.sweep import _point_file
    for v in ("../../etc/x", "a/b", "..", "/abs"):
        p = _point_file(tmp_path, "suspension", v, {"seed": 0})
        assert p.parent == tmp_path / "points" and "/" not in p.name and p.name != ".."
    # distinct values, distinct files
    assert _point_file(tmp_path, "suspension", "a/b", {}) != _point_file(tmp_path, "suspension",
                                                                         "a_b", {})


def test_failures_that_are_not_a_design_outcome_are_never_cached(tmp_path, monkeypatch):
    import h2hinf.models.etlf_design
    from compare.sweep import run_point
    from h2hinf import DataMissingError, SolverError

    def missing(*a, **k):
        raise DataMissingError("no data here")
    monkeypatch.setattr(h2hinf.models.etlf_design, "design", missing)
    rec = run_point("modulus-margin", 0.3, 0, 5, tmp_path)
    assert rec["failed"] and "DataMissingError" in rec["error"]
    assert not list((tmp_path / "points").glob("*.json")) if (tmp_path / "points").exists() \
        else True

    def impossible(*a, **k):
        raise SolverError("no design at this point")
    monkeypatch.setattr(h2hinf.models.etlf_design, "design", impossible)
    rec = run_point("modulus-margin", 0.3, 0, 5, tmp_path)
    assert not rec.get("failed") and "SolverError" in rec["error"]
    assert len(list((tmp_path / "points").glob("*.json"))) == 1   # a design outcome is cached


def test_the_sweep_exit_code_says_that_points_failed(tmp_path, monkeypatch, capsys):
    import h2hinf.models.etlf_design
    from compare.__main__ import main
    from h2hinf import DataMissingError

    def missing(*a, **k):
        raise DataMissingError("no data here")
    monkeypatch.setattr(h2hinf.models.etlf_design, "design", missing)
    rc = main(["sweep", "--param", "modulus-margin", "--values", "0.3", "--out", str(tmp_path)])
    assert rc == 1
    assert "not their design's outcome" in capsys.readouterr().err


def test_sweep_workers_end_with_their_parent_on_sigterm(tmp_path):
    """A sweep in a subprocess (two loky workers on long points), sent SIGTERM: the parent
    exits and no worker process is left."""
    env = dict(os.environ, H2HINF_DATA=str(data_file("compleib.json").parent))
    code = ("import sys; from compare.__main__ import main; "
            f"sys.exit(main(['sweep', '--param', 'modulus-margin', '--values', '0.25', '0.3', "
            f"'--jobs', '2', '--maxiter', '200', '--out', {str(tmp_path)!r}]))")
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)

    def children():
        out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(proc.pid)], capture_output=True,
                             text=True).stdout.split()
        return [int(p) for p in out]
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not children():
            time.sleep(0.5)
        kids = children()
        assert kids, "the sweep started no worker"
        time.sleep(3)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:              # (a hung parent: the whole group goes)
            os.killpg(proc.pid, signal.SIGKILL)
    time.sleep(2)
    alive = []
    for pid in kids:
        try:
            os.kill(pid, 0)
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split()[2] != "Z":
                    alive.append(pid)
        except (ProcessLookupError, FileNotFoundError):
            pass
    for pid in alive:                       # (clean up before failing)
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"workers {alive} outlived the sweep"
    assert proc.returncode != 0


# -- bad data files --------------------------------------------------------------------------

def test_bad_data_files_raise_the_data_error_naming_the_file(tmp_path):
    from h2hinf.models import dac_requirement_asd, load_compleib, platform_asd
    src = data_file("compleib.json").read_text()
    cases = [
        (lambda p: load_compleib("AC1", path=p), "c.json", src[:2000]),
        (lambda p: load_compleib("AC1", path=p), "d.json", json.dumps({"AC1": {"nx": 2}})),
        (lambda p: platform_asd([1.0], path=p), "s.json", '{"NLNM": {"P_s": [1, 2]}}'),
        (lambda p: platform_asd([1.0], path=p), "t.json", '{"NLNM": '),
        (lambda p: dac_requirement_asd([1.0], path=p), "e.txt", "1 2\n3 x\n"),
        (lambda p: dac_requirement_asd([1.0], path=p), "f.txt", "1 2\n"),
    ]
    for call, name, text in cases:
        p = tmp_path / name
        p.write_text(text)
        with pytest.raises(DataFormatError) as exc:
            call(p)
        assert str(p) in str(exc.value)
        assert isinstance(exc.value, H2HinfError) and isinstance(exc.value, ValueError)
