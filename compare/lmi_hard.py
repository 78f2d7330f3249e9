"""The LMI baseline on ill-conditioned plants, against independent references.

``python -m compare lmi-hard --out DIR [--random 200] [--seed 0]`` writes
``lmi_hard.json``/``.csv`` and prints a markdown table and a summary:

* ``robust_siso``: python-control's ``examples/robust_siso.py`` design 2
  (:func:`compare.problems.robust_siso_design2`), reference γ of
  ``control.hinfsyn`` (SB10AD);
* ``compleib:NAME``: the badly scaled COMPleib plants (HF2D10, HF2D12,
  HF2D14, HF2D16, HF2D17, HF2D_IS5, TF2), reference the best static gain of
  ``nonsmooth.tune`` (order 0, 5 starts) and the full-information /
  full-control lower bound :func:`lmi.hinf_lower_bound`;
* ``random:SEED``: seeded regular plants with optimal γ from 1 to 1e6
  (:func:`compare.problems.ill_conditioned_plant`), reference an SB10FD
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
from h2hinf import H2, Hinf, Problem

from ._io import Progress, write_rows
from .problems import ill_conditioned_plant, robust_siso_design2

KNOWN_BAD = ("HF2D10", "HF2D12", "HF2D14", "HF2D16", "HF2D17", "HF2D_IS5", "TF2")


def _ab13dd(A, B, C, D):
    import slycot
    n = A.shape[0]
    if n and np.max(np.linalg.eigvals(A).real) >= 0:
        return np.inf
    return float(slycot.ab13dd("C", "I", "S", "D", n, B.shape[1], C.shape[0], A, np.eye(n),
                               B, C, D, 1e-10)[0])


def closed_loop(P, nmeas, ncon, K):
    """``lft(P, K)`` by python-control (``u = K y``), independent of h2hinf."""
    K = ct.ss(K)
    return P.lft(K, nu=ncon, ny=nmeas)


def scored_hinf(P, nmeas, ncon, K, iw=None, iz=None):
    """AB13DD H∞ norm of the (sub)channel of ``lft(P, K)``, inf when unstable."""
    cl = closed_loop(P, nmeas, ncon, K)
    A, B, C, D = (np.asarray(M, float) for M in (cl.A, cl.B, cl.C, cl.D))
    if iw is not None:
        B, D = B[:, iw], D[:, iw]
    if iz is not None:
        C, D = C[iz], D[iz]
    return _ab13dd(A, B, C, D)


def grid_hinf(P, nmeas, ncon, K, omega=None, extra=()):
    """max σ(F_l(P(jω), K(jω))) on a dense log grid plus ``extra`` frequencies.

    The plant's and the controller's responses are evaluated separately
    (numpy solves) and closed frequency by frequency: no closed-loop
    realisation, nothing of h2hinf.  A lower bound of the H∞ norm that no
    stiff realisation spoils (AB13DD overstated a stiff loop's norm by 4e-4,
    a pole at -2e6 beside one at -0.014: grid and level set agree to 1e-14).
    """
    omega = np.logspace(-9, 7, 20001) if omega is None else np.asarray(omega, float)
    # DC always (python-control's hinfsyn controller for robust_siso design 2 reports γ 2.2083
    # and reaches 75.9 at ω = 0: its slow poles miss the weight's by 6e-6 rad/s)
    omega = np.r_[0.0, omega, [w for w in extra if np.isfinite(w)]]
    K = ct.ss(K)
    Pa, Pb, Pc, Pd = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    Ka, Kb, Kc, Kd = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    nz, nw = Pc.shape[0] - nmeas, Pb.shape[1] - ncon
    best = 0.0
    for w in omega:
        try:   # a pole of the plant or the controller on the grid: skip that point
            G = Pc @ np.linalg.solve(1j * w * np.eye(Pa.shape[0]) - Pa, Pb) + Pd
            Kj = (Kc @ np.linalg.solve(1j * w * np.eye(Ka.shape[0]) - Ka, Kb) + Kd) if Ka.size \
                else Kd
            T = G[:nz, :nw] + G[:nz, nw:] @ Kj @ np.linalg.solve(
                np.eye(nmeas) - G[nz:, nw:] @ Kj, G[nz:, :nw])
        except np.linalg.LinAlgError:
            continue
        best = max(best, np.linalg.norm(T, 2))
    return float(best)


def sb10fd_bisection(P, nmeas, ncon, rtol=1e-5):
    """Smallest γ (to ``rtol``) at which SB10FD's central controller achieves ≤ γ (AB13DD)."""
    from .riccati import riccati_hinf_bisection
    return riccati_hinf_bisection(P, nmeas, ncon, hi=None, rtol=rtol, score=scored_hinf)


def _lmi_row(label, prob, P, nmeas, ncon, ref, ref_kind):
    t0 = time.perf_counter()
    r = lmi.synthesize(prob)
    dt = time.perf_counter() - t0
    value = scored_hinf(P, nmeas, ncon, r.K) if r.K is not None else np.inf
    # AB13DD can overstate the norm of a stiff loop: the certificate check also takes a dense
    # frequency-domain LFT grid, refined at the frequency where our level set puts the peak
    grid = np.nan
    if r.K is not None and np.isfinite(value):
        grid = grid_hinf(P, nmeas, ncon, r.K, np.logspace(-9, 7, 4001),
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


def third_order_mixed():
    """``1/(s+1)³``: H2 of ``[d, n] → [y, 0.1 u]`` s.t. ``‖S‖∞ ≤ 1.5``, ``‖KS‖∞ ≤ 5`` (from r)."""
    G = ct.ss(ct.tf(1, [1, 3, 3, 1]))
    A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
    n = A.shape[0]
    # inputs [d, n, r, u], outputs [y, 0.1u, e, u, e_meas]; e = r - y, measured e - 0.1 n
    Bf = np.hstack([B, np.zeros((n, 2)), B])
    Cf = np.vstack([C, np.zeros((1, n)), -C, np.zeros((1, n)), -C])
    Df = np.array([[0, 0, 0, 0], [0, 0, 0, 0.1], [0, 0, 1, 0], [0, 0, 0, 1], [0, -0.1, 1, 0]], float)
    P = ct.ss(A, Bf, Cf, Df, inputs=["d", "n", "r", "u"], outputs=["y", "zu", "e", "uks", "em"])
    return Problem(P, 1, 1, objective=H2(["d", "n"], ["y", "zu"]),
                   constraints=[Hinf("r", "e", bound=1.5, name="|S| <= 1.5"),
                                Hinf("r", "uks", bound=5.0, name="|KS| <= 5")]), P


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
        g, _ = sb10fd_bisection(Pr, ny, nu)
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
        ref = scored_hinf(Pc, info["nmeas"], info["ncon"], sof.K) if sof.K is not None else np.inf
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
        row["S_ab13dd"] = scored_hinf(Pm, 1, 1, r.K, [2], [2])
        row["KS_ab13dd"] = scored_hinf(Pm, 1, 1, r.K, [2], [3])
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
