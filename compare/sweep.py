"""Design-space sweeps of the ET-LF problem, point by point, cached and resumable.

``python -m compare sweep --param modulus-margin --values 0.2 0.25 0.4 --out DIR --jobs 2``

Each point runs the paper pipeline (:func:`h2hinf.models.etlf_design.design` and
``verify``) with one parameter changed and writes
``DIR/points/<param>=<value>__<options hash>.json`` atomically; the key covers
every option that changes a result (``--seed``, ``--maxiter``, the library
version, stored in the record too), a valid file for the same key is not
recomputed (an interrupted sweep resumes with the same results), a corrupt or
truncated one is, and a point whose design fails is recorded with its reason.
Points are independent and run with joblib (process based, ``--jobs N``) or,
with ``--scheduler ADDRESS``, on a Dask distributed cluster through joblib's
Dask backend (needs ``dask[distributed]``).
"""

import hashlib
import json
import re
import sys
import time
from pathlib import Path

import numpy as np

from h2hinf import BackendMissingError

from ._io import Progress, write_atomic

#: CLI name → (ETLFParams field, type)
PARAMS = {"modulus-margin": ("Wrob", float), "dac-noise": ("Vu", float),
          "safety": ("safety", float), "suspension": ("suspension", str),
          "order": (None, int)}


#: keys every point record has (a file without them is corrupt and recomputed)
_RECORD_KEYS = ("param", "value", "options", "feasible", "x_rms_m", "J", "J_lower_riccati")


def canonical_value(param, value):
    """The point's value in its parameter's type (``"0.250"`` and ``"0.25"`` are one point),
    checked as the model checks it (:class:`h2hinf.models.ETLFParams`) before any point runs.

    Raises
    ------
    h2hinf.ArgumentError
        A value of the wrong type, not finite, or out of the parameter's range.
    """
    from h2hinf import ArgumentError, H2HinfError
    from h2hinf.models import ETLFParams
    field, typ = PARAMS[param]
    try:
        v = typ(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"--values for {param} must be {typ.__name__}s; got "
                            f"{value!r}") from None
    if typ is float and not np.isfinite(v):
        raise ArgumentError(f"--values for {param} must be finite; got {value!r}")
    if field is None:
        if v < 1:
            raise ArgumentError(f"--values for {param} must be at least 1; got {value!r}")
    else:
        try:
            ETLFParams(**{field: v})
        except H2HinfError as exc:
            raise ArgumentError(f"--values {value!r} for {param}: {exc}") from None
    return v


#: exceptions that are a design's outcome at a point (recorded and cached as "no design");
#: anything else (missing data, memory, a bug) is reported, never cached, and fails the run
def _design_outcome(exc):
    from h2hinf import (AssumptionError, GoalError, IllPosedError, SolverError,
                        UnsupportedSystemError)
    return isinstance(exc, (AssumptionError, GoalError, IllPosedError, SolverError,
                            UnsupportedSystemError))


def point_options(seed, maxiter):
    """Every option that changes a point's result; part of its cache key and of its record."""
    from h2hinf import __version__
    return {"seed": int(seed), "maxiter": int(maxiter), "h2hinf": __version__}


def _point_file(out, param, value, options):
    """``out/points/<param>=<value>__<key>.json``: the value spelled with safe characters only
    (a ``/`` or ``..`` cannot leave ``out``), the key hashing the options and the exact value."""
    key = hashlib.sha256(json.dumps([options, repr(value)], sort_keys=True).encode()).hexdigest()[:12]
    safe = re.sub(r"[^A-Za-z0-9_.+-]", "_", repr(value)).strip(".")[:40] or "_"
    return Path(out) / "points" / f"{param}={safe}__{key}.json"


def _read_point(path, options):
    """A cached record, or ``None`` when the file is missing, corrupt or from other options."""
    if not path.exists():
        return None
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or any(k not in rec for k in _RECORD_KEYS):
        return None
    return rec if rec["options"] == options else None


def run_point(param, value, seed, maxiter, out):
    """Compute one sweep point (or read it from the cache) and return its record.

    A point whose design fails (e.g. a modulus margin no controller of this
    order reaches) is recorded as such (``feasible`` false, ``error``), not
    raised, so that one point does not abort the sweep.
    """
    value = canonical_value(param, value)
    options = point_options(seed, maxiter)
    path = _point_file(out, param, value, options)
    cached = _read_point(path, options)
    if cached is not None:
        return cached | {"cached": True}
    from h2hinf.models import ETLFParams
    from h2hinf.models.etlf_design import design, riccati_bound, verify
    field, typ = PARAMS[param]
    kw = {} if field is None else {field: value}
    t0 = time.perf_counter()
    rec = {"param": param, "value": value, "options": options}
    try:
        d = design(ETLFParams(**kw), order=value if field is None else None, seed=seed,
                   maxiter=maxiter, progress=lambda *a: None)
        v = verify(d.E, d.K, d.Ka, min_decay=d.min_decay)
        J, J_opt = riccati_bound(d["E"], d["K"], d["Ka"])
        rec.update({"x_rms_m": v["x_rms_m"], "x_rms_model": v["x_rms_model"],
                    "gamma_dac": v["gamma_dac"], "modulus_margin": v["modulus_margin"],
                    "u_rms": v["u_rms"], "feasible": all(v["requirements"].values()),
                    "order": d["order"], "J": J, "J_lower_riccati": J_opt,
                    "controller_source": d["controller_source"], "stable": v["stable"]})
        if not rec["stable"]:        # no design at this point: nothing to plot as if it were one
            rec["x_rms_m"] = rec["x_rms_model"] = None
    except Exception as exc:  # noqa: BLE001 - recorded with its reason; the sweep goes on
        rec.update({"x_rms_m": None, "x_rms_model": None, "feasible": False, "stable": False,
                    "J": None, "J_lower_riccati": None,
                    "error": f"{type(exc).__name__}: {exc}"})
        if not _design_outcome(exc):
            # not this point's design failing (missing data, memory, a bug): never cached, and
            # the run's exit code says so
            rec["seconds"] = time.perf_counter() - t0
            return rec | {"cached": False, "failed": True}
    rec["seconds"] = time.perf_counter() - t0
    rec = {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in rec.items()}
    write_atomic(path, json.dumps(rec, indent=1))
    return rec | {"cached": False}


