"""LMI baseline studies: COMPleib table, Scherer Ex. 7 trade-off, cost growth.

* ``python -m compare lmi-compleib --max-nx 30 --out DIR``: per plant the LMI
  status, bound, achieved value and time, beside the Riccati value (SB10AD via
  ``control.hinfsyn``, recomputed from its own closed loop) where D12 and D21
  are regular.
* ``python -m compare lmi-tradeoff --out DIR``: Scherer Ex. 7, minimise H2
  subject to H∞ ≤ γ0.
* ``python -m compare lmi-scaling --orders 5 10 20 40 60 --out DIR``: solve
  time against plant order on seeded random plants, beside ``control.hinfsyn``
  and an SB10FD γ-bisection; the fitted growth exponent.
"""

import time
from pathlib import Path

import numpy as np

import lmi
from h2hinf import H2, AssumptionError, Hinf, Problem
from h2hinf.models import compleib_names, load_compleib, scherer_ex7

from ._io import oracles, write_rows as _write
from .plotting import loglog_axes, pyplot, save
from h2hinf.models import random_plant


def compleib_table(max_nx=30, names=None, path=None, progress=print):
    riccati_hinf_achieved = oracles().riccati_hinf_achieved
    rows = []
    names = names or compleib_names(path=path, max_nx=max_nx)
    for name in names:
        P, info = load_compleib(name, path=path)
        prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
        reg = bool(info["D12_full_column_rank"] and info["D21_full_row_rank"])
        row = {"plant": name, "nx": info["nx"], "regular": reg}
        t0 = time.perf_counter()
        try:
            r = lmi.synthesize(prob)
            row.update(status=r.status, success=bool(r.success), bound=float(r.bounds[0]),
                       value=float(r.values[0]), attempts=len(r.attempts))
        except AssumptionError as exc:
            row.update(status="not_stabilisable", success=False, message=str(exc)[:80])
        row["seconds"] = time.perf_counter() - t0
        if reg:
            t0 = time.perf_counter()
            row["riccati_value"] = float(riccati_hinf_achieved(P, info["nmeas"], info["ncon"]))
            row["riccati_seconds"] = time.perf_counter() - t0
        rows.append(row)
        progress(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    return rows


def tradeoff(gammas=(10, 12, 15, 20, 30), progress=print):
    P, part = scherer_ex7()
    rows = []
    for g0 in gammas:
        prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                       constraints=[Hinf(0, part["hinf_outputs"], bound=g0)])
        t0 = time.perf_counter()
        r = lmi.synthesize(prob)
        rows.append({"gamma0": g0, "status": r.status, "h2_bound": float(r.bounds[0]),
                     "h2_value": float(r.values[0]), "hinf_value": float(r.values[1]),
                     "seconds": time.perf_counter() - t0})
        progress(rows[-1])
    return rows


def scaling(orders=(5, 10, 20, 40, 60), seed=0, repeats=1, progress=print, riccati=True):
    import control as ct

    riccati_hinf_bisection = oracles().riccati_hinf_bisection
    rows = []
    for n in orders:
        rng = np.random.default_rng([seed, n])
        P = random_plant(rng, n)
        prob = Problem(P, 1, 1, objective=Hinf())
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = lmi.synthesize(prob)
            ts.append(time.perf_counter() - t0)
        row = {"n": n, "lmi_seconds": float(np.median(ts)), "lmi_status": r.status,
               "lmi_value": float(r.values[0]), "lmi_solver_seconds": float(r.solve_time)}
        if riccati:
            t0 = time.perf_counter()
            try:
                K, _, _, _ = ct.hinfsyn(P, 1, 1)
                row["hinfsyn_value"] = float(prob.evaluate(K)["values"][0])
            except Exception as exc:  # noqa: BLE001 - reported, not hidden
                row["hinfsyn_error"] = str(exc)[:80]
            row["hinfsyn_seconds"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            g, _ = riccati_hinf_bisection(P, 1, 1, hi=2.001 * r.values[0] if r.success else 1e6)
            row["bisection_gamma"] = float(g)
            row["bisection_seconds"] = time.perf_counter() - t0
        rows.append(row)
        progress(row)
    ns = np.array([r["n"] for r in rows], float)
    ts = np.array([r["lmi_seconds"] for r in rows])
    big = ns >= 10
    expo = float(np.polyfit(np.log(ns[big]), np.log(ts[big]), 1)[0]) if big.sum() >= 2 else float("nan")
    return rows, expo


def plot_scaling(rows, expo, path):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.6), constrained_layout=True)
    n = [r["n"] for r in rows]
    ax.loglog(n, [r["lmi_seconds"] for r in rows], "o-", label=f"lmi.synthesize (∝ n^{expo:.1f})")
    if "hinfsyn_seconds" in rows[0]:
        ax.loglog(n, [r["hinfsyn_seconds"] for r in rows], "s-", label="control.hinfsyn (SB10AD)")
        ax.loglog(n, [r["bisection_seconds"] for r in rows], "^-", label="SB10FD γ-bisection")
    loglog_axes(ax, "plant order n", "time [s]")
    save(fig, path)


def main(args):
    if args.study == "lmi-compleib":
        rows = compleib_table(max_nx=args.max_nx, names=args.plants)
        print("wrote", _write(rows, args.out, "lmi_compleib"))
    elif args.study == "lmi-tradeoff":
        rows = tradeoff(args.gammas)
        print("wrote", _write(rows, args.out, "lmi_tradeoff"))
    elif args.study == "lmi-scaling":
        rows, expo = scaling(args.orders, seed=args.seed, repeats=args.repeats)
        rows.append({"growth_exponent": expo})
        path = _write(rows, args.out, "lmi_scaling")
        plot_scaling(rows[:-1], expo, Path(args.out) / "lmi_scaling")
        print(f"growth exponent {expo:.2f}; wrote {path}")
