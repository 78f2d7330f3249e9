"""The ET-LF design pipeline: sizing, a full-order start, reduction, refinement, verification.

The ET-LF problem's own chain around the generic design search
(:func:`nonsmooth.design_search`): its sizing, start, requirements and verification.  Used by
``python -m paper_figures`` and by the ET-LF studies of ``compare``.

Stages (each timed):

1. ``model``: the generalized plant (:func:`h2hinf.models.etlf_problem`): the objective
   is the whole closed-loop mirror motion (seismic + DAC + sensing noise).
2. ``sizing``: the start of Ka — ``ETLFParams.Ka_start`` if given, else the model's
   neutral start (``E.Ka.initial``: each actuator in proportion to what its DAC noise
   allows, nothing taken from the paper), or with ``sizing="paper"`` the paper's Table A3
   scaled into the DAC bound.  After the start and after each tune, each actuator's gain
   and controller row are rescaled together (:func:`balance_actuators`: the loop is
   unchanged) so that every DAC's range is spent.
3. ``start``: a full-order H2 Riccati controller (:func:`h2hinf.riccati_h2`, on the
   channel [w_x, w_u, n] → [z_p, z_u]) of the model with the start's sensing noise
   ``start_eps`` (a homotopy: more noise, fewer states needed), or with ``lmi_options``
   the full-order mixed LMI controller of that model where it verifies
   (:func:`start_lmi_problem`; ``python -m paper_figures`` asks for it by default), reduced by
   :func:`h2hinf.reduce_controller` to the lowest order whose loop meets every goal.
4. ``tune``: :func:`nonsmooth.tune` of K (that order) together with Ka on the true model,
   every closed-loop pole at Re ≤ −``min_decay`` (0.01 rad/s by default).
5. ``search``: continuation to lower orders — the order-k design, reduced by one state,
   starts the order-(k−1) tune — while the designs meet every requirement; a failed step
   is retried from other starts (a longer tune, the higher orders' designs and the
   full-order start reduced to that order; :func:`design`).
6. ``verify``: every goal recomputed twice — state space (our norms) and a frequency
   grid (no closed-loop state-space matrix) — and every requirement checked against
   the *data* (the detailed disturbance x_m, the ET-D-LF DAC curve).
"""

import functools
import time
from dataclasses import replace

import control as ct
import numpy as np
from scipy.linalg import expm
from scipy.optimize import OptimizeResult
from scipy.signal import sosfreqz
from threadpoolctl import threadpool_limits

import nonsmooth
from h2hinf import (H2, H2HinfError, Problem, SynthesisResult, export_controller, freqresp,
                    hinfnorm, riccati_h2)
from h2hinf.kernels import check_float
from ._etlf import (ETLFParams, dac_requirement_asd, detailed_disturbance_asd, etlf_problem,
                    fit_platform_filter)

__all__ = ["design", "Design", "verify", "verify_sampled", "balance_actuators", "sized_gains",
           "lmi_problem", "start_lmi_problem", "pipeline_lmi_problem", "riccati_bound",
           "loop_spectra", "platform_filter_report", "frequency_grid", "tuner_decay", "model_set",
           "MODEL_SET", "CORNERS", "FIVE", "PAPER", "BAND_EDGES", "U_GOALS", "START_DECAY_MARGIN"]

#: The seed paper's published values (x_rms [m], the DAC and robustness H∞ levels, its Table A3
#: sizing [N/V] and its actuators' u_rms [V]), shown beside ours, never used by the design.
PAPER = {"x_rms_m": 9.88e-14, "gamma_dac": 1.07, "gamma_rob": 0.89,
         "sizing": [1.0e-7, 1.2e-9, 7.2e-11], "u_rms": [6.0, 1.5, 1.3]}

#: Lower band edges [Hz] at which x_rms is reported besides the band's own.
BAND_EDGES = (1e-3, 2e-3, 5e-3, 1e-2)


def frequency_grid(fmin=1e-3, fmax=1e3, n=4000):
    """Log grid [Hz], denser over 0.2–1.5 Hz (the suspension's modes).

    Parameters
    ----------
    fmin, fmax : float
        The grid's ends [Hz].
    n : int
        The log grid's number of points (1500 more over the modes).

    Returns
    -------
    ndarray
        The sorted grid [Hz].
    """
    f = np.logspace(np.log10(fmin), np.log10(fmax), n)
    return np.unique(np.concatenate([f, np.logspace(np.log10(0.2), np.log10(1.5), 1500)]))


def _riccati_start(E, Ka, decay=0.0):
    """``(K, info, plant, iw, iz)``: the full-order H2 Riccati controller of ``E`` at gains
    ``Ka`` on the channel [w_x, w_u, n] → [z_p, z_u], with that plant and channel; with
    ``decay > 0`` the α-shifted one (every movable closed-loop pole at Re ≤ −decay,
    :func:`h2hinf.riccati_h2`)."""
    pl = E.problem.with_blocks([np.asarray(Ka, float)]).plant
    iw, iz = E.riccati_channel(pl)
    info = riccati_h2(pl, iw, iz, decay=decay)
    K = info.K
    return K, info, pl, iw, iz


#: the Riccati start's decay rate, in units of the design's floor ``min_decay``
START_DECAY_MARGIN = 1.25

#: Goals of :attr:`h2hinf.models.ETLF.problem` that are each actuator's u_rms
U_GOALS = (3, 4, 5)


