"""How conservative is the LMI relaxation, and what does the refinement buy?

``conservatism(problem, orders=...)`` returns rows
``{"method", "order", "goal", "value", "bound", "stable", "seconds"}``:

* ``lmi``: the full-order SGC97 controller — its certified bound and achieved value;
* ``lmi-truncated``: its balanced truncations to each order (stable or not);
* ``nonsmooth-warm`` / ``nonsmooth-random``: :func:`nonsmooth.tune` at each
  order, from the truncated LMI controller and from random starts;
* ``lower-*``: lower bounds no controller meeting the constraints can beat —
  each goal minimised alone at full order (single-goal LMIs are exact, no
  common-Lyapunov conservatism; for the H2 objective also the Riccati optimum
  where the channel is regular, and the Lagrangian bound of the H2 constraints
  that share its inputs, :func:`h2_dual_lower_bound`).

``python -m compare conservatism --problem scherer-ex7|etlf|etlf-true-eps|compleib:NAME --out DIR``
writes ``conservatism.json``, ``conservatism.csv`` and a plot.
"""

import time

import numpy as np

import lmi
import nonsmooth
from h2hinf import OPTIMAL, H2, Hinf, Problem, balred
from h2hinf import H2HinfError
from h2hinf import riccati_h2

from .plotting import pyplot, save


def _rows(method, order, problem, values, bounds, stable, seconds):
    out = []
    for i, g in enumerate(problem.goals):
        out.append({"method": method, "order": int(order), "goal": problem.goal_label(i),
                    "value": (float(values[i]) if values is not None and np.isfinite(values[i])
                              else None),
                    "bound": (float(bounds[i]) if bounds is not None and np.isfinite(bounds[i])
                              else None),
                    "stable": bool(stable), "seconds": float(seconds)})
    return out


def h2_dual_lower_bound(problem, maxiter=200):
    r"""Lagrangian lower bound of the objective under the H2 constraints that share its inputs.

    For multipliers :math:`\lambda_j \ge 0` and every controller meeting the H2 constraints
    :math:`\|T_j\|_2 \le b_j` (weak duality),

    .. math::
        \|T_0\|_2^2 \;\ge\; \|T_0\|_2^2 + \sum_j \lambda_j (\|T_j\|_2^2 - b_j^2)
        \;\ge\; \min_K \Big\|\begin{bmatrix} z_0 \\ \sqrt{\lambda_j}\, z_j
        \end{bmatrix}\Big\|_2^2 - \sum_j \lambda_j b_j^2 ,

    the inner minimum an H2 Riccati problem (Zhou, Doyle & Glover, Thm. 14.7) over every
    stabilising controller of any order; the H∞ constraints are dropped (a relaxation, still
    a bound).  Maximised over :math:`\log \lambda` (Nelder–Mead; the dual function is
    concave in λ).  Applies where every H2 constraint has the objective's inputs and
    weights (the sum is then one H2 norm) and the weighted channel is regular; returns
    ``None`` otherwise, else ``(bound, lambdas)`` with ``bound`` on the norm.
    """
    from scipy.optimize import minimize
    import control as ct
    g0 = problem.goals[0]
    iw0, iz0, wi0, wo0 = problem.channels[0]
    if not isinstance(g0, H2):
        return None
    cons = []
    for j, g in enumerate(problem.goals[1:], start=1):
        iw, iz, wi, wo = problem.channels[j]
        if not isinstance(g, H2):
            continue
        if not (np.array_equal(iw, iw0) and np.array_equal(wi, wi0)):
            return None
        cons.append((iz, wo, g.bound))
    if not cons:
        return None
    pl = problem.plant

    def dual(loglam):
        lam = np.exp(np.clip(loglam, -60, 60))
        rows = [(iz0, wo0)] + [(iz, wo * np.sqrt(l)) for (iz, wo, _), l in zip(cons, lam)]
        C1 = np.vstack([w[:, None] * pl.C1[iz] for iz, w in rows])
        D11 = np.vstack([w[:, None] * pl.D11[iz] for iz, w in rows])
        D12 = np.vstack([w[:, None] * pl.D12[iz] for iz, w in rows])
        B1, D21 = pl.B1[:, iw0] * wi0[None, :], pl.D21[:, iw0] * wi0[None, :]
        sysw = ct.ss(pl.A, np.hstack([B1, pl.B2]), np.vstack([C1, pl.C2]),
                     np.block([[D11[:, iw0] * wi0[None, :], D12], [D21, pl.D22]]))
        nz = C1.shape[0]
        prob = Problem(sysw, pl.ny, pl.nu, objective=H2(list(range(len(iw0))), list(range(nz))))
        try:
            K = riccati_h2(prob.plant).K
        except H2HinfError:
            return -np.inf
        ev = prob.evaluate(K)
        if not ev["stable"] or not np.isfinite(ev["values"][0]):
            return -np.inf
        return ev["values"][0] ** 2 - sum(l * b ** 2 for (_, _, b), l in zip(cons, lam))

    best = {"v": -np.inf, "x": None}

    def f(x):
        v = dual(x)
        if v > best["v"]:
            best.update(v=v, x=np.array(x))
        return -v if np.isfinite(v) else 1e300

    x0 = np.zeros(len(cons))
    minimize(f, x0, method="Nelder-Mead",
             options={"maxiter": maxiter, "xatol": 1e-3, "fatol": 1e-9, "initial_simplex":
                      np.vstack([x0, x0 + 2.0 * np.eye(len(cons))])})
    if not np.isfinite(best["v"]) or best["v"] <= 0:
        return None
    return float(np.sqrt(best["v"])), [float(np.exp(v)) for v in best["x"]]


