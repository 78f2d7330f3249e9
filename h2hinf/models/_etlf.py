r"""The ET-LF payload suspension problem (seed paper, Sections 2–5; SEED_MODEL.md).

Model set (every choice a named parameter of :class:`ETLFParams`):

* **Pendulum** in absolute coordinates of the three masses (no cancellation
  between disturbance and plant states):
  :math:`M\ddot p + D(\dot p - \mathbf 1\dot x_0) + K(p - \mathbf 1 x_0) = F`,
  ``M = diag(m)``, ``K`` the tridiagonal wire-spring matrix with
  :math:`k_i = T_i/l_i`, :math:`T_i = g\sum_{j\ge i} m_j`, ``D`` modal viscous
  damping ζ on the motion relative to the platform.  The input derivative is
  removed by :math:`v = \dot p - M^{-1}D\mathbf 1 x_0`.  The mirror
  displacement is the state :math:`p_3`.
* **Platform motion** :math:`x_0 = V_0(s)\, w_x`: four second-order sections of
  zeros and poles (distinct; default) or five distinct real corners, in cascade,
  fitted (log least squares) to pygwinc's 6D-isolated platform spectrum over
  0.0116–3 Hz and scaled so that the mirror RMS over [0.0116, 100] Hz equals
  that of the detailed disturbance :math:`x_m = |T_{pend}|\cdot ISI_{6D}`.
* **DAC noise** :math:`V_u` flat per channel; **sensing noise** ε on
  :math:`y = p_3 + d + \varepsilon n`.  The objective is the *whole* closed-loop
  mirror motion, seismic + DAC + sensing: ``H2([w_x, w_u, n] → z_p)``.  ε is kept
  for regularity (D21 full row rank; ε = 0 makes the H2 problem singular, its
  infimum 0 at infinite bandwidth) at 1e-18 m/√Hz: interferometric readout of the
  arm, still 100× above ET-LF's in-band sensitivity × L, and small enough that the
  seismic term dominates the budget (measured on the default design, in band with
  x_m: seismic 7.7e-14 m, sensing 3.8e-18 m; on an earlier design, at 3e-18 they were
  3.5e-17 / 2.4e-17, and the earlier 1e-15 sensing set x_rms, 4.95e-15 m against a
  seismic 6.1e-16 m).
* **Band**: the RMS requirement applies over ``band`` = 0.0116–100 Hz.  The paper
  does not state the lower edge; 0.0116 Hz is the edge at which this model
  reproduces the paper's top-actuator effort (≥ 5.96 V to cancel the in-band
  disturbance against its 6.0 V, SEED_MODEL.md).  Below it the platform's tilt-driven
  drift rises as f⁻⁵ (2.7e-2 m/√Hz at 1 mHz): the model's disturbance is high-passed
  at the edge, because holding that drift with these actuators is impossible (a flat
  continuation of the model below the band needs ≈ 36 V RMS on the top stage) — as
  in Virgo and LIGO, drifts below ~10 mHz are offloaded to the isolation chain's
  tidal actuators.  The design's x_rms is reported for lower edges 1, 2, 5 and
  10 mHz beside it.
* **Actuators** Ka: tunable, bounded by ``Ka_max/Ka_range … Ka_max`` with
  ``Ka_max`` the largest gain each actuator's DAC noise alone allows
  (:func:`dac_limited_gains`), not the paper's result.  The block's ``initial`` is
  the neutral start (each actuator in proportion to its ``Ka_max``, combined DAC
  bound with 5 % slack); the pipeline (``h2hinf.models.etlf_design.design``) still starts from
  the paper's sizing scaled into the DAC bound (``ETLFParams.Ka_start`` overrides).
* **Weights**: :math:`W_p` (x_rms in units of 1e-13 m), :math:`W_{dac}` with
  :math:`W_{dac}^{-1} \approx h_{LF} L / 6` (fitted coefficients below),
  :math:`W_{rob} = 0.25` (modulus margin), :math:`W_u = 1/(10\,V)`.

Conventions: noise shaping filters of the H2 channels carry a factor 1/√2, so
that an H2 norm *is* the RMS for one-sided ASDs
(``RMS² = ∫₀^∞ |V(j2πf)|² df = ‖V‖₂²/2``); the H∞ DAC channel compares ASDs
and uses V_u itself.
"""

import json
from dataclasses import dataclass, field
from pathlib import Path

import control as ct
import numpy as np
import scipy.signal as sig

from .._blocks import TunableGain
from .._exceptions import ArgumentError, DataFormatError, DataMissingError, UnknownNameError
from .._statespace import tf_to_ss
from .._validate import check_float
from .._goals import H2, Hinf
from .._norms import freqresp
from .._problem import Problem
from ._compleib import default_data_dir

__all__ = ["ETLFParams", "SUSPENSION_SETS", "pendulum", "platform_asd", "detailed_disturbance_asd",
           "wdac", "fit_wdac", "dac_requirement_asd", "dac_limited_gains", "etlf_problem", "ETLF"]

G_EARTH = 9.81
SQRT_HALF = np.sqrt(0.5)

#: Masses [kg] and lengths [m] of the three stages (top, middle, mirror).
SUSPENSION_SETS = {
    "R": {"m": (422.0, 422.0, 211.0), "l": (2.0, 2.0, 2.0)},
    "K": {"m": (422.0, 211.0, 211.0), "l": (2.0, 1.0, 1.2)},
}

#: Our fit of W_dac^{-1} to the ET-D-LF curve × L / 6, SEED_MODEL.md form
#: W_dac = (1/A) [s²/(s² + √2 ω0 s + ω0²)]² · Butterworth_12,HP(ω1), fitted *from below*
#: (:func:`fit_wdac`: log least squares over 1.5–30 Hz subject to W_dac^{-1} ≤ 0.995·curve on
#: 1–1000 Hz), so that meeting ‖W_dac·DAC‖∞ ≤ 1 meets the curve itself.  Rounded coefficients:
#: W_dac^{-1} is 0.76–0.99 of the curve over 2–10 Hz, at most 0.991 of it on 1–1000 Hz.  (The
#: earlier least-squares fit A = 1.8e-21, f0 = 6.3, f1 = 1.8 was up to 47 % *above* the curve
#: near 1.7 Hz, where the top actuator's DAC noise peaks.)
WDAC_FIT = {"A": 1.32e-21, "f0": 6.38, "f1": 1.77}