def balance_actuators(E, K, Ka, target=0.99, iters=3):
    r"""Spend each DAC's range: rescale actuator *i*'s gain and controller row together.

    The loop sees actuator *i* only through the product :math:`K_{a,i} K_i(s)` (``K_i``
    the controller's row *i*, ``u_i = K_i y``): with :math:`K_i \to \alpha_i K_i`,
    :math:`K_{a,i} \to K_{a,i}/\alpha_i` the loop gain :math:`L = \sum_i G_i K_{a,i}
    K_i`, the sensitivity, the margins and the seismic and sensing motion are unchanged,
    :math:`u_{i,rms}` scales by :math:`\alpha_i` and actuator *i*'s DAC noise (force
    :math:`K_{a,i} V_u`) by :math:`1/\alpha_i`.  The objective (whole mirror motion)
    therefore falls along this direction until a ``u_rms`` bound stops it, so its
    constrained optimum has every :math:`u_{i,rms}` at its bound (or :math:`K_{a,i}` at
    its lower bound).  The slope along it is the DAC noise's share of the objective (on
    ET-LF ~1e-6 of its square: a 4 % step changes it by ~3e-8 relative), below any tuner's
    stopping test: the step is taken here in closed form.

    Parameters
    ----------
    E : h2hinf.models.ETLF
    K : control.StateSpace
        Controller, ``u = K y``.
    Ka : array_like, shape (3,)
        Actuator gains [N/V].
    target : float
        Each ``u_rms`` is brought to ``target`` times its bound (an explicit margin).
    iters : int
        Fixed-point passes (``u_rms`` is linear in α but for the DAC noise's own share).

    Returns
    -------
    K, Ka, alpha : control.StateSpace, ndarray, ndarray
        The rescaled controller and gains, and the factors α (``K_a / α``, clipped to
        the gains' bounds).
    """
    prob = E.problem
    Ka = np.asarray(Ka, float).copy()
    A, B, C, D = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    C, D = C.copy(), D.copy()
    alpha = np.ones(3)
    for _ in range(iters):
        v = prob.evaluate(ct.ss(A, B, C, D), block_values=[Ka])["values"]
        u = np.array([v[j] / prob.goals[j].bound for j in U_GOALS])
        a = np.where(u > 0, target / np.where(u > 0, u, 1.0), 1.0)
        a = np.clip(a, Ka / E.Ka.upper, Ka / E.Ka.lower)     # Ka/a within its bounds
        C, D, Ka, alpha = a[:, None] * C, a[:, None] * D, Ka / a, alpha * a
    return ct.ss(A, B, C, D), Ka, alpha


def _one_blas_thread(f):
    """Run ``f`` with the BLAS libraries on one thread.

    The design search branches on rounding-level differences (which order's tune first
    meets every requirement), and a multithreaded BLAS rounds differently with the number
    of threads: measured on this problem (the earlier platform fit), the default run ended
    at order 10 with OpenBLAS on two threads and at order 9 on one.  One thread makes the
    result independent of the machine's core count (and was no slower here: 55 s against
    66 s).
    """
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return f(*args, **kwargs)
    return wrapper


@_one_blas_thread
def design(params=ETLFParams(), order=None, seed=0, maxiter=200, data_path=None, progress=print,
           lmi_options=None, min_decay=0.01, start_eps=1e-13, sizing="neutral", retry=3,
           ftol=1e-3, search_maxiter=40, fs=None, x_rms_target=9e-14, n_jobs=1):
    """The ET-LF design: sizing, a full-order start, weighted reduction, refinement, order search.

    Parameters
    ----------
    params : h2hinf.models.ETLFParams
        The problem's parameters.
    seed : int
        Seed of the tuner's random elements (:func:`nonsmooth.tune`).
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).
    progress : callable
        ``progress(str)`` receives one line per stage (default ``print``).
    order : int, optional
        Controller order.  Default: the lowest order meeting every requirement, found by
        continuation (below).  Below the lowest order whose reduced start meets every
        goal (``k_min``), the continuation goes down to it (or to the first order whose
        tune ends infeasible) and returns that design whatever it meets; above it, the
        ``k_min`` design, padded, starts the tune at ``order``.
    maxiter : int
        Iteration safeguard of each :func:`nonsmooth.tune` (each tune normally stops on its
        stationarity or relative-progress test first).
    ftol : float
        Relative-progress test of each tune (:func:`nonsmooth.design_search`).
    search_maxiter : int
        Iterations of each tune of the order search (:func:`nonsmooth.design_search`; at most
        ``maxiter``).
    fs : float, optional
        Sample rate [Hz]: a design meets every requirement only where its exported loop does
        too (:func:`verify_sampled`).
    n_jobs : int
        Processes for the other starts of a failed order (:func:`nonsmooth.design_search`;
        the design does not depend on it).
    x_rms_target : float or None
        Target [m] of the objective, the model's x_rms (``nonsmooth.tune(target=...)``,
        systune's ``SoftTarget``): each tune ends at its first point that meets every
        constraint with x_rms at or below it.  The default, 9e-14 m, is the requirement
        (1e-13 m) with 10 % for the detailed disturbance ``x_m`` and the sampled loop.
        ``None``: minimise x_rms to convergence.  Below the requirement the objective of
        this problem keeps falling, by decades, for hundreds of iterations (the sensing
        noise ε that bounds it is tiny): a minimised x_rms depends on the iterations
        spent, a target does not.
    retry : int
        Other starts tried when a step of the order search fails a requirement
        (:func:`nonsmooth.design_search`); 0: stop at the first failure.
    min_decay : float
        Damping floor [rad/s]: every closed-loop pole at Re ≤ −min_decay, a hard
        constraint of the tune and a requirement of :func:`verify` (0: only the tuner's
        1e-7 default).
    sizing : {"neutral", "paper"}
        Start of Ka when ``params.Ka_start`` is not given: the neutral DAC-limited shares
        (default) or the paper's sizing scaled into the DAC bound.
    start_eps : float or None
        Sensing noise [m/√Hz] of the model the full-order Riccati start is computed on
        (``None``: the true ε of ``params``).  A homotopy in the noise level: with more
        sensing noise the H2 controller has a lower bandwidth and reduces to fewer states
        (on the ET-LF model with the earlier, degenerate platform fit: the lowest order whose
        reduced start meets every goal was 13 from ε = 1e-18 and 10 from 1e-13; 13 from
        1e-13 on the current fit); the design is then tuned and verified on the true model.
    lmi_options : dict, optional
        Keyword arguments of :func:`lmi.synthesize` (``{}``: Clarabel and the defaults) for
        a full-order mixed LMI start on :func:`start_lmi_problem` (the start model at the
        Riccati start's DAC balance there); where it fails or is not asked for (``None``,
        the default here, for the studies' speed: the LMI takes ~2 min), the start is the
        H2 Riccati controller; ``d["start"]`` says which and why, with the LMI's bounds,
        routes and loss against the full plant's Riccati optimum.

    Returns
    -------
    Design
        ``E``, ``K``, ``Ka``, ``order``, ``k_min`` (lowest order whose reduced start meets
        every goal), ``orders`` (each tuned order: values, Ka, ``requirements_met``),
        ``tune`` (the chosen order's result), ``start``, ``times``, ...

    Notes
    -----
    Stages 3-5 are :func:`nonsmooth.design_search` (weighted reduction to the lowest order
    whose loop meets every goal, converged tunes, the order search with retries), with the
    requirements of :func:`verify` as its ``accept`` and :func:`balance_actuators` as its
    ``polish``.
    """
    retry = int(check_float(retry, "retry", low=0))
    min_decay = check_float(min_decay, "min_decay", low=0.0)
    start_eps = check_float(start_eps, "start_eps", low=0.0, low_open=True, allow_none=True)
    x_rms_target = check_float(x_rms_target, "x_rms_target", low=0.0, low_open=True,
                               allow_none=True)
    times = {}
    t0 = time.perf_counter()
    E = etlf_problem(params, path=data_path)
    prob = E.problem
    times["model"] = time.perf_counter() - t0
    progress(f"[model] ET-LF plant: {E.plant.nstates} states ({times['model']:.1f} s)")

    t0 = time.perf_counter()
    Ka, why, g_dac = sized_gains(E, sizing)
    times["sizing"] = time.perf_counter() - t0
    progress(f"[sizing] Ka start {np.array2string(Ka, precision=3)} N/V: {why} "
             f"(open-loop DAC peak {min(g_dac, 0.99):.3f} of W_dac^-1)")

    t_start = time.perf_counter()
    E_start = E if start_eps is None else etlf_problem(replace(params, eps=start_eps), path=data_path)
    K_full, Ka, ric_info, start = _full_order_start(E, E_start, Ka, min_decay, lmi_options,
                                                    progress)
    reqs = _Requirements(E, data_path, min_decay, fs)
    t_pre = time.perf_counter() - t_start
    target = None if x_rms_target is None else x_rms_target * params.Wp
    s = nonsmooth.design_search(
        prob, SynthesisResult(K=K_full, blocks={"Ka": Ka}), order=order, maxiter=maxiter,
        search_maxiter=min(search_maxiter, maxiter), ftol=ftol, retry=retry, seed=seed,
        accept=reqs.accept, polish=reqs.polish, progress=progress,
        min_decay=tuner_decay(min_decay), target=target, margin=x_rms_target is not None,
        n_jobs=n_jobs)
    times["start"] = t_pre + s.times["start"]
    times["tune"] = s.times["tune"]
    res = s.tune
    ev0 = prob.evaluate(s.K_start, block_values=[Ka])
    source = "nonsmooth.design_search" + ("" if s.success else
                                          " (no order met every requirement)")
    return Design(E=E, K=s.K, Ka=np.asarray(s.blocks["Ka"]), tune=res, K_full=K_full,
                  order=s.order, k_min=s.k_min, orders=s.orders, riccati=ric_info, times=times,
                  start=start, controller_source=source, start_values=ev0["values"],
                  min_decay=min_decay, search=s)


