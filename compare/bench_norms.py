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
from scipy.optimize import minimize_scalar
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


_X = np.linspace(0.0, 1.0, 10)


def _reference_workload():
    """Python and small-array numpy work without BLAS (what the norms do between their LAPACK
    calls): its time beside the busy process over its quiet time is the machine's own share
    of the slowdown (cores that share a cache or a host), which no thread setting removes."""
    s = 0.0
    for _ in range(200):
        s += float(np.abs(_X - 0.5).sum())
    return s + minimize_scalar(lambda t: (t - 0.3) ** 2, bounds=(0.0, 1.0), method="bounded").x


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


def _floor_times(A, B, C, D, gamma, repeats):
    r"""The LAPACK kernels that a certified norm built on SciPy's LAPACK cannot do without,
    timed alone (no Python around them): for H∞, the poles (dgeev of ``A``, eigenvalues only)
    and one eigenproblem of the 2n × 2n Hamiltonian at the level
    :math:`(1 + 2\cdot 10^{-10})\|G\|_\infty` (dgeev, eigenvalues only: the certificate
    that ends the level-set iteration); for H2, the real Schur form of ``A`` (dgees) and one
    triangular Lyapunov solve on it (dtrsyl).  SLICOT's AB13DD has a structure-preserving
    Hamiltonian eigensolver of its own, which SciPy's LAPACK does not: a floor above 1× AB13DD
    is a time that no arrangement of SciPy calls around dgeev reaches."""
    from scipy.linalg import lapack, schur
    m = B.shape[1]
    g = gamma * (1 + 2e-10)
    R = np.eye(m) - D.T @ D / g ** 2
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C / g ** 2
    H = np.block([[Ah, B @ Ri @ B.T / g],
                  [-C.T @ (np.eye(C.shape[0]) + D @ Ri @ D.T / g ** 2) @ C / g, -Ah.T]])

    def hinf_kernels():
        lapack.dgeev(A, compute_vl=0, compute_vr=0)
        lapack.dgeev(H, compute_vl=0, compute_vr=0)

    def h2_kernels():
        T, Z = schur(A.T, output="real", check_finite=False)          # dgees
        lapack.dtrsyl(T, T, -(Z.T @ C.T @ C @ Z), trana="N", tranb="T")

    return _median_time(hinf_kernels, repeats)[0], _median_time(h2_kernels, repeats)[0]


def _one_config(slycot, orders, repeats, seed, tol, threads, busy, with_ctrl, progress):
    """One configuration's rows: each code timed over every order in a block of its own, ours
    first (a peer's BLAS threads spin on after its calls and would slow whatever runs next
    beside a busy process; ours run on one thread and leave nothing behind)."""
    systems = {}
    for n in orders:
        rng = np.random.default_rng([seed, n])
        systems[n] = random_stable(rng, n, 3, 3, zeta_min=1e-3, mag=1.0, feedthrough=True)
    rows = {n: {"n": n, "threads": threads, "busy": busy} for n in orders}

    def block(fn):
        with threadpool_limits(threads):
            for n in orders:
                fn(n, rows[n], *systems[n])
        time.sleep(0.5)                       # let a peer's BLAS threads go idle

    def ours(n, row, A, B, C, D):
        # the reference workload and hinfnorm in alternation, so that both see the same
        # machine state (this 2-core machine's own noise is of the busy process's order)
        ref, hinf = [], []
        for _ in range(repeats):
            ref.append(_median_time(_reference_workload, 1)[0])
            t, (row["hinf_ours"], _w) = _median_time(lambda: hinfnorm((A, B, C, D), tol=tol), 1)
            hinf.append(t)
        row["t_reference"], row["t_hinf_ours"] = float(np.median(ref)), float(np.median(hinf))
        row["t_h2_ours"], row["h2_ours"] = _median_time(lambda: h2norm((A, B, C, 0 * D)), repeats)
        row["t_hinf_floor"], row["t_h2_floor"] = _floor_times(A, B, C, D, row["hinf_ours"],
                                                             repeats)

    def ctrl(n, row, A, B, C, D):
        sys_, sys0 = ct.ss(A, B, C, D), ct.ss(A, B, C, 0 * D)
        row["t_hinf_ctrl_scipy"], gs = _median_time(
            lambda: ct.norm(sys_, p="inf", tol=tol, method="scipy", print_warning=False), repeats)
        row["hinf_ctrl_scipy"] = float(gs)
        row["t_h2_ctrl_scipy"], hs = _median_time(
            lambda: ct.norm(sys0, p=2, method="scipy", print_warning=False), repeats)
        row["h2_ctrl_scipy"] = float(hs)

    def slicot(n, row, A, B, C, D):
        E = np.eye(n)
        row["t_hinf_ab13dd"], (gr, _) = _median_time(
            lambda: slycot.ab13dd("C", "I", "S", "D", n, 3, 3, A, E, B, C, D, tol), repeats)
        row["hinf_ab13dd"] = float(gr)
        row["t_h2_ab13bd"], hr = _median_time(
            lambda: slycot.ab13bd("C", "H", n, 3, 3, A, B, C, 0 * D), repeats)
        row["h2_ab13bd"] = float(hr)

    block(ours)
    if with_ctrl:
        block(ctrl)
    if slycot is not None:
        block(slicot)
    for n in orders:
        row = rows[n]
        if slycot is not None:
            row["hinf_rel_diff"] = abs(row["hinf_ours"] - row["hinf_ab13dd"]) / row["hinf_ab13dd"]
            row["h2_rel_diff"] = abs(row["h2_ours"] - row["h2_ab13bd"]) / row["h2_ab13bd"]
            row["hinf_speedup_vs_ab13dd"] = row["t_hinf_ab13dd"] / row["t_hinf_ours"]
            row["h2_time_ratio_vs_ab13bd"] = row["t_h2_ours"] / row["t_h2_ab13bd"]
            row["hinf_floor_ratio_vs_ab13dd"] = row["t_hinf_floor"] / row["t_hinf_ab13dd"]
            row["h2_floor_ratio_vs_ab13bd"] = row["t_h2_floor"] / row["t_h2_ab13bd"]
        progress(_fmt_row(row))
    return [rows[n] for n in orders]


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
