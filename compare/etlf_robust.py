"""ET-LF over a model set: the nominal design against one controller and one Ka tuned for all.

``python -m compare etlf-robust --out DIR [--corners] [--maxiter N] [--seed S]``

The model set (``MODEL_SET``, 7 models): the nominal suspension, every mass ×1.05 and ×0.95,
the masses ×(1.05, 0.95, 1.05) and ×(0.95, 1.05, 0.95), the modal damping ×1.5 and ×0.5
(``--corners`` adds the four uniform-mass × damping corners: 11 models).  The
ground is the same for every model: the platform filter is the nominal model's fit (the
platform's motion does not depend on what hangs from it), and so are the actuators' bounds
(the nominal model's DAC-limited gains); each model's mirror disturbance x_m and
requirements follow from its own pendulum.

1. The nominal design (:func:`h2hinf.models.etlf_design.design`, the pipeline's default: order, Ka).
2. Its verification on every model (:func:`h2hinf.models.etlf_design.verify`, against the data curves).
3. :func:`nonsmooth.tune` over the model set (``tune([P_1, ..., P_M])``: the worst model's
   x_rms is minimised, every model's constraints and the damping floor hold), Ka tuned with
   K, by continuation in the variations' size (``--sizes``, default 0.05, 0.2, 0.5, 1: each
   stage's design starts the next; a failed stage is retried half way, ``--max-halvings``):
   started on the full set the tune does not recover from the nominal design, which is
   unstable on 4 of the 7 models.
4. Its verification on every model.

Writes ``DIR/etlf_robust.json`` (every model's requirements and figures for both designs),
``DIR/etlf_robust.md`` (the table) and ``DIR/etlf_robust.png`` / ``.pdf``.
"""

import json
import time
from pathlib import Path

import numpy as np

import nonsmooth
from h2hinf.models import ETLFParams, fit_platform_filter

from ._io import write_atomic
from h2hinf.models.etlf_design import balance_actuators, design, model_set, tuner_decay, verify

def _summary(v):
    return {"requirements_met": bool(all(v["requirements"].values())),
            "failed": [k for k, ok in v["requirements"].items() if not ok],
            "x_rms_m": v["x_rms_m"], "modulus_margin": v["modulus_margin"],
            "gamma_rob": v["gamma_rob"], "gamma_dac": v["gamma_dac"],
            "gamma_dac_curve": v["gamma_dac_curve"], "u_rms": v["u_rms"],
            "closed_loop_max_real_pole": v["closed_loop_max_real_pole"]}