def _full_order_start(E, E_start, Ka, min_decay, lmi_options, progress):
    """Stage 3 of :func:`design`: the full-order start on ``E_start`` at the sized gains ``Ka``
    — the H2 Riccati controller, or the mixed LMI controller where asked for and verified —
    with every DAC's range spent (:func:`balance_actuators` on the true model ``E``).

    Returns ``(K_full, Ka, riccati_info, start)``, ``start`` the record of where it came from.
    """
    t0 = time.perf_counter()
    # the decay floor carried by the start (the α-shift on the movable modes, with 25 % for
    # the reduction), so that the tunes start feasible
    K_full, ric_info = _riccati_start(E_start, Ka, decay=START_DECAY_MARGIN * min_decay)[:2]
    start = {"source": "riccati", "model": f"sensing noise ε = {E_start.params.eps:g} m/√Hz"
             + (" (the start's synthesis model; the design is tuned and verified on the true "
                f"ε = {E.params.eps:g})" if E_start is not E else ""),
             "reduction": "h2hinf.reduce_controller (stability-weighted balanced truncation)",
             "why": "LMI not asked for (lmi_options=None; python -m paper_figures asks for it "
                    "by default, --start riccati does not)"}
    if lmi_options is not None:
        K_full, Ka = _lmi_start(E, E_start, Ka, K_full, lmi_options, start, progress, t0)
    Ka_sized = Ka
    K_full, Ka, alpha = balance_actuators(E, K_full, Ka)
    start["balanced"] = {"Ka_before": [float(x) for x in Ka_sized], "alpha": [float(a) for a in alpha],
                         "Ka": [float(x) for x in Ka]}
    progress(f"[balance] start's u_rms brought to 99 % of the bound: Ka "
             f"{np.array2string(Ka, precision=3)} N/V (alpha {np.array2string(alpha, precision=3)})")
    return K_full, Ka, ric_info, start