@dataclass(frozen=True)
class ETLFParams:
    """Documented parameters of the ET-LF problem (defaults: SEED_MODEL.md).

    Attributes
    ----------
    suspension : str
        The suspension's mass and length set, a key of ``SUSPENSION_SETS`` (``"R"``, ``"K"``).
    zeta : float
        Modal damping ratio of the pendulum (≤ 0.01 in SEED_MODEL.md).
    mass_scale : tuple of 3 float
        Factors on the set's masses (top, middle, mirror): the model sets' variations.
    Ka_nominal : tuple of 3 float
        The paper's actuator gains [N/V] (Table A3): compared with, never a start or a bound.
    Ka_start : tuple of 3 float or None
        The start of the gains [N/V]; ``None``: the neutral start of :func:`dac_limited_gains`.
    Ka_range : float
        The gains' bounds: ``Ka_max / Ka_range … Ka_max``.
    Vu : float
        DAC noise [V/√Hz] per channel.
    eps : float
        Sensing noise [m/√Hz].
    Wp : float
        Performance weight [1/m] (x_rms / 1e-13 m for the default).
    Wrob : float
        The modulus margin required (``‖S‖∞ ≤ 1/Wrob``).
    u_max_rms : float
        Each actuator's RMS drive bound [V].
    safety : float
        Safety factor of the DAC requirement (``W_dac⁻¹ = h·L/safety``).
    L : float
        Arm length [m].
    band : tuple of 2 float
        The RMS band [Hz].
    platform_model : {"sections", "corners"}
        The platform filter's form (:func:`fit_platform_filter`).
    wdac : dict
        The W_dac fit's parameters ``A``, ``f0``, ``f1`` (:func:`fit_wdac`).
    """

    suspension: str = "R"
    zeta: float = 0.01                    # modal damping (≤ 0.01, SEED_MODEL)
    mass_scale: tuple = (1.0, 1.0, 1.0)   # factors on the suspension set's masses (model sets)
    Ka_nominal: tuple = (5.2e-4, 2.3e-6, 4.9e-8)   # N/V, the paper's result (Table A3 / G(0)):
    #                                       compared with, never used as a start or a bound
    Ka_start: tuple | None = None                # N/V; None: the neutral start of dac_limited_gains
    Ka_range: float = 1000.0              # bounds: Ka_max / range … Ka_max (dac_limited_gains)
    Vu: float = 1.0e-8                    # V/√Hz per DAC channel
    eps: float = 1.0e-18                  # m/√Hz sensing noise (module notes: why this value)
    Wp: float = 1.0e13                    # 1/m
    Wrob: float = 0.25                    # modulus margin 0.25 ⇔ ‖S‖∞ ≤ 4
    u_max_rms: float = 10.0               # V
    safety: float = 6.0                   # W_dac^{-1} = h L / safety
    L: float = 1.0e4                      # m, arm length
    band: tuple = (0.0116, 100.0)         # Hz, RMS band
    platform_model: str = "sections"      # platform filter's form: "sections" | "corners"
    wdac: dict = field(default_factory=lambda: dict(WDAC_FIT))

    def __post_init__(self):
        if self.suspension not in SUSPENSION_SETS:
            raise UnknownNameError(f"suspension {self.suspension!r} is not a known set; choose one "
                                   f"of {sorted(SUSPENSION_SETS)}")
        check_float(self.zeta, "ETLFParams.zeta", low=0.0, high=1.0)
        for name, hi in (("Vu", None), ("eps", None), ("Wp", None), ("Wrob", 1.0),
                         ("u_max_rms", None), ("safety", None), ("L", None)):
            check_float(getattr(self, name), f"ETLFParams.{name}", low=0.0, high=hi, low_open=True)
        check_float(self.Ka_range, "ETLFParams.Ka_range", low=1.0)
        if self.platform_model not in ("corners", "sections"):
            raise ArgumentError(f"ETLFParams.platform_model must be 'corners' or 'sections'; "
                                f"got {self.platform_model!r}")
        try:
            lo, hi = (float(b) for b in self.band)
        except (TypeError, ValueError):
            raise ArgumentError(f"ETLFParams.band must be (f_low, f_high) in Hz; got "
                                f"{self.band!r}") from None
        if not 0 < lo < hi < np.inf:
            raise ArgumentError(f"ETLFParams.band must have 0 < f_low < f_high; got {self.band!r}")
        ms = np.asarray(self.mass_scale, dtype=float) if np.ndim(self.mass_scale) == 1 else None
        if ms is None or ms.size != 3 or not np.all(np.isfinite(ms) & (ms > 0)):
            raise ArgumentError(f"ETLFParams.mass_scale must be three positive factors (top, "
                                f"middle, mirror); got {self.mass_scale!r}")
        for name in ("Ka_nominal", "Ka_start"):
            v = getattr(self, name)
            if v is None and name == "Ka_start":
                continue
            a = np.asarray(v, dtype=float) if np.ndim(v) == 1 else None
            if a is None or a.size != 3 or not np.all(np.isfinite(a) & (a > 0)):
                raise ArgumentError(f"ETLFParams.{name} must be three positive gains [N/V] "
                                    f"(top, middle, bottom); got {v!r}")

    def masses_lengths(self):
        s = SUSPENSION_SETS[self.suspension]
        return np.array(s["m"]) * np.asarray(self.mass_scale, float), np.array(s["l"])


def _params(params):
    if not isinstance(params, ETLFParams):
        raise ArgumentError(f"params must be an h2hinf.models.ETLFParams; got "
                            f"{type(params).__name__}")
    return params


def _hz(f):
    try:
        f = np.asarray(f, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"f must be frequencies in Hz (a number or an array); got {f!r}") from None
    if np.isnan(f).any():
        raise ArgumentError("f contains NaN")
    return f


def _stiffness(m, l):
    T = G_EARTH * np.cumsum(m[::-1])[::-1]      # tension of wire i carries stages i..3
    k = T / l
    K = np.diag(k + np.r_[k[1:], 0.0])
    K -= np.diag(k[1:], 1) + np.diag(k[1:], -1)
    return K, k