def lower_bounds(problem):
    """Each goal minimised alone (full order): values no constrained design beats."""
    rows = []
    for i, g in enumerate(problem.goals):
        solo = problem.goal_alone(i)
        t0 = time.perf_counter()
        r = lmi.synthesize(solo)
        if r.success:
            # a single-goal LMI is exact, so its value is the goal's full-order optimum — when
            # the solve reached it: status optimal on the first attempt.  A result of the retry
            # ladder (rescaled, larger margin) is a feasible design, not a lower bound
            # (on ET-LF: 0.607 while the Riccati-based design reaches 0.052).
            exact = r.status == OPTIMAL and len(r.get("attempts", [])) <= 1
            rows.append({"method": "lower-lmi-goal-alone" if exact else "lmi-goal-alone",
                         "order": problem.plant.nx,
                         "goal": problem.goal_label(i), "value": float(r.values[0]),
                         "bound": float(r.bounds[0]), "stable": True,
                         "seconds": time.perf_counter() - t0})
        if i == 0 and isinstance(g, H2):
            iw, iz, wi, wo = problem.channels[0]
            t0 = time.perf_counter()
            try:
                K = riccati_h2(problem.plant, iw, iz).K if np.all(wi == 1) and np.all(wo == 1) else None
            except H2HinfError:
                K = None
            if K is not None:
                ev = solo.evaluate(K)
                if ev["stable"]:
                    rows.append({"method": "lower-riccati-h2", "order": K.nstates,
                                 "goal": problem.goal_label(0), "value": float(ev["values"][0]),
                                 "bound": None, "stable": True,
                                 "seconds": time.perf_counter() - t0})
            t0 = time.perf_counter()
            dual = h2_dual_lower_bound(problem)
            if dual is not None:
                rows.append({"method": "lower-h2-dual", "order": problem.plant.nx,
                             "goal": problem.goal_label(0), "value": dual[0], "bound": None,
                             "stable": True, "multipliers": dual[1],
                             "seconds": time.perf_counter() - t0})
    return rows


def _riccati_start(problem):
    """A full-order H2 Riccati controller to warm-start from when the LMI fails.

    The objective's channel where it is regular, else the combined channel of
    every H2 goal (objective and H2 constraints, e.g. x and u together where
    the objective alone has no control penalty); ``None`` where neither applies.
    """
    chans = [problem.channels[0]] + [c for g, c in zip(problem.goals, problem.channels)
                                      if isinstance(g, H2)]
    if not isinstance(problem.goals[0], H2):
        return None
    iw_all = sorted({int(i) for c in chans for i in c[0]})
    iz_all = sorted({int(i) for c in chans for i in c[1]})
    for iw, iz in ((list(chans[0][0]), list(chans[0][1])), (iw_all, iz_all)):
        try:
            K = riccati_h2(problem.plant, iw, iz).K
        except H2HinfError:
            continue
        if problem.evaluate(K)["stable"]:
            return K
    return None


