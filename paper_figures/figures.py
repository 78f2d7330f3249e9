"""Figures and tables of the seed paper, from a verified design (paper Sections 4–5)."""

from pathlib import Path

import control as ct
import numpy as np

from compare.plotting import pyplot, save
from h2hinf import freqresp

L_ARM = 1.0e4


def _plt():
    plt = pyplot()
    plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                         "figure.dpi": 150, "savefig.bbox": "tight"})
    return plt


def _save(fig, out, name):
    return save(fig, Path(out) / name)


def _cumrms(asd, f):
    """Cumulative RMS integrated from high to low frequency (paper Fig. 3)."""
    seg = 0.5 * (asd[1:] ** 2 + asd[:-1] ** 2) * np.diff(f)
    c = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    return np.sqrt(c)


def _mag(sys, w):
    """|G(jω)| of a SISO system (the library's frequency response)."""
    return np.abs(freqresp(sys, w)[:, 0, 0])


def fig_cumulative_rms(d, v, out):
    """Mirror motion: ASDs and cumulative RMS (high → low frequency, paper Fig. 3).

    The closed-loop cumulative RMS is of the *whole* motion (seismic from x_m, DAC,
    sensing) integrated from 100 Hz down; its value at the band's lower edge is the
    headline x_rms.  The band is shaded."""
    plt = _plt()
    E, p = d["E"], d["E"].params
    f = v["loop"]["f"]
    w = 2 * np.pi * f
    S = np.abs(v["loop"]["S"])
    xd = _mag(ct.series(E.V0, _pendulum_T(E)), w) * np.sqrt(2)    # x_d model ASD (undo 1/√2)
    xm = v["loop"]["xm"]
    tot = v["loop"]["total"]
    lo, hi = p.band
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    ax.axvspan(lo, hi, color="0.92", zorder=0, label=f"RMS band {lo:g}–{hi:g} Hz")
    for asd, lab, st in ((xd, "open loop, model $x_d$", "C0--"), (xm, "open loop, detailed $x_m$", "C1--"),
                         (S * xm, "closed loop, seismic ($x_m$)", "C1-"),
                         (tot, "closed loop, all sources", "C2-")):
        ax.loglog(f, asd, st, lw=1.0, label=f"ASD, {lab}")
    sel = f <= hi
    ax.loglog(f[sel], _cumrms(tot[sel], f[sel]), "k-", lw=1.4,
              label="cumulative RMS, closed loop, all sources")
    ax.loglog(f[sel], _cumrms(xm[sel], f[sel]), "k:", lw=1.4, label="cumulative RMS, open loop $x_m$")
    ax.plot([lo], [v["x_rms_m"]], "ko", ms=4)
    ax.axhline(1e-13, color="r", lw=0.8, ls="-.", label="requirement $10^{-13}$ m")
    ax.set_xlim(1e-3, 1e2)
    ax.set_ylim(1e-22, 1e-3)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("ASD [m/√Hz], cumulative RMS [m]")
    ax.set_title(f"Mirror motion: x_rms = {v['x_rms_m']:.2e} m over {lo:g}–{hi:g} Hz (all sources)")
    ax.legend(fontsize=6, loc="upper right")
    return _save(fig, out, "fig3_cumulative_rms")


def fig_noise_budget(d, v, out):
    """Closed-loop mirror-motion ASD by source and their quadrature sum (noise budget)."""
    plt = _plt()
    f = v["loop"]["f"]
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for name, asd in v["loop"]["sources"].items():
        ax.loglog(f, asd, lw=1.0, label=f"{name}: {v['x_rms_by_source'][name]:.2e} m RMS")
    ax.loglog(f, v["loop"]["total"], "k", lw=1.4, label=f"total: {v['x_rms_m']:.2e} m RMS")
    lo, hi = d["E"].params.band
    ax.axvspan(lo, hi, color="0.92", zorder=0)
    ax.set_xlim(1e-3, 1e3)
    ax.set_ylim(1e-26, 1e-12)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("closed-loop mirror motion [m/√Hz]")
    ax.set_title("Noise budget (RMS over the band)")
    ax.legend(fontsize=6.5)
    return _save(fig, out, "fig6_noise_budget")