def pendulum(params=ETLFParams()):
    r"""3-stage pendulum, inputs ``[x0, F1, F2, F3]`` (m, N), outputs ``[p1, p2, p3]`` (m).

    States ``[p; v]`` with :math:`v = \dot p - M^{-1} D \mathbf 1 x_0` (module notes).

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).

    Returns
    -------
    control.StateSpace
        The pendulum, 6 states.
    """
    params = _params(params)
    m, l = params.masses_lengths()
    M = np.diag(m)
    K, _ = _stiffness(m, l)
    Mi = np.diag(1 / m)
    # modal damping: D = M Φ diag(2 ζ ω) Φ^T M, Φ mass-normalised modes of K
    w2, Phi = np.linalg.eigh(np.diag(m ** -0.5) @ K @ np.diag(m ** -0.5))
    Phi = np.diag(m ** -0.5) @ Phi
    Dm = M @ Phi @ np.diag(2 * params.zeta * np.sqrt(w2)) @ Phi.T @ M
    one = np.ones(3)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ Dm]])
    b0 = np.r_[Mi @ Dm @ one, Mi @ (K @ one - Dm @ Mi @ Dm @ one)]
    B = np.column_stack([b0, np.vstack([np.zeros((3, 3)), Mi])])
    C = np.hstack([np.eye(3), np.zeros((3, 3))])
    return ct.ss(A, B, C, np.zeros((3, 4)), inputs=["x0", "F1", "F2", "F3"],
                 outputs=["p1", "p2", "p3"], name="pendulum")


def modes_hz(params=ETLFParams()):
    """The pendulum's normal-mode frequencies [Hz].

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).

    Returns
    -------
    ndarray
        The three frequencies [Hz], ascending.
    """
    params = _params(params)
    m, l = params.masses_lengths()
    K, _ = _stiffness(m, l)
    return np.sort(np.sqrt(np.linalg.eigvals(np.diag(1 / m) @ K).real)) / (2 * np.pi)


# -- spectra -------------------------------------------------------------------------------

def _seismic_tables(path=None):
    p = Path(path) if path is not None else default_data_dir() / "gwinc0.6.2_seismic_models.json"
    if not p.exists():
        raise DataMissingError(f"pygwinc seismic tables not found at {p}; pass path=... or set "
                               "H2HINF_DATA (the data is not distributed with h2hinf)")
    try:
        d = json.loads(p.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"pygwinc seismic tables {p} are not valid JSON ({exc}): the file "
                              "is truncated or not pygwinc's export; replace it") from None
    need = {"NLNM": ("P_s", "A_dB", "B_dB"), "ISI_6D": ("F_Hz", "T_self_m")}
    for table, cols in need.items():
        t = d.get(table) if isinstance(d, dict) else None
        missing = [c for c in cols if not isinstance(t, dict) or c not in t]
        if missing:
            raise DataFormatError(f"pygwinc seismic tables {p}: table {table!r} lacks "
                                  f"{', '.join(missing)}; replace the file")
        lens = {len(t[c]) if isinstance(t[c], list) else -1 for c in cols}
        if len(lens) != 1 or min(lens) < 2:
            raise DataFormatError(f"pygwinc seismic tables {p}: the columns of {table!r} are "
                                  "not lists of one length (at least 2 rows)")
    return d


def platform_asd(f, path=None):
    """pygwinc's ``seismic_BSC_ISI_6D`` translational platform ASD [m/√Hz].

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).

    Returns
    -------
    ndarray
        The ASD [m/√Hz] at ``f`` (log-log interpolated).
    """
    f = _hz(f)
    from scipy.interpolate import PchipInterpolator
    d = _seismic_tables(path)
    f = np.asarray(f, float)
    nl = d["NLNM"]
    P = 1 / f
    A = np.interp(P, nl["P_s"], nl["A_dB"])
    B = np.interp(P, nl["P_s"], nl["B_dB"])
    nlnm = 10 ** ((A + B * np.log10(P)) / 20) / (2 * np.pi * f) ** 2
    t = d["ISI_6D"]
    self_ = 10 ** PchipInterpolator(t["F_Hz"], np.log10(t["T_self_m"]))(f)
    tilt = np.abs(100 / (1 + 1j * f / 0.01) ** 4) * 10 * nlnm
    return np.sqrt(self_ ** 2 + tilt ** 2)


def _mag(sys, f):
    """|G(j2πf)| of a SISO system (:func:`h2hinf.freqresp`).

    Ours, not python-control's response: python-control evaluates through slycot's TB05AD
    when slycot is installed and through NumPy otherwise, which differ in the last bit, and
    the fitted platform gain (:func:`_mirror_rms`) carries that bit into the design: the
    README's figures command (no slycot) and the tests (slycot) had branched apart at the
    first tune (order 7, x_rms 7.6e-14 m against order 6, 7.4e-16 m).
    """
    return np.abs(freqresp(sys, 2 * np.pi * np.asarray(f, float))[:, 0, 0])


def detailed_disturbance_asd(f, params=ETLFParams(), path=None):
    """``x_m(f) = |T_pend(f)| · ISI_6D(f)``: mirror motion from the platform [m/√Hz].

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).

    Returns
    -------
    ndarray
        The ASD [m/√Hz] at ``f``.
    """
    params = _params(params)
    T = pendulum(params)[2, 0]
    return _mag(T, f) * platform_asd(f, path)


def _rms(asd, f):
    return float(np.sqrt(np.trapezoid(asd ** 2, f)))


_FIT_CACHE: dict = {}


def _section_response(s, f0, zeta):
    """``1 + 2ζ s/ω0 + (s/ω0)²`` at ``s`` (``ω0 = f0``, the same unit as ``s``)."""
    return 1 + 2 * zeta * s / f0 + (s / f0) ** 2


def _highpass_sections(unit=1.0):
    """The leaky high-pass below the band as second-order sections ``[(num, den), ...]`` in
    ``s / unit`` (``unit = 1``: s in Hz, ``2π``: rad/s): a 4th-order Butterworth at
    ``PLATFORM_HP_HZ`` over the same Butterworth polynomial at ``PLATFORM_HP_LEAK`` of it,
    so that its four poles and its four zeros are distinct (two equal 2nd-order sections
    had made every V0 defective)."""
    fc, fl = unit * PLATFORM_HP_HZ, unit * PLATFORM_HP_HZ * PLATFORM_HP_LEAK
    return [(np.array([1.0, c * fl, fl ** 2]), np.array([1.0, c * fc, fc ** 2]))
            for c in _BUTTER4_2ZETA]


def _highpass_response(s):
    H = 1.0
    for num, den in _highpass_sections():
        H = H * np.polyval(num, s) / np.polyval(den, s)
    return H