def run(params=ETLFParams(), corners=False, maxiter=60, seed=0, data_path=None, progress=print,
        sizes=(0.05, 0.2, 0.5, 1.0), max_halvings=4, order=None, five=False, final_maxiter=None,
        u_margin=0.95):
    """The study; returns the record written to ``etlf_robust.json``.

    ``maxiter`` iterations per intermediate stage, ``final_maxiter`` (default: ``maxiter``)
    at the full set.  The design reported is the one meeting every requirement on the most
    models of the full set: the last stage's design, or a full-set tune that ended short of
    every model (both are recorded).  ``u_margin``: the nominal design's u_rms are
    rebalanced to this fraction of their bound before the study (the loop unchanged,
    :func:`h2hinf.models.etlf_design.balance_actuators`; ``None``: as designed, 0.99)."""
    t0 = time.perf_counter()
    d = design(params, seed=seed, data_path=data_path, progress=lambda *a: None)
    if u_margin is not None:
        # the nominal design spends each DAC's range (u_rms at 99 % of 10 V); the set's heavier
        # models need more: the same loop, each u_rms at u_margin of its bound, starts the study
        d.K, d.Ka, _ = balance_actuators(d.E, d.K, d.Ka, target=u_margin)
    progress(f"[nominal] order {d.order}, x_rms {verify(d.E, d.K, d.Ka, data_path=data_path)['x_rms_m']:.3e} m "
             f"({time.perf_counter() - t0:.1f} s)")
    fit = fit_platform_filter(params, data_path)          # the same ground at every stage
    models = model_set(params, corners, data_path, five=five, platform_fit=fit)
    decay = tuner_decay(d.min_decay)
    nominal = [_summary(verify(E, d.K, d.Ka, data_path=data_path, min_decay=d.min_decay))
               for _, E in models]
    progress(f"[nominal on the set] every requirement met on "
             f"{sum(r['requirements_met'] for r in nominal)}/{len(models)} models")
    t1 = time.perf_counter()
    # continuation in the variations' size: the nominal design loses stability on the set at a
    # tenth of its size (the alternating masses: +0.098 rad/s at ±0.5 %), and the tune started
    # there did not recover in 60 iterations (0/7 models met); each stage's design, meeting
    # every requirement on its set, starts the next, larger, one; a stage that fails is
    # retried half way from the last size reached (at most max_halvings times)
    K, Ka, stages, r = d.K, np.asarray(d.Ka), [], None
    queue, reached, halvings = sorted(sizes), 0.0, 0
    full = max(sizes)
    final_maxiter = maxiter if final_maxiter is None else final_maxiter
    candidates = []                    # full-set tunes that did not meet every requirement
    while queue:
        size = queue[0]
        ms = model_set(params, corners, data_path, size=size, five=five, platform_fit=fit)
        met = [all(verify(E, K, Ka, data_path=data_path, min_decay=d.min_decay)
                   ["requirements"].values()) for _, E in ms]
        if all(met):
            stages.append({"size": size, "tuned": False, "met": len(ms), "models": len(ms)})
            progress(f"[stage {size:g}] the current design meets every requirement on all "
                     f"{len(ms)} models")
            reached = queue.pop(0)
            continue
        ts = time.perf_counter()
        r = nonsmooth.tune([E.problem for _, E in ms], order=order or d.order, start=K,
                           block_start=[Ka], min_decay=decay,
                           maxiter=final_maxiter if size == full else maxiter, seed=seed)
        met_r = [all(verify(E, r.K, np.asarray(r.blocks["Ka"]), data_path=data_path,
                            min_decay=d.min_decay)["requirements"].values()) for _, E in ms]
        if size == full and not all(met_r):
            candidates.append((int(sum(met_r)), r.K, np.asarray(r.blocks["Ka"]),
                               f"the full-set tune ended {r.status} ({r.nit} iterations)"))
        stages.append({"size": size, "tuned": True, "status": r.status, "nit": r.nit,
                       "met_before": int(sum(met)), "met": int(sum(met_r)), "models": len(ms),
                       "seconds": time.perf_counter() - ts})
        progress(f"[stage {size:g}] tune {r.status} ({r.nit} iterations): every requirement met "
                 f"on {sum(met_r)}/{len(ms)} models (before: {sum(met)}) "
                 f"({time.perf_counter() - ts:.1f} s)")
        if all(met_r):
            K, Ka = r.K, np.asarray(r.blocks["Ka"])
            reached = queue.pop(0)
        elif halvings < max_halvings:
            # the step was too large: go half way from the last size the design meets
            halvings += 1
            queue.insert(0, 0.5 * (reached + size))
        else:
            break
    t_tune = time.perf_counter() - t1
    robust = [_summary(verify(E, K, Ka, data_path=data_path, min_decay=d.min_decay))
              for _, E in models]
    chosen = f"the last stage reached (size {reached:g})"
    n_met = sum(x["requirements_met"] for x in robust)
    best = max(candidates, key=lambda c: c[0], default=None)
    if best is not None and best[0] > n_met:
        _, K, Ka, chosen = best
        robust = [_summary(verify(E, K, Ka, data_path=data_path, min_decay=d.min_decay))
                  for _, E in models]
    progress(f"[model-set design] {chosen}")
    progress(f"[model-set design] every requirement met on "
             f"{sum(x['requirements_met'] for x in robust)}/{len(models)} models ({t_tune:.1f} s)")
    return {
        "models": [{"label": lab, "mass_scale": list(E.params.mass_scale), "zeta": E.params.zeta}
                   for lab, E in models],
        "order": d.order, "model_set_order": int(K.nstates), "min_decay_rad_s": d.min_decay, "maxiter": maxiter, "seed": seed,
        "u_margin": u_margin,
        "nominal_design": {"Ka": [float(x) for x in d.Ka], "per_model": nominal,
                           "all_met": all(x["requirements_met"] for x in nominal)},
        "model_set_design": {"Ka": [float(x) for x in Ka], "per_model": robust,
                             "all_met": all(x["requirements_met"] for x in robust),
                             "stages": stages, "seconds": t_tune, "chosen": chosen,
                             "size_reached": reached, "final_maxiter": final_maxiter,
                             "last_tune": None if r is None else {
                                 "status": r.status, "message": r.message,
                                 "success": bool(r.success), "nit": r.nit,
                                 "worst_objective": float(r.worst_objective)},
                             "controller": {k: np.asarray(getattr(K, k)).tolist() for k in "ABCD"}},
        "seconds": time.perf_counter() - t0,
    }


