"""The LMI baseline on ill-conditioned plants, against independent references.

``python -m compare lmi-hard --out DIR [--random 200] [--seed 0]`` writes
``lmi_hard.json``/``.csv`` and prints a markdown table and a summary:

* ``robust_siso``: python-control's ``examples/robust_siso.py`` design 2
  (:func:`h2hinf.models.robust_siso_design2`), reference γ of
  ``control.hinfsyn`` (SB10AD);
* ``compleib:NAME``: the badly scaled COMPleib plants (HF2D10, HF2D12,
  HF2D14, HF2D16, HF2D17, HF2D_IS5, TF2), reference the best static gain of
  ``nonsmooth.tune`` (order 0, 5 starts) and the full-information /
  full-control lower bound :func:`lmi.hinf_lower_bound`;
* ``random:SEED``: seeded regular plants with optimal γ from 1 to 1e6
  (:func:`h2hinf.models.ill_conditioned_plant`), reference an SB10FD
  γ-bisection (slycot);
* ``mixed:third_order``: ``1/(s+1)³``, H2 of ``[d, n] → [y, 0.1 u]`` subject
  to ``‖S‖∞ ≤ 1.5`` and ``‖KS‖∞ ≤ 5``.

Every achieved value is scored by SLICOT AB13DD (through slycot) on an
independently formed closed loop, never by the library's own norm; the
closed loop's stability by its eigenvalues.  ``ratio`` is value / reference.
"""

import time

import control as ct
import numpy as np

import lmi
from h2hinf import Hinf, Problem

from h2hinf.models import ill_conditioned_plant, robust_siso_design2, third_order_mixed

from ._io import Progress, oracles, write_rows

KNOWN_BAD = ("HF2D10", "HF2D12", "HF2D14", "HF2D16", "HF2D17", "HF2D_IS5", "TF2")


def _lmi_row(label, prob, P, nmeas, ncon, ref, ref_kind):
    t0 = time.perf_counter()
    r = lmi.synthesize(prob)
    dt = time.perf_counter() - t0
    value = oracles().scored_hinf(P, nmeas, ncon, r.K) if r.K is not None else np.inf
    # AB13DD can overstate the norm of a stiff loop: the certificate check also takes a dense
    # frequency-domain LFT grid, refined at the frequency where our level set puts the peak
    grid = np.nan
    if r.K is not None and np.isfinite(value):
        grid = oracles().grid_hinf(P, nmeas, ncon, r.K, np.logspace(-9, 7, 4001),
                         extra=[_peak_frequency(prob, r.K)])
    return {"case": label, "nx": int(P.nstates), "status": r.status, "success": bool(r.success),
            "solves": len(r.attempts), "bound": float(r.bounds[0]), "value_ab13dd": value,
            "value_grid": grid, "reference": float(ref), "reference_kind": ref_kind,
            "ratio": value / ref if np.isfinite(ref) and ref > 0 else np.nan,
            # the bound holds for AB13DD's value, or at least for the grid's (a lower bound)
            "certified_ab13dd": bool(r.success and value <= r.bounds[0]),
            "certified_grid": bool(r.success and grid <= r.bounds[0]),
            "seconds": dt}


def _peak_frequency(prob, K):
    from h2hinf import hinfnorm
    return hinfnorm(prob.goal_channels(K)[0])[1]


def run(n_random=200, seed=0, compleib_path=None, sof_starts=5, progress=None, max_order=12,
        gamma_decades=2.0, random_only=False):
    rows = []
    bar = Progress((0 if random_only else 2 + len(KNOWN_BAD)) + n_random, "lmi-hard",
                   stream=progress)  # about
    if not random_only:
        _fixed_cases(rows, bar, compleib_path, sof_starts, seed)
    rng = np.random.default_rng(seed)
    counted = 0
    while counted < n_random:
        s = int(rng.integers(0, 2 ** 31))
        Pr, ny, nu = ill_conditioned_plant(np.random.default_rng(s), n_range=(2, max_order),
                                           gamma_decades=(0.0, gamma_decades))
        g, _ = oracles().sb10fd_bisection(Pr, ny, nu)
        row = _lmi_row(f"random:{s}", Problem(Pr, ny, nu, objective=Hinf()), Pr, ny, nu, g,
                       "SB10FD bisection")
        # the study is about large optimal γ: a plant whose optimum is ~0 (perfect
        # rejection possible) or that SB10FD cannot solve is listed but not counted
        row["counted"] = bool(np.isfinite(g) and g >= 1e-3)
        counted += row["counted"]
        rows.append(row)
        bar.update(row)
    if not random_only:
        _mixed_case(rows, bar)
    return rows


