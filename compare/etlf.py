"""The ET-LF design pipeline: start controller, non-smooth refinement, verification.

Imported by the studies (`compare sweep`, `etlf-lmi`, `conservatism`) and by
`paper_figures`, which nothing imports.

Stages (each timed):

1. ``model``: the generalized plant (:func:`h2hinf.models.etlf_problem`).
2. ``sizing``: first guess of Ka — the nominal sizing, scaled down if it
   violates the DAC bound (the DAC channel is open loop: it depends on Ka only).
3. ``start``: a full-order H2 controller with Ka fixed.  The LMI route does not
   solve this problem in double precision (issue 7, SEED_MODEL.md), so the
   start is Riccati-based (our SciPy implementation, :func:`h2hinf.riccati_h2`,
   on the channel [w_x, w_u, n] → [z_p, z_u]) — stated in ``results.json``.
   It is reduced to the lowest order whose balanced truncation still meets
   every requirement.
4. ``tune``: :func:`nonsmooth.tune` of K (that order) together with Ka.
5. ``verify``: every goal recomputed twice — state space (our norms) and a
   frequency-domain LFT grid (no closed-loop state-space matrix) — and the
   requirements checked.
"""

import time

import control as ct
import numpy as np

import nonsmooth
from h2hinf import freqresp, hinfnorm
from h2hinf import balred, hankel_singular_values
from h2hinf import riccati_h2 as h2syn
from h2hinf.models import ETLFParams, detailed_disturbance_asd, etlf_problem

PAPER = {"x_rms_m": 9.88e-14, "gamma_dac": 1.07, "gamma_rob": 0.89,
         "sizing": [1.0e-7, 1.2e-9, 7.2e-11], "u_rms": [6.0, 1.5, 1.3]}


def frequency_grid(fmin=1e-3, fmax=1e3, n=4000):
    """Log grid [Hz], denser over 0.2–1.5 Hz (the suspension's modes)."""
    f = np.logspace(np.log10(fmin), np.log10(fmax), n)
    return np.unique(np.concatenate([f, np.logspace(np.log10(0.2), np.log10(1.5), 1500)]))


def design(params=ETLFParams(), order=None, seed=0, maxiter=40, data_path=None, progress=print,
           lmi_options=None):
    """The ET-LF design: sizing, a full-order start, reduction, refinement.

    ``lmi_options``: keyword arguments of :func:`lmi.synthesize` (e.g.
    ``solver="SDPA"`` with its options) for a full-order LMI start on
    :func:`lmi_problem`; where it fails or is not asked for, the start is the
    H2 Riccati controller, and ``d["start"]`` says which and why.
    """
    times = {}
    t0 = time.perf_counter()
    E = etlf_problem(params, path=data_path)
    prob = E.problem
    times["model"] = time.perf_counter() - t0
    progress(f"[model] ET-LF plant: {E.plant.nstates} states ({times['model']:.1f} s)")

    t0 = time.perf_counter()
    Ka = np.array(params.Ka_nominal, float)
    g_dac = hinfnorm(E.Wdac * E.G * ct.ss([], [], [], np.diag(Ka * params.Vu)))[0]
    if g_dac > 1:
        Ka = Ka * 0.99 / g_dac
    times["sizing"] = time.perf_counter() - t0
    progress(f"[sizing] nominal Ka: open-loop DAC peak {g_dac:.3f} of W_dac^-1")

    t0 = time.perf_counter()
    P0 = prob.with_blocks([Ka])
    pl = P0.plant
    iw = [pl.w_labels.index(s) for s in RICCATI_INPUTS]
    iz = [pl.z_labels.index(s) for s in RICCATI_OUTPUTS]
    K_full, ric_info = h2syn(pl, iw, iz)
    start = {"source": "riccati", "why": "LMI not asked for (lmi_options=None): with Clarabel it "
             "does not solve this problem in double precision (python -m compare etlf-lmi)"}
    if lmi_options is not None:
        import lmi
        r = lmi.synthesize(lmi_problem(E, Ka), **lmi_options)
        start["lmi"] = {"status": r.status, "message": r.message, "bounds": list(r.bounds),
                        "values": list(r.values), "seconds": time.perf_counter() - t0}
        if r.success:
            K_full = r.K
            start.update(source="lmi", why="verified full-order LMI controller")
        else:
            start["why"] = f"LMI failed ({r.status}): {r.message}; Riccati start instead"
        progress(f"[lmi] {r.status}: bounds {np.round(r.bounds, 4)}, values "
                 f"{np.round(r.values, 4)} -> start from {start['source']}")
    hsv, nunst = hankel_singular_values(K_full)
    k_min = None
    for k in range(max(nunst, 1), K_full.nstates + 1):
        try:
            Kr = balred(K_full, k)
        except Exception:  # noqa: BLE001 - orders that cannot be reached are skipped
            continue
        if P0.evaluate(Kr)["feasible"]:
            k_min = k
            break
    order = k_min if order is None else order
    K_start = balred(K_full, order)
    times["start"] = time.perf_counter() - t0
    ev0 = P0.evaluate(K_start)
    progress(f"[start] {start['source']} controller ({K_full.nstates} states) reduced to {order} "
             f"(lowest order meeting every requirement by truncation: {k_min}); "
             f"feasible={ev0['feasible']} ({times['start']:.1f} s)")

    t0 = time.perf_counter()
    res = nonsmooth.tune(prob, order=order, start=K_start, seed=seed, maxiter=maxiter,
                         block_start=[Ka])
    times["tune"] = time.perf_counter() - t0
    progress(f"[tune] {res.status}: {res.message} ({times['tune']:.1f} s)")
    if res.success and res.values[0] <= ev0["values"][0]:
        K, Ka_final, source = res.K, res.blocks["Ka"], "nonsmooth.tune"
    else:
        K, Ka_final, source = K_start, Ka, "Riccati start (tune did not improve it)"
    return {"E": E, "K": K, "Ka": np.asarray(Ka_final), "tune": res, "K_full": K_full,
            "order": order, "k_min": k_min, "riccati": ric_info, "hsv": hsv, "times": times,
            "start": start,
            "controller_source": source, "start_values": ev0["values"]}