def table(rec):
    """The study's Markdown table: per model, both designs."""
    st = rec["model_set_design"]["stages"]
    lines = ["Continuation: " + ", ".join(
        f"size {x['size']:g}: {x['met']}/{x['models']}" + ("" if x["tuned"] else " (untuned)")
        for x in st) + f"; nominal order {rec['order']}, model-set order "
        f"{rec['model_set_order']}; reported: {rec['model_set_design'].get('chosen', '')}", "",
             "| model | design | every requirement | x_rms [m] | modulus margin | "
             "u_rms top / mid / bottom [V] | DAC (fit / curve) | slowest pole [rad/s] |",
             "|---|---|---|---|---|---|---|---|"]
    for m, a, b in zip(rec["models"], rec["nominal_design"]["per_model"],
                       rec["model_set_design"]["per_model"]):
        for name, x in (("nominal", a), ("model set", b)):
            met = "yes" if x["requirements_met"] else "**no**: " + "; ".join(x["failed"])
            lines.append(f"| {m['label']} | {name} | {met} | {x['x_rms_m']:.3g} | "
                         f"{x['modulus_margin']:.3f} | "
                         + " / ".join(f"{u:.2f}" for u in x["u_rms"])
                         + f" | {x['gamma_dac']:.3f} / {x['gamma_dac_curve']:.3f} | "
                         f"{x['closed_loop_max_real_pole']:.4f} |")
    return "\n".join(lines) + "\n"


def _figure(rec, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    labels = [m["label"] for m in rec["models"]]
    x = np.arange(len(labels))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for k, (name, key) in enumerate((("nominal design", "nominal_design"),
                                     ("model-set design", "model_set_design"))):
        per = rec[key]["per_model"]
        ax[0].bar(x + (k - 0.5) * 0.38, [p["x_rms_m"] for p in per], 0.38, label=name)
        ax[1].bar(x + (k - 0.5) * 0.38, [p["modulus_margin"] for p in per], 0.38, label=name)
    ax[0].axhline(1e-13, color="k", ls="--", lw=1, label="requirement")
    ax[1].axhline(0.25, color="k", ls="--", lw=1, label="requirement")
    ax[0].set_yscale("log")
    ax[0].set_ylabel("x_rms over the band [m]")
    ax[1].set_ylabel("modulus margin")
    for a in ax:
        a.set_xticks(x, labels, rotation=30, ha="right", fontsize=8)
        a.legend(fontsize=8)
    fig.suptitle(f"ET-LF model set: nominal design order {rec['order']}, model-set design order "
                 f"{rec['model_set_order']}")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(Path(out) / f"etlf_robust.{ext}", dpi=130)
    plt.close(fig)


def main(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rec = run(corners=args.corners, maxiter=args.maxiter, seed=args.seed, sizes=tuple(args.sizes),
              max_halvings=args.max_halvings, order=args.order, five=args.five,
              final_maxiter=args.final_maxiter, u_margin=args.u_margin)
    write_atomic(out / "etlf_robust.json", json.dumps(rec, indent=2, default=float))
    write_atomic(out / "etlf_robust.md", table(rec))
    _figure(rec, out)
    print(table(rec))
    print(f"wrote {out / 'etlf_robust.json'}, .md, .png, .pdf ({rec['seconds']:.0f} s)")
