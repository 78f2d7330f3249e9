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
    success : bool
        True when a stabilising controller meeting every constraint was
        found and the method ended normally.
    status : str
        One of the module-level status constants.
    message : str
        A human-readable account of the outcome, naming the goal at fault.
    stable : bool
        Closed-loop stability of ``lft(P, K)``, checked from its poles.
    """

    # ``values`` would otherwise resolve to ``dict.values``: expose the field.
    @property
    def values(self):
        return self["values"]

    def __repr__(self):
        keys = [k for k in ("success", "status", "message", "values", "bounds") if k in self]
        body = ", ".join(f"{k}={self[k]!r}" for k in keys)
        return f"SynthesisResult({body}, ...)"