def _pendulum_T(E):
    from h2hinf.models import pendulum
    return pendulum(E.params)[2, 0]


def fig_dac_noise(d, v, out, data_path=None):
    plt = _plt()
    E, p, Ka = d["E"], d["E"].params, d["Ka"]
    f = v["loop"]["f"]
    sel = (f >= 1.0) & (f <= 100.0)
    f, w = f[sel], 2 * np.pi * f[sel]
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    tot = np.zeros_like(f)
    names = ("top", "middle", "bottom (mirror)")
    for i in range(3):
        a = _mag(E.G[0, i], w) * Ka[i] * p.Vu
        tot += a ** 2
        ax.loglog(f, a, lw=1.0, label=f"DAC noise, {names[i]} actuator")
    ax.loglog(f, np.sqrt(tot), "k", lw=1.4, label="DAC noise, total")
    ax.loglog(f, 1 / _mag(E.Wdac, w), "r--", lw=1.2, label="$W_{dac}^{-1}$ (our fit, from below)")
    try:
        from h2hinf.models import default_data_dir
        path = Path(data_path) if data_path else default_data_dir() / "ET_D_strain_ASD_LF_HF_sum.txt"
        dat = np.loadtxt(path)
        ax.loglog(dat[:, 0], dat[:, 1] * L_ARM / p.safety, "m:", lw=1.2,
                  label=f"ET-D-LF × L / {p.safety:g}")
    except OSError:
        pass
    ax.set_xlim(1, 100)
    ax.set_ylim(1e-24, 1e-15)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("open-loop equivalent [m/√Hz]")
    ax.set_title(f"Open-loop-equivalent DAC noise: {v['gamma_dac']:.3f} of the fit, "
                 f"{v['gamma_dac_curve']:.3f} of the curve")
    ax.legend(fontsize=7)
    return _save(fig, out, "fig4_dac_noise")


def fig_nyquist(d, v, out):
    plt = _plt()
    L = v["loop"]["L"]
    mm = v["modulus_margin"]
    fig, axs = plt.subplots(1, 2, figsize=(8.0, 3.8))
    th = np.linspace(0, 2 * np.pi, 400)
    for ax, lim in ((axs[0], None), (axs[1], 3.0)):
        ax.plot(L.real, L.imag, "C0", lw=1.0, label="L(j2πf), f > 0")
        ax.plot(L.real, -L.imag, "C0:", lw=0.8, label="f < 0")
        ax.plot(-1 + 0.25 * np.cos(th), 0.25 * np.sin(th), "r", lw=1.0, label="modulus margin 0.25")
        ax.plot(-1 + mm * np.cos(th), mm * np.sin(th), "g--", lw=0.8, label=f"achieved {mm:.2f}")
        ax.plot(-1, 0, "r+")
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("Re L")
        ax.set_ylabel("Im L")
        if lim:
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_title("zoom around −1")
        else:
            r = np.max(np.abs(L))
            ax.set_xlim(-r, r)
            ax.set_ylim(-r, r)
            ax.set_title("Nyquist plot of L = G·Ka·K")
    axs[1].legend(fontsize=6.5)
    return _save(fig, out, "fig5_nyquist")


def fig_bode(d, v, out):
    plt = _plt()
    f, L = v["loop"]["f"], v["loop"]["L"]
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(6.0, 4.4))
    a1.loglog(f, np.abs(L), "C0")
    a1.axhline(1, color="k", lw=0.6)
    for fc in v.get("crossovers_hz", []):
        a1.axvline(fc, color="C3", lw=0.6, ls=":")
        a2.axvline(fc, color="C3", lw=0.6, ls=":")
    a1.set_ylabel("|L|")
    a1.set_title(f"Loop gain: GM {v['gain_margin']:.2f} (increase), {v['gain_reduction_margin']:.2f} "
                 f"(reduction), PM {v['phase_margin']:.1f}°")
    a2.semilogx(f, np.degrees(np.unwrap(np.angle(L))), "C0")
    for k in range(-5, 2):
        a2.axhline(-180 + 360 * k, color="k", lw=0.5, ls="--")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    return _save(fig, out, "figA1_bode")