def _lmi_start(E, E_start, Ka, K_riccati, lmi_options, start, progress, t0):
    """The full-order mixed LMI start (:func:`lmi.synthesize` on :func:`start_lmi_problem`),
    recorded in ``start``; ``(K, Ka)`` of it where it succeeds, else the Riccati start's."""
    import lmi
    # the LMI at the gains the Riccati start's DAC balancing on the start model gives (Ka
    # is not an LMI variable; at the sizing's own gains, or those balanced on the true
    # model, Clarabel ended every route in a solver error)
    P_lmi, Ka_lmi = start_lmi_problem(E_start, Ka, K_riccati)
    r = lmi.synthesize(P_lmi, **lmi_options)
    start["lmi"] = {"status": r.status, "message": r.message, "bounds": list(r.bounds),
                    "values": list(r.values), "Ka": [float(x) for x in Ka_lmi],
                    "synthesis_model": start["model"],
                    "routes": [a["route"] for a in r.get("attempts", [])],
                    "seconds": time.perf_counter() - t0}
    K, Ka_out = K_riccati, Ka
    if r.success:
        K, Ka_out = r.K, Ka_lmi
        # the loss against the full plant's Riccati optimum (same Ka, true model, every
        # controller of any order, no constraint: a lower bound of the combined cost)
        J, J_opt = riccati_bound(E, r.K, Ka_lmi)
        start["lmi"].update(J_full_plant=J, J_riccati_optimum_full_plant=J_opt,
                            loss_vs_riccati_optimum=J / J_opt)
        start.update(source="lmi", why="verified full-order mixed LMI controller (SGC97, "
                     f"{lmi_options.get('solver', 'CLARABEL')}) of the start's synthesis "
                     "model; every constraint certified there")
    else:
        start["why"] = f"LMI failed ({r.status}): {r.message}; Riccati start instead"
    progress(f"[lmi] {r.status}: bounds {np.round(r.bounds, 4)}, values "
             f"{np.round(r.values, 4)} -> start from {start['source']}")
    return K, Ka_out


class _Requirements:
    """The ET-LF requirements as :func:`nonsmooth.design_search` asks for them: ``accept``
    (every requirement of :func:`verify`, and of :func:`verify_sampled` at ``fs``) and
    ``polish`` (the closed-form actuator balance of :func:`balance_actuators`)."""

    def __init__(self, E, data_path, min_decay, fs):
        self.E, self.data_path, self.min_decay, self.fs = E, data_path, min_decay, fs

    def polish(self, r):
        # the tuner stops before the flat direction of each actuator's scaling: taken exactly
        Kb, Kab, _ = balance_actuators(self.E, r.K, r.blocks["Ka"])
        evb = self.E.problem.evaluate(Kb, block_values=[Kab])
        # the objective falls along it by the DAC noise's share, below the H2 norm's own
        # accuracy on this plant: accepted unless it rises beyond that
        if evb["feasible"] and evb["values"][0] <= r.values[0] * (1 + 1e-6):
            r.K, r.blocks["Ka"], r["values"] = Kb, Kab, evb["values"]
            r.balanced = True
        return r

    def accept(self, K, blocks):
        v = verify(self.E, K, blocks[0], data_path=self.data_path, min_decay=self.min_decay)
        if not all(v["requirements"].values()):
            return False
        if self.fs is None:
            return True
        sv = verify_sampled(self.E, K, blocks[0], fs=self.fs, data_path=self.data_path,
                            min_decay=self.min_decay)
        return all(sv["requirements"].values())


class Design(OptimizeResult):
    """The ET-LF design (a dict with attribute access, as SciPy's ``OptimizeResult``).

    Attributes
    ----------
    E : h2hinf.models.ETLF
        The model.
    K : control.StateSpace
        The controller (``u = K y``).
    Ka : ndarray
        The actuator gains [N/V].
    tune : h2hinf.SynthesisResult
        The refinement's result at the chosen order.
    K_full, order, k_min, orders, riccati, start, controller_source, start_values,
    min_decay, times
        The full-order start, the order chosen and the lowest whose reduced start meets
        every goal, the
        per-order records, the Riccati start's information, where the start came
        from, the start's goal values, the damping floor, the stage times [s].
    """


def platform_filter_report(E, data_path=None):
    """The fitted platform filter V0 of ``E``: form, states, shape error of the fit, the
    realised (RMS-scaled) filter against the data on a dense grid of the fit band, and the
    conditioning of its realisation (pole separation, eigenvector condition, Hankel
    singular values).

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).

    Returns
    -------
    dict
        The report's entries.
    """
    from h2hinf import hankel_singular_values
    from h2hinf.models import fit_platform_filter, platform_asd
    p = E.params
    fit = fit_platform_filter(p, data_path)
    f = np.logspace(np.log10(0.0116), np.log10(3.0), 2000)
    V = freqresp(E.V0, 2 * np.pi * f)[:, 0, 0] * np.sqrt(2)          # undo the 1/√2 convention
    err = 20 * np.log10(np.abs(V) / platform_asd(f, data_path))
    A = np.asarray(E.V0.A)
    lam = np.linalg.eigvals(A)
    sep = min(abs(a - b) / max(abs(a), abs(b)) for i, a in enumerate(lam) for b in lam[i + 1:])
    hsv = hankel_singular_values(E.V0)[0]
    out = {"form": p.platform_model, "states": int(E.V0.nstates),
           "fit_error_db": {"worst": fit[3], "rms": fit[4]},
           "realised_vs_data_db": {"min": float(err.min()), "median": float(np.median(err)),
                                   "max": float(err.max())},
           "min_relative_pole_separation": float(sep),
           "eigenvector_condition": float(np.linalg.cond(np.linalg.eig(A)[1])),
           "hankel_sv_smallest_ratio": float(hsv[-1] / hsv[0])}
    if p.platform_model == "corners":
        out.update(zeros_hz=[float(z) for z in fit[1]], poles_hz=[float(q) for q in fit[2]])
    else:
        out.update(zero_sections=np.asarray(fit[1]).tolist(),
                   pole_sections=np.asarray(fit[2]).tolist())
    return out


def lmi_problem(E, Ka):
    """The ET-LF problem for the LMI: :meth:`h2hinf.models.ETLF.loop_problem`.

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].

    Returns
    -------
    h2hinf.Problem
        The loop problem at ``Ka``.
    """
    return E.loop_problem(Ka)


