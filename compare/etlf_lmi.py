"""The LMI baseline on the ET-LF problem: every route, its status, bound and conditioning.

``python -m compare etlf-lmi --out DIR [--solver NAME]`` runs the SGC97 LMIs
(:func:`lmi.synthesize`) on the pipeline's LMI problem (the loop-only plant of the
start's synthesis model, ε = 1e-13, at the Riccati start's DAC-balanced Ka,
:func:`h2hinf.models.etlf_design.start_lmi_problem`; the open-loop DAC channel and its states
are uncontrollable from u and left out)
along each route below and writes one row per route (status, bound, achieved
value, the full-order Riccati reference, cond(I − XY), time; for a verified
controller also x_rms with ``x_m``, γ_dac, γ_rob, the modulus margin, u_rms and
which requirements it meets, on the whole true-ε plant at that Ka) to
``etlf_lmi.json``/``.csv``, with a markdown table on stdout:

* ``pure-h2``: H2 of ``[w_x, w_u, n] → [z_p, z_u]`` alone (the Riccati
  problem: its optimum is the reference), default scaling and retry ladder;
* ``pure-h2-riccati-scaling``: the same with the diagonal state scaling of
  :func:`lmi.riccati_state_scaling` (the exact, clipping-free part of a
  Riccati-based congruence);
* ``mixed`` / ``mixed-riccati-scaling``: H2 of ``[w_x, n] → z_p`` subject to
  ``‖W_rob S‖∞ ≤ 1`` and each ``u_rms ≤ 10 V``.

``--solver NAME`` repeats the pure-H2 route with another CVXPY SDP solver
that the user has installed (e.g. ``SDPA`` with the multiprecision SDPA
build; it is not a dependency of this package).

The table also reports the coordinate-free obstacle: the eigenvalues of
``X Y`` (Riccati solutions) are invariant under any state transformation, and
``cond(X) · cond(Y) ≥ λ_max(XY) / λ_min(XY)`` in every coordinate system.
"""

import time

import control as ct
import numpy as np

import lmi
from h2hinf import H2, Problem
from h2hinf import riccati_h2
from h2hinf.models import ETLF


from ._io import write_rows


def _pure_h2_problem():
    from h2hinf.models.etlf_design import pipeline_lmi_problem
    P, Ka = pipeline_lmi_problem()
    pl = P.plant
    wi, zi = ETLF.riccati_channel(pl)
    sysr = ct.ss(pl.A, np.hstack([pl.B1[:, wi], pl.B2]), np.vstack([pl.C1[zi], pl.C2]),
                 np.block([[pl.D11[np.ix_(zi, wi)], pl.D12[zi]], [pl.D21[:, wi], pl.D22]]))
    return P, Problem(sysr, 1, 3, objective=H2(list(range(len(wi))), list(range(len(zi))))), Ka


def riccati_invariants(prob):
    """Spread of λ(XY) and the conditioning of the Riccati solutions."""
    info = riccati_h2(prob.plant, prob.channels[0][0], prob.channels[0][1])
    X, Y = info["X"], info["Y"]
    lam = np.sort(np.abs(np.linalg.eigvals(X @ Y)))
    return {"lambda_XY_max": float(lam[-1]), "lambda_XY_min": float(lam[0]),
            "lambda_XY_spread": float(lam[-1] / lam[0]) if lam[0] > 0 else float("inf"),
            "cond_X_riccati": info["cond_X"], "cond_Y_riccati": info["cond_Y"]}


def _route(name, prob, reference, progress, Ka, **kw):
    t0 = time.perf_counter()
    r = lmi.synthesize(prob, **kw)
    row = {"route": name, "status": r.status, "success": bool(r.success),
           "bound": float(r.bounds[0]) if np.isfinite(r.bounds[0]) else None,
           "value": float(r.values[0]) if np.isfinite(r.values[0]) else None,
           "riccati_reference": reference, "cond_I_minus_XY": r.get("cond_I_minus_XY"),
           "attempts": len(r.get("attempts", [])) or 1, "seconds": time.perf_counter() - t0,
           "message": r.message[:160]}
    if row["bound"] is not None and reference:
        row["bound_over_reference"] = row["bound"] / reference
    if r.success and r.K is not None:
        row.update(_physical(r.K, Ka))
    progress(f"{name}: {r.status}, bound {row['bound']}, value {row['value']} "
             f"({row['seconds']:.1f} s)")
    return row