def sweep(param, values, out, jobs=1, scheduler=None, seed=0, maxiter=40, progress=print):
    from joblib import Parallel, delayed, parallel_config
    values = list(dict.fromkeys(canonical_value(param, v) for v in values))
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
        with _workers_end_with_parent():
            recs = _collect(Parallel(n_jobs=jobs, backend="loky", verbose=0,
                                     return_as="generator")(tasks), param, progress, len(tasks))
    return recs


def _child_pids():
    """PIDs of this process's children (Linux ``/proc``; empty elsewhere)."""
    import os
    me, out = os.getpid(), []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return out
    for e in entries:
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if ppid == me:
            out.append(int(e))
    return out


class _workers_end_with_parent:
    """On SIGTERM or SIGINT, kill the loky worker processes before the parent exits (by
    default they outlive it and go on writing points); the previous handlers come back after."""

    def __enter__(self):
        import signal
        import threading
        self.old = {}
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGTERM, signal.SIGINT):
            self.old[sig] = signal.signal(sig, self._handler)
        return self

    @staticmethod
    def _handler(signum, frame):
        # the workers are killed and the parent leaves at once: an orderly shutdown waits for
        # the running points (minutes); each point file is written atomically, so nothing
        # half-written is ever read back
        import os
        import signal
        pids = set(_child_pids())
        try:
            from joblib.externals.loky import reusable_executor
            ex = getattr(reusable_executor, "_executor", None)
            pids |= set(getattr(ex, "_processes", {}) or {})
        except Exception:  # noqa: BLE001 - best effort: the /proc scan found the children
            pass
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        sys.stderr.write(f"sweep: signal {signum}: workers stopped, points written so far are "
                         "kept (run the same command again to resume)\n")
        sys.stderr.flush()
        os._exit(128 + signum)

    def __exit__(self, *exc):
        import signal
        for sig, h in self.old.items():
            signal.signal(sig, h)
        return False


def _collect(gen, param, progress, total=None):
    recs = []
    bar = Progress(total or 1, f"sweep {param}", stream=sys.stderr if progress else None)
    for r in gen:
        recs.append(r)
        if r.get("failed"):
            bar.update(f"{param}={r['value']}: FAILED, not a design outcome, not cached "
                       f"({r['error']})")
            continue
        if r.get("error"):
            bar.update(f"{param}={r['value']}: no design ({r['error']})"
                       f"{' (cached)' if r['cached'] else ''}")
            continue
        x = f"{r['x_rms_m']:.3e} m" if r["x_rms_m"] is not None else "– (closed loop unstable)"
        J = f"{r['J']:.4g}" if r["J"] is not None else "–"
        Jl = f"{r['J_lower_riccati']:.4g}" if r["J_lower_riccati"] is not None else "–"
        bar.update(f"{param}={r['value']}: x_rms {x}, J {J} (Riccati lower bound "
                   f"{Jl}), feasible {r['feasible']}{' (cached)' if r['cached'] else ''}")
    return recs


def main(args):
    from .plotting import pyplot, save
    recs = sweep(args.param, args.values, args.out, jobs=args.jobs, scheduler=args.scheduler,
                 seed=args.seed, maxiter=args.maxiter)
    out = Path(args.out)
    write_atomic(out / "sweep.json", json.dumps(recs, indent=1))
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    xs = [r["value"] for r in recs]
    pos = range(len(xs))
    st = [bool(r.get("stable", True)) and r["x_rms_m"] is not None for r in recs]
    ax.semilogy([p for p, k in zip(pos, st) if k], [r["x_rms_m"] for r, k in zip(recs, st) if k],
                "o-", label="x_rms (x_m), verified")
    if not all(st):
        ax.plot([p for p, k in zip(pos, st) if not k], [1e-13] * (len(st) - sum(st)), "rx", ms=9,
                label="closed loop unstable (no design)")
    ax.axhline(1e-13, color="r", ls="--", lw=0.8, label="requirement")
    ax.set_ylabel("x_rms [m]")
    ax2.plot(pos, [r["J"] if r["J"] is not None else np.nan for r in recs], "o-",
             label="design (non-smooth / reduced start)")
    ax2.plot(pos, [r["J_lower_riccati"] if r["J_lower_riccati"] is not None else np.nan
                   for r in recs], "k--", marker="v",
             label="lower bound: full-order Riccati optimum")
    ax2.set_ylabel("combined H2 cost J (x and u, normalised)")
    for a in (ax, ax2):
        a.set_xticks(pos, [str(x) for x in xs])
        a.set_xlabel(args.param)
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    save(fig, out / "sweep")
    print("wrote", out / "sweep.json")
    failed = [r for r in recs if r.get("failed")]
    if failed:
        print(f"{len(failed)} point(s) failed for a reason that is not their design's outcome "
              "(not cached; run again once fixed): "
              + "; ".join(f"{r['param']}={r['value']}: {r['error']}" for r in failed),
              file=sys.stderr)
        return 1
    return 0