def sized_gains(E, sizing="neutral"):
    """The start of Ka (stage 2 of :func:`design`): ``(Ka, why, open-loop DAC peak)``.

    ``E.params.Ka_start`` if given, else the neutral DAC-limited shares (``sizing="neutral"``)
    or the paper's Table A3 (``"paper"``); scaled into the DAC bound (peak ≤ 0.99 of
    W_dac⁻¹) and clipped to the gains' bounds.

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    sizing : {"neutral", "paper"}
        The start's rule where ``E.params.Ka_start`` is not given.

    Returns
    -------
    Ka : ndarray, shape (3,)
        The gains [N/V].
    why : str
        Where they come from.
    g_dac : float
        The open-loop DAC peak, a fraction of W_dac⁻¹.
    """
    params = E.params
    if sizing not in ("neutral", "paper"):
        raise H2HinfError(f"sizing must be 'neutral' or 'paper'; got {sizing!r}")
    if params.Ka_start is not None:
        Ka, why = np.array(params.Ka_start, float), "given (ETLFParams.Ka_start)"
    elif sizing == "neutral":
        Ka, why = np.array(E.Ka.initial, float), ("neutral: each actuator in proportion to "
                                                  "what its DAC noise allows")
    else:
        Ka, why = np.array(params.Ka_nominal, float), "the paper's sizing"
    g_dac = hinfnorm(E.Wdac * E.G * ct.ss([], [], [], np.diag(Ka * params.Vu)))[0]
    if g_dac > 0.99:
        Ka, why = Ka * 0.99 / g_dac, why + f", scaled by {0.99 / g_dac:.3f} into the DAC bound"
    return np.clip(Ka, E.Ka.lower, E.Ka.upper), why, g_dac


def start_lmi_problem(E_start, Ka, K_riccati=None):
    """The pipeline's mixed LMI problem: ``(problem, Ka_lmi)``.

    The loop problem (:func:`lmi_problem`) of the start's synthesis model ``E_start`` at
    the gains ``Ka_lmi`` that the DAC balancing of the Riccati start on that model gives
    (:func:`balance_actuators` on ``E_start``: each u_rms at 99 % of its bound there; Ka is
    not an LMI variable).  ``K_riccati`` defaults to the Riccati start of ``E_start`` at
    ``Ka``.

    Parameters
    ----------
    E_start : h2hinf.models.ETLF
        The start's synthesis model.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].
    K_riccati : control.StateSpace, optional
        The Riccati start to balance.

    Returns
    -------
    problem : h2hinf.Problem
        The LMI problem.
    Ka_lmi : ndarray, shape (3,)
        Its gains [N/V].
    """
    if K_riccati is None:
        K_riccati = _riccati_start(E_start, Ka)[0]
    _, Ka_lmi, _ = balance_actuators(E_start, K_riccati, Ka)
    return lmi_problem(E_start, Ka_lmi), Ka_lmi


def pipeline_lmi_problem(params=ETLFParams(), start_eps=1e-13, sizing="neutral", data_path=None):
    """The LMI problem of :func:`design` with ``lmi_options`` (the default pipeline's):
    ``(problem, Ka_lmi)`` from :func:`start_lmi_problem` of the model with sensing noise
    ``start_eps`` at the sizing's gains (:func:`sized_gains`; they do not depend on ε).

    Parameters
    ----------
    params : h2hinf.models.ETLFParams
        The problem's parameters.
    start_eps : float
        The start model's sensing noise [m/√Hz].
    sizing : {"neutral", "paper"}
        As in :func:`sized_gains`.
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).

    Returns
    -------
    problem : h2hinf.Problem
        The LMI problem.
    Ka_lmi : ndarray, shape (3,)
        Its gains [N/V].
    """
    E_start = etlf_problem(replace(params, eps=start_eps), path=data_path)
    return start_lmi_problem(E_start, sized_gains(E_start, sizing)[0])


def riccati_bound(E, K, Ka):
    """``(J, J_opt)``: the combined cost of ``K`` and its full-order Riccati optimum.

    Both at the same actuator gains ``Ka``: ``J_opt`` (every stabilising
    controller of any order, no constraint) is a lower bound on ``J``; the
    design trades ``J`` for the constraints.

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    K : control.StateSpace
        The controller, ``u = K y``.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].

    Returns
    -------
    J, J_opt : float
        The cost of ``K`` and the Riccati optimum.
    """
    K_opt, _, pl, iw, iz = _riccati_start(E, Ka)
    prob = Problem(pl, pl.ny, pl.nu, objective=H2(iw, iz))
    return float(prob.evaluate(K)["values"][0]), float(prob.evaluate(K_opt)["values"][0])


def _band_rms(asd, f, lo, hi):
    sel = (f >= lo) & (f <= hi)
    return float(np.sqrt(np.trapezoid(asd[sel] ** 2, f[sel])))


def loop_spectra(E, K, Ka, f):
    """Closed-loop mirror-motion ASDs [m/√Hz] on the grid ``f`` [Hz], by source.

    With the paper's sign (u = −K_paper y), L = G·Ka·K_paper, S = 1/(1 + L),
    T = L/(1 + L): seismic ``|S|·x_m`` (the detailed disturbance, data), DAC channel i
    ``|S G_i Ka_i| V_u``, sensing ``|T| ε``.  Returns a dict with ``L``, ``S``, the ASDs by
    source, their ``total`` and the actuators' ASDs ``u`` [V/√Hz].

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    K : control.StateSpace
        The controller, ``u = K y``.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].
    f : array_like
        The frequency grid [Hz].

    Returns
    -------
    dict
        As above.
    """
    w = 2 * np.pi * f
    return _spectra(E, freqresp(E.G, w)[:, 0, :], -freqresp(K, w)[:, :, 0], Ka, f)


def _spectra(E, Gj, Kj, Ka, f):
    """:func:`loop_spectra` from the suspension's response ``Gj`` (nf, 3) and the paper-sign
    controller's ``Kj`` (nf, 3): continuous or sampled (:func:`verify_sampled`)."""
    Ka = np.asarray(Ka, float)
    p = E.params
    L = np.einsum("fi,i,fi->f", Gj, Ka, Kj)
    S = 1.0 / (1.0 + L)
    xm = detailed_disturbance_asd(f, p)
    src = {"seismic": np.abs(S) * xm}
    for i, name in enumerate(("DAC top", "DAC middle", "DAC bottom")):
        src[name] = np.abs(S * Gj[:, i]) * Ka[i] * p.Vu
    src["sensing"] = np.abs(L * S) * p.eps
    # the actuators: u = -K_paper (S y_open), y_open = x_m + DAC through G + ε n
    y2 = (np.abs(S) * xm) ** 2 + sum(src[k] ** 2 for k in ("DAC top", "DAC middle", "DAC bottom")) \
        + (np.abs(S) * p.eps) ** 2
    return {"f": f, "L": L, "S": S, "sources": src,
            "total": np.sqrt(sum(a ** 2 for a in src.values())),
            "u": [np.abs(Kj[:, i]) * np.sqrt(y2) for i in range(Kj.shape[1])]}


