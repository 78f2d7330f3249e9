"""``python -m paper_figures --out DIR``: the seed paper's ET-LF case, end to end.

Builds the ET-LF generalized plant, designs a controller (Riccati start, weighted reduction,
non-smooth refinement of K and Ka, an order search by continuation), verifies every requirement independently
(state-space norms and a frequency-domain LFT grid), and writes the paper's
figures (PNG + PDF), the actuator table (Markdown + CSV) and ``results.json``.
The data files are read from ``$H2HINF_DATA`` or ``../shared/data``.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from h2hinf import H2HinfError
from h2hinf.models import ETLFParams


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (np.floating, float)):
        return float(o) if np.isfinite(o) else str(float(o))
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.bool_,)):
        return bool(o)
    return o


def _ss(sys):
    return {k: np.asarray(getattr(sys, k)).tolist() for k in "ABCD"}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m paper_figures", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="figures", help="output folder")
    ap.add_argument("--suspension", choices=["R", "K"], default="R", help="mass/length set")
    ap.add_argument("--safety", type=float, default=6.0, help="W_dac^-1 = h_LF L / safety")
    ap.add_argument("--modulus-margin", type=float, default=0.25)
    ap.add_argument("--dac-noise", type=float, default=1e-8, help="V/√Hz per DAC channel")
    ap.add_argument("--order", type=int, default=None,
                    help="controller order (default: the lowest order meeting every requirement, "
                         "by continuation from the lowest reduced start that meets every goal)")
    ap.add_argument("--maxiter", type=int, default=200,
                    help="iteration safeguard of each tune (each tune stops on its stationarity "
                         "or relative-progress test first)")
    ap.add_argument("--ftol", type=float, default=1e-3,
                    help="relative-progress test of each tune: stop when the objective fell by "
                         "at most this fraction over the last 10 feasible steps")
    ap.add_argument("--min-decay", type=float, default=0.01,
                    help="damping floor: every closed-loop pole at Re <= -min_decay [rad/s] "
                         "(0: only the tuner's 1e-7)")
    ap.add_argument("--platform-model", choices=["sections", "corners"], default="sections",
                    help="form of the fitted platform filter: four second-order sections of "
                         "zeros and poles (default; 12 states, 1.3 dB worst / 0.4 dB RMS error) "
                         "or five real zeros and poles at least 1.3x apart (9 states, 16.5 dB / "
                         "6.3 dB)")
    ap.add_argument("--sizing", choices=["neutral", "paper"], default="neutral",
                    help="start of the actuator gains Ka: each in proportion to what its DAC noise "
                         "allows (neutral), or the paper's Table A3 scaled into the DAC bound; "
                         "either way Ka is then tuned and each DAC's range spent")
    ap.add_argument("--start-eps", type=float, default=1e-13,
                    help="sensing noise [m/sqrt(Hz)] of the model the Riccati start is computed "
                         "on (a homotopy; the design is tuned and verified on the true model)")
    ap.add_argument("--fs", type=float, default=16384.0,
                    help="sample rate [Hz] of the exported controller (Tustin, prewarped at the "
                         "highest crossover), verified in the sampled loop")
    ap.add_argument("--x-rms-target", type=float, default=9e-14,
                    help="target [m] of the model's x_rms: each tune stops once it is met with "
                         "every constraint (systune's SoftTarget; the requirement is 1e-13 m "
                         "on the detailed disturbance); 0: minimise x_rms to convergence")
    ap.add_argument("--jobs", type=int, default=2,
                    help="processes for the other starts of an order that failed (the design "
                         "does not depend on it)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--data", default=None, help="folder with the shared data files")
    ap.add_argument("--start", choices=["lmi", "riccati"], default="riccati",
                    help="full-order start: the H2 Riccati controller of the start model "
                         "(default: seconds), or the mixed H2/Hinf LMI (SGC97; x_rms s.t. W_rob S "
                         "and each u_rms, falling back to the Riccati controller where it is not "
                         "verified; 1.5-3 min, and its loop does not carry the decay floor)")
    ap.add_argument("--lmi-solver", default="CLARABEL",
                    help="CVXPY solver of the LMI start (default Clarabel; e.g. SDPA from the "
                         "separately installed, GPL, sdpa-multiprecision)")
    ap.add_argument("--lmi-solver-options", default="{}", help="JSON dict of solver options")
    ap.add_argument("--lmi-margin", type=float, default=1e-6, help="LMI strictness margin")
    args = ap.parse_args(argv)
    try:
        return _run(args)
    except H2HinfError as exc:          # bad values reach the library's checks: say it as argparse does
        ap.exit(2, f"{ap.prog}: error: {exc}\n")


def _run(args):
    from compare import output_dir
    from h2hinf import ArgumentError
    from h2hinf.kernels import check_float, check_int
    # every argument checked before any computation (the output folder last: it is created)
    check_float(args.fs, "--fs", low=0.0, low_open=True)
    check_int(args.maxiter, "--maxiter", low=1)
    check_int(args.seed, "--seed", low=0)
    check_int(args.order, "--order", low=1, allow_none=True)
    check_float(args.ftol, "--ftol", low=0.0)
    check_float(args.min_decay, "--min-decay", low=0.0)
    check_float(args.start_eps, "--start-eps", low=0.0, low_open=True)
    check_float(args.lmi_margin, "--lmi-margin", low=0.0)
    check_float(args.x_rms_target, "--x-rms-target", low=0.0)
    check_int(args.jobs, "--jobs", low=1)
    try:
        solver_options = json.loads(args.lmi_solver_options)
    except ValueError as exc:
        raise ArgumentError(f"--lmi-solver-options is not JSON ({exc})") from None
    if not isinstance(solver_options, dict):
        raise ArgumentError("--lmi-solver-options must be a JSON object (a dict of options)")
    if args.data is not None and not Path(args.data).is_dir():
        raise ArgumentError(f"--data {args.data!r} is not a folder")
    out = output_dir(args.out)
    if args.data:
        import os
        os.environ["H2HINF_DATA"] = args.data
    from . import figures
    from h2hinf.models.etlf_design import PAPER, design, platform_filter_report, verify, verify_sampled

    t_all = time.perf_counter()
    params = ETLFParams(suspension=args.suspension, safety=args.safety, Wrob=args.modulus_margin,
                        Vu=args.dac_noise, platform_model=args.platform_model)
    lmi_options = None
    if args.start == "lmi":
        lmi_options = {"solver": args.lmi_solver, "margin": args.lmi_margin, "retry": False,
                       "solver_options": solver_options}
    d = design(params, order=args.order, seed=args.seed, maxiter=args.maxiter, ftol=args.ftol,
               lmi_options=lmi_options, min_decay=args.min_decay, start_eps=args.start_eps,
               sizing=args.sizing, fs=args.fs, n_jobs=args.jobs,
               x_rms_target=args.x_rms_target or None)
    t0 = time.perf_counter()
    v = verify(d.E, d.K, d.Ka, min_decay=d.min_decay)
    d["times"]["verify"] = time.perf_counter() - t0
    print("[verify] " + ", ".join(f"{k}: {'ok' if ok else 'FAILED'}" for k, ok in v["requirements"].items()))
    t0 = time.perf_counter()
    sv = verify_sampled(d.E, d.K, d.Ka, fs=args.fs, min_decay=d.min_decay)
    d["times"]["export"] = time.perf_counter() - t0
    print(f"[export] {args.fs:g} Hz, Tustin prewarped at {sv['prewarp_hz']:.3g} Hz: sampled loop "
          + ", ".join(f"{k}: {'ok' if ok else 'FAILED'}" for k, ok in sv["requirements"].items()))
    t0 = time.perf_counter()
    files = []
    files += figures.fig_cumulative_rms(d, v, out)
    files += figures.fig_dac_noise(d, v, out)
    files += figures.fig_nyquist(d, v, out)
    files += figures.fig_bode(d, v, out)
    files += figures.fig_noise_budget(d, v, out)
    files += figures.table_sizing(v, out)
    files += figures.tables_model(d, v, out)
    d["times"]["figures"] = time.perf_counter() - t0
    d["times"]["total"] = time.perf_counter() - t_all
    E = d["E"]
    prob = E.problem
    res = {k: v[k] for k in ("x_rms_m", "x_rms_model", "gamma_dac", "gamma_rob", "modulus_margin",
                             "gain_margin", "gain_reduction_margin", "phase_margin", "u_rms", "Ka",
                             "sizing", "stable", "requirements", "values_state_space", "values_grid",
                             "closed_loop_max_real_pole", "x_rms_by_source", "x_rms_model_by_source",
                             "x_rms_lower_edges", "band_hz", "gamma_dac_curve", "gamma_dac_curve_hz",
                             "active_constraints", "crossovers_hz")}
    res.update({
        "controller": _ss(-d["K"]) | {"convention": "paper: u = -K y (S = 1/(1 + G diag(Ka) K))"},
        "suspension": _ss(E.G) | {"inputs": "forces F1..F3 [N]", "outputs": "mirror displacement [m]"},
        "generalized_plant": _ss(E.plant) | {"inputs": E.signals["inputs"],
                                               "outputs": E.signals["outputs"],
                                               "nmeas": 1, "ncon": 3, "blocks": "Ka (3 gains, 2 copies)"},
        "goals": [g.label() for g in prob.goals],
        "controller_order": d["order"], "lowest_order_reduced_start": d["k_min"],
        "orders": d["orders"], "min_decay_rad_s": d["min_decay"],
        "controller_source": d["controller_source"],
        "start": d["start"] | {"riccati": "H2 (SciPy CARE) on [w_x, w_u, n] -> [z_p, z_u]"},
        "headline": "x_rms of the whole closed-loop mirror motion (seismic from x_m, DAC, sensing) "
                    "over the band; requirements checked against x_m and the ET-D-LF curve",
        "tune": {"status": d["tune"].status, "message": d["tune"].message,
                 "values": d["tune"].values, "nit": d["tune"].nit,
                 "convergence": d["tune"].get("convergence"),
                 "stationarity": d["tune"].get("stationarity")},
        "start_values": d["start_values"],
        "stage_seconds": d["times"], "paper": PAPER,
        "parameters": {k: getattr(params, k) for k in params.__dataclass_fields__},
        "sampled": {k: sv[k] for k in ("fs", "prewarp_hz", "spectral_radius", "x_rms_m",
                                         "x_rms_m_continuous", "modulus_margin",
                                         "modulus_margin_continuous", "u_rms_band",
                                         "u_rms_band_continuous", "requirements")}
        | {"controller": [{"output": c["output"], "zpk_hz": c["foton"],
                           "sos": np.asarray(c["sos"]).tolist()} for c in sv["export"].channels],
           "convention": "u = -K y (the paper's); second-order sections b0 b1 b2 a0 a1 a2"},
        "platform_filter": platform_filter_report(E),
        "files": files,
    })
    (out / "results.json").write_text(json.dumps(_jsonable(res), indent=2))
    print(f"[done] {len(files)} files and results.json in {out} ({d['times']['total']:.1f} s)")
    print(f"       x_rms (all sources) {v['x_rms_m']:.3e} m (paper {PAPER['x_rms_m']:.3g}): "
          + ", ".join(f"{k} {x:.2e}" for k, x in v["x_rms_by_source"].items()))
    print(f"       gamma_dac {v['gamma_dac']:.3f} of the fit, {v['gamma_dac_curve']:.3f} of the curve "
          f"(paper {PAPER['gamma_dac']}), MM {v['modulus_margin']:.3f}, u_rms "
          + " / ".join(f"{u:.2f}" for u in v["u_rms"]) + " V")
    return 0 if all(v["requirements"].values()) and all(sv["requirements"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