def _filter_response(k, zeros, poles, f):
    """V0(j2πf) of :func:`fit_platform_filter`'s parameters (in Hz: s = jf)."""
    s = 1j * np.asarray(f, float)
    H = k * _highpass_response(s)
    for f0, z in zeros:
        H = H * _section_response(s, f0, z)
    for f0, z in poles:
        H = H / _section_response(s, f0, z)
    return H


#: Band of the platform filter's fit [Hz]
_FIT_BAND = (0.0116, 3.0)


def _mirror_rms(params, path, V0):
    """``(x_rms of x_m, x_rms of the pendulum driven by V0)`` over ``params.band``: the
    ratio scales a fitted V0 so that the model's mirror RMS is the data's."""
    fb = np.logspace(np.log10(params.band[0]), np.log10(params.band[1]), 6000)
    Tp = pendulum(params)[2, 0]
    return (_rms(detailed_disturbance_asd(fb, params, path), fb),
            _rms(_mag(Tp, fb) * _mag(V0, fb), fb))


def _fit_shape(path, nsec, starts):
    """The least-squares fit of log|V0| to log ISI_6D: ``(k, zeros, poles, worst_dB, rms_dB)``."""
    key = (str(path), nsec, starts)
    if key in _FIT_CACHE:
        return _FIT_CACHE[key]
    from scipy.optimize import least_squares
    f = np.logspace(np.log10(_FIT_BAND[0]), np.log10(_FIT_BAND[1]), 120)
    target = np.log10(platform_asd(f, path))

    def unpack(q):
        zp = 10 ** q[1::2], q[2::2]
        sec = np.column_stack(zp)
        return q[0], sec[:nsec], sec[nsec:]

    def resid(q):
        k, zeros, poles = unpack(q)
        return np.log10(np.abs(_filter_response(10 ** k, zeros, poles, f))) - target

    sj = 1j * f

    def jac(q):
        # d log10|F| / d log10 f0 = Re((-2ζ s/f0 - 2 (s/f0)²)/F), d log10|F| / dζ = Re(2 s/f0 / F)/ln 10
        J = np.empty((f.size, q.size))
        J[:, 0] = 1.0
        for i in range(2 * nsec):
            f0, z = 10 ** q[1 + 2 * i], q[2 + 2 * i]
            x = sj / f0
            F = 1 + 2 * z * x + x ** 2
            sign = 1.0 if i < nsec else -1.0
            J[:, 1 + 2 * i] = sign * np.real((-2 * z * x - 2 * x ** 2) / F)
            J[:, 2 + 2 * i] = sign * np.real(2 * x / F) / np.log(10)
        return J

    # corners log-spaced over the band's decades; damping: zeros up to 20 (a pair of real
    # zeros), poles from 0.02 (the microseismic peaks are resonant) up to 20
    lo = np.r_[-30.0, np.tile([np.log10(0.005), 0.02], 2 * nsec)]
    hi = np.r_[30.0, np.tile([np.log10(30.0), 20.0], 2 * nsec)]
    rng = np.random.default_rng(0)
    best = None
    for _ in range(starts):
        q0 = np.empty(1 + 4 * nsec)
        q0[1::2] = np.r_[np.sort(rng.uniform(np.log10(0.02), np.log10(3.0), nsec)),
                         np.sort(rng.uniform(np.log10(0.01), np.log10(3.0), nsec))]
        q0[2::2] = rng.uniform(0.1, 1.5, 2 * nsec)
        q0[0] = 0.0
        q0[0] = -np.mean(resid(q0))
        q0 = np.clip(q0, lo + 1e-9, hi - 1e-9)
        # (a start that converges does so in a few hundred evaluations; one that has not by
        # 400 is crawling along a valley, and is kept only where it is still the best)
        sol = least_squares(resid, q0, jac=jac, bounds=(lo, hi), max_nfev=400)
        if best is None or sol.cost < best.cost:
            best = sol
    k, zeros, poles = unpack(best.x)
    zeros, poles = zeros[np.argsort(zeros[:, 0])], poles[np.argsort(poles[:, 0])]
    # the error reported on a grid 17× denser than the fit's
    fd = np.logspace(np.log10(_FIT_BAND[0]), np.log10(_FIT_BAND[1]), 2000)
    err = 20 * np.log10(np.abs(_filter_response(10 ** k, zeros, poles, fd)) / platform_asd(fd, path))
    out = (10 ** k, zeros, poles, float(np.max(np.abs(err))), float(np.sqrt(np.mean(err ** 2))))
    _FIT_CACHE[key] = out
    return out


def _fit_sections(params, path, nsec=4, starts=8):
    r"""The ``"sections"`` fit of the platform filter (``ETLFParams.platform_model``).

    .. math::
        V_0(s) = k\,\frac{\prod_{i=1}^{n} (1 + 2\zeta_{z,i} s/\omega_{z,i} + s^2/\omega_{z,i}^2)}
                      {\prod_{i=1}^{n} (1 + 2\zeta_{p,i} s/\omega_{p,i} + s^2/\omega_{p,i}^2)}
                 \,H_{hp}(s),

    ``n = nsec`` second-order sections of zeros and of poles (complex pairs, or real pairs
    where ζ > 1) and the fixed high-pass :math:`H_{hp}` below the band; the log-magnitude
    is fitted by least squares (120 log-spaced points, analytic Jacobian) from ``starts``
    seeded starts.  Four sections fit to 1.3 dB worst, 0.41 dB RMS (on a 2000-point grid)
    with 12 states; the earlier real-corner fit (9 poles, 8 zeros, 13
    states) fitted to 16.5 dB with 7 coincident zeros and 4 + 4 coincident poles — a nearly
    defective realisation.  :func:`etlf_problem` realises the sections in cascade (each its
    own 2-state block, no high-degree polynomial).

    Returns ``(k, zeros, poles, max_error_dB, rms_error_dB)``: ``zeros`` and ``poles``
    arrays ``(nsec, 2)`` of (corner [Hz], ζ).
    """
    k, zeros, poles, err_max, err_rms = _fit_shape(path, nsec, starts)
    V0 = _sections_ss(k, zeros, poles)
    rms_xm, rms_model = _mirror_rms(params, path, V0)
    return k * rms_xm / rms_model, zeros, poles, err_max, err_rms


