"""COMPleib fixed-order (default static output feedback) H∞ study.

``python -m compare compleib --order 0 --max-nx 30 --out DIR``: per plant
the non-smooth result (value recomputed with our norms, status, time, starts),
the full-order LMI value (a lower bound the fixed-order value can never beat:
checked), and the published HIFOO / hinfstruct values where known.
"""

import time

import numpy as np

import lmi
import nonsmooth
from h2hinf import AssumptionError, Hinf, Problem
from h2hinf.models import compleib_names, load_compleib

from .lmi_studies import _write

#: Published static-output-feedback H∞ values (HIFOO / hinfstruct), DESIGN.md.
PUBLISHED = {"AC15": (15.2919, 15.2), "HE4": (22.8382, 22.8), "DLR2": (4006.6, 4010),
             "HF2D11": (77237, 77200)}


def run(order=0, max_nx=30, names=None, starts=5, seed=0, path=None, progress=print):
    rows = []
    names = names or compleib_names(path=path, max_nx=max_nx)
    for name in names:
        P, info = load_compleib(name, path=path)
        prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
        row = {"plant": name, "nx": info["nx"], "order": order, "starts": starts}
        try:
            prob.check_assumptions()
        except AssumptionError as exc:
            row.update(status="not_stabilisable", message=str(exc)[:100])
            rows.append(row)
            progress(row)
            continue
        t0 = time.perf_counter()
        r = nonsmooth.tune(prob, order=order, starts=starts, seed=seed)
        row.update(value=float(r.values[0]), status=r.status, success=bool(r.success),
                   seconds=time.perf_counter() - t0, nit=int(r.nit))
        t0 = time.perf_counter()
        full = lmi.synthesize(prob)
        row.update(full_order_lmi=float(full.values[0]) if full.success else None,
                   full_order_lmi_status=full.status, lmi_seconds=time.perf_counter() - t0)
        if full.success and r.success:
            row["above_full_order"] = bool(r.values[0] >= full.values[0] * (1 - 1e-4))
        if name in PUBLISHED:
            row["hifoo"], row["hinfstruct"] = PUBLISHED[name]
            row["rel_to_hifoo"] = float(r.values[0] / PUBLISHED[name][0] - 1)
        rows.append(row)
        progress(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    return rows


def main(args):
    rows = run(order=args.order, max_nx=args.max_nx, names=args.plants, starts=args.starts,
               seed=args.seed)
    ok = [r for r in rows if r.get("success")]
    secs = [r["seconds"] for r in ok if r["nx"] <= 20]
    summary = {"summary": True, "plants": len(rows), "solved": len(ok),
               "median_seconds_nx_le_20": float(np.median(secs)) if secs else None,
               "never_below_full_order": all(r.get("above_full_order", True) for r in rows)}
    rows.append(summary)
    print(summary)
    print("wrote", _write(rows, args.out, f"compleib_order{args.order}"))
