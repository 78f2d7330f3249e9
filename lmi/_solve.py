"""One CVXPY solve for every SDP of the package, and its status in the library's vocabulary."""

import time
import warnings

import cvxpy as cp

from h2hinf import (INFEASIBLE, INFEASIBLE_INACCURATE, NUMERICAL_ERROR, OPTIMAL,
                    OPTIMAL_INACCURATE, SOLVER_ERROR, UNBOUNDED, ArgumentError)

__all__ = ["DENSE_DEFAULTS", "SOLVER_DEFAULTS", "SOLVER_STATUS", "solve"]

#: CVXPY's solver statuses in the library's vocabulary (h2hinf's status constants);
#: any other status (``solver_error``, ``user_limit``, …) is ``NUMERICAL_ERROR``
SOLVER_STATUS = {
    cp.OPTIMAL: OPTIMAL,
    cp.OPTIMAL_INACCURATE: OPTIMAL_INACCURATE,
    cp.INFEASIBLE: INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: INFEASIBLE_INACCURATE,
    cp.UNBOUNDED: UNBOUNDED,
    cp.UNBOUNDED_INACCURATE: UNBOUNDED,
}


#: options every SDP of the package is solved with, per solver, unless the caller sets them:
#: Clarabel's KKT solver on one thread (no thread contention beside other work; the
#: cost-growth study, docs/studies.rst, measures it against the default)
SOLVER_DEFAULTS = {"CLARABEL": {"max_threads": 1}}
#: and, for the synthesis LMIs, whose blocks are dense: no chordal decomposition (it splits
#: them into overlapping cliques that cost more than they save; the sparse FI/FC bound
#: SDPs keep it: without it, COMPleib CSE1's full-control bound ends optimal_inaccurate),
#: and Clarabel's supernodal factorisation (faer) where the installed Clarabel has it
#: (:func:`dense_defaults`): a seeded 40-state plant's full-order H∞ LMI in 14 s against
#: 127 s with QDLDL, the same bound to 5e-12 (``direct_solve_method="qdldl"`` gives it back)
DENSE_DEFAULTS = {"CLARABEL": {"chordal_decomposition_enable": False}}

_FAER = None


def _has_faer():
    """True when the installed Clarabel accepts ``direct_solve_method="faer"`` (a 1-variable
    LP, once; builds without the faer feature reject the setting)."""
    global _FAER
    if _FAER is None:
        try:
            import clarabel
            import numpy as np
            import scipy.sparse as sp
            s = clarabel.DefaultSettings()
            s.verbose, s.direct_solve_method = False, "faer"
            clarabel.DefaultSolver(sp.csc_matrix((1, 1)), np.ones(1), sp.csc_matrix(-np.ones((1, 1))),
                                   np.zeros(1), [clarabel.NonnegativeConeT(1)], s).solve()
            _FAER = True
        except Exception:                        # an older or a faer-less build
            _FAER = False
    return _FAER


def dense_defaults(key):
    """:data:`DENSE_DEFAULTS` of solver ``key``, with faer for Clarabel where it is there."""
    out = dict(DENSE_DEFAULTS.get(key, {}))
    if key == "CLARABEL" and _has_faer():
        out["direct_solve_method"] = "faer"
    return out


def solve(prob, solver, options=None, verbose=False, dense=False):
    """Solve the CVXPY problem ``prob``: ``(status, raw, seconds)``.

    ``status`` is one of h2hinf's constants (:data:`SOLVER_STATUS`; ``SOLVER_ERROR``
    when the solver raised), ``raw`` what the solver said (CVXPY's status, or the
    error's text).  CVXPY's "Solution may be inaccurate" warning is silenced: the
    status says it.  A solver option the solver does not know is an ``ArgumentError``.
    ``options`` extend :data:`SOLVER_DEFAULTS` (and, ``dense``, :func:`dense_defaults`)
    for that solver and take precedence.
    """
    key = str(solver).upper()
    options = {**SOLVER_DEFAULTS.get(key, {}), **(dense_defaults(key) if dense else {}),
               **(options or {})}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, verbose=verbose, **options)
        status, raw = SOLVER_STATUS.get(prob.status, NUMERICAL_ERROR), prob.status
    except TypeError as exc:          # an option the solver does not know
        raise ArgumentError(f"solver_options {sorted(options)} rejected by {solver}: {exc}; "
                            "see the solver's settings") from None
    except cp.error.SolverError as exc:
        status, raw = SOLVER_ERROR, f"SolverError: {exc}"
    return status, raw, time.perf_counter() - t0