def _fit_corners(params, path, ncorner=5, ratio=1.3, starts=16):
    r"""The ``"corners"`` fit: distinct real corners,

    .. math::
        V_0(s) = k \prod_{i=1}^{n} \frac{1 + s/\omega_{z,i}}{1 + s/\omega_{p,i}}\,H_{hp}(s),
        \qquad \omega_{\cdot,i+1} \ge \rho\,\omega_{\cdot,i},

    ``n = ncorner`` zeros and poles (biproper: the platform spectrum is flat above 1 Hz),
    each corner at least ``ρ = ratio`` above the one before and within [0.01, 30] Hz: the
    fit is parametrised by its lowest corners and the log-gaps (bounded below by
    log ρ), fitted by least squares of the log-magnitude (300 log-spaced points) from
    ``starts`` seeded starts.  Five and five corners 1.3× apart fit to 16.5 dB worst,
    6.3 dB RMS (on a 2000-point grid; the worst at the band's lower edge, where the
    high-pass ends the model), with 9 states, poles ≥ 23 % apart (eigenvector condition
    ≈ 4e2) and Hankel singular values ≥ 1.8e-4 of the largest.  (The earlier
    unconstrained real-corner fit — 9 poles, 8 zeros, 13 states, the same 16.5 dB — had
    its optimum at 7 coincident zeros and 4 + 4 coincident poles, a nearly defective
    realisation, its smallest Hankel singular value 7.6e-9.)

    Returns ``(k, fz, fp, max_error_dB, rms_error_dB)`` (corners in Hz, ascending).
    """
    key = ("corners", repr(params), str(path), ncorner, ratio, starts)
    if key in _FIT_CACHE:
        return _FIT_CACHE[key]
    from scipy.optimize import least_squares
    n, gap = ncorner, np.log10(ratio)
    f = np.logspace(np.log10(_FIT_BAND[0]), np.log10(_FIT_BAND[1]), 300)
    target = np.log10(platform_asd(f, path))
    fmin, fmax = np.log10(0.01), np.log10(30.0)

    def corners(q):         # q = [log10 k, log10 fz_1, gaps of fz, log10 fp_1, gaps of fp]
        return (q[0], q[1] + np.r_[0.0, np.cumsum(q[2:1 + n])],
                q[1 + n] + np.r_[0.0, np.cumsum(q[2 + n:])])

    def response(q, s):
        lk, lz, lp = corners(q)
        return 10 ** lk * np.prod((1 + s / 10 ** lz[:, None]) / (1 + s / 10 ** lp[:, None]),
                                  axis=0) * _highpass_response(s)

    def resid(q):
        lz, lp = corners(q)[1:]
        # the highest corners stay below 30 Hz (a penalty: the gaps carry the order)
        over = np.maximum(np.r_[lz[-1], lp[-1]] - fmax, 0.0)
        return np.r_[np.log10(np.abs(response(q, 1j * f))) - target, 10 * over]

    lo = np.r_[-30.0, fmin, np.full(n - 1, gap), fmin, np.full(n - 1, gap)]
    hi = np.r_[30.0, fmax, np.full(n - 1, 4.0), fmax, np.full(n - 1, 4.0)]
    rng = np.random.default_rng(0)
    best = None
    for _ in range(starts):
        lz0 = np.sort(rng.uniform(-1.8, 0.3, n))
        lp0 = np.sort(rng.uniform(-2.0, 0.3, n))
        q0 = np.r_[0.0, lz0[0], np.maximum(np.diff(lz0), gap + 1e-3),
                   lp0[0], np.maximum(np.diff(lp0), gap + 1e-3)]
        q0[0] = -np.mean(resid(q0)[:f.size])
        sol = least_squares(resid, np.clip(q0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi))
        if best is None or sol.cost < best.cost:
            best = sol
    lk, lz, lp = corners(best.x)
    fd = np.logspace(np.log10(_FIT_BAND[0]), np.log10(_FIT_BAND[1]), 2000)
    err = 20 * np.log10(np.abs(response(best.x, 1j * fd)) / platform_asd(fd, path))
    k, fz, fp = 10 ** lk, 10 ** lz, 10 ** lp
    rms_xm, rms_model = _mirror_rms(params, path, _corners_ss(k, fz, fp))
    _FIT_CACHE[key] = (k * rms_xm / rms_model, fz, fp, float(np.max(np.abs(err))),
                       float(np.sqrt(np.mean(err ** 2))))
    return _FIT_CACHE[key]


def fit_platform_filter(params=ETLFParams(), path=None):
    """Fit the platform filter V0 to ISI_6D over 0.0116–3 Hz, RMS-matched.

    ``params.platform_model`` chooses the form: ``"sections"`` (default; four
    second-order sections of zeros and of poles in cascade, 12 states, 1.3 dB worst /
    0.40 dB RMS error, :func:`_fit_sections`) or ``"corners"`` (five real zeros and poles
    at least 1.3× apart, 9 states, 16.5 dB worst / 6.3 dB RMS error, :func:`_fit_corners`).
    Returns the parameters that :func:`etlf_problem` realises and the fit's shape error:
    ``(k, fz, fp, max_error_dB, rms_error_dB)`` or ``(k, zeros, poles, max_error_dB,
    rms_error_dB)``, with ``k`` scaled so that the mirror RMS over ``params.band`` equals
    that of x_m.

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).

    Returns
    -------
    tuple
        ``(k, fz, fp, max_error_dB, rms_error_dB)`` (corners) or ``(k, zeros, poles,
        max_error_dB, rms_error_dB)`` (sections), as above.
    """
    params = _params(params)
    if params.platform_model == "sections":
        return _fit_sections(params, path)
    return _fit_corners(params, path)


def _platform_ss(params, k, a, b):
    """V0 in state space from :func:`fit_platform_filter`'s ``(k, a, b)``."""
    return (_sections_ss if params.platform_model == "sections" else _corners_ss)(k, a, b)


#: Corner [Hz] of the 4th-order Butterworth high-pass that ends the disturbance
#: model below the RMS band: an H2 norm integrates 0…∞, the requirement the band.
PLATFORM_HP_HZ = 0.0116
#: The high-pass is "leaky" (its zeros the Butterworth roots at 0.1·ω_c: a floor of 1e-4
#: below the band): zeros at s = 0 would violate the H2 synthesis assumption on
#: (A, B1, C2, D21).  Measured: with one 2nd-order section and a 0.3 leak the model's
#: below-band motion raised the top actuator's minimum RMS from 6.2 V (band) to 18 V.
PLATFORM_HP_LEAK = 0.1
#: 2ζ of the two sections of a 4th-order Butterworth: 2 sin(π/8), 2 sin(3π/8)
_BUTTER4_2ZETA = (2 * np.sin(np.pi / 8), 2 * np.sin(3 * np.pi / 8))