#: The Riccati start's channel: the combined cost J = ‖[w_x, w_u, n] → [z_p, z_u]‖₂.
RICCATI_INPUTS = ("wx", "wu1", "wu2", "wu3", "n")
RICCATI_OUTPUTS = ("zp", "zu1", "zu2", "zu3")


def lmi_problem(E, Ka):
    """The ET-LF problem for the LMI: Ka fixed, the loop-only plant.

    The open-loop DAC channel and its states (G copy and W_dac) are
    uncontrollable from u and independent of K: left out.  Objective
    ``H2(w_x, n → z_p)``, constraints ``‖W_rob S‖∞ ≤ 1`` and each ``u_rms ≤ 10 V``
    (the DAC goal is K-independent and checked with Ka).
    """
    from h2hinf import Problem
    P0 = E.problem.with_blocks([np.asarray(Ka, float)])
    pl = P0.plant
    n_loop = 6 + E.V0.nstates
    keep = np.arange(n_loop)
    P = ct.ss(pl.A[np.ix_(keep, keep)], pl.B[keep], pl.C[:, keep], pl.D,
              inputs=list(pl.w_labels) + [f"u{i + 1}" for i in range(P0.ncon)],
              outputs=list(pl.z_labels) + ["y"])
    goals = E.problem.goals
    return Problem(P, P0.nmeas, P0.ncon, objective=goals[0], constraints=[goals[2]] + goals[3:])


def riccati_bound(E, K, Ka):
    """``(J, J_opt)``: the combined cost of ``K`` and its full-order Riccati optimum.

    Both at the same actuator gains ``Ka``: ``J_opt`` (every stabilising
    controller of any order, no constraint) is a lower bound on ``J``; the
    design trades ``J`` for the constraints.
    """
    P0 = E.problem.with_blocks([np.asarray(Ka, float)])
    pl = P0.plant
    iw = [pl.w_labels.index(s) for s in RICCATI_INPUTS]
    iz = [pl.z_labels.index(s) for s in RICCATI_OUTPUTS]
    from h2hinf import H2, Problem
    prob = Problem(pl.sys, P0.nmeas, P0.ncon, objective=H2(iw, iz))
    K_opt, _ = h2syn(pl, iw, iz)
    return float(prob.evaluate(K)["values"][0]), float(prob.evaluate(K_opt)["values"][0])


