"""COMPleib fixed-order (default static output feedback) H∞ study.

``python -m compare compleib --order 0 --max-nx 30 --out DIR``: per plant
the non-smooth result (value recomputed with our norms, status, time, starts),
the full-order LMI controller's value (``above_full_order``: the fixed-order
value is not below it — a valid check only where the LMI reaches the optimum;
with D12 or D21 rank deficient its margins keep it above), the lower bound
max(γ_FI, γ_FC) of the full-order optimum (:mod:`compare._bounds`;
``above_lower_bound``: a check that holds whatever the LMI's accuracy; bounds
from an inaccurate SDP, or above the LMI controller's value — the bound SDP's
own inaccuracy, where the optimum is 0 — are dropped, with a note), and the
published HIFOO / hinfstruct values where known.  Three
fixed-order methods — non-smooth from random starts, non-smooth warm-started
from the LMI controller, and the LMI controller's balanced truncation — are
compared by Dolan–Moré performance profiles of value and run time
(``DIR/compleib_order<k>_profile.png``).
"""

import time
from pathlib import Path

import numpy as np

import lmi
import nonsmooth
from h2hinf import AssumptionError, Hinf, Problem, balred
from h2hinf import H2HinfError
from h2hinf.models import compleib_names, load_compleib

from lmi import hinf_lower_bound
from ._io import Progress, write_rows as _write

#: Published static-output-feedback H∞ values (HIFOO / hinfstruct), DESIGN.md.
PUBLISHED = {"AC15": (15.2919, 15.2), "HE4": (22.8382, 22.8), "DLR2": (4006.6, 4010),
             "HF2D11": (77237, 77200)}


#: Methods of the performance profile (columns), each a fixed-order design.
METHODS = ("nonsmooth, random starts", "nonsmooth, LMI warm start", "LMI truncated")


def run(order=0, max_nx=30, names=None, starts=5, seed=0, path=None, progress=print, jobs=1,
        lmi_columns=True, ftol=0.0, default_call=False):
    rows = []
    names = names or compleib_names(path=path, max_nx=max_nx)
    bar = Progress(len(names), "compleib")
    for name in names:
        P, info = load_compleib(name, path=path)
        prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
        row = {"plant": name, "nx": info["nx"], "order": order,
               "starts": "default" if default_call else starts}
        try:
            prob.check_assumptions()
        except AssumptionError as exc:
            row.update(status="not_stabilisable", message=str(exc)[:100])
            rows.append(row)
            bar.update(f"{name}: not stabilisable")
            continue
        t0 = time.perf_counter()
        full = lmi.synthesize(prob) if lmi_columns else None
        if full is not None:
            row.update(full_order_lmi=float(full.values[0]) if full.success else None,
                       full_order_lmi_status=full.status, lmi_seconds=time.perf_counter() - t0)
            lb = hinf_lower_bound(prob.plant)
            row["full_order_lower"] = float(lb["bound"]) if lb["reliable"] else None
            if not lb["reliable"]:
                row["full_order_lower_note"] = f"bound SDPs: {lb['status']}"
            # a lower bound above a verified full-order controller's value is the SDP's
            # inaccuracy (plants whose optimum is 0: AC1, UWV, IH give 1e-8…4e-6): no check
            elif full.success and row["full_order_lower"] > full.values[0] * (1 + 1e-6):
                row["full_order_lower_note"] = (f"bound {row['full_order_lower']:.4g} above the "
                                                "LMI controller's value: SDP inaccurate")
                row["full_order_lower"] = None
        t0 = time.perf_counter()
        if default_call:        # what a user gets from tune(prob, order=...): its defaults
            r = nonsmooth.tune(prob, order=order, seed=seed)
        else:
            r = nonsmooth.tune(prob, order=order, starts=starts, seed=seed, n_jobs=jobs, ftol=ftol)
        row["starts_run"] = len(r.starts)
        row.update(value=float(r.values[0]), status=r.status, success=bool(r.success),
                   seconds=time.perf_counter() - t0, nit=int(r.nit))
        if full is not None and full.success and full.K is not None:
            try:
                ev = prob.evaluate(balred(full.K, order))
                row["lmi_truncated"] = float(ev["values"][0]) if ev["stable"] else None
            except H2HinfError:
                row["lmi_truncated"] = None
            t0 = time.perf_counter()
            try:
                w = nonsmooth.tune(prob, order=order, start=full, seed=seed, n_jobs=jobs, ftol=ftol)
                row.update(value_warm=float(w.values[0]) if w.success else None,
                           status_warm=w.status, seconds_warm=time.perf_counter() - t0)
            except H2HinfError as exc:     # e.g. more unstable controller poles than `order`
                row.update(value_warm=None, status_warm=f"no warm start: {exc}"[:100])
        found = [v for v in (row["value"] if r.success else None, row.get("value_warm"))
                 if v is not None]
        best = min(found) if found else None
        if full is not None and full.success and best is not None:
            row["above_full_order"] = bool(best >= full.values[0] * (1 - 1e-4))
        if row.get("full_order_lower") is not None and best is not None:
            row["above_lower_bound"] = bool(best >= row["full_order_lower"] * (1 - 1e-6))
        if name in PUBLISHED and best is not None:
            row["hifoo"], row["hinfstruct"] = PUBLISHED[name]
            row["rel_to_hifoo"] = float(best / PUBLISHED[name][0] - 1)
        rows.append(row)
        bar.update(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in row.items()))
    return rows


def profile_costs(rows):
    """Per plant, the achieved value of each method in :data:`METHODS` (``None`` = failed)."""
    out = []
    for r in rows:
        if "value" not in r:
            continue
        out.append([r["value"] if r.get("success") else None, r.get("value_warm"),
                    r.get("lmi_truncated")])
    return out


def plot(rows, stem, order):
    from .plotting import pyplot, save
    from .perf_profiles import plot_profile
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    plot_profile(axs[0], profile_costs(rows), METHODS,
                 title=f"COMPleib, order {order}: achieved H∞ norm")
    times = [[r.get("seconds") if r.get("success") else None,
              r.get("seconds_warm") if r.get("value_warm") is not None else None]
             for r in rows if "value" in r]
    plot_profile(axs[1], times, METHODS[:2], title="run time (s)")
    return save(fig, stem)


def main(args):
    rows = run(order=args.order, max_nx=args.max_nx, names=args.plants, starts=args.starts,
               seed=args.seed, jobs=args.jobs, lmi_columns=not args.no_lmi, ftol=args.ftol,
               default_call=args.default_call)
    ok = [r for r in rows if r.get("success")]
    secs = [r["seconds"] for r in ok if r["nx"] <= 20]
    summary = {"summary": True, "plants": len(rows), "solved": len(ok),
               "median_seconds_nx_le_20": float(np.median(secs)) if secs else None,
               "never_below_full_order": all(r.get("above_full_order", True) for r in rows),
               "below_full_order_lmi": [r["plant"] for r in rows
                                        if r.get("above_full_order") is False],
               "never_below_lower_bound": all(r.get("above_lower_bound", True) for r in rows),
               "lower_bound_unusable": [r["plant"] for r in rows if "full_order_lower_note" in r]}
    print(summary)
    stem = f"compleib_order{args.order}"
    Path(args.out).mkdir(parents=True, exist_ok=True)
    plot(rows, Path(args.out) / f"{stem}_profile", args.order)
    rows.append(summary)
    print("wrote", _write(rows, args.out, stem))
