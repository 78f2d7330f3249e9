r"""``nonsmooth.design_search``: the chain from a full-order start to the lowest order.

LMI full order → weighted reduction → fixed-order tune → order search, for any
:class:`h2hinf.Problem`:

1. *start*: a full-order controller (``start``, e.g. the verified :func:`lmi.synthesize`
   result, or :func:`h2hinf.riccati_h2` with ``decay``, whose movable poles are on the decay
   floor);
2. *reduction*: :func:`h2hinf.reduce_controller` (balanced truncation with the loop's
   stability weight) to the lowest order :math:`k_{min}` whose loop meets every goal and the
   tune's decay floor (every goal alone where no reduction meets the floor), so that the
   tune starts feasible;
3. *tune*: :func:`nonsmooth.tune` at :math:`k_{min}`, stopped by its stationarity test, by
   relative progress (``ftol``) or at the objective's ``target`` (a tune option), the budget
   a safeguard only;
4. *order search*: the last met design, reduced, starts the next lower order's tune: at the
   lowest order whose reduction is within ``_JUMP_TOL`` (10 %) of every constraint and of
   the floor, else one order down.  A step that fails is tried again from other starts
   (the same start with a larger budget, in its given coordinates, the designs of the
   higher orders and the full-order start, each reduced), ``n_jobs`` of them at a time; a
   failed jump goes on one order at a time.  The lowest order at which any start meets
   every requirement is the result;
5. *convergence*: where the chosen design's tune ended on its budget, it is tuned again from
   itself until a convergence test stops it (kept where it still meets every requirement).

A requirement beyond the problem's goals (a check against measured data, a sampled-loop
test) is ``accept``; a closed-form step after each tune (a flat direction the tuner does not
see, such as the actuator scaling of :func:`h2hinf.models.etlf_design.balance_actuators`) is ``polish``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf.typing import System

import time

import numpy as np

from h2hinf import (H2HinfError, Problem, SynthesisResult, balred, one_blas_thread,
                    reduce_controller)
from h2hinf.kernels import check_float, check_int

from ._tune import DEFAULT_MIN_DECAY, _UNSET, _decay_floor, _decay_floor_of, tune

__all__ = ["design_search"]


def _blocks_list(problem, blocks):
    return None if not problem.blocks else [np.asarray(blocks[b.name], float)
                                            for b in problem.blocks]


#: the order search jumps to the lowest order whose reduced start is within this (relative) of
#: every constraint's bound and of the decay floor
_JUMP_TOL = 0.1


def _tune_task(problem, k, K0, blocks, budget, realization, seed, ftol, tune_options, polish,
               accept):
    """One tune of the search with its polish and its requirements: ``(result, met, s)``."""
    tk = time.perf_counter()
    r = tune(problem, order=k, start=K0, seed=seed, maxiter=budget, ftol=ftol,
             block_start=blocks or None, **{"realization": realization, **tune_options})
    if r.goals_met and polish is not None:
        r = polish(r)
    met = bool(r.success) and (accept is None or bool(accept(r.K, _blocks_list(problem, r.blocks))))
    return r, met, time.perf_counter() - tk


def _one_thread_task(args):
    with one_blas_thread():
        return _tune_task(*args)


def _parallel(tasks):
    """The tasks in ``len(tasks)`` loky processes, results in order."""
    from joblib import Parallel, delayed
    return Parallel(n_jobs=len(tasks), backend="loky")(delayed(_one_thread_task)(t) for t in tasks)


def design_search(problem: Problem, start: System | SynthesisResult, *, order: int | None = None,
                  maxiter: int = 200, search_maxiter: int = 40, ftol: float = 1e-3, retry: int = 3,
                  climb: int = 3, skip: int = 1, margin: bool = False, seed: int = 0,
                  accept: Callable[[System, Any], bool] | None = None,
                  polish: Callable[[SynthesisResult], SynthesisResult] | None = None,
                  progress: Callable[[str], Any] | None = None, n_jobs: int = 1,
                  **tune_options: Any) -> SynthesisResult:
    r"""The lowest-order controller meeting every requirement, from a full-order start.

    Parameters
    ----------
    problem : h2hinf.Problem
        Plant, goals and tunable blocks.
    start : control.StateSpace or h2hinf.SynthesisResult
        The full-order start (a result's ``blocks`` start the blocks), typically
        ``lmi.synthesize(problem)`` (the library's LMI baseline; ``nonsmooth`` does not
        import ``lmi``, so the caller passes its result).
    order : int, optional
        Search no lower than this order (and tune at it when it is above
        :math:`k_{min}`).  Default: as low as the requirements allow.
    maxiter : int
        Iteration safeguard of the final tune at the chosen order (which normally ends on
        its stationarity or relative-progress test first).
    search_maxiter : int
        Iterations of each tune of the order search (it needs a design that meets every
        requirement at each order, not an optimum; a failed step is retried from the same
        start with twice as many).
    ftol : float
        Relative-progress test of each tune: stop when the objective fell by at most
        ``ftol`` (relative) over the last 10 feasible steps.
    retry : int
        Other starts tried when an order fails (at most this many): the same start with
        twice the budget, the same start in its given coordinates (twice the budget too),
        the higher orders' designs and the full-order start reduced.
    climb : int
        Where no start meets every requirement at :math:`k_{min}`, the full-order start
        reduced to each of up to ``climb`` higher orders is tried, and the search goes down
        from the first that does.
    skip : int
        Orders below a failed one still tried (from the lowest met design, reduced) before
        the search ends: an order at which no start meets every requirement does not prove
        that none below does.
    margin : bool
        With a ``target`` (a tune option): the chosen design is tuned once more with
        ``tune(margin=True)`` — the objective held at or below its target, the smallest
        relative margin of every requirement maximised to convergence — and kept where it
        meets every requirement.  The search's tunes stop at the target, at a point that
        depends on the path that reached it; this last stage's optimum does not, and its
        status is a convergence test's.
    seed : int
        Seed passed to :func:`nonsmooth.tune` (the search itself is deterministic).
    accept : callable, optional
        ``accept(K, blocks) -> bool``: a requirement beyond the goals, checked on each
        design that meets the goals (default: the goals only).
    polish : callable, optional
        ``polish(result) -> result``: applied to each tune's result that meets the goals.
    progress : callable, optional
        ``progress(str)`` receives one line per stage (e.g. ``print``).
    n_jobs : int
        The other starts of a failed order run in that many processes (joblib's loky
        backend, one BLAS thread each).  The design does not depend on it: the first start
        in the list above that meets every requirement is taken either way.  ``accept``
        and ``polish`` then run in the workers (closures are sent with cloudpickle).
    **tune_options
        Passed to :func:`nonsmooth.tune` (``min_decay``, ``tol``, ``structure`` ...;
        ``realization`` defaults to ``"modal"`` here: each start is tuned in its modal
        coordinates).

    Returns
    -------
    h2hinf.SynthesisResult
        ``K``, ``blocks``, ``values``, ``order``, ``success`` (every requirement met by the
        returned design), ``status`` and ``message`` of the final tune, ``convergence`` and
        ``stationarity`` (its stop test and measure), ``k_min`` (the lowest order whose
        reduced start meets every goal and the decay floor) and ``K_start`` (that reduced start), ``orders`` (one
        record per tune: order, start,
        status, convergence, values, iterations, seconds, requirements met), ``tune``
        (the final tune's result), ``K_full`` and ``start_source``, ``times``.

    Examples
    --------
    >>> import lmi, nonsmooth
    >>> from h2hinf.models import third_order_mixed
    >>> problem, P = third_order_mixed()
    >>> s = nonsmooth.design_search(problem, lmi.synthesize(problem))
    >>> s.success, s.order, s.k_min
    (True, 1, 1)

    Raises
    ------
    H2HinfError
        ``start`` is missing, or not a controller of the problem.
    """
    if not isinstance(problem, Problem):
        raise H2HinfError(f"design_search takes an h2hinf.Problem; got {type(problem).__name__}")
    opts = dict(order=check_int(order, "order", low=1, allow_none=True),
                maxiter=check_int(maxiter, "maxiter", low=1),
                search_maxiter=check_int(search_maxiter, "search_maxiter", low=1),
                retry=check_int(retry, "retry", low=0), climb=check_int(climb, "climb", low=0),
                skip=check_int(skip, "skip", low=0), n_jobs=check_int(n_jobs, "n_jobs", low=1),
                ftol=check_float(ftol, "ftol", low=0.0), seed=seed, accept=accept,
                polish=polish, say=progress or (lambda s: None))
    if margin and tune_options.get("target") is None:
        raise H2HinfError("design_search(margin=True) holds the objective at its target: give "
                          "target=... (a tune option)")
    if start is None:
        raise H2HinfError("design_search needs a full-order start: pass start=lmi.synthesize("
                          "problem) (verified), a Riccati controller, or any stabilising "
                          "controller")
    search = _Search(problem, start, tune_options, **opts)
    t0 = time.perf_counter()
    search.lowest_admissible_reduction()
    search.times["start"] = time.perf_counter() - t0
    search.say_reduction()
    t0 = time.perf_counter()
    k, rk, met = search.first_order()
    search.descend(k, rk, met)
    korder, res, good = search.chosen()
    res = search.finished(korder, res, good, margin)
    search.times["tune"] = time.perf_counter() - t0
    return search.result(korder, res, bool(good))


class _Search:
    """The state and the steps of :func:`design_search` (stages 2–5 of the module's list):
    the problem, the full-order start, the decay floor, the tunes' records and the chain of
    ``(order, result, met)`` of the order search."""

    def __init__(self, problem, start, tune_options, *, order, maxiter, search_maxiter, retry,
                 climb, skip, n_jobs, ftol, seed, accept, polish, say):
        self.problem, self.order, self.maxiter = problem, order, maxiter
        self.search_maxiter, self.retry, self.climb, self.skip = search_maxiter, retry, climb, skip
        self.n_jobs, self.ftol, self.seed, self.accept, self.polish = n_jobs, ftol, seed, accept, polish
        self.say, self.times, self.records, self.chain = say, {}, [], []
        self.source = "given"
        if isinstance(start, SynthesisResult) and "attempts" in start and start.get("success"):
            self.source = "lmi"
        if isinstance(start, SynthesisResult):
            blocks0, self.K_full = start.get("blocks") or {}, start.K
        else:
            blocks0, self.K_full = {}, start
        blocks_full = [np.asarray(blocks0.get(b.name, b.initial), float) for b in problem.blocks]
        self.bv = blocks_full or None
        self.P0 = problem.with_blocks(blocks_full) if problem.blocks else problem
        # the tune's decay floor (its min_decay and the problem's own region, the stricter);
        # the deprecated max_abscissa is converted once, here
        a = _decay_floor_of(tune_options.pop("min_decay", DEFAULT_MIN_DECAY),
                            tune_options.pop("max_abscissa", _UNSET), "design_search")
        tune_options["min_decay"] = None if a is None else -a
        self.tune_options = tune_options
        self.floor = _decay_floor(problem, a)
        self.top = None                 # the order the downward search starts from

    # -- stage 2: the reduction ------------------------------------------------------------
    def reduced(self, K, blocks, k):
        try:
            return reduce_controller(self.problem, K, k, block_values=blocks or None)
        except H2HinfError:
            return None

    def admissible(self, ev):
        # every goal met and every movable pole on the floor: a tune from it starts feasible
        return ev["feasible"] and (self.floor is None or ev["abscissa"] <= self.floor)

    def near(self, ev):
        # stable, each constraint within _JUMP_TOL of its bound and the poles within _JUMP_TOL
        # of the floor: a start a tune repairs in a few steps
        if not ev["stable"] or not np.isfinite(ev["values"][0]):
            return False
        ok = all(ev["values"][j] <= (1 + _JUMP_TOL) * g.bound
                 for j, g in enumerate(self.problem.goals) if j > 0)
        return ok and (self.floor is None or ev["abscissa"] <= (1 - _JUMP_TOL) * self.floor)

    def lowest_admissible_reduction(self):
        """``k_min`` and ``K_start``: the lowest order whose weighted truncation meets every
        goal and the floor (every goal alone where none meets the floor; else full order)."""
        K_full, bv = self.K_full, self.bv
        k_min = K_start = None
        self.on_floor = False
        first_goals = None               # the lowest order meeting the goals, the floor aside
        for k in range(1, K_full.nstates + 1):
            Kr = self.reduced(K_full, bv, k)
            if Kr is None:
                continue
            ev = self.P0.evaluate(Kr)
            if ev["feasible"] and first_goals is None:
                first_goals = (k, Kr)
            if self.admissible(ev):
                k_min, K_start, self.on_floor = k, Kr, True
                break
        if k_min is None and first_goals is not None:
            k_min, K_start = first_goals
        if k_min is None:                       # no reduction meets every goal: the full order
            k_min = K_full.nstates
            K_start = self.reduced(K_full, bv, k_min)
            if K_start is None:
                K_start = balred(K_full, k_min)
        self.k_min, self.K_start, self.top = k_min, K_start, k_min

    def say_reduction(self):
        self.say(f"[reduce] full-order start ({self.K_full.nstates} states) reduced to "
                 f"{self.k_min}: the lowest order whose weighted truncation meets every goal"
                 + (" and the decay floor" if self.on_floor
                    else " (none meets the decay floor too)")
                 + f" ({self.times['start']:.1f} s)")

    # -- stage 3: one tune, recorded -------------------------------------------------------
    def record(self, k, label, budget, out):
        r, met, seconds = out
        self.records.append({"order": k, "start": label, "status": r.status,
                             "convergence": r.get("convergence"),
                             "stationarity": float(r.get("stationarity", np.nan)),
                             "values": [float(v) for v in r.values], "nit": int(r.nit),
                             "maxiter": budget, "seconds": seconds,
                             "requirements_met": met})
        self.say(f"[tune] order {k} from {label}: {r.status}"
                 + (f" ({r.convergence})" if r.get("convergence") else "")
                 + f", {r.nit} iterations, objective {r.values[0]:.4g}, every requirement met: "
                   f"{met} ({seconds:.1f} s)")
        return r, met

    def task(self, k, K0, blocks, budget, realization, options=None):
        return (self.problem, k, K0, blocks, budget, realization, self.seed, self.ftol,
                self.tune_options if options is None else options, self.polish, self.accept)

    def run(self, k, K0, blocks, budget, label, realization="modal", options=None):
        return self.record(k, label, budget,
                           _tune_task(*self.task(k, K0, blocks, budget, realization, options)))

    # -- stage 4: the order search ---------------------------------------------------------
    def alternatives(self, k, failed, K_k, bl_k):
        """Other starts of a failed order: the same start with a larger budget, the same start
        in its given coordinates, the higher orders' designs and the full-order start, each
        reduced to ``k`` (at most ``retry``)."""
        out, budget = [], self.search_maxiter
        if failed.status != "unstable" and failed.get("convergence") is None:
            # (a tune that stopped on its stationarity test ends there again)
            out.append((K_k, bl_k, 2 * budget, "the same start, a larger budget", "modal"))
        out.append((K_k, bl_k, 2 * budget, "the same start in its given coordinates", "given"))
        parents = [(r.K, _blocks_list(self.problem, r.blocks), kk)
                   for kk, r, m in reversed(self.chain) if m][1:]
        for Kp, blp, kk in parents:
            Kr = self.reduced(Kp, blp, k)
            if Kr is not None:
                out.append((Kr, blp, budget, f"the order-{kk} design reduced", "modal"))
        if k < self.top:
            Kr = self.reduced(self.K_full, self.bv, k)
            if Kr is not None:
                out.append((Kr, self.bv, budget, "the full-order start reduced", "modal"))
        return out[:self.retry]

    def attempt(self, k, K_k, bl_k, label):
        """The tune of order ``k`` from ``K_k``, and where it fails the alternatives in list
        order, ``n_jobs`` at a time: the first that meets every requirement is taken, as one
        at a time would (the outcome does not depend on ``n_jobs``)."""
        rk, met = self.run(k, K_k, bl_k, self.search_maxiter, label)
        if met:
            return rk, met
        alts = self.alternatives(k, rk, K_k, bl_k)
        for i in range(0, len(alts), self.n_jobs):
            batch = alts[i:i + self.n_jobs]
            tasks = [self.task(k, K_alt, bl_alt, budget, real)
                     for K_alt, bl_alt, budget, lab, real in batch]
            outs = _parallel(tasks) if len(tasks) > 1 else [_tune_task(*tasks[0])]
            for (K_alt, bl_alt, budget, lab, real), out in zip(batch, outs):
                r2, m2 = self.record(k, lab, budget, out)
                if m2:
                    return r2, m2
        return rk, met

    def first_order(self):
        """The first order: ``k_min``, or up to ``climb`` orders above it (the full-order
        start reduced to each) where no start at ``k_min`` meets every requirement."""
        k, K_k, label = self.k_min, self.K_start, "the reduced full-order start"
        self.first = None              # the k_min attempt: the result where nothing is met
        while True:
            rk, met = self.attempt(k, K_k, self.bv, label)
            self.first = self.first or (k, rk)
            if met or k >= min(self.K_full.nstates, self.k_min + self.climb):
                break
            k += 1
            K_k = self.reduced(self.K_full, self.bv, k)
            if K_k is None:
                break
            label, self.top = "the full-order start reduced", k
        self.chain.append((k, rk, met))
        return k, rk, met

    def descend(self, k, rk, met):
        """The order search: the lowest met design, reduced, starts each lower order's tune
        (a jump to the lowest order it reduces to near admissible, else one order down); an
        order at which no start meets every requirement does not end the search while fewer
        than ``skip`` orders in a row have failed (an order below may still be met)."""
        problem = self.problem
        last, fails, jump = (k, rk), 0, True
        floor_k = 1 if self.order is None else self.order
        while met and k > floor_k:
            kb, rb = last
            bl = _blocks_list(problem, rb.blocks)
            Pb = problem.with_blocks(bl) if problem.blocks else problem
            k_next, K_next, jumped = k - 1, None, False
            if jump and fails == 0:
                for kk in range(floor_k, k - 1):
                    Kr = self.reduced(rb.K, bl, kk)
                    if Kr is not None and self.near(Pb.evaluate(Kr)):
                        k_next, K_next, jumped = kk, Kr, True
                        break
            if K_next is None:
                K_next = self.reduced(rb.K, bl, k_next)
            if K_next is None:
                break
            k = k_next
            rk_, met_ = self.attempt(k, K_next, bl, f"the order-{kb} design reduced")
            self.chain.append((k, rk_, met_))
            if met_:
                last, fails, jump = (k, rk_), 0, True
            elif jumped:
                # a jump that failed: the orders between are still open, one at a time from
                # the last met design
                k, jump = kb, False
            else:
                fails += 1
                if fails > self.skip:
                    break
        if self.order is not None and self.order > self.top and self.chain[0][2]:
            r0_ = self.chain[0][1]
            rk, met = self.run(self.order, r0_.K, _blocks_list(problem, r0_.blocks),
                               self.search_maxiter, f"the order-{self.top} design padded")
            self.chain.append((self.order, rk, met))

    # -- stage 5: the chosen design, converged ---------------------------------------------
    def chosen(self):
        """``(order, result, good)``: the lowest met order (``order``'s where one is given),
        else the ``k_min`` attempt; ``good`` the met ``(order, result)`` of the chain."""
        good = [(kk, r) for kk, r, m in self.chain if m]
        if good:
            korder, res = min(good, key=lambda t: t[0]) if self.order is None else good[-1]
        else:
            korder, res = self.first
        return korder, res, good

    def finished(self, korder, res, good, margin):
        """The chosen design tuned to convergence: the margin phase (``margin``), or from
        itself where its tune ended on its budget; kept where it still meets every
        requirement (and, without ``margin``, is no worse)."""
        if not good:
            return res
        bl = _blocks_list(self.problem, res.blocks)
        if margin:
            r2, m2 = self.run(korder, res.K, bl, self.maxiter,
                              f"the order-{korder} design (margins)",
                              options={**self.tune_options, "margin": True})
            return r2 if m2 else res
        if res.get("convergence") is None:
            r2, m2 = self.run(korder, res.K, bl, self.maxiter,
                              f"the order-{korder} design (convergence)")
            if m2 and r2.values[0] <= res.values[0]:
                return r2
        return res

    def result(self, korder, res, success):
        return SynthesisResult(
            K=res.K, blocks=res.blocks, values=res.values, order=korder, success=success,
            status=res.status,
            message=(f"order {korder}: " + res.message) if success else
                    (f"no order met every requirement (the order-{korder} design: "
                     f"{res.message})"),
            convergence=res.get("convergence"), stationarity=res.get("stationarity", np.nan),
            k_min=self.k_min, K_start=self.K_start, orders=self.records, tune=res,
            K_full=self.K_full, start_source=self.source, times=self.times, stable=res.stable)
