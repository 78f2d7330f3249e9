"""Cost growth: run time against plant order for ``lmi.synthesize`` and ``nonsmooth.tune``.

``python -m compare cost-growth --orders 4 8 16 30 60 --out DIR``: on
``--plants`` seeded random generalized plants per order
(:func:`compare.problems.random_plant`, H∞ of w → z), the median over plants
and ``--repeats`` runs of

* ``lmi.synthesize`` (full order; skipped above ``--lmi-max-n``: 60–270 s at n = 50
  on this 2-core machine) — its total time, its first solve's and its number of
  solves — beside the installed peers (dkpy's ``HinfSynLmi``, one solve of its own
  LMI; ``control.hinfsyn``),
* ``nonsmooth.tune`` of a controller of order ``--tune-order`` from one seeded
  random start with ``--maxiter`` iterations at most — its total time and its
  time per iteration (the number of iterations to convergence varies from plant
  to plant; the time per iteration measures the cost of one step),

and the growth exponents ``p`` of ``t ∝ n^p`` fitted by least squares on
``log t`` against ``log n`` for ``n ≥ 8``.  Writes ``cost_growth.json``/``.csv``
and a log–log plot.
"""

import time
from pathlib import Path

import numpy as np

import lmi
import nonsmooth
from h2hinf import Hinf, Problem

from ._io import Progress, write_rows
from .plotting import loglog_axes, pyplot, save
from h2hinf.models import random_plant


def growth_exponent(n, t, n_min=8):
    """Least-squares slope of ``log t`` against ``log n`` over ``n ≥ n_min``."""
    n, t = np.asarray(n, float), np.asarray(t, float)
    ok = (n >= n_min) & np.isfinite(t) & (t > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(n[ok]), np.log(t[ok]), 1)[0])


def _peers(probs, repeats):
    """Median times of the peers that are installed: dkpy's HinfSynLmi (one CVXPY + Clarabel
    solve of its own LMI) and control.hinfsyn (SB10AD); never dependencies of the library."""
    out = {}
    try:
        import dkpy
    except ImportError:
        dkpy = None
    import control as ct
    for name, fn in (("dkpy_seconds", None if dkpy is None else
                      lambda p: dkpy.HinfSynLmi().synthesize(p.plant.sys, p.nmeas, p.ncon)),
                     ("hinfsyn_seconds", lambda p: ct.hinfsyn(p.plant.sys, p.nmeas, p.ncon))):
        if fn is None:
            continue
        ts = []
        for prob in probs:
            for _ in range(repeats):
                t0 = time.perf_counter()
                try:
                    fn(prob)
                except Exception:  # noqa: BLE001 - a peer's failure is timed, not fatal
                    pass
                ts.append(time.perf_counter() - t0)
        out[name] = float(np.median(ts))
    return out


def run(orders=(4, 8, 16, 30, 60), repeats=1, seed=0, lmi_max_n=40, tune_order=2, maxiter=100,
        plants=3, progress=True):
    """Median times over ``plants`` seeded random plants per order × ``repeats`` runs each."""
    import sys
    rows = []
    bar = Progress(len(orders), "cost-growth", stream=sys.stderr if progress else None)
    for n in orders:
        probs = [Problem(random_plant(np.random.default_rng([seed, n, k]), n), 1, 1, objective=Hinf())
                 for k in range(plants)]
        row = {"n": int(n), "plants": plants, "repeats": repeats}
        if n <= lmi_max_n:
            ts, st, first, nsolve = [], [], [], []
            for prob in probs:
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    r = lmi.synthesize(prob)
                    ts.append(time.perf_counter() - t0)
                    first.append(r.attempts[0]["seconds"])
                st.append(r.status)
                nsolve.append(len(r.attempts))
            row.update(lmi_seconds=float(np.median(ts)), lmi_first_solve_seconds=float(np.median(first)),
                       lmi_solves=",".join(map(str, nsolve)), lmi_status=",".join(st))
            row.update(_peers(probs, repeats))
        ts, per, nit = [], [], []
        for prob in probs:
            for _ in range(repeats):
                t0 = time.perf_counter()
                s = nonsmooth.tune(prob, order=tune_order, starts=1, seed=seed, maxiter=maxiter)
                dt = time.perf_counter() - t0
                ts.append(dt)
                per.append(dt / max(int(s.nit), 1))
            nit.append(int(s.nit))
        row.update(tune_seconds=float(np.median(ts)), tune_seconds_per_iteration=float(np.median(per)),
                   tune_nit_median=float(np.median(nit)))
        rows.append(row)
        bar.update(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in row.items()))
    expo = {k: growth_exponent([r["n"] for r in rows if k in r], [r[k] for r in rows if k in r])
            for k in ("lmi_seconds", "dkpy_seconds", "hinfsyn_seconds", "tune_seconds",
                      "tune_seconds_per_iteration")}
    return rows, expo


def plot(rows, expo, stem):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 3.8), constrained_layout=True)
    for key, label, mk in (("lmi_seconds", "lmi.synthesize (full order)", "o-"),
                           ("dkpy_seconds", "dkpy HinfSynLmi (peer)", "x:"),
                           ("hinfsyn_seconds", "control.hinfsyn (Riccati)", "+:"),
                           ("tune_seconds", "nonsmooth.tune (total)", "s-"),
                           ("tune_seconds_per_iteration", "nonsmooth.tune (per iteration)", "^--")):
        pts = [(r["n"], r[key]) for r in rows if key in r]
        if pts:
            n, t = zip(*pts)
            ax.loglog(n, t, mk, label=f"{label}: ∝ n^{expo[key]:.1f}")
    loglog_axes(ax, "plant order n", "time [s] (median)")
    ns = [r["n"] for r in rows]
    ax.set_xticks(ns, [str(n) for n in ns])
    ax.minorticks_off()
    return save(fig, stem)


def main(args):
    rows, expo = run(args.orders, repeats=args.repeats, seed=args.seed, lmi_max_n=args.lmi_max_n,
                     tune_order=args.tune_order, maxiter=args.maxiter, plants=args.plants)
    print("growth exponents:", {k: round(v, 2) for k, v in expo.items()})
    Path(args.out).mkdir(parents=True, exist_ok=True)
    plot(rows, expo, Path(args.out) / "cost_growth")
    print("wrote", write_rows(rows + [{"growth_exponents": expo}], args.out, "cost_growth"))
