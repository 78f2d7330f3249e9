"""Result type and status vocabulary shared by ``lmi`` and ``nonsmooth``.

In the style of :class:`scipy.optimize.OptimizeResult`: a dict with
attribute access, open-ended so that each method can add its own fields
(certificates, histories, solver statistics) without changing a signature.
"""

from scipy.optimize import OptimizeResult

__all__ = [
    "SynthesisResult",
    "OPTIMAL",
    "OPTIMAL_INACCURATE",
    "INFEASIBLE",
    "INFEASIBLE_INACCURATE",
    "UNBOUNDED",
    "NUMERICAL_ERROR",
    "SOLVER_ERROR",
    "CONVERGED",
    "MAXITER",
    "STALLED",
    "UNSTABLE",
    "CONSTRAINTS_VIOLATED",
    "UNVERIFIED",
    "SOLUTION_PRESENT",
]

#: The solver reached its optimality tolerances.
OPTIMAL = "optimal"
#: The solver stopped at reduced accuracy; the controller is still verified.
OPTIMAL_INACCURATE = "optimal_inaccurate"
#: The specification cannot be met (certified infeasible by the solver).
INFEASIBLE = "infeasible"
#: The solver suspects infeasibility but could not prove it (no certificate either way).
INFEASIBLE_INACCURATE = "infeasible_inaccurate"
#: The problem is unbounded (should not happen for well-posed goals).
UNBOUNDED = "unbounded"
#: The solver failed numerically; no certificate.
NUMERICAL_ERROR = "numerical_error"
#: The solver raised an error.
SOLVER_ERROR = "solver_error"
#: Non-smooth optimiser: stationarity test satisfied.
CONVERGED = "converged"
#: Non-smooth optimiser: iteration limit reached.
MAXITER = "maxiter"
#: Non-smooth optimiser: no progress in the line search.
STALLED = "stalled"
#: No stabilising controller was found / the returned loop is unstable.
UNSTABLE = "unstable"
#: A controller exists but violates at least one hard constraint.
CONSTRAINTS_VIOLATED = "constraints_violated"

#: The solver claimed a bound that the returned controller does not achieve.
UNVERIFIED = "unverified"

#: Statuses for which ``result.K`` holds a controller.
SOLUTION_PRESENT = frozenset(
    {OPTIMAL, OPTIMAL_INACCURATE, CONVERGED, MAXITER, STALLED, CONSTRAINTS_VIOLATED,
     UNVERIFIED}
)


class SynthesisResult(OptimizeResult):
    """Outcome of a synthesis or tuning run.

    Attributes
    ----------
    K : control.StateSpace or None
        The controller, for the feedback law ``u = K y``.
    values : list of float
        Achieved value of every goal (objective first, then constraints),
        recomputed from the closed loop ``lft(P, K)`` with the library's own
        norms, never copied from a solver.
    bounds : list of float
        Per-goal bounds certified by the method (LMI), where it has them.
    certificate : str
        :func:`lmi.synthesize`: what certifies ``bounds[0]``: ``"lmi"`` (the LMI's own
        optimum, its controller at or below it), or ``"analysis"`` (the LMI's controller
        missed the LMI's bound — a reconstruction at ``I - XY`` nearly singular — but is
        stable and meets every constraint: the bound is its value recomputed with the
        library's norms, times ``1 + 1e-6``; the LMI's own bound is in ``lmi_bound``).
    success : bool
        True when a stabilising controller meeting every constraint was
        found and the method ended normally.
    status : str
        One of the module-level status constants (table below).
    message : str
        A human-readable account of the outcome, naming the goal at fault.
    stable : bool
        Closed-loop stability of ``lft(P, K)``, checked from its poles.
    convergence : str or None
        :func:`nonsmooth.tune` and :func:`nonsmooth.design_search`: which test stopped the returned start: ``"stationary"`` (the tangent program's
        predicted decrease below ``tol``), ``"relative_progress"`` (the objective fell by at
        most ``ftol`` over 10 feasible steps), ``"accuracy"`` (an H∞ objective fell by less
        than its values' accuracy, 2e-8 relative, over 30 feasible steps), ``"target"`` (every constraint met with the
        objective at or below ``target``), ``"stop"``; ``None``: the budget or a stall.
    stationarity : float
        The last predicted decrease of the tangent program (0 at a stationary point).
    nit : int
        Iterations over all starts (a start's feasibility phase included).
    starts : list of dict
        Per start: ``start``, ``status``, ``message``, ``f`` (objective), ``cmax`` (the worst
        constraint, relative: ``value / bound − 1``, ≤ 0 when met), ``nit``, ``history``
        (``(f, cmax)`` of each accepted iterate), ``seconds``, ``convergence``,
        ``stationarity``, ``feasibility_phase`` (``None``, or ``nit``, ``cmax``, ``status`` of
        the phase that first minimised the worst violation of a start that violated one),
        ``worst_share`` (``tune(margin=True)``: the minimised
        ``max(f / target, value_j / bound_j)``, ≤ 1 when every requirement is met).
    best_start, blocks, abscissa, fixed_poles, goals_met, order
        The winning start's label, the tuned plant blocks (name → values), the largest real
        part of the movable closed-loop poles, the fixed modes, every goal met (the pole
        constraint aside), the controller order.
    k_min, orders, K_start, K_full, tune, times
        :func:`nonsmooth.design_search` only: the lowest order whose reduced start meets
        every goal and the decay floor, one record per tune of the search, that start, the
        full-order start, the final tune's result, the stages' times.

    Notes
    -----
    The statuses:

    ============================  ==========================================================
    ``optimal``                   LMI: the solver met its tolerances (the controller verified)
    ``optimal_inaccurate``        LMI: reduced accuracy, the controller still verified
    ``infeasible``                LMI: the specification certified impossible
    ``infeasible_inaccurate``     LMI: infeasibility suspected, not proved
    ``numerical_error``,          LMI: the solver failed; no certificate
    ``solver_error``
    ``unverified``                LMI: a bound the returned controller does not achieve
    ``converged``                 tune: a convergence test stopped it (``convergence``)
    ``maxiter``                   tune: the iteration budget ended it (``success`` may still be
                                  True: every constraint met, not converged)
    ``stalled``                   tune: the line search found no decrease, or the tangent
                                  program predicted an increase along its own step
    ``constraints_violated``      a controller, but a hard constraint or the pole region missed
                                  (the message names it, with value and bound)
    ``unstable``                  no stabilising controller found
    ============================  ==========================================================
    """

    # ``values`` would otherwise resolve to ``dict.values``: expose the field.
    @property
    def values(self):
        return self["values"]

    def __repr__(self):
        def show(v):
            # plain numbers, not numpy's np.float64(...) reprs
            if isinstance(v, (list, tuple)):
                return "[" + ", ".join(show(x) for x in v) + "]"
            try:
                import numpy as np
                if isinstance(v, np.ndarray):
                    return show(v.tolist())
                if isinstance(v, np.generic):
                    return repr(v.item())
            except ImportError:             # pragma: no cover
                pass
            return repr(v)
        keys = [k for k in ("success", "status", "message", "values", "bounds") if k in self]
        body = ", ".join(f"{k}={show(self[k])}" for k in keys)
        return f"SynthesisResult({body}, ...)"