def _dac_against_curve(E, Ka, data_path=None):
    """Open-loop DAC noise over the ET-D-LF requirement curve: max ratio and its frequency."""
    f = np.logspace(0, 3, 3000)
    req = dac_requirement_asd(f, E.params, data_path)
    G = freqresp(E.G, 2 * np.pi * f)[:, 0, :]
    dac = np.sqrt(np.sum(np.abs(G * (np.asarray(Ka) * E.params.Vu)) ** 2, axis=1))
    r = dac / req
    i = int(np.argmax(r))
    return float(r[i]), float(f[i]), {"f": f, "dac": dac, "requirement": req}


def _delta_zoh(G, T):
    r"""The zero-order-hold discretisation of ``G`` in the delta operator, as a state-space
    object whose ``A, B`` are :math:`(A_d - I)/T = A\,\varphi_1(AT)` and
    :math:`B_d/T = \varphi_1(AT) B` (:math:`\varphi_1(X) = X^{-1}(e^X - I)`, the upper right
    block of :math:`\exp([[X, I], [0, 0]])`): no ``e^{AT} − I`` cancellation."""
    A, B = np.asarray(G.A, float), np.asarray(G.B, float)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:] = A * T, np.eye(n)
    phi1 = expm(M)[:n, n:]
    return ct.ss(A @ phi1, phi1 @ B, G.C, G.D)


def _delta_tustin(K, T, prewarp):
    r"""The Tustin discretisation prewarped at ``prewarp`` [rad/s] (python-control's
    ``c2d(..., "tustin", prewarp_frequency=...)``: step :math:`T_w = 2\tan(\omega T/2)/\omega`)
    in the delta operator: with :math:`M = I - A T_w/2`, :math:`(A_d - I)/T = M^{-1} A T_w/T`,
    :math:`B_d/T = M^{-1} B T_w/T`, :math:`C_d = C M^{-1}`, :math:`D_d = D + C M^{-1} B T_w/2`."""
    A, B, C, D = (np.asarray(X, float) for X in (K.A, K.B, K.C, K.D))
    Tw = 2 * np.tan(prewarp * T / 2) / prewarp
    n = A.shape[0]
    Mi_A = np.linalg.solve(np.eye(n) - A * Tw / 2, A)
    Mi_B = np.linalg.solve(np.eye(n) - A * Tw / 2, B)
    Cd = np.linalg.solve((np.eye(n) - A * Tw / 2).T, C.T).T
    return ct.ss(Mi_A * Tw / T, Mi_B * Tw / T, Cd, D + C @ Mi_B * Tw / 2)


def tuner_decay(min_decay):
    """The tuner's ``min_decay`` for a design floor ``min_decay`` [rad/s] (the sign stated
    once: every movable closed-loop pole at Re λ ≤ −min_decay); a floor of 0, no requirement,
    tunes at the tuner's own stability margin ``nonsmooth.DEFAULT_MIN_DECAY``.

    Parameters
    ----------
    min_decay : float
        The design's damping floor [rad/s] (≥ 0).

    Returns
    -------
    float
        :func:`nonsmooth.tune`'s ``min_decay``.
    """
    return min_decay if min_decay > 0 else nonsmooth.DEFAULT_MIN_DECAY


def verify_sampled(E, K, Ka, fs=16384.0, f=None, data_path=None, min_decay=0.0):
    """The ET-LF loop with ``K`` exported at ``fs`` [Hz]: Tustin prewarped at the highest
    gain crossover (:func:`h2hinf.export_controller`), the suspension sampled by a zero-order
    hold, every grid requirement of :func:`verify` recomputed on the sampled loop with the
    controller's second-order sections (the form that runs); the discrete closed-loop poles
    from the exported state-space model.

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    K : control.StateSpace
        The controller, ``u = K y``.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].
    fs : float
        The sample rate [Hz].
    f : array_like, optional
        The frequency grid [Hz] (default: :func:`frequency_grid`).
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).
    min_decay : float
        The damping floor [rad/s] required of every movable closed-loop pole (0: stability).

    Returns
    -------
    dict
        ``export`` (the :class:`h2hinf.ExportResult`), ``spectral_radius`` of the discrete
        closed loop, the continuous and sampled ``x_rms_m``, ``modulus_margin``,
        ``u_rms_band`` (per actuator, over the band, all sources, with x_m) and
        ``requirements`` (x_rms ≤ 1e-13 m, modulus margin ≥ 0.25, u_rms ≤ 10 V, stable,
        every discrete pole with ``|z| ≤ exp(−min_decay/fs)``).
    """
    Ka = np.asarray(Ka, float)
    p = E.params
    f = frequency_grid() if f is None else f
    f = f[f < 0.45 * fs]
    T = 1.0 / fs
    cont = loop_spectra(E, K, Ka, f)
    xover = _margins(cont["L"], f)[3]
    wc = 2 * np.pi * (max(xover) if xover else 1.0)
    ex = export_controller(-K, fs, prewarp=wc)             # the paper's sign: u = -K_paper y
    Gd = ct.c2d(ct.ss(E.G), T, method="zoh")
    Gj = np.moveaxis(ct.frequency_response(Gd, 2 * np.pi * f).complex, -1, 0)[:, 0, :]
    # the controller as it will run: each channel's second-order sections
    Kj = np.stack([sosfreqz(c["sos"], worN=2 * np.pi * f * T)[1] for c in ex.channels], axis=1)
    smp = _spectra(E, Gj, Kj, Ka, f)
    lo, hi = p.band
    u_band = [_band_rms(u, f, lo, hi) for u in smp["u"]]
    u_band_c = [_band_rms(u, f, lo, hi) for u in cont["u"]]
    # the discrete closed loop (suspension by ZOH, Ka, the controller by prewarped Tustin) in
    # the delta operator: z = 1 + T·δ with δ the eigenvalues of the loop built from
    # (Φ − I)/T, formed without cancellation; the slow modes (|Tδ| ~ 1e-7 at 16384 Hz) keep
    # their digits, where eig of the z-domain matrix moved them by ~1e-6 (a pole at Re −0.01
    # read as |z| = 1 + 6e-7)
    Gdl = _delta_zoh(ct.ss(E.G), T)
    Kdl = _delta_tustin(-K, T, wc)
    dl = np.linalg.eigvals(ct.feedback(Gdl * ct.ss([], [], [], np.diag(Ka)) * Kdl, 1).A)
    log_z = 0.5 * np.log1p(2 * T * dl.real + T * T * np.abs(dl) ** 2)    # ln|1 + T δ|
    rho = float(np.exp(np.max(log_z)))
    out = {"export": ex, "fs": fs, "prewarp_hz": wc / (2 * np.pi), "spectral_radius": rho,
           "x_rms_m": _band_rms(smp["total"], f, lo, hi),
           "x_rms_m_continuous": _band_rms(cont["total"], f, lo, hi),
           "modulus_margin": float(np.min(np.abs(1 + smp["L"]))),
           "modulus_margin_continuous": float(np.min(np.abs(1 + cont["L"]))),
           "u_rms_band": u_band, "u_rms_band_continuous": u_band_c}
    out["requirements"] = {
        "x_rms (all sources, x_m) <= 1e-13 m": out["x_rms_m"] <= 1e-13,
        "modulus margin >= 0.25": out["modulus_margin"] >= p.Wrob - 1e-12,
        "u_rms (band, x_m) <= 10 V": all(u <= p.u_max_rms for u in u_band),
        "sampled loop stable": bool(np.max(log_z) < 0),
        f"decay >= {min_decay:g} rad/s (|z| <= exp(-decay T))":
            bool(np.max(log_z) <= -min_decay * T),
    }
    return out