def _cascade_ss(k, blocks):
    """``k`` through the high-pass sections, then through each of ``blocks`` (transfer
    functions in rad/s), every part realised on its own (:func:`tf_to_ss`): no
    high-degree polynomial, no nearly defective companion matrix."""
    sys = ct.ss([], [], [], [[k]])
    for part in [ct.tf(num, den) for num, den in _highpass_sections(2 * np.pi)] + blocks:
        sys = tf_to_ss(part) * sys
    return ct.ss(sys.A, sys.B, sys.C, sys.D)


def _sections_ss(k, zeros, poles):
    """The platform filter in cascade (:func:`_cascade_ss`): one 2-state block per pair of
    zero and pole sections."""
    blocks = []
    for (fz, zz), (fp, zp) in zip(zeros, poles):
        wz, wp = 2 * np.pi * fz, 2 * np.pi * fp
        blocks.append(ct.tf(np.array([1.0, 2 * zz * wz, wz ** 2]) / wz ** 2,
                            np.array([1.0, 2 * zp * wp, wp ** 2]) / wp ** 2))
    return _cascade_ss(k, blocks)


def _corners_ss(k, fz, fp):
    r"""The ``"corners"`` platform filter in cascade (:func:`_cascade_ss`): one 1-state
    block :math:`(1 + s/\omega_{z,i})/(1 + s/\omega_{p,i})` per pair of corners."""
    return _cascade_ss(k, [ct.tf([1 / (2 * np.pi * z), 1.0], [1 / (2 * np.pi * p), 1.0])
                           for z, p in zip(fz, fp)])


def wdac(params=ETLFParams()):
    r"""W_dac(s): W_dac^{-1} ≈ h_LF·L/safety (our fit; module notes).

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).

    Returns
    -------
    control.StateSpace
        The weight W_dac (its inverse bounds the DAC noise's mirror motion).
    """
    params = _params(params)
    c = params.wdac
    w0, w1 = 2 * np.pi * c["f0"], 2 * np.pi * c["f1"]
    notch = tf_to_ss(ct.tf([1, 0, 0], [1, np.sqrt(2) * w0, w0 ** 2]))
    # the 12th-order Butterworth as a cascade of second-order sections: a single
    # polynomial transfer function of degree 16 loses digits (coefficients up to ω1^12)
    z, p, k = sig.butter(12, w1, btype="high", analog=True, output="zpk")
    sos = sig.zpk2sos(z, p, k, analog=True) if hasattr(sig, "zpk2sos") else None
    W = ct.series(notch, notch)
    for sec in sos:
        W = ct.series(W, tf_to_ss(ct.tf(sec[:3], sec[3:])))
    # safety factor relative to the fit's default 6
    gain = (1 / c["A"]) * (params.safety / 6.0)
    return ct.ss(W.A, W.B, W.C * gain, W.D * gain)


def _winv_fit(q, f):
    """|W_dac^{-1}(j2πf)| for coefficients ``q = (log10 A, f0, f1)`` (the WDAC_FIT form)."""
    lA, f0, f1 = q
    s = 2j * np.pi * np.asarray(f, float)
    w0, w1 = 2 * np.pi * f0, 2 * np.pi * f1
    notch = (s ** 2 / (s ** 2 + np.sqrt(2) * w0 * s + w0 ** 2)) ** 2
    z, p, k = sig.butter(12, w1, btype="high", analog=True, output="zpk")
    hp = k * np.prod([s - zz for zz in z], axis=0) / np.prod([s - pp for pp in p], axis=0)
    return 10 ** lA / np.abs(notch * hp)


def dac_requirement_asd(f, params=ETLFParams(), path=None):
    r"""The DAC-noise requirement ET-D-LF(f)·L/safety [m/√Hz] (log-log interpolated).

    Reads ``ET_D_strain_ASD_LF_HF_sum.txt`` (column 2, the LF strain ASD) from
    ``path`` (a file or its folder) or the data folder.  Returns ``inf`` outside
    the curve's frequency range (no requirement there).

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).

    Returns
    -------
    ndarray
        The requirement [m/√Hz] at ``f`` (``inf`` outside the curve).
    """
    params = _params(params)
    p = Path(path) if path is not None else default_data_dir()
    if p.is_dir():
        p = p / "ET_D_strain_ASD_LF_HF_sum.txt"
    if not p.exists():
        raise DataMissingError(f"ET-D sensitivity curve not found at {p}; pass path=... or set "
                               "H2HINF_DATA (the data is not distributed with h2hinf)")
    try:
        d = np.loadtxt(p, ndmin=2)
    except ValueError as exc:
        raise DataFormatError(f"ET-D sensitivity curve {p} is not a table of numbers ({exc}); "
                              "replace it") from None
    if d.shape[0] < 2 or d.shape[1] < 2 or not np.all(np.isfinite(d[:, :2])) or \
            np.any(d[:, :2] <= 0) or np.any(np.diff(d[:, 0]) <= 0):
        raise DataFormatError(f"ET-D sensitivity curve {p} must have rows (f [Hz] > 0, "
                              "increasing; ASD > 0), at least two; it has "
                              f"{d.shape[0]} rows of {d.shape[1]} columns or bad values")
    f = np.asarray(f, float)
    out = 10 ** np.interp(np.log10(f), np.log10(d[:, 0]), np.log10(d[:, 1] * params.L / params.safety))
    return np.where((f < d[0, 0]) | (f > d[-1, 0]), np.inf, out)


