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
import time
from pathlib import Path

from h2hinf._exceptions import BackendMissingError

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
    rec = {"param": param, "value": value, "x_rms_m": v["x_rms_m"], "x_rms_model": v["x_rms_model"],
           "gamma_dac": v["gamma_dac"], "modulus_margin": v["modulus_margin"], "u_rms": v["u_rms"],
           "feasible": all(v["requirements"].values()), "order": d["order"],
           "seconds": time.perf_counter() - t0}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rec, indent=1))
    return rec | {"cached": False}


def sweep(param, values, out, jobs=1, scheduler=None, seed=0, maxiter=20, progress=print):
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
            recs = Parallel(verbose=0)(tasks)
        client.close()
    else:
        recs = Parallel(n_jobs=jobs, backend="loky", verbose=0)(tasks)
    for r in recs:
        progress(f"{param}={r['value']}: x_rms {r['x_rms_m']:.3e} m, feasible {r['feasible']}"
                 f"{' (cached)' if r['cached'] else ''}")
    return recs


def main(args):
    from ._plot import pyplot, save
    recs = sweep(args.param, args.values, args.out, jobs=args.jobs, scheduler=args.scheduler,
                 seed=args.seed, maxiter=args.maxiter)
    out = Path(args.out)
    (out / "sweep.json").write_text(json.dumps(recs, indent=1))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.4))
    xs = [r["value"] for r in recs]
    ax.semilogy(range(len(xs)), [r["x_rms_m"] for r in recs], "o-", label="x_rms (x_m), verified")
    ax.axhline(1e-13, color="r", ls="--", lw=0.8, label="requirement")
    ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.set_xlabel(args.param)
    ax.set_ylabel("x_rms [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out / "sweep")
    print("wrote", out / "sweep.json")
