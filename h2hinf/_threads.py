"""One BLAS thread for the small dense kernels (issue 36).

On matrices of a few hundred rows OpenBLAS's threads cost more than they give, and beside
a second busy process (a parallel study, the test suite, a notebook) they spin against each
other: one ``hinfnorm`` at n = 60 took 0.4–2 s instead of 25 ms.  The norms and the tuner
run their kernels under :func:`one_blas_thread`, which limits the BLAS to one thread for
systems up to :data:`SMALL` states and leaves larger ones to the machine's setting.
"""

from __future__ import annotations

from typing import Any

import contextlib

__all__ = ["one_blas_thread", "SMALL"]

#: systems up to this many states run their dense kernels on one BLAS thread
SMALL = 200

_controller = None


def _get_controller():
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
            import scipy.linalg  # noqa: F401  (its BLAS loaded before the snapshot)
            _controller = ThreadpoolController()
        except Exception:                      # pragma: no cover - threadpoolctl unusable
            _controller = False
    return _controller


def one_blas_thread(n: int | None = None) -> Any:
    """Context manager: one BLAS thread while working on an ``n``-state system.

    Parameters
    ----------
    n : int, optional
        The system's order: a no-op for ``n > SMALL`` (200), where the BLAS's threads pay;
        ``None``: always one thread.  Also a no-op where threadpoolctl cannot act.

    Returns
    -------
    contextlib.AbstractContextManager
        Use as ``with one_blas_thread(n): ...``.

    Examples
    --------
    >>> import control as ct
    >>> from h2hinf import hinfnorm, one_blas_thread
    >>> with one_blas_thread():                 # e.g. around a loop of many small norms
    ...     g = [round(hinfnorm(ct.tf([1], [1, a]))[0], 6) for a in (1.0, 2.0)]
    >>> g
    [1.0, 0.5]
    """
    c = _get_controller()
    if not c or (n is not None and n > SMALL):
        return contextlib.nullcontext()
    return c.limit(limits=1, user_api="blas")
