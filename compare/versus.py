"""COMPleib static output feedback, this tree against an earlier commit, in one run.

``python -m compare versus --baseline REV --out DIR [--plants ...] [--starts 5 --jobs 2 |
--default-call]`` checks ``REV`` out into a temporary git worktree and tunes each plant
(``nonsmooth.tune(prob, order=0, ...)`` on the plant's H∞ problem) with the baseline's code
and with this tree's, plant by plant in alternation (the same machine state for both), each
in a fresh subprocess that imports only that tree's packages.  Per plant: value, status,
time, iterations and starts run of each; the summary gives the medians and how many plants
reach the same value (``rtol`` relative) or a better one.  The call uses only what both
trees have (``starts``, ``seed``, ``n_jobs``), or nothing but ``seed`` with
``--default-call`` (what a user gets from ``tune(prob, order=0)``).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from ._io import Progress, git_worktree, write_rows

ROOT = Path(__file__).resolve().parents[1]

#: one plant's tune, run by ``python -c`` with the tree under test first on sys.path
_SNIPPET = r"""
import json, sys, time
import nonsmooth
from h2hinf import Hinf, Problem
from h2hinf.models import load_compleib
name, kw = sys.argv[1], json.loads(sys.argv[2])
P, info = load_compleib(name)
prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
t0 = time.perf_counter()
r = nonsmooth.tune(prob, order=0, **kw)
print(json.dumps({"value": float(r.values[0]), "status": r.status, "success": bool(r.success),
                  "seconds": time.perf_counter() - t0, "nit": int(r.nit),
                  "starts_run": len(r.starts), "nx": info["nx"]}))
"""


def _tune_in(tree, name, kw, env):
    env = dict(env, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", _SNIPPET, name, json.dumps(kw)], cwd=tree,
                         env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else
                f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(baseline, names, kw, rtol=1e-4, progress=print):
    """Rows ``{"plant", "baseline": {...}, "current": {...}}`` and a summary row."""
    rows = []
    from h2hinf.models import default_data_dir
    # the data folder as this tree resolves it (the worktree's own default, ../shared/data
    # beside it, is not there)
    env = dict(os.environ, H2HINF_DATA=os.environ.get("H2HINF_DATA") or str(default_data_dir()))
    with git_worktree(baseline) as (base, rev):
        bar = Progress(len(names), "versus")
        for name in names:
            row = {"plant": name, "baseline": _tune_in(base, name, kw, env),
                   "current": _tune_in(ROOT, name, kw, env)}
            rows.append(row)
            b, c = row["baseline"], row["current"]
            bar.update(f"{name}: baseline {b.get('value', b.get('error'))} in "
                       f"{b.get('seconds', float('nan')):.2f} s, current "
                       f"{c.get('value', c.get('error'))} in {c.get('seconds', float('nan')):.2f} s")
    rows.append(summary(rows, rev, kw, rtol))
    return rows


def summary(rows, rev, kw, rtol):
    """Medians of time and iterations, solved counts and value agreement of the two trees."""
    plants = [r for r in rows if "plant" in r]
    both = [r for r in plants if r["baseline"].get("success") and r["current"].get("success")]

    def med(side, key, rs):
        v = [r[side][key] for r in rs if key in r[side]]
        return float(np.median(v)) if v else None

    def rel(r):
        return r["current"]["value"] / r["baseline"]["value"] - 1 if r["baseline"]["value"] else 0.0

    return {"summary": True, "baseline": rev, "call": kw, "plants": len(plants),
            "solved_baseline": sum(bool(r["baseline"].get("success")) for r in plants),
            "solved_current": sum(bool(r["current"].get("success")) for r in plants),
            "solved_both": len(both),
            "median_seconds_baseline": med("baseline", "seconds", both),
            "median_seconds_current": med("current", "seconds", both),
            "median_nit_baseline": med("baseline", "nit", both),
            "median_nit_current": med("current", "nit", both),
            "same_value": sum(abs(rel(r)) <= rtol for r in both),
            "better": sum(rel(r) < -rtol for r in both),
            "worse": sum(rel(r) > rtol for r in both),
            "worst_rel_diff": max((rel(r) for r in both), default=None),
            "rtol": rtol}


def main(args):
    from h2hinf.models import compleib_names
    names = args.plants or compleib_names(max_nx=args.max_nx)
    kw = {"seed": args.seed} if args.default_call else \
        {"seed": args.seed, "starts": args.starts, "n_jobs": args.jobs}
    rows = run(args.baseline, names, kw)
    stem = "versus_default" if args.default_call else "versus"
    write_rows(rows, args.out, stem)
    s = rows[-1]
    print(f"{s['plants']} plants: solved {s['solved_baseline']} (baseline {s['baseline']}) / "
          f"{s['solved_current']} (current); median time {s['median_seconds_baseline']:.2f} s / "
          f"{s['median_seconds_current']:.2f} s; same value {s['same_value']}, better "
          f"{s['better']}, worse {s['worse']} (rtol {s['rtol']:g})")
