"""Design-space sweeps of the ET-LF problem, point by point, cached and resumable.

``python -m compare sweep --param modulus-margin --values 0.2 0.25 0.4 --out DIR --jobs 2``

Each point runs the paper pipeline (:func:`paper_figures.pipeline.design` and
``verify``) with one parameter changed and writes ``DIR/points/<param>=<value>.json``;
a point whose file exists is not recomputed, so an interrupted sweep resumes.
Points are independent and run with joblib (process based, ``--jobs N``) or,
with ``--scheduler ADDRESS``, on a Dask distributed cluster through joblib's
Dask backend (needs ``dask[distributed]``).
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from h2hinf._exceptions import BackendMissingError

from ._io import Progress

#: CLI name → (ETLFParams field, type)
PARAMS = {"modulus-margin": ("Wrob", float), "dac-noise": ("Vu", float),
          "safety": ("safety", float), "suspension": ("suspension", str),
          "order": (None, int)}


def _point_file(out, param, value):
    return Path(out) / "points" / f"{param}={value}.json"


def run_point(param, value, seed, maxiter, out):
    """Compute one sweep point (or read it from the cache) and return its record."""
    path = _point_file(out, param, value)
    if path.exists():
        return json.loads(path.read_text()) | {"cached": True}
    from h2hinf.models import ETLFParams
    from paper_figures.pipeline import design, verify
    field, typ = PARAMS[param]
    kw = {} if field is None else {field: typ(value)}
    t0 = time.perf_counter()
    d = design(ETLFParams(**kw), order=typ(value) if field is None else None, seed=seed,
               maxiter=maxiter, progress=lambda *a: None)
    v = verify(d)
    from paper_figures.pipeline import riccati_bound
    J, J_opt = riccati_bound(d["E"], d["K"], d["Ka"])
    rec = {"param": param, "value": value, "x_rms_m": v["x_rms_m"], "x_rms_model": v["x_rms_model"],
           "gamma_dac": v["gamma_dac"], "modulus_margin": v["modulus_margin"], "u_rms": v["u_rms"],
           "feasible": all(v["requirements"].values()), "order": d["order"],
           "J": J, "J_lower_riccati": J_opt, "controller_source": d["controller_source"],
           "stable": v["stable"],
           "seconds": time.perf_counter() - t0}
    if not rec["stable"]:            # no design at this point: nothing to plot as if it were one
        rec["x_rms_m"] = rec["x_rms_model"] = None
    rec = {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in rec.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rec, indent=1))
    return rec | {"cached": False}


def sweep(param, values, out, jobs=1, scheduler=None, seed=0, maxiter=40, progress=print):
    from joblib import Parallel, delayed, parallel_config
    tasks = [delayed(run_point)(param, v, seed, maxiter, out) for v in values]
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError as exc:
            raise BackendMissingError("--scheduler needs dask[distributed] (pip install "
                                      "'dask[distributed]')") from exc
        client = Client(scheduler)
        with parallel_config(backend="dask"):
            recs = _collect(Parallel(verbose=0, return_as="generator")(tasks), param, progress,
                            len(tasks))
        client.close()
    else:
        recs = _collect(Parallel(n_jobs=jobs, backend="loky", verbose=0,
                                 return_as="generator")(tasks), param, progress, len(tasks))
    return recs


def _collect(gen, param, progress, total=None):
    recs = []
    bar = Progress(total or 1, f"sweep {param}", stream=sys.stderr if progress else None)
    for r in gen:
        recs.append(r)
        x = f"{r['x_rms_m']:.3e} m" if r["x_rms_m"] is not None else "– (closed loop unstable)"
        J = f"{r['J']:.4g}" if r["J"] is not None else "–"
        bar.update(f"{param}={r['value']}: x_rms {x}, J {J} (Riccati lower bound "
                   f"{r['J_lower_riccati']:.4g}), feasible {r['feasible']}"
                   f"{' (cached)' if r['cached'] else ''}")
    return recs


def main(args):
    from ._plot import pyplot, save
    recs = sweep(args.param, args.values, args.out, jobs=args.jobs, scheduler=args.scheduler,
                 seed=args.seed, maxiter=args.maxiter)
    out = Path(args.out)
    (out / "sweep.json").write_text(json.dumps(recs, indent=1))
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    xs = [r["value"] for r in recs]
    pos = range(len(xs))
    st = [bool(r.get("stable", True)) for r in recs]
    ax.semilogy([p for p, k in zip(pos, st) if k], [r["x_rms_m"] for r, k in zip(recs, st) if k],
                "o-", label="x_rms (x_m), verified")
    if not all(st):
        ax.plot([p for p, k in zip(pos, st) if not k], [1e-13] * (len(st) - sum(st)), "rx", ms=9,
                label="closed loop unstable (no design)")
    ax.axhline(1e-13, color="r", ls="--", lw=0.8, label="requirement")
    ax.set_ylabel("x_rms [m]")
    ax2.plot(pos, [r["J"] if r["J"] is not None else np.nan for r in recs], "o-",
             label="design (non-smooth / reduced start)")
    ax2.plot(pos, [r["J_lower_riccati"] for r in recs], "k--", marker="v",
             label="lower bound: full-order Riccati optimum")
    ax2.set_ylabel("combined H2 cost J (x and u, normalised)")
    for a in (ax, ax2):
        a.set_xticks(pos, [str(x) for x in xs])
        a.set_xlabel(args.param)
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    save(fig, out / "sweep")
    print("wrote", out / "sweep.json")