def _fixed_cases(rows, bar, compleib_path, sof_starts, seed):
    """robust_siso and the badly scaled COMPleib plants."""
    import nonsmooth
    from h2hinf.models import load_compleib
    P = robust_siso_design2()
    _, _, gam, _ = ct.hinfsyn(P, 1, 1)
    rows.append(_lmi_row("robust_siso", Problem(P, 1, 1, objective=Hinf()), P, 1, 1, gam,
                         "hinfsyn"))
    bar.update(rows[-1])
    for name in KNOWN_BAD:
        Pc, info = load_compleib(name, path=compleib_path)
        prob = Problem(Pc, info["nmeas"], info["ncon"], objective=Hinf())
        sof = nonsmooth.tune(prob, order=0, starts=sof_starts, seed=seed)
        ref = oracles().scored_hinf(Pc, info["nmeas"], info["ncon"], sof.K) if sof.K is not None else np.inf
        row = _lmi_row(f"compleib:{name}", prob, Pc, info["nmeas"], info["ncon"], ref,
                       "best static gain (nonsmooth.tune)")
        row["lower_bound"] = float(lmi.hinf_lower_bound(prob.plant)["bound"])
        rows.append(row)
        bar.update(row)


def _mixed_case(rows, bar):
    """``third_order_mixed`` with its two H∞ constraints scored by AB13DD."""
    prob, Pm = third_order_mixed()
    t0 = time.perf_counter()
    r = lmi.synthesize(prob)
    row = {"case": "mixed:third_order", "nx": 3, "status": r.status, "success": bool(r.success),
           "solves": len(r.attempts), "bound": float(r.bounds[0]), "seconds": time.perf_counter() - t0}
    if r.K is not None:
        row["S_ab13dd"] = oracles().scored_hinf(Pm, 1, 1, r.K, [2], [2])
        row["KS_ab13dd"] = oracles().scored_hinf(Pm, 1, 1, r.K, [2], [3])
    rows.append(row)
    bar.update(row)


def summary(rows):
    rnd = [r for r in rows if r["case"].startswith("random:") and r.get("counted")]
    within = [r for r in rnd if r["ratio"] <= 1.01]
    ok = [r for r in rows if r.get("success") and "certified_grid" in r]
    succ = [r for r in rnd if r["success"]]
    worst = max(succ, key=lambda r: r["ratio"]) if succ else None
    return {"random_plants": len(rnd), "random_within_1pct": len(within),
            "random_successes": len(succ),
            "random_successes_within_1pct": sum(r["ratio"] <= 1.01 for r in succ),
            "worst_success_ratio": None if worst is None else float(worst["ratio"]),
            "worst_success_case": None if worst is None else worst["case"],
            "random_statuses": {st: sum(r["status"] == st for r in rnd)
                                for st in sorted({r["status"] for r in rnd})},
            "random_not_counted": sum(1 for r in rows if r["case"].startswith("random:")
                                      and not r.get("counted")),
            "random_never_infeasible": all(r["status"] != "infeasible" for r in rnd),
            "successes": len(ok),
            "bound_above_ab13dd": sum(r["certified_ab13dd"] for r in ok),
            "bound_above_grid": sum(r["certified_grid"] for r in ok),
            "median_seconds_random": float(np.median([r["seconds"] for r in rnd])) if rnd else None,
            "median_solves_random": float(np.median([r["solves"] for r in rnd])) if rnd else None}


def main(args):
    import sys
    rows = run(n_random=args.random, seed=args.seed, sof_starts=args.sof_starts,
               progress=sys.stderr, max_order=args.max_order, gamma_decades=args.gamma_decades,
               random_only=args.random_only)
    path = write_rows(rows, args.out, "lmi_hard")
    print("| case | nx | status | solves | bound | value (AB13DD) | reference | ratio | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['nx']} | {r['status']} | {r['solves']} | {r['bound']:.6g} | "
              f"{r.get('value_ab13dd', float('nan')):.6g} | {r.get('reference', float('nan')):.6g} | "
              f"{r.get('ratio', float('nan')):.4f} | {r['seconds']:.2f} |")
    print(summary(rows))
    print(f"rows: {path}")
