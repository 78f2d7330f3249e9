"""Dolan–Moré performance profiles.

For problems ``p`` and methods ``m`` with costs ``t[p, m]`` (a value to
minimise — an achieved norm, a run time; ``inf`` or ``None`` for a failure),
the performance ratio is ``r[p, m] = t[p, m] / min_m t[p, m]`` and the profile
of method ``m`` is

.. math:: \\rho_m(\\tau) = \\frac{1}{n_p} \\, \\#\\{p : r_{p,m} \\le \\tau\\}, \\qquad \\tau \\ge 1

(Dolan & Moré, Math. Program. 91, 2002): ``ρ_m(1)`` is the fraction of
problems on which ``m`` is best, ``lim ρ_m(τ)`` the fraction it solves.
Problems that no method solves are left out.
"""

import numpy as np


def performance_ratios(costs):
    """``r[p, m]`` from a ``(problems, methods)`` array of costs (``nan``/``None`` = failed)."""
    t = np.array([[np.inf if c is None else float(c) for c in row] for row in costs], float)
    t[~np.isfinite(t)] = np.inf
    best = t.min(axis=1)
    keep = np.isfinite(best)
    t, best = t[keep], best[keep]
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(np.isfinite(t), t / best[:, None], np.inf)
    r[(t == 0) & (best[:, None] == 0)] = 1.0
    return r


def performance_profile(costs, taus=None):
    """``(taus, rho)`` with ``rho[k, m] = ρ_m(taus[k])`` (see the module docstring)."""
    r = performance_ratios(costs)
    if taus is None:
        finite = r[np.isfinite(r)]
        top = max(2.0, float(finite.max()) * 1.05) if finite.size else 2.0
        taus = np.unique(np.concatenate([[1.0], np.sort(finite), [top]]))
    taus = np.asarray(taus, float)
    rho = (r[None, :, :] <= taus[:, None, None]).mean(axis=1) if r.shape[0] else \
        np.zeros((taus.size, np.shape(costs)[1] if len(costs) else 0))
    return taus, rho


def plot_profile(ax, costs, methods, title=None):
    """Draw the profiles of ``methods`` (columns of ``costs``) as step curves on ``ax``."""
    taus, rho = performance_profile(costs)
    for m, name in enumerate(methods):
        ax.step(taus, rho[:, m], where="post", label=name)
    ax.set_xscale("log")
    ax.set_xlabel("τ (ratio to the best method)")
    ax.set_ylabel("fraction of problems with ratio ≤ τ")
    ax.set_ylim(0, 1.02)
    ax.grid(True, which="both", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