def table_sizing(v, out):
    from h2hinf.models.etlf_design import PAPER
    rows = [("top", 0), ("middle", 1), ("bottom", 2)]
    md = ["| actuator | Ka [N/V] | Ka·G(0) [m/V] | paper Ka·G(0) | u_rms [V] | paper u_rms |",
          "|---|---|---|---|---|---|"]
    csv = ["actuator,Ka_N_per_V,sizing_m_per_V,paper_sizing_m_per_V,u_rms_V,paper_u_rms_V"]
    for name, i in rows:
        md.append(f"| {name} | {v['Ka'][i]:.3g} | {v['sizing'][i]:.3g} | {PAPER['sizing'][i]:.2g} | "
                  f"{v['u_rms'][i]:.3g} | {PAPER['u_rms'][i]:.2g} |")
        csv.append(f"{name},{v['Ka'][i]:.6g},{v['sizing'][i]:.6g},{PAPER['sizing'][i]:.6g},"
                   f"{v['u_rms'][i]:.6g},{PAPER['u_rms'][i]:.6g}")
    (Path(out) / "tableA3_sizing.md").write_text("\n".join(md) + "\n")
    (Path(out) / "tableA3_sizing.csv").write_text("\n".join(csv) + "\n")
    return [str(Path(out) / "tableA3_sizing.md"), str(Path(out) / "tableA3_sizing.csv")]


#: Paper Table A1 (signals) for the ET-LF generalized plant, as built by etlf_problem.
SIGNALS = [
    ("w_x", "white noise coloured by V_0 (platform motion)", "[-]"),
    ("w_u1..3", "white noise coloured by V_u (DAC noise, one per actuator)", "[-]"),
    ("n", "white sensing noise, scaled by ε", "[-]"),
    ("d", "sensitivity test input (robustness channel)", "[m]"),
    ("u1..3", "controller commands", "[V]"),
    ("y", "measured mirror displacement x_3 + d + ε n", "[m]"),
    ("z_p", "W_p · mirror motion (x_rms / 1e-13 m)", "[-]"),
    ("z_dac", "W_dac · open-loop DAC noise at the mirror", "[-]"),
    ("z_rob", "W_rob · S d", "[-]"),
    ("z_u1..3", "W_u · u_i (u_rms / 10 V)", "[-]"),
]


def tables_model(d, v, out):
    """Paper Tables A1 (signals) and A2 (systems) as Markdown, with this model's values."""
    E = d["E"]
    p = E.params
    a1 = ["| signal | description | unit |", "|---|---|---|"]
    a1 += [f"| {n} | {t} | {u} |" for n, t, u in SIGNALS]
    a2 = ["| system | description | value / order |", "|---|---|---|",
          f"| G(s) | 3-stage pendulum, forces → mirror (suspension {p.suspension}) | "
          f"{E.G.nstates} states |",
          f"| V_0(s) | platform-motion filter (fit to ISI 6D, RMS-matched) | {E.V0.nstates} states |",
          f"| V_u | DAC noise per channel | {p.Vu:g} V/√Hz |",
          f"| ε | sensing noise | {p.eps:g} m/√Hz |",
          f"| W_p | performance weight | {p.Wp:g} 1/m |",
          f"| W_dac(s) | inverse of ET-D-LF · L / {p.safety:g}, fitted from below | "
          f"{E.Wdac.nstates} states |",
          f"| W_rob | robustness weight (modulus margin) | {p.Wrob:g} |",
          f"| W_u | control weight | 1/({p.u_max_rms:g} V) |",
          "| K_a | actuator gains (tuned, Table A3) | "
          + " / ".join(f"{x:.3g}" for x in v["Ka"]) + " N/V |",
          f"| K(s) | controller | {d['K'].nstates} states |"]
    files = []
    for name, rows in (("tableA1_signals.md", a1), ("tableA2_systems.md", a2)):
        (Path(out) / name).write_text("\n".join(rows) + "\n")
        files.append(str(Path(out) / name))
    return files