def fit_wdac(params=ETLFParams(), path=None, fit_band=(1.5, 30.0), check_band=(1.0, 1000.0),
             slack=0.995):
    r"""Fit W_dac^{-1} to the DAC requirement *from below* (the WDAC_FIT form).

    Minimises the mean squared log error over ``fit_band`` subject to
    :math:`|W_{dac}^{-1}| \le` ``slack`` · requirement at every curve point in
    ``check_band`` (SLSQP), so that ‖W_dac·DAC‖∞ ≤ 1 implies the requirement.
    Returns ``({"A", "f0", "f1"}, max ratio fit/curve, min ratio over 2–10 Hz)``, ``A``
    at the reference safety factor 6 (the form of ``ETLFParams.wdac``: :func:`wdac`
    applies ``params.safety / 6`` itself).

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).
    fit_band : tuple of 2 float
        The band [Hz] of the least-squares fit.
    check_band : tuple of 2 float
        The band [Hz] where the fit must stay below the requirement.
    slack : float
        The fit's bound as a fraction of the requirement.

    Returns
    -------
    wdac : dict
        ``('A', 'f0', 'f1')``.
    max_ratio, min_ratio : float
        The fit's largest ratio to the curve, and its smallest over 2–10 Hz.
    """
    params = _params(params)
    from scipy.optimize import minimize
    f = np.logspace(np.log10(check_band[0]), np.log10(check_band[1]), 3000)
    c = dac_requirement_asd(f, params, path)
    fb = (f >= fit_band[0]) & (f <= fit_band[1])
    q0 = [np.log10(WDAC_FIT["A"]), WDAC_FIT["f0"], WDAC_FIT["f1"]]
    sol = minimize(lambda q: np.mean(np.log10(_winv_fit(q, f[fb]) / c[fb]) ** 2), q0, method="SLSQP",
                   constraints=[{"type": "ineq",
                                 "fun": lambda q: np.log10(slack * c) - np.log10(_winv_fit(q, f))}],
                   options={"maxiter": 500})
    r = _winv_fit(sol.x, f) / c
    sel = (f >= 2) & (f <= 10)
    return ({"A": float(10 ** sol.x[0] * params.safety / 6.0), "f0": float(sol.x[1]),
             "f1": float(sol.x[2])},
            float(r.max()), float(r[sel].min()))


def dac_limited_gains(params=ETLFParams()):
    r"""Per actuator, the largest gain its DAC noise alone allows [N/V].

    :math:`K_{a,i}^{max} = 1 / \|W_{dac} G_i V_u\|_\infty` (the DAC channel is open
    loop and linear in each Ka_i).  The neutral start of the design is
    :math:`c\,K_a^{max}` with ``c`` such that the combined channel
    :math:`\max_f \sqrt{\sum_i |W_{dac} G_i K_{a,i} V_u|^2}` is 0.95 — each
    actuator in proportion to what its noise allows, nothing taken from the
    paper's result.  Returns ``(Ka_max, Ka_start)``.

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).

    Returns
    -------
    Ka_max, Ka_start : ndarray, shape (3,)
        The largest gains and the neutral start [N/V].
    """
    params = _params(params)
    from .._norms import PreparedSystem, _level_set, is_stable
    from .._statespace import as_abcd
    G = pendulum(params)[2, 1:]
    W = wdac(params)
    if not (is_stable(G) and is_stable(W)):
        raise ArgumentError("the pendulum or the DAC weight of these parameters is unstable: "
                            "check the masses, lengths and W_dac")

    def norm(sys):
        # a series connection of the stable G and W_dac: stable, decided on the factors (the
        # series realisation has nearly coincident poles, whose stability test is the costly
        # 50-digit one)
        return float(_level_set(PreparedSystem(*as_abcd(sys)), 1e-10)[0])
    kmax = np.array([1.0 / norm(W * G[0, i] * params.Vu) for i in range(3)])
    comb = norm(W * G * ct.ss([], [], [], np.diag(kmax * params.Vu)))
    return kmax, kmax * 0.95 / comb


# -- the generalized plant ---------------------------------------------------------------------

@dataclass
class ETLF:
    """The ET-LF problem and its parts (everything in SI units).

    Attributes
    ----------
    params : ETLFParams
        The parameters it was built from.
    problem : h2hinf.Problem
        Goals (paper eq. (7)) and the tunable block ``Ka``.
    plant : control.StateSpace
        The generalized plant.
    Ka : h2hinf.TunableGain
        The actuator gains [N/V] with their bounds.
    G : control.StateSpace
        Forces [N] → mirror motion [m].
    V0 : control.StateSpace
        The platform filter (with the 1/√2 of a one-sided ASD).
    Wdac : control.StateSpace
        The DAC-noise weight.
    signals : dict
        The plant's signal names and their meaning.
    loop_states : int
        The number of the feedback loop's states (they come first).
    """

    params: ETLFParams
    problem: Problem
    plant: ct.StateSpace
    Ka: TunableGain
    G: ct.StateSpace           # forces [N] → mirror [m]
    V0: ct.StateSpace          # platform filter (includes 1/√2)
    Wdac: ct.StateSpace
    signals: dict
    #: states of the feedback loop (pendulum, platform filter) come first; the rest (the
    #: open-loop DAC copy, W_dac) are unreachable from u and independent of K
    loop_states: int = 0

    #: the channel of the Riccati start: J = ‖[w_x, w_u, n] → [z_p, z_u]‖₂ (signal names)
    RICCATI_INPUTS = ("wx", "wu1", "wu2", "wu3", "n")
    RICCATI_OUTPUTS = ("zp", "zu1", "zu2", "zu3")

    @classmethod
    def riccati_channel(cls, plant):
        """``(iw, iz)`` of :attr:`RICCATI_INPUTS` → :attr:`RICCATI_OUTPUTS` in ``plant``."""
        return ([plant.w_labels.index(s) for s in cls.RICCATI_INPUTS],
                [plant.z_labels.index(s) for s in cls.RICCATI_OUTPUTS])

    def loop_problem(self, Ka):
        """The problem with Ka fixed on the loop-only plant (for the LMI).

        The open-loop DAC channel and its states (the G copy and W_dac) are uncontrollable
        from u and independent of K: left out.  Objective ``H2(w_x, w_u, n → z_p)``,
        constraints ``‖W_rob S‖∞ ≤ 1`` and each ``u_rms ≤ 10 V`` (the DAC goal is
        K-independent and checked with Ka).
        """
        P0 = self.problem.with_blocks([np.asarray(Ka, float)])
        pl = P0.plant
        keep = np.arange(self.loop_states)
        P = ct.ss(pl.A[np.ix_(keep, keep)], pl.B[keep], pl.C[:, keep], pl.D,
                  inputs=list(pl.w_labels) + list(pl.u_labels),
                  outputs=list(pl.z_labels) + list(pl.y_labels))
        goals = self.problem.goals
        return Problem(P, P0.nmeas, P0.ncon, objective=goals[0],
                       constraints=[goals[2]] + goals[3:])


