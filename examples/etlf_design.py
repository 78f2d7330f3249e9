"""
The seed paper's ET-LF payload suspension: design, noise budget, requirements
===============================================================================

A three-stage pendulum (marionette, intermediate mass, mirror) with an
actuator on each stage must keep the mirror's residual motion below 1e-13 m
RMS over 0.0116–100 Hz against ground motion, with DAC noise, modulus margin
(``‖W_rob S‖∞ ≤ 1``, i.e. ``|1 + L| ≥ 0.25``) and actuator RMS (≤ 10 V) as
constraints and the actuator gains Ka tuned with the controller
(:func:`h2hinf.models.etlf_problem`).  :func:`h2hinf.models.etlf_design.design` runs the
pipeline (a Riccati start whose movable poles are on the decay floor, weighted
reduction, :func:`nonsmooth.tune` of K and Ka until x_rms reaches its target);
:func:`h2hinf.models.etlf_design.verify` re-checks every requirement against the data curves
on a frequency grid.  Here the controller has 18 states, the order to which the
start reduces with every goal met (a short run: no order search);
``python -m paper_figures`` searches the lowest order and writes the figures.

Run: ``python examples/etlf_design.py`` (under a minute; needs the project's
data, ``../shared/data`` or ``$H2HINF_DATA``).
"""

from h2hinf.models.etlf_design import design, verify


def main(maxiter=40, order=18):
    d = design(order=order, maxiter=maxiter, progress=lambda msg: None)
    v = verify(d.E, d.K, d.Ka)
    print(f"controller order {d.order}, start: {d.start['source']}, tune: {d.tune.status}")
    print(f"x_rms over {v['band_hz'][0]:g}–{v['band_hz'][1]:g} Hz: {v['x_rms_m']:.3e} m "
          "(requirement 1e-13 m)")
    for src, x in v["x_rms_by_source"].items():
        print(f"  {src:>14s}: {x:.2e} m")
    print(f"DAC noise: {v['gamma_dac']:.3f} of the fitted W_dac^-1, {v['gamma_dac_curve']:.3f} of "
          "the ET-D-LF curve")
    print(f"‖W_rob S‖∞ {v['gamma_rob']:.3f} (modulus margin {v['modulus_margin']:.3f}), "
          f"u_rms " + " / ".join(f"{u:.2f}" for u in v["u_rms"]) + " V")
    print("Ka·G(0) [m/V]: " + " / ".join(f"{x:.2e}" for x in v["sizing"]))
    for req, ok in v["requirements"].items():
        print(f"  {'met' if ok else 'FAILED':6s} {req}")
    return d, v


def plot(d):
    """The noise budget: the mirror's residual motion by source, and its RMS below f."""
    import matplotlib.pyplot as plt
    import numpy as np
    from h2hinf.models.etlf_design import frequency_grid, loop_spectra
    f = frequency_grid(1e-2, 1e2, 2000)
    sp = loop_spectra(d.E, d.K, d.Ka, f)
    fig, ax = plt.subplots(figsize=(6, 3.8), constrained_layout=True)
    ax.loglog(f, sp["total"], color="0.75", lw=4, label="total")
    for name, asd in sp["sources"].items():
        ax.loglog(f, asd, lw=1, label=name)
    # cumulative RMS from the top of the band down (what an RMS requirement reads)
    rms = np.sqrt(np.cumsum((sp["total"] ** 2 * np.gradient(f))[::-1]))[::-1]
    ax.loglog(f, rms, "k--", lw=1, label="RMS above f")
    ax.axhline(1e-13, color="r", lw=0.8, ls=":", label="requirement 1e-13 m RMS")
    ax.set_xlabel("f [Hz]")
    ax.set_ylabel("mirror motion [m/√Hz], [m]")
    ax.set_title(f"ET-LF, order-{d.order} controller")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


if __name__ == "__main__":
    d, _ = main()
    plot(d)