def _physical(K, Ka):
    """The LMI controller on the whole ET-LF plant at the gains ``Ka``, verified as the pipeline's design.

    The loop-only plant has the same ``y`` and ``u`` as the full one (the open-loop DAC
    channel is uncontrollable from ``u``), so ``K`` closes the full loop as it is;
    :func:`h2hinf.models.etlf_design.verify` recomputes x_rms with ``x_m``, the margins and
    every requirement.
    """
    from h2hinf.models import etlf_problem
    from h2hinf.models.etlf_design import verify
    E = etlf_problem()
    v = verify(E, K, Ka)
    return {"x_rms_m": v["x_rms_m"], "gamma_dac": v["gamma_dac"], "gamma_rob": v["gamma_rob"],
            "modulus_margin": v["modulus_margin"], "u_rms": v["u_rms"],
            "requirements_met": all(v["requirements"].values()),
            "requirements_failed": [k for k, ok in v["requirements"].items() if not ok]}


def run(solver=None, solver_options=None, margin=1e-6, mixed=False, progress=print):
    P_mixed, pure, Ka = _pure_h2_problem()
    K = riccati_h2(pure.plant, pure.channels[0][0], pure.channels[0][1]).K
    ref = float(pure.evaluate(K)["values"][0])
    inv = riccati_invariants(pure)
    progress(f"Riccati H2 optimum {ref:.6g}; λ(XY) spread {inv['lambda_XY_spread']:.2e}, "
             f"cond X {inv['cond_X_riccati']:.1e}, cond Y {inv['cond_Y_riccati']:.1e}")
    s_ric = lmi.riccati_state_scaling(pure, pure.channels[0][0], pure.channels[0][1])
    rows = [_route("pure-h2", pure, ref, progress, Ka),
            _route("pure-h2-riccati-scaling", pure, ref, progress, Ka, scale=s_ric),
            _route("mixed", P_mixed, None, progress, Ka),
            _route("mixed-riccati-scaling", P_mixed, None, progress, Ka, scale=s_ric)]
    if solver:
        kw = dict(solver=solver, solver_options=solver_options or {}, retry=False, margin=margin)
        rows.append(_route(f"pure-h2-{solver}", pure, ref, progress, Ka, **kw))
        # the solver's own K̂ (full SGC form): with cond(I - XY) ~ 1e23 the closed-form K̂
        # of the eliminated form, computed in double from the rounded X, Y, is not consistent
        rows.append(_route(f"pure-h2-{solver}-full-form", pure, ref, progress, Ka, eliminate=False, **kw))
        if mixed:
            rows.append(_route(f"mixed-{solver}", P_mixed, None, progress, Ka, **kw))
    for r in rows:
        r.update(inv)
    return rows


def markdown(rows):
    out = ["| route | status | bound | achieved | Riccati optimum | cond(I−XY) | x_rms [m] "
           "| requirements | s |",
           "|---|---|---|---|---|---|---|---|---|"]
    f = (lambda v: "–" if v is None else f"{v:.4g}")
    for r in rows:
        req = ("–" if "requirements_met" not in r else
               "all met" if r["requirements_met"] else "fail: " + ", ".join(r["requirements_failed"]))
        out.append(f"| {r['route']} | {r['status']} | {f(r['bound'])} | {f(r['value'])} | "
                   f"{f(r['riccati_reference'])} | {f(r['cond_I_minus_XY'])} | "
                   f"{f(r.get('x_rms_m'))} | {req} | {r['seconds']:.1f} |")
    return "\n".join(out)


def main(args):
    import json
    rows = run(solver=args.solver, solver_options=json.loads(args.solver_options),
               margin=args.margin, mixed=args.mixed)
    print(markdown(rows))
    print("wrote", write_rows(rows, args.out, "etlf_lmi"))