def verify(E, K, Ka, f=None, data_path=None, min_decay=0.0):
    """Independent checks of a controller ``K`` with gains ``Ka`` on the model ``E``,
    on a grid and in state space.

    Every requirement is checked against the data: x_rms of the whole mirror motion
    (seismic from x_m, DAC, sensing) over the band, and the open-loop DAC noise
    against ET-D-LF·L/safety itself; the fitted weights are only the optimisation's.

    Parameters
    ----------
    E : h2hinf.models.ETLF
        The model.
    K : control.StateSpace
        The controller, ``u = K y``.
    Ka : array_like, shape (3,)
        The actuator gains [N/V].
    f : array_like, optional
        The frequency grid [Hz] (default: :func:`frequency_grid`).
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).
    min_decay : float
        The damping floor [rad/s] required of every movable closed-loop pole (0: stability).

    Returns
    -------
    dict
        The values on the grid and in state space (``values_grid``, ``x_rms_m``,
        ``gamma_dac``, ``u_rms``, ``modulus_margin``, ...) and ``requirements``: each
        requirement's name and whether it holds.
    """
    Ka = np.asarray(Ka, float)
    p = E.params
    prob = E.problem
    f = frequency_grid() if f is None else f
    w = 2 * np.pi * f
    ev = prob.evaluate(K, block_values=[Ka])
    resp = prob.goal_responses(K, w, block_values=[Ka])
    grid = []
    for j, g in enumerate(prob.goals):
        Sg = np.sum(np.abs(resp[j]) ** 2, axis=(1, 2))
        if isinstance(g, H2):
            grid.append(float(np.sqrt(2 * np.trapezoid(Sg, f))))
        else:
            grid.append(float(np.linalg.svd(resp[j], compute_uv=False)[:, 0].max()))
    ls = loop_spectra(E, K, Ka, f)
    L, S = ls["L"], ls["S"]
    lo, hi = p.band
    by_source = {k: _band_rms(a, f, lo, hi) for k, a in ls["sources"].items()}
    x_rms_m = _band_rms(ls["total"], f, lo, hi)
    edges = {f"{e * 1e3:g} mHz": _band_rms(ls["total"], f, e, hi) for e in BAND_EDGES}
    model_by_source = {}
    for name, ins in (("seismic", ["wx"]), ("DAC", ["wu1", "wu2", "wu3"]), ("sensing", ["n"])):
        pr = Problem(E.plant, nmeas=1, ncon=3, blocks=[E.Ka], objective=H2(ins, ["zp"]))
        model_by_source[name] = float(pr.evaluate(K, block_values=[Ka])["values"][0]) / p.Wp
    mm = float(np.min(np.abs(1.0 + L)))
    gm, gm_low, pm, xover = _margins(L, f)
    g_curve, f_curve, _ = _dac_against_curve(E, Ka, data_path)
    Acl = prob.closed_loop(K, block_values=[Ka]).A
    # the decay floor is on the poles a controller moves; the fixed modes (the disturbance and
    # weight models' own poles, h2hinf.fixed_modes) need only be stable
    decay = -float(np.max(np.linalg.eigvals(prob.fixed_modes.movable(Acl)).real))
    fixed_poles = prob.fixed_modes.poles
    active = [prob.goal_label(j) for j, g in enumerate(prob.goals)
              if j > 0 and ev["values"][j] >= 0.97 * g.bound]
    if g_curve >= 0.97:
        active.append("DAC noise / ET-D-LF curve")
    out = {
        "stable": bool(ev["stable"]), "values_state_space": ev["values"], "values_grid": grid,
        "x_rms_model": ev["values"][0] / p.Wp, "x_rms_m": x_rms_m,
        "x_rms_by_source": by_source, "x_rms_model_by_source": model_by_source,
        "x_rms_lower_edges": edges, "band_hz": list(p.band),
        "gamma_dac": ev["values"][1], "gamma_dac_curve": g_curve, "gamma_dac_curve_hz": f_curve,
        "gamma_rob": ev["values"][2],
        "modulus_margin": mm, "gain_margin": gm, "gain_reduction_margin": gm_low,
        "phase_margin": pm, "crossovers_hz": xover,
        "u_rms": [v * p.u_max_rms for v in ev["values"][3:6]],
        "Ka": [float(x) for x in Ka],
        "sizing": [float(Ka[i] * freqresp(E.G[0, i], 0.0)[0, 0, 0].real) for i in range(3)],
        "Ka_within_bounds": bool(np.all(Ka >= E.Ka.lower * (1 - 1e-12)) and
                                 np.all(Ka <= E.Ka.upper * (1 + 1e-12))),
        "closed_loop_max_real_pole": -decay, "fixed_poles": fixed_poles,
        "fixed_max_real_pole": float(np.max(fixed_poles.real, initial=-np.inf)),
        "active_constraints": active,
        "loop": {"f": f, "L": L, "S": S, "xm": detailed_disturbance_asd(f, p),
                 "sources": ls["sources"], "total": ls["total"]},
    }
    out["requirements"] = {
        "x_rms (all sources, x_m) <= 1e-13 m": out["x_rms_m"] <= 1e-13,
        "modulus margin >= 0.25": mm >= p.Wrob - 1e-12,
        "DAC noise <= ET-D-LF L/6 (curve)": g_curve <= 1.0,
        "gamma_dac (fit) <= 1": out["gamma_dac"] <= 1.0,
        "u_rms <= 10 V": all(u <= p.u_max_rms for u in out["u_rms"]),
        "closed loop stable": out["stable"],
        f"closed-loop decay >= {min_decay:g} rad/s": decay >= min_decay * (1 - 1e-9),
        "fixed modes stable": bool(np.all(fixed_poles.real < 0)),
        "Ka within bounds": out["Ka_within_bounds"],
    }
    return out