def verify(d, f=None):
    """Independent checks of the design on a grid and in state space."""
    E, K, Ka = d["E"], d["K"], d["Ka"]
    p = E.params
    prob = E.problem
    f = frequency_grid() if f is None else f
    w = 2 * np.pi * f
    ev = prob.evaluate(K, block_values=[Ka])
    resp = prob.goal_responses(K, w, block_values=[Ka])
    grid = []
    for j, g in enumerate(prob.goals):
        S = np.sum(np.abs(resp[j]) ** 2, axis=(1, 2))
        if g.kind == "H2":
            grid.append(float(np.sqrt(2 * np.trapezoid(S, f))))
        else:
            grid.append(float(max(np.linalg.norm(r, 2) for r in resp[j])))
    # loop quantities with the paper's sign (u = -K_paper y)
    Gj = freqresp(E.G, w)[:, 0, :]                                       # (nf, 3)
    Kj = -freqresp(K, w)[:, :, 0]                                        # (nf, 3)
    L = np.einsum("fi,i,fi->f", Gj, Ka, Kj)
    S = 1.0 / (1.0 + L)
    xm = detailed_disturbance_asd(f, p)
    band = (f >= p.band[0]) & (f <= p.band[1])
    x_rms_m = float(np.sqrt(np.trapezoid((np.abs(S) * xm)[band] ** 2, f[band])))
    mm = float(np.min(np.abs(1.0 + L)))
    gm, gm_low, pm = _margins(L, f)
    Acl = prob.closed_loop(K, block_values=[Ka]).A
    out = {
        "stable": bool(ev["stable"]), "values_state_space": ev["values"], "values_grid": grid,
        "x_rms_model": ev["values"][0] * 1e-13, "x_rms_m": x_rms_m,
        "gamma_dac": ev["values"][1], "gamma_rob": ev["values"][2],
        "modulus_margin": mm, "gain_margin": gm, "gain_reduction_margin": gm_low,
        "phase_margin": pm,
        "u_rms": [v * p.u_max_rms for v in ev["values"][3:6]],
        "Ka": [float(x) for x in Ka],
        "sizing": [float(Ka[i] * ct.evalfr(E.G[0, i], 0j).real) for i in range(3)],
        "Ka_within_bounds": bool(np.all(Ka >= E.Ka.lower * (1 - 1e-12)) and
                                 np.all(Ka <= E.Ka.upper * (1 + 1e-12))),
        "closed_loop_max_real_pole": float(np.max(np.linalg.eigvals(Acl).real)),
        "loop": {"f": f, "L": L, "S": S, "xm": xm},
    }
    out["requirements"] = {
        "x_rms_m <= 1e-13 m": out["x_rms_m"] <= 1e-13,
        "modulus margin >= 0.25": mm >= p.Wrob - 1e-12,
        "gamma_dac <= 1": out["gamma_dac"] <= 1.0,
        "u_rms <= 10 V": all(u <= p.u_max_rms for u in out["u_rms"]),
        "closed loop stable": out["stable"],
        "Ka within bounds": out["Ka_within_bounds"],
    }
    return out


def _margins(L, f):
    """Margins of L on the grid, crossings linearly interpolated.

    Returns ``(gm, gm_low, pm)``: the gain-increase margin (1/|L| at phase
    crossings with |L| < 1), the gain-reduction margin (|L| at phase crossings
    with |L| > 1: a conditionally stable loop also goes unstable when its gain
    drops by this factor) and the phase margin [deg] at the gain crossings.
    """
    mag = np.abs(L)
    gm, gm_low, pm = np.inf, np.inf, np.inf
    for i in range(len(f) - 1):
        if (mag[i] - 1) * (mag[i + 1] - 1) <= 0 and mag[i] != mag[i + 1]:
            t = (1 - mag[i]) / (mag[i + 1] - mag[i])
            z = L[i] + t * (L[i + 1] - L[i])
            pm = min(pm, float(np.degrees(np.pi - abs(np.angle(z)))))
        # phase crossing: L crosses the negative real axis
        if L[i].imag * L[i + 1].imag <= 0 and (L[i].real < 0 or L[i + 1].real < 0):
            den = L[i].imag - L[i + 1].imag
            t = L[i].imag / den if den != 0 else 0.0
            z = L[i] + t * (L[i + 1] - L[i])
            if z.real < 0:
                m = abs(z.real)
                if m < 1:
                    gm = min(gm, 1 / m)
                else:
                    gm_low = min(gm_low, m)
    return float(gm), float(gm_low), float(pm)