def conservatism(problem, orders=(), starts=2, seed=0, maxiter=300, progress=print):
    rows = []
    t0 = time.perf_counter()
    r = lmi.synthesize(problem)
    # a failed LMI leaves rows with value None (inf) and bound None: the finding stays visible
    rows += _rows("lmi", problem.plant.nx, problem, r.values, r.bounds, r.get("stable", False),
                  time.perf_counter() - t0)
    progress(f"lmi: {r.status}, values {np.round(r.values, 6)}, bounds {np.round(r.bounds, 6)}")
    start, warm = (r.K, "nonsmooth-warm") if r.success else (None, None)
    if start is None:
        # the finding is reported, never hidden: the LMI failed, the warm start is the
        # full-order H2 Riccati controller of the objective's channel where it applies
        K_ric = _riccati_start(problem)
        if K_ric is not None:
            start, warm = K_ric, "nonsmooth-warm-riccati"
            progress(f"lmi failed ({r.status}): warm starts from the Riccati H2 controller "
                     f"({K_ric.nstates} states)")
    for k in orders:
        if start is not None:
            try:
                t0 = time.perf_counter()
                Kr = balred(start, k)
                ev = problem.evaluate(Kr)
                rows += _rows("lmi-truncated" if r.success else "riccati-truncated", k, problem,
                              ev["values"], None, ev["stable"], time.perf_counter() - t0)
            except H2HinfError:
                pass
            t0 = time.perf_counter()
            try:
                s = nonsmooth.tune(problem, order=k, start=r if r.success else start, seed=seed,
                                   maxiter=maxiter)
                rows += _rows(warm, k, problem, s.values, None, s.stable, time.perf_counter() - t0)
                progress(f"order {k} warm: {s.status}, values {np.round(s.values, 6)}")
            except H2HinfError as exc:              # e.g. more unstable poles than the order
                progress(f"order {k} warm: no start ({exc})")
        t0 = time.perf_counter()
        s = nonsmooth.tune(problem, order=k, starts=starts, seed=seed, maxiter=maxiter)
        rows += _rows("nonsmooth-random", k, problem, s.values, None, s.stable,
                      time.perf_counter() - t0)
        progress(f"order {k} random: {s.status}, values {np.round(s.values, 6)}")
    rows += lower_bounds(problem)
    return rows


def problem_by_name(name):
    from h2hinf.models import etlf_problem, load_compleib, scherer_ex7
    if name == "scherer-ex7":
        P, part = scherer_ex7()
        return Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                       constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    if name.startswith("compleib:"):
        P, info = load_compleib(name.split(":", 1)[1])
        return Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    if name in ("etlf", "etlf-true-eps"):
        # the open-loop DAC channel (K-independent) and its states are left out of the LMI:
        # they are uncontrollable from u
        from h2hinf.models.etlf_design import lmi_problem, pipeline_lmi_problem
        if name == "etlf-true-eps":     # the true sensing noise, Ka at the neutral sizing
            E = etlf_problem()
            return lmi_problem(E, E.Ka.initial)
        return pipeline_lmi_problem()[0]
    raise ValueError(f"unknown problem {name!r}: scherer-ex7, etlf, etlf-true-eps or "
                     "compleib:NAME")


def plot(rows, path):
    plt = pyplot()
    goals = list(dict.fromkeys(r["goal"] for r in rows))
    fig, axs = plt.subplots(1, len(goals), figsize=(3.2 * len(goals), 3.2), squeeze=False)
    for ax, g in zip(axs[0], goals):
        for method in dict.fromkeys(r["method"] for r in rows):
            pts = [(r["order"], r["value"]) for r in rows if r["goal"] == g and r["method"] == method
                   and r["value"] is not None and np.isfinite(r["value"])]
            if pts:
                o, v = zip(*sorted(pts))
                ax.semilogy(o, v, "o-" if not method.startswith("lower") else "k--", label=method, ms=4)
        ax.set_title(g, fontsize=8)
        ax.set_xlabel("controller order")
        ax.grid(True, alpha=0.3)
    axs[0][0].legend(fontsize=6)
    return save(fig, path)


def main(args):
    from ._io import write_rows as _write
    prob = problem_by_name(args.problem)
    rows = conservatism(prob, orders=args.orders, starts=args.starts, seed=args.seed,
                        maxiter=args.maxiter)
    path = _write(rows, args.out, "conservatism")
    plot(rows, path.with_suffix(""))
    print("wrote", path)