def _margins(L, f):
    """Margins of L on the grid, crossings linearly interpolated.

    Returns ``(gm, gm_low, pm, crossovers)``: the gain-increase margin (1/|L| at phase
    crossings with |L| < 1), the gain-reduction margin (|L| at phase crossings
    with |L| > 1: a conditionally stable loop also goes unstable when its gain
    drops by this factor), the phase margin [deg] at the gain crossings, and
    the gain-crossover frequencies [Hz].
    """
    mag = np.abs(L)
    gm, gm_low, pm = np.inf, np.inf, np.inf
    xover = []
    for i in range(len(f) - 1):
        if (mag[i] - 1) * (mag[i + 1] - 1) <= 0 and mag[i] != mag[i + 1]:
            t = (1 - mag[i]) / (mag[i + 1] - mag[i])
            z = L[i] + t * (L[i + 1] - L[i])
            pm = min(pm, float(np.degrees(np.pi - abs(np.angle(z)))))
            xover.append(float(f[i] + t * (f[i + 1] - f[i])))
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
    return float(gm), float(gm_low), float(pm), xover


#: (label, factors on the masses (top, middle, mirror), factor on the modal damping ζ).
#: Scaling every mass alike scales the stiffness with them (k_i = g Σm / l): the modes stay and
#: only the force-to-motion gain changes; the alternating sets move the modes too.
MODEL_SET = [("nominal", (1.0, 1.0, 1.0), 1.0),
             ("masses +5 %", (1.05, 1.05, 1.05), 1.0), ("masses -5 %", (0.95, 0.95, 0.95), 1.0),
             ("masses +5/-5/+5 %", (1.05, 0.95, 1.05), 1.0),
             ("masses -5/+5/-5 %", (0.95, 1.05, 0.95), 1.0),
             ("damping +50 %", (1.0, 1.0, 1.0), 1.5), ("damping -50 %", (1.0, 1.0, 1.0), 0.5)]
#: The issue's minimal set: the nominal model, the masses ±5 % alike, the damping ±50 %.
FIVE = [m for m in MODEL_SET if "/" not in m[0]]
CORNERS = [(f"masses {m} %, damping {z} %", (1 + int(m) / 100,) * 3, 1 + int(z) / 100)
           for m in ("+5", "-5") for z in ("+50", "-50")]


def model_set(params=ETLFParams(), corners=False, data_path=None, size=1.0, five=False,
              platform_fit=None):
    """``[(label, ETLF)]``: the model set, every model on the nominal platform filter.

    ``size`` scales every variation (a factor f becomes 1 + size·(f − 1)): the stages of the
    continuation in ``compare.etlf_robust``.  ``platform_fit``: the nominal platform filter's fit
    (:func:`~h2hinf.models.fit_platform_filter` of ``params``; computed when not given).

    Parameters
    ----------
    params : h2hinf.models.ETLFParams
        The problem's parameters.
    corners : bool
        Add the four mass × damping corners (``CORNERS``).
    data_path : str or path-like, optional
        The data folder (default: :func:`h2hinf.models.default_data_dir`).
    size : float
        The variations' scale.
    five : bool
        The five-model subset (``FIVE``) instead of ``MODEL_SET``.
    platform_fit : tuple, optional
        As above.

    Returns
    -------
    list of (str, h2hinf.models.ETLF)
        The labelled models, the nominal first.
    """
    fit = fit_platform_filter(params, data_path) if platform_fit is None else platform_fit
    E0 = etlf_problem(params, path=data_path, platform_fit=fit)
    bounds = (E0.Ka.lower, E0.Ka.upper)          # one actuator block for all models
    out = []
    for label, ms, zs in (FIVE if five else MODEL_SET) + (CORNERS if corners else []):
        ms = 1 + size * (np.asarray(ms, float) - 1)
        p = replace(params, mass_scale=tuple(float(x) for x in
                                             ms * np.asarray(params.mass_scale, float)),
                    zeta=params.zeta * (1 + size * (zs - 1)))
        out.append((label, E0 if p == params else
                    etlf_problem(p, path=data_path, platform_fit=fit, Ka_bounds=bounds)))
    return out
