"""Where the time goes: profiles of ``hinfnorm`` and of one ET-LF tune iteration, this tree
against an earlier commit.

``python -m compare profiles --baseline REV --out DIR`` runs, in a fresh subprocess per tree
(``REV`` checked out into a temporary git worktree, and this tree), on one BLAS thread, under
:mod:`cProfile`:

* ``hinfnorm`` at n = 60 (the seeded 3 × 3 system of ``bench-norms``, modes damped down to
  ζ = 1e-3), ``--calls`` calls;
* the ET-LF tune at order 18: the H2 Riccati controller of the ET-LF model at its sized
  gains (:func:`h2hinf.models.etlf_design.sized_gains`, the decay floor of the default
  design, 0.0125 rad/s), reduced to 18 states by
  :func:`h2hinf.reduce_controller`, tuned for ``--iterations`` iterations
  (``nonsmooth.tune(maxiter=...)``); the time per iteration is the total over ``nit``.

The two trees alternate, ``--rounds`` profiles of each (the fastest round is kept).  Each
profile is summarised as the cumulative time of a few disjoint stages (named in
:data:`STAGES`) per call or per iteration, the rest being everything else.  Writes
``profiles.json``.
"""

import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path

from ._io import git_worktree

ROOT = Path(__file__).resolve().parents[1]

#: stage -> function names (``file suffix:function``) whose cumulative time it is
STAGES = {
    "hinfnorm": {
        "Hamiltonian eigenproblems": ["_norms.py:hamiltonian_eigs", "_norms.py:pencil_eigs"],
        "poles and stability": ["_norms.py:_eig", "_norms.py:stable"],
        "peak searches (with their evaluations)": ["_norms.py:_peak_in"],
        "other frequency responses": ["_norms.py:smax_many", "_norms.py:screen"],
    },
    "tune": {
        "H∞/H2 values with subgradients": ["_closedloop.py:goal_pieces"],
        "values of trial points (line search)": ["_closedloop.py:goal_value",
                                                 "_tune.py:_decide",
                                                 "_tune.py:_lower_bound_exceeds"],
        "stability (spectral abscissa)": ["_tune.py:stable_abscissa"],
        "tangent QP and metric": ["_optimizer.py:_tangent_qp", "_optimizer.py:_metric"],
    },
}

_SNIPPET = r"""
import cProfile, json, pstats, sys, time
import numpy as np
from threadpoolctl import threadpool_limits
which, calls, iterations = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
stages = json.loads(sys.argv[4])
pr = cProfile.Profile()
with threadpool_limits(1):
    if which == "hinfnorm":
        from h2hinf import hinfnorm
        from h2hinf.models import random_stable
        sysm = random_stable(np.random.default_rng([0, 60]), 60, 3, 3, zeta_min=1e-3, mag=1.0,
                             feedthrough=True)
        hinfnorm(sysm)
        t0 = time.perf_counter()
        pr.enable()
        for _ in range(calls):
            hinfnorm(sysm)
        pr.disable()
        total, per = time.perf_counter() - t0, calls
    else:
        import nonsmooth
        from h2hinf import SynthesisResult, reduce_controller
        from h2hinf.models import ETLFParams, etlf_problem
        from h2hinf.models.etlf_design import _riccati_start, sized_gains
        E = etlf_problem(ETLFParams())
        Ka = sized_gains(E)[0]
        K = _riccati_start(E, Ka, decay=0.0125)[0]
        Kr = reduce_controller(E.problem, K, 18, block_values=[Ka])
        start = SynthesisResult(K=Kr, blocks={"Ka": Ka})
        t0 = time.perf_counter()
        pr.enable()
        r = nonsmooth.tune(E.problem, order=18, start=start, maxiter=iterations, seed=0)
        pr.disable()
        total, per = time.perf_counter() - t0, max(int(r.nit), 1)
st = pstats.Stats(pr).stats
out = {"seconds_per_unit": total / per, "units": per, "stages": {}}
for name, keys in stages.items():
    cum = 0.0
    for (fn, line, func), (cc, nc, tt, ct, callers) in st.items():
        if any(fn.endswith(k.split(":")[0]) and func == k.split(":")[1] for k in keys):
            cum += ct
    out["stages"][name] = cum / per
top = sorted(st.items(), key=lambda kv: -kv[1][2])[:12]
out["top"] = [[f"{Path_(fn)}:{func}", tt / per] for (fn, line, func), (cc, nc, tt, ct, c) in top]
print(json.dumps(out))
""".replace("Path_(fn)", "fn.rsplit('/', 2)[-2] + '/' + fn.rsplit('/', 1)[-1] if '/' in fn else fn")


def _profile_in(tree, which, calls, iterations):
    from h2hinf.models import default_data_dir
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1",
               H2HINF_DATA=os.environ.get("H2HINF_DATA") or str(default_data_dir()))
    out = subprocess.run([sys.executable, "-c", _SNIPPET, which, str(calls), str(iterations),
                          json.dumps(STAGES[which])], cwd=tree, env=env, capture_output=True,
                         text=True, check=False)
    if out.returncode != 0:
        return {"error": (out.stderr.strip().splitlines() or [f"exit {out.returncode}"])[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(baseline=None, calls=50, iterations=5, rounds=5, progress=print):
    """``{"baseline": rev, "hinfnorm": {"baseline": ..., "current": ...}, "tune": {...}}``.

    The trees' profiles alternate, ``rounds`` of each (this 2-core machine's speed drifts by
    up to 2× over a minute: one profile of each tree after the other compared the drift, and
    three rounds of one tree spread over 278–368 ms an iteration); each tree keeps its
    fastest round (the drift only ever adds time: ``timeit``'s advice), with every round's
    time in ``seconds_per_unit_rounds``."""
    res = {"baseline": None, "calls": calls, "iterations": iterations, "rounds": rounds}
    with contextlib.ExitStack() as stack:
        trees = {"current": ROOT}
        if baseline is not None:
            base, res["baseline"] = stack.enter_context(git_worktree(baseline))
            trees = {"baseline": base, "current": ROOT}
        for which in ("hinfnorm", "tune"):
            runs = {label: [] for label in trees}
            for k in range(rounds):
                for label, tree in trees.items():
                    progress(f"[profiles] {which}, {label} tree, round {k + 1} of {rounds}")
                    runs[label].append(_profile_in(tree, which, calls, iterations))
            res[which] = {label: _fastest_round(rs) for label, rs in runs.items()}
    return res


def _fastest_round(rs):
    """The profile of the fastest round (an error if any round failed)."""
    bad = [r for r in rs if "error" in r]
    if bad:
        return bad[0]
    rs = sorted(rs, key=lambda r: r["seconds_per_unit"])
    out = dict(rs[0])
    out["seconds_per_unit_rounds"] = [r["seconds_per_unit"] for r in rs]
    return out


def main(args):
    res = run(args.baseline, calls=args.calls, iterations=args.iterations, rounds=args.rounds)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "profiles.json").write_text(json.dumps(res, indent=2))
    for which in ("hinfnorm", "tune"):
        for label, r in res[which].items():
            unit = "call" if which == "hinfnorm" else "iteration"
            if "error" in r:
                print(f"{which} {label}: {r['error']}")
                continue
            print(f"{which} {label}: {1e3 * r['seconds_per_unit']:.2f} ms per {unit}; " +
                  ", ".join(f"{k} {1e3 * v:.2f} ms" for k, v in r["stages"].items()))
    print("wrote", out / "profiles.json")
