"""Building blocks for method authors (as ``scipy.linalg.lapack`` beside ``scipy.linalg``).

What :mod:`lmi`, :mod:`nonsmooth` and :mod:`compare` are built on, public for those who write
a synthesis or tuning method of their own on :class:`h2hinf.Problem`; a user of the methods
does not need them (the user API is :mod:`h2hinf`'s namespace).

* norm internals: :class:`PreparedSystem` (a balanced system, Hessenberg-reduced above 24
  states, for many frequency responses and level sets), :func:`h2_gramians` and :class:`H2Info` (the H2 norm
  with the Gramians its gradient needs), :func:`hinf_peaks_reusing` (the peaks of a level-set
  iteration, reusing the last call's), :func:`hinf_level_decision` (``‖G‖∞ ≤ γ``? without the
  norm);
* stability predicates on matrices and spectra: :func:`is_hurwitz`, :func:`stable_eigs` (the
  user's predicate on a system is :func:`h2hinf.is_stable`);
* linear fractional pieces: :func:`static_lft`, :func:`augment`, :func:`channel_matrices`;
* the stabilising solutions of the two H2 Riccati equations, :func:`h2_riccati_solutions`
  (the user's H2 design is :func:`h2hinf.riccati_h2`);
* argument checks with the library's errors: :func:`check_float`, :func:`check_int`.
"""

from ._lft import augment, channel_matrices, static_lft
from ._norms import H2Info, PreparedSystem, h2_gramians, hinf_level_decision, hinf_peaks_reusing
from ._riccati import h2_riccati_solutions
from ._stability import is_hurwitz, stable_eigs
from ._validate import check_float, check_int

__all__ = ["PreparedSystem", "H2Info", "h2_gramians", "hinf_peaks_reusing",
           "hinf_level_decision", "is_hurwitz", "stable_eigs", "static_lft", "augment",
           "channel_matrices", "h2_riccati_solutions", "check_float", "check_int"]
