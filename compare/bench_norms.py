"""Benchmark: our H∞/H2 norms against SLICOT (through slycot) and python-control.

``python -m compare bench-norms --out DIR`` times, for each order, the median
of ``--repeats`` runs of

* ``h2hinf.hinfnorm`` vs. SLICOT AB13DD vs. ``control.norm(p='inf', method='scipy')``,
* ``h2hinf.h2norm`` vs. SLICOT AB13BD vs. ``control.norm(p=2, method='scipy')``,

on seeded random stable MIMO systems (3 inputs, 3 outputs, lightly damped
modes, a feedthrough for H∞), and the relative difference of each value to
SLICOT's.  slycot is GPL and only an optional oracle: it is imported here, at
run time, when installed (``pip install .[test]``); the library never imports it.
"""

import contextlib
import importlib
import json
import subprocess
import sys
import time
from pathlib import Path

import control as ct
import numpy as np
from threadpoolctl import threadpool_limits

from h2hinf import h2norm, hinfnorm

from .plotting import loglog_axes, pyplot, save
from h2hinf.models import random_stable


def _median_time(f, repeats):
    ts = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), out


#: the busy second process: a BLAS loop on one thread, as a worker of a parallel study runs
_BUSY = ("import os, numpy as np\n"
         "from threadpoolctl import threadpool_limits\n"
         "a = np.random.default_rng(0).random((400, 400))\n"
         "with threadpool_limits({threads}):\n"
         "    while True:\n"
         "        a = a @ a; a /= np.abs(a).max()\n")


@contextlib.contextmanager
def busy_process(threads=1):
    """A second process multiplying matrices on ``threads`` BLAS threads while the block runs."""
    proc = subprocess.Popen([sys.executable, "-c", _BUSY.format(threads=threads)])
    try:
        time.sleep(1.0)                  # started and spinning
        yield proc
    finally:
        proc.kill()
        proc.wait()


def _one_config(slycot, orders, repeats, seed, tol, threads, busy, with_ctrl, progress):
    rows = []
    for n in orders:
        rng = np.random.default_rng([seed, n])
        A, B, C, D = random_stable(rng, n, 3, 3, zeta_min=1e-3, mag=1.0, feedthrough=True)
        row = {"n": n, "threads": threads, "busy": busy}
        with threadpool_limits(threads):
            row["t_hinf_ours"], (g, _) = _median_time(lambda: hinfnorm((A, B, C, D), tol=tol),
                                                      repeats)
            row["hinf_ours"] = g
            row["t_h2_ours"], h = _median_time(lambda: h2norm((A, B, C, 0 * D)), repeats)
            row["h2_ours"] = h
            if with_ctrl:
                sys_, sys0 = ct.ss(A, B, C, D), ct.ss(A, B, C, 0 * D)
                row["t_hinf_ctrl_scipy"], gs = _median_time(
                    lambda: ct.norm(sys_, p="inf", tol=tol, method="scipy", print_warning=False),
                    repeats)
                row["hinf_ctrl_scipy"] = float(gs)
                row["t_h2_ctrl_scipy"], hs = _median_time(
                    lambda: ct.norm(sys0, p=2, method="scipy", print_warning=False), repeats)
                row["h2_ctrl_scipy"] = float(hs)
            if slycot is not None:
                E = np.eye(n)
                row["t_hinf_ab13dd"], (gr, _) = _median_time(
                    lambda: slycot.ab13dd("C", "I", "S", "D", n, 3, 3, A, E, B, C, D, tol),
                    repeats)
                row["hinf_ab13dd"] = float(gr)
                row["t_h2_ab13bd"], hr = _median_time(
                    lambda: slycot.ab13bd("C", "H", n, 3, 3, A, B, C, 0 * D), repeats)
                row["h2_ab13bd"] = float(hr)
                row["hinf_rel_diff"] = abs(g - gr) / gr
                row["h2_rel_diff"] = abs(h - hr) / hr
                row["hinf_speedup_vs_ab13dd"] = row["t_hinf_ab13dd"] / row["t_hinf_ours"]
                row["h2_time_ratio_vs_ab13bd"] = row["t_h2_ours"] / row["t_h2_ab13bd"]
        rows.append(row)
        progress(_fmt_row(row))
    return rows


def run(orders=(10, 20, 50, 100, 200), repeats=7, seed=0, tol=1e-10, threads=(1, 2), busy=True,
        progress=print):
    """Time the norms at each order, for each BLAS thread count, quiet and (``busy``) beside a
    second process multiplying matrices on one thread; rows carry ``threads`` and ``busy``.
    python-control's columns are timed in the quiet run at the last thread count only."""
    try:
        slycot = importlib.import_module("slycot")
    except ImportError:
        slycot = None
        progress("slycot not installed: SLICOT columns left empty (pip install '.[test]')")
    rows = []
    for busy_ in (False, True) if busy else (False,):
        for t in threads:
            progress(f"-- {t} BLAS thread(s), {'beside a busy process' if busy_ else 'quiet'}")
            ctx = busy_process() if busy_ else contextlib.nullcontext()
            with ctx:
                rows += _one_config(slycot, orders, repeats, seed, tol, t, busy_,
                                    not busy_ and t == threads[-1], progress)
    return rows


def _fmt_row(r):
    s = f"n={r['n']:4d}  {r.get('threads', '?')} thr{' busy' if r.get('busy') else ''}  hinf ours {1e3 * r['t_hinf_ours']:8.2f} ms"
    if "t_hinf_ab13dd" in r:
        s += (f"  AB13DD {1e3 * r['t_hinf_ab13dd']:8.2f} ms (rel diff {r['hinf_rel_diff']:.1e})"
              f"  | h2 ours {1e3 * r['t_h2_ours']:7.2f} ms  AB13BD {1e3 * r['t_h2_ab13bd']:7.2f} ms"
              f" (rel diff {r['h2_rel_diff']:.1e})")
    return s


def plot(rows, path):
    """Median times against n: the quiet run with python-control's columns."""
    plt = pyplot()
    rows = [r for r in rows if "t_hinf_ctrl_scipy" in r] or rows
    n = [r["n"] for r in rows]
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    for ax, kind, series in (
            (axs[0], "H∞ norm", [("t_hinf_ours", "h2hinf.hinfnorm"), ("t_hinf_ab13dd", "SLICOT AB13DD"),
                                ("t_hinf_ctrl_scipy", "python-control (scipy)")]),
            (axs[1], "H2 norm", [("t_h2_ours", "h2hinf.h2norm"), ("t_h2_ab13bd", "SLICOT AB13BD"),
                                 ("t_h2_ctrl_scipy", "python-control (scipy)")])):
        for key, label in series:
            if key in rows[0]:
                ax.loglog(n, [r[key] for r in rows], "o-", label=label)
        loglog_axes(ax, "state dimension n", "median time [s]", kind)
    save(fig, path)


def main(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run(orders=args.orders, repeats=args.repeats, seed=args.seed,
               threads=tuple(args.threads), busy=not args.quiet_only)
    (out / "bench_norms.json").write_text(json.dumps(rows, indent=2))
    plot(rows, out / "bench_norms")
    print(f"wrote {out / 'bench_norms.json'} and {out / 'bench_norms.png'}")