def etlf_problem(params=ETLFParams(), path=None, platform_fit=None, Ka_bounds=None):
    r"""The ET-LF generalized plant with Ka as a tunable block (copies = 2).

    Inputs ``[w_x, w_u1..3, n, d | v1..3 (Ka in the loop), v4..6 (Ka, open-loop DAC copy) | u1..3]``,
    outputs ``[z_p, z_dac, z_rob, z_u1..3 | r1..3 = u + V_u w_u, r4..6 = V_u w_u | y]``.

    Goals (paper eq. (7)): objective H2(w_x, w_u, n → z_p) (the whole mirror
    motion, x_rms / 1e-13 m);
    constraints H∞(w_u → z_dac) ≤ 1, H∞(d → z_rob) ≤ 1, H2(w → z_u,i) ≤ 1 each.

    ``platform_fit`` (default: :func:`fit_platform_filter` of ``params``) and ``Ka_bounds``
    (``(lower, upper)`` [N/V], default from :func:`dac_limited_gains`) let the models of a
    model set share the ground and the actuators' bounds.

    Parameters
    ----------
    params : ETLFParams
        The problem's parameters (default: SEED_MODEL.md's).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).
    platform_fit : tuple, optional
        A :func:`fit_platform_filter` result to use (shared by a model set).
    Ka_bounds : tuple of 2 array_like, optional
        The gains' ``(lower, upper)`` bounds [N/V].

    Returns
    -------
    ETLF
        The problem and its parts.
    """
    params = _params(params)
    if platform_fit is None:
        platform_fit = fit_platform_filter(params, path)
    k, fz, fp = platform_fit[:3]
    V0 = _platform_ss(params, SQRT_HALF * k, fz, fp)
    pend = pendulum(params)
    G = pend[2, 1:]                        # forces → mirror
    Gd = ct.ss(G.A, G.B, G.C, G.D)         # the open-loop DAC copy
    W = wdac(params)
    p = params
    Vu = SQRT_HALF * p.Vu
    eps = SQRT_HALF * p.eps
    # interconnection by matrices: states [pendulum (6), V0, Gd (6), W]
    n1, n0, nd, nw_ = pend.nstates, V0.nstates, Gd.nstates, W.nstates
    N = n1 + n0 + nd + nw_
    # input order
    names_in = ["wx", "wu1", "wu2", "wu3", "n", "d", "v1", "v2", "v3", "v4", "v5", "v6", "u1", "u2", "u3"]
    names_out = ["zp", "zdac", "zrob", "zu1", "zu2", "zu3", "r1", "r2", "r3", "r4", "r5", "r6", "y"]
    I_ = {s: i for i, s in enumerate(names_in)}
    O_ = {s: i for i, s in enumerate(names_out)}
    A = np.zeros((N, N))
    B = np.zeros((N, len(names_in)))
    C = np.zeros((len(names_out), N))
    D = np.zeros((len(names_out), len(names_in)))
    s1, s0, sd, sw = (slice(0, n1), slice(n1, n1 + n0), slice(n1 + n0, n1 + n0 + nd),
                      slice(n1 + n0 + nd, N))
    Ap, Bp, Cp = np.asarray(pend.A), np.asarray(pend.B), np.asarray(pend.C)
    A0, B0, C0, D0 = (np.asarray(M) for M in (V0.A, V0.B, V0.C, V0.D))
    # pendulum driven by x0 = V0 w_x and forces v1..3
    A[s1, s1] = Ap
    A[s1, s0] = np.outer(Bp[:, 0], C0[0])
    B[s1, I_["wx"]] = Bp[:, 0] * D0[0, 0]
    B[s1, I_["v1"]:I_["v3"] + 1] = Bp[:, 1:]
    A[s0, s0] = A0
    B[s0, I_["wx"]] = B0[:, 0]
    # open-loop DAC copy: forces v4..6
    A[sd, sd] = np.asarray(Gd.A)
    B[sd, I_["v4"]:I_["v6"] + 1] = np.asarray(Gd.B)
    # W_dac driven by the copy's mirror output
    Aw, Bw, Cw, Dw = (np.asarray(M) for M in (W.A, W.B, W.C, W.D))
    A[sw, sw] = Aw
    A[sw, sd] = Bw @ np.asarray(Gd.C)
    x3 = Cp[2]
    C[O_["zp"], s1] = p.Wp * x3
    C[O_["zdac"], sw] = Cw[0]
    C[O_["zdac"], sd] = Dw[0, 0] * np.asarray(Gd.C)[0]
    C[O_["zrob"], s1] = p.Wrob * x3
    D[O_["zrob"], I_["d"]] = p.Wrob
    for i in range(3):
        D[O_[f"zu{i + 1}"], I_[f"u{i + 1}"]] = 1.0 / p.u_max_rms
        D[O_[f"r{i + 1}"], I_[f"u{i + 1}"]] = 1.0
        D[O_[f"r{i + 1}"], I_[f"wu{i + 1}"]] = Vu         # RMS convention (1/√2) in the loop
        D[O_[f"r{i + 4}"], I_[f"wu{i + 1}"]] = p.Vu       # the ASD itself in the H∞ DAC channel
    C[O_["y"], s1] = x3
    D[O_["y"], I_["d"]] = 1.0
    D[O_["y"], I_["n"]] = eps
    plant = ct.ss(A, B, C, D, inputs=names_in, outputs=names_out, name="ETLF")
    kmax, kstart = dac_limited_gains(p)
    if p.Ka_start is not None:
        kstart = np.asarray(p.Ka_start, float)
    lower, upper = kmax / p.Ka_range, kmax
    if Ka_bounds is not None:           # a model set's shared bounds: the start projected into them
        lower, upper = (np.asarray(b, float) for b in Ka_bounds)
        kstart = np.clip(kstart, lower, upper)
    Ka = TunableGain("Ka", size=3, initial=kstart, lower=lower, upper=upper, copies=2)
    goals = dict(
        objective=H2(["wx", "wu1", "wu2", "wu3", "n"], ["zp"],
                     name="x_rms (seismic + DAC + sensing) / 1e-13 m"),
        constraints=[Hinf(["wu1", "wu2", "wu3"], ["zdac"], bound=1.0, name="DAC noise / W_dac^-1"),
                     Hinf(["d"], ["zrob"], bound=1.0, name="W_rob S")]
        + [H2(["wx", "wu1", "wu2", "wu3", "n"], [f"zu{i + 1}"], bound=1.0,
              name=f"u{i + 1}_rms / {p.u_max_rms:g} V") for i in range(3)])
    prob = Problem(plant, nmeas=1, ncon=3, blocks=[Ka], **goals)
    return ETLF(params=p, problem=prob, plant=plant, Ka=Ka, G=G, V0=V0, Wdac=W,
                signals={"inputs": names_in, "outputs": names_out}, loop_states=n1 + n0)
