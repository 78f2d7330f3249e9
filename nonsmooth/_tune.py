"""``nonsmooth.tune``: fixed-order / structured controllers and tunable blocks."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:   # names of the annotations only (no import cycle at run time)
    from h2hinf.typing import ArrayLike, System

import multiprocessing
import os
import sys
import time
import warnings

import control as ct
import numpy as np
import scipy.linalg as sla

from h2hinf import (CONSTRAINTS_VIOLATED, CONVERGED, MAXITER, STALLED, UNSTABLE, ArgumentError,
                    DimensionError, GoalError, H2HinfError, Hinf, IllPosedError,
                    NotStabilizableError, Problem, SynthesisResult, UnsupportedSystemError, balred,
                    controller_matrices, freqresp, one_blas_thread)

from h2hinf.kernels import check_float, check_int, stable_eigs

from ._closedloop import ClosedLoopMap, Structure
from ._goals import HINF_TOL, level_decision, proved_above
from ._optimizer import Evaluation, progress_descent
from ._pid import PIDF

__all__ = ["tune"]

_STATUS = {"converged": CONVERGED, "maxiter": MAXITER, "stalled": STALLED,
           "unstable_start": UNSTABLE}


#: Constraints are imposed at (1 - _CMARGIN)·bound so that the optimiser, which
#: reaches active constraints from either side within its tolerance, ends
#: strictly feasible.
_CMARGIN = 1e-6


def _value_limit(j, goal, f_max, c_max):
    """The largest value of goal ``j`` that passes the Armijo test ``reject = (f_max, c_max)``:
    ``f_max`` for the objective (j = 0), ``(1 + c_max)·(1 - _CMARGIN)·bound`` for a
    constraint, whose normalised value is ``c_j = value / ((1 - _CMARGIN)·bound) - 1``."""
    return f_max if j == 0 else goal.bound * (1 - _CMARGIN) * (1.0 + c_max)


def _damping_phi(zmin):
    """``φ = ζ_min − ζ(λ) = ζ_min + Re λ/|λ|`` and its partials (``ζ = 1`` at λ = 0)."""
    def phi(lam):
        x, y = lam.real, lam.imag
        r = np.abs(lam)
        ok = r > 0
        rs = np.where(ok, r, 1.0)
        val = np.where(ok, zmin + x / rs, zmin - 1.0)
        return val, np.where(ok, y * y / rs ** 3, 0.0), np.where(ok, -x * y / rs ** 3, 0.0)
    return phi


def _frequency_phi(wmax):
    """``φ = |λ|/ω_max − 1`` and its partials."""
    def phi(lam):
        r = np.abs(lam)
        rs = np.where(r > 0, r, 1.0)
        return (r / wmax - 1.0, np.where(r > 0, lam.real / (rs * wmax), 0.0),
                np.where(r > 0, lam.imag / (rs * wmax), 0.0))
    return phi


def _decay_phi(alpha):
    """``φ = Re λ/α + 1`` (≤ 0 ⇔ Re λ ≤ −α) and its partials."""
    def phi(lam):
        return lam.real / alpha + 1.0, np.full(lam.size, 1.0 / alpha), np.zeros(lam.size)
    return phi


def _pole_constraints(poles, decay=False):
    """The damping and frequency parts of an :class:`h2hinf.Poles` as ``[(name, φ)]``
    (the closed loop's decay rate is the abscissa constraint; ``decay=True`` adds it, for
    the controller's poles)."""
    out = []
    if decay and poles is not None and poles.min_decay > 0:
        out.append(("min_decay", _decay_phi(poles.min_decay)))
    if poles is not None and poles.min_damping > 0:
        out.append(("min_damping", _damping_phi(poles.min_damping)))
    if poles is not None and np.isfinite(poles.max_frequency):
        out.append(("max_frequency", _frequency_phi(poles.max_frequency)))
    return out


class _GoalEvaluator:
    """Evaluation of the problem's goals as the optimiser's f and c_j."""

    def __init__(self, cmap, eps_rel, max_abscissa):
        self.m, self.eps_rel, self.max_abscissa = cmap, eps_rel, max_abscissa
        self.goals = cmap.prob.goals
        self.pole_constraints = _pole_constraints(cmap.prob.poles)
        self.k_pole_constraints = _pole_constraints(cmap.prob.controller_poles, decay=True) \
            if cmap.k else []
        self.omegas = {}          # peak frequencies of each H∞ goal at the last pieces evaluation
        self._level = None        # (x bytes, {goal: level-set result}) of the last value-only call

    def stable_abscissa(self, cl):
        """``(a, stable)``: the abscissa of the movable poles (the pole constraints' poles,
        kept in ``_lam``) and the stability of the whole loop (fixed modes included)."""
        lam = np.linalg.eigvals(cl[0]) if cl[0].size else np.zeros(0)
        ok = stable_eigs(lam)
        if self.m.movable_projection is not None:
            lam = self.m.movable_poles(cl[0])
        self._lam = lam
        if lam.size == 0:
            return -np.inf, ok
        return float(np.max(lam.real)), ok

    def _lower_bound_exceeds(self, cl, reject):
        """True when σ_max at the current peaks already proves F(y) above the Armijo level.

        ``hinf_peaks(tol)`` returns γ with ``γ ≥ ‖G‖∞ / (1 + 2 tol)``; a sampled
        ``σ_max(G(jω)) > (1 + 1e-7) · limit`` therefore means the full evaluation
        would exceed ``limit`` too: the line search rejects the same points, sooner.
        """
        f_max, c_max = reject
        for j, g in enumerate(self.goals):
            om = self.omegas.get(j)
            if om and proved_above(g, self.m, j, cl, om, _value_limit(j, g, f_max, c_max)):
                return True
        return False

    def _decide(self, cl, a, reject, lam_k):
        """The Armijo test without the values: True when every goal is proved within
        ``reject = (f_max, c_max)`` (f ≤ f_max, c_j ≤ c_max), False when one is proved
        above, None when an H∞ goal is undecided (then the values are computed).

        An H∞ goal costs one Hamiltonian eigenproblem at its limit
        (:func:`h2hinf.kernels.hinf_level_decision`): below the limit ⇔ no imaginary
        eigenvalue, above it proved by σ_max > (1 + 1e-7)·limit at a sampled
        frequency — where the level-set value ``γ ≥ ‖G‖∞ / (1 + 2 tol)`` is above
        the limit too, so the decision is the one the values would give.  H2 goals
        and the abscissa bound are computed and compared as in the full path."""
        f_max, c_max = reject
        m = self.m
        valued = []                     # goals without a test cheaper than their value
        for j, g in enumerate(self.goals):
            d = level_decision(g, m, j, cl, _value_limit(j, g, f_max, c_max))
            if d is None:
                valued.append((j, g))
            elif d > 0:
                return False
            elif d == 0:
                return None
        for j, g in valued:
            v = m.goal_value(j, cl)
            if not np.isfinite(v):
                return False
            if (v > f_max) if j == 0 else (v / (g.bound * (1 - _CMARGIN)) - 1.0 > c_max):
                return False
        if self.max_abscissa is not None:
            if (a - self.max_abscissa) / abs(self.max_abscissa) > c_max:
                return False
        for _, phi in self.pole_constraints:
            if self._lam.size and float(np.max(phi(self._lam)[0])) > c_max:
                return False
        for _, phi in self.k_pole_constraints:
            if float(np.max(phi(lam_k)[0])) > c_max:
                return False
        return True

    def __call__(self, x, pieces, eps=None, reject=None):
        m = self.m
        eps_rel = self.eps_rel if eps is None else eps
        try:
            cl, aux = m.closed_loop(x)
        except (np.linalg.LinAlgError, IllPosedError):
            return Evaluation(False)
        if reject is not None and not pieces:
            try:
                if self._lower_bound_exceeds(cl, reject):
                    return Evaluation(True, rejected=True)
            except (np.linalg.LinAlgError, IllPosedError):
                pass                                  # (jωI - A) singular: the full path decides
        a, ok = self.stable_abscissa(cl)
        if not ok:
            return Evaluation(False)
        Ak = aux[2]["A"]
        # the controller's poles, once per point, where a value (not pieces) needs them
        lam_k = np.linalg.eigvals(Ak) if self.k_pole_constraints and not pieces else None
        if reject is not None and not pieces:
            verdict = self._decide(cl, a, reject, lam_k)
            if verdict is not None:
                return Evaluation(True, rejected=not verdict, accepted=verdict)
        c, cp = [], []
        # the line search evaluates a point without pieces and, if it accepts it, again with
        # pieces: the second call reuses the first's level-set results (same matrices)
        key = x.tobytes()
        known = self._level[1] if pieces and self._level is not None and self._level[0] == key \
            else {}
        level = {} if not pieces else None
        if pieces:
            f, fp = m.goal_pieces(0, cl, aux, active_rtol=eps_rel, known=known.get(0))
            fpieces = [(p.value, p.grad) for p in fp]
            self.omegas[0] = sorted({p.omega for p in fp if np.isfinite(p.omega)})[:4]
        else:
            f, fpieces = m.goal_value(0, cl, level=level), []
        if not np.isfinite(f):
            return Evaluation(False)
        for j, g in enumerate(self.goals[1:], start=1):
            if pieces:
                v, pj = m.goal_pieces(j, cl, aux, active_rtol=eps_rel, known=known.get(j))
                self.omegas[j] = sorted({p.omega for p in pj if np.isfinite(p.omega)})[:4]
                b = g.bound * (1 - _CMARGIN)
                cp.append([(p.value / b - 1.0, p.grad / b) for p in pj])
            else:
                v = m.goal_value(j, cl, level=level)
            if not np.isfinite(v):
                return Evaluation(False)
            c.append(v / (g.bound * (1 - _CMARGIN)) - 1.0)
        if level is not None:
            self._level = (key, level)
        if self.max_abscissa is not None:
            ref = abs(self.max_abscissa)
            c.append((a - self.max_abscissa) / ref)
            # far inside (c < -1) the pieces are never within the activity threshold (≤ 0.5)
            # of the top: skip the left/right eigenvectors
            if pieces and c[-1] >= -1.0:
                _, ap = m.abscissa_pieces(cl, aux, active_abs=eps_rel * ref)
                cp.append([((p.value - self.max_abscissa) / ref, p.grad / ref) for p in ap])
            elif pieces:
                cp.append([])
        for _, phi in self.pole_constraints:
            if not self._lam.size:
                continue
            if pieces:
                v, pp = m.pole_pieces(cl, aux, phi, active_abs=eps_rel)
                cp.append([(p.value, p.grad) for p in pp])
            else:
                v = float(np.max(phi(self._lam)[0]))
            c.append(v)
        for _, phi in self.k_pole_constraints:
            if pieces:
                v, pp = m.controller_pole_pieces(Ak, phi, active_abs=eps_rel)
                cp.append([(p.value, p.grad) for p in pp])
            else:
                v = float(np.max(phi(lam_k)[0]))
            c.append(v)
        return Evaluation(True, f, c, fpieces, cp)


class _FeasibilityPhase:
    """The worst constraint as the objective, no constraint: ``f = max_j c_j``.

    Phase 1 of a start that violates a constraint (systune's feasibility phase): the objective
    may rise freely while the violation falls, where the progress function would hold its rise
    to ``μ c(x)_+`` (ANR08) and stall next to the feasible set.  The line search's early
    decisions pass through: ``f ≤ f_max`` is every ``c_j ≤ f_max``.
    """

    def __init__(self, evaluate):
        self.evaluate = evaluate

    def __call__(self, x, pieces, eps=None, reject=None):
        E = self.evaluate(x, pieces, eps, None if reject is None else (np.inf, reject[0]))
        if not E.ok or E.rejected or E.accepted:
            return E
        if not E.c:
            return Evaluation(True, -np.inf)
        return Evaluation(True, float(max(E.c)), [],
                          [p for pj in E.c_pieces for p in pj] if pieces else [])


class _MarginPhase:
    r"""The worst share of a bound as the objective, no constraint (``tune(margin=True)``).

    .. math:: f_m(x) = \max\Big(\frac{f(x)}{f_t},\; 1 + c_1(x),\; \dots,\; 1 + c_m(x)\Big),

    with :math:`f_t` the objective's ``target`` and :math:`c_j` the normalised constraints
    (:math:`1 + c_j = v_j / b_j` for a goal, the pole constraints shifted alike): the
    objective becomes the constraint :math:`f \le f_t`, and the smallest relative margin of
    all of them is maximised.  Its minimiser is a property of the problem (the margins are
    equalised on the active set), not of the path that reached the feasible set, as a stop
    at the first point below :math:`f_t` is.  The line search's early decisions pass through:
    ``f_m ≤ f_max`` is ``f ≤ f_t f_max`` and every ``c_j ≤ f_max - 1``.
    """

    def __init__(self, evaluate, target):
        self.evaluate, self.target = evaluate, target

    def __call__(self, x, pieces, eps=None, reject=None):
        t = self.target
        E = self.evaluate(x, pieces, eps,
                          None if reject is None else (t * reject[0], reject[0] - 1.0))
        if not E.ok or E.rejected or E.accepted:
            return E
        f = max([E.f / t] + [1.0 + c for c in E.c])
        fp = ([(v / t, g / t) for v, g in E.f_pieces]
              + [(1.0 + v, g) for pj in E.c_pieces for v, g in pj]) if pieces else []
        return Evaluation(True, float(f), [], fp)


class _Progress:
    """``tune(verbose=...)``: one line per start's begin and end, one every k iterations."""

    def __init__(self, problems, floor, label):
        self.p, self.floor, self.label = problems[0], floor, label
        self.nmodels = len(problems)

    def worst(self, E):
        """The worst constraint as value against bound, with its goal's name."""
        if not E.c:
            return "no constraint"
        j = int(np.argmax(E.c))
        per = len(E.c) // self.nmodels
        jj, m = j % per, j // per
        pre = f"model {m}: " if self.nmodels > 1 else ""
        ng = len(self.p.goals) - 1
        if jj < ng:
            g = self.p.goals[jj + 1]
            v = (E.c[j] + 1.0) * g.bound * (1 - _CMARGIN)
            return f"{pre}{self.p.goal_label(jj + 1)} = {v:.5g} (bound {g.bound:.5g})"
        if jj == ng and self.floor is not None:
            a = self.floor + E.c[j] * abs(self.floor)
            return f"{pre}max Re of the movable poles = {a:.4g} (floor {self.floor:.4g})"
        return f"{pre}pole region, {E.c[j]:+.3g} (relative)"

    def begin(self, E):
        print(f"[tune] start {self.label}: objective {E.f:.6g}, worst "
              f"{self.worst(E)}", flush=True)

    @staticmethod
    def _every(every, line, offset=0):
        """A progress_descent callback printing ``line(i, E, t, stationarity)`` every
        ``every`` iterations (numbered from ``offset``)."""
        def cb(it, E, t, stat):
            if (it + offset) % every == 0:
                print(line(it + offset, E, t, stat), flush=True)
        return cb

    def feasibility(self, every):
        return self._every(every, lambda i, E, t, s: f"  feasibility {i:4d}: worst violation "
                                                     f"{E.f:+.3g} (relative), step {t:.2g}")

    def margin(self, every):
        return self._every(every, lambda i, E, t, s: f"  margin {i:4d}: worst share of a bound "
                                                     f"{E.f:.6g}, step {t:.2g}, stationarity "
                                                     f"{s:.2g}")

    def iteration(self, every, offset):
        return self._every(every, lambda i, E, t, s: f"  iteration {i:4d}: objective {E.f:.6g}, "
                                                     f"worst {self.worst(E)}, step "
                                                     f"{t:.2g}, stationarity {s:.2g}", offset)

    def end(self, E, status, nit, message):
        print(f"[tune] start {self.label}: {status} after {nit} iterations, objective "
              f"{E.f:.6g}, worst {self.worst(E)}; {message}", flush=True)


#: phase 1 ends this far inside every constraint (normalised: ``c_j ≤ -FEASIBILITY_MARGIN``)
FEASIBILITY_MARGIN = 1e-3


class _ModelSetEvaluator:
    """The goals of several models sharing x (one controller, one set of blocks).

    ``f = max_m f_m`` (the worst model's objective, systune's worst case over a model
    array) with the union of the models' objective pieces — a max of maxes is the max
    over all their pieces, so the tangent program sees every model at once; the
    constraints are every model's, concatenated.  A point is admissible when every
    model's loop is stable.
    """

    def __init__(self, evaluators):
        self.evs = evaluators

    def __call__(self, x, pieces, eps=None, reject=None):
        outs = []
        for e in self.evs:
            E = e(x, pieces, eps, reject)
            if not E.ok or E.rejected:
                return E
            outs.append(E)
        if all(E.accepted for E in outs):
            return Evaluation(True, accepted=True)
        # values are needed: the models the fast test accepted without them are computed
        outs = [e(x, pieces, eps, None) if E.accepted else E for e, E in zip(self.evs, outs)]
        for E in outs:
            if not E.ok:
                return E
        return Evaluation(True, max(E.f for E in outs), [c for E in outs for c in E.c],
                          [p for E in outs for p in E.f_pieces],
                          [p for E in outs for p in E.c_pieces])


def _abscissa_eval(cmaps):
    """The largest closed-loop spectral abscissa over the models, with its pieces."""
    def ev(x, pieces, eps=None, reject=None):
        cls = [m.closed_loop(x) for m in cmaps]
        a0 = [float(np.max(m.movable_poles(cl[0]).real, initial=-np.inf))
              for m, (cl, _) in zip(cmaps, cls)]
        if not pieces:
            return Evaluation(True, max(a0), [])
        fp = []
        for m, (cl, aux), a in zip(cmaps, cls, a0):
            _, ap = m.abscissa_pieces(cl, aux, active_abs=(eps or 1e-3) * max(1.0, abs(a)))
            fp.extend((p.value, p.grad) for p in ap)
        return Evaluation(True, max(a0), [], fp, [])
    return ev


def _inadmissible(cmaps, x):
    """Why a stabilised point is still not admissible: marginal poles, or an infinite goal."""
    for i, cmap in enumerate(cmaps):
        where = f"model {i}: " if len(cmaps) > 1 else ""
        cl, _ = cmap.closed_loop(x)
        lam = np.linalg.eigvals(cl[0]) if cl[0].size else np.zeros(0)
        a = float(np.max(lam.real)) if lam.size else -np.inf
        if a >= 0 or not stable_eigs(lam):
            return (f"{where}stabilisation reached the stability boundary only (spectral "
                    f"abscissa {a:.3g})")
        bad = [cmap.prob.goal_label(j) for j in range(len(cmap.prob.goals))
               if not np.isfinite(cmap.goal_value(j, cl))]
        if bad:
            return (f"{where}the loop is stable but {', '.join(bad)} is infinite (an H2 goal "
                    "with a closed-loop feedthrough D11 + D12·Dk·D21 ≠ 0)")
    return "a goal is infinite or a loop marginal at the stabilised point"


def _stabilise(cmaps, x, maxiter=200):
    """Minimise the largest closed-loop spectral abscissa until it is negative (HIFOO's phase 1)."""
    ev = _abscissa_eval(cmaps)
    E0 = ev(x, False)
    target = -1e-3 * max(1.0, abs(E0.f))
    out = progress_descent(ev, x, cmaps[0].lower, cmaps[0].upper, maxiter=maxiter, tol=1e-10,
                           f_ref=max(1.0, abs(E0.f)), stop=lambda E: E.f < target)
    return out["x"], out["E"].f < 0, out


def _reduced_start(K, order, nu, ny):
    """Start of the requested order from a controller (balanced truncation or padding)."""
    Ak, Bk, Ck, Dk = controller_matrices(K, nu, ny)
    n = Ak.shape[0]
    if n == order:
        return Ak, Bk, Ck, Dk
    if n > order:
        best = None
        for method in ("truncate", "matchdc"):
            try:
                r = balred((Ak, Bk, Ck, Dk), order, method=method)
            except UnsupportedSystemError:
                continue
            best = best or (np.asarray(r.A), np.asarray(r.B), np.asarray(r.C), np.asarray(r.D))
        if best is None:
            raise UnsupportedSystemError(
                f"the start controller has more unstable poles than order={order}")
        return best
    # pad with fast, weakly coupled stable states (C = 0, small B) to reach the order
    pad = order - n
    rho = max(1.0, np.max(np.abs(np.linalg.eigvals(Ak)))) if n else 1.0
    A2 = np.zeros((order, order))
    A2[:n, :n] = Ak
    A2[n:, n:] = -rho * np.eye(pad)
    B2 = np.vstack([Bk, 1e-3 * np.ones((pad, ny))])
    C2 = np.hstack([Ck, np.zeros((nu, pad))])
    return A2, B2, C2, Dk


def _modal_realization(Ak, Bk, Ck, Dk, max_cond=1e8):
    r"""The same controller in its real modal coordinates, each mode scaled so that its
    rows of ``B_K`` and columns of ``C_K`` have one norm.

    ``A_K = V \Lambda V^{-1}`` in real form: a 1×1 block per real pole, a 2×2 block
    ``[[σ, ω], [−ω, σ]]``-like per complex pair, so that a relative change of an entry moves
    a pole by as much (the eigenvalues of a normal matrix are perfectly conditioned) — in a
    balanced-truncation basis the entries span nine decades and a 1e-6 relative step of them
    doubled ‖W S‖∞.  The transfer function is unchanged.  Returned as given where ``V`` is
    singular or ill-conditioned (``cond > max_cond``: nearly defective poles).
    """
    A = np.asarray(Ak, float)
    n = A.shape[0]
    if n == 0:
        return Ak, Bk, Ck, Dk
    try:
        # the eigenvectors of the diagonally balanced A (a badly scaled basis is not a badly
        # conditioned eigenproblem), mapped back: A = Db Ab Db⁻¹, Ab = V Λ V⁻¹
        Ab, (db, _) = sla.matrix_balance(A, permute=False, separate=True)
        w, Vb = np.linalg.eig(Ab)
    except (np.linalg.LinAlgError, ValueError):
        return Ak, Bk, Ck, Dk
    if not np.all(np.isfinite(w)) or np.linalg.cond(Vb) > max_cond:
        return Ak, Bk, Ck, Dk
    V = db[:, None] * Vb
    # the real basis [Re v, Im v] of each pair, in which A T = T M exactly with
    # M = [[σ, ω], [−ω, σ]]; one column (and M = λ) per real pole
    cols, groups, Am, i = [], [], np.zeros((n, n)), 0
    while i < n:
        lam, k = w[i], len(cols)
        if abs(lam.imag) > 0:
            if i + 1 >= n or abs(w[i + 1] - np.conj(lam)) > 1e-9 * max(abs(lam), 1.0):
                return Ak, Bk, Ck, Dk            # (LAPACK returns conjugate pairs adjacent)
            cols += [V[:, i].real, V[:, i].imag]
            groups.append([k, k + 1])
            Am[k, k] = Am[k + 1, k + 1] = lam.real
            Am[k, k + 1], Am[k + 1, k] = lam.imag, -lam.imag
            i += 2
        else:
            cols.append(V[:, i].real)
            groups.append([k])
            Am[k, k] = lam.real
            i += 1
    T = np.array(cols).T
    Ti = np.linalg.inv(T)
    Bm, Cm = Ti @ np.asarray(Bk, float), np.asarray(Ck, float) @ T
    sc = np.ones(n)
    for g in groups:
        nb, nc = np.linalg.norm(Bm[g]), np.linalg.norm(Cm[:, g])
        if nb > 0 and nc > 0:
            sc[g] = np.sqrt(nb / nc)
    # z = S⁻¹ x̂ with S = diag(sc): A' = S⁻¹ A S, B' = S⁻¹ B, C' = C S, so that
    # ‖B'_g‖ = nb / sc = √(nb nc) = nc sc = ‖C'_g‖
    # (one factor per mode: the blocks of Am are unchanged)
    Bm = Bm / sc[:, None]
    Cm = Cm * sc[None, :]
    return Am, Bm, Cm, np.asarray(Dk, float)


def _block_gains(plant, omegas):
    """``(g11, g12, g21, g22)``: the largest σ̄ of the plant's blocks ``P_zw, P_zu, P_yw,
    P_yu`` over the frequencies ``omegas`` (:func:`h2hinf.freqresp`; points where
    ``jωI − A`` is singular are skipped; a static plant is its ``D``)."""
    pl = plant
    nw, nz = pl.B1.shape[1], pl.C1.shape[0]
    g = np.zeros(4)
    for w in (omegas if pl.A.shape[0] else [0.0]):
        try:
            G = freqresp((pl.A, pl.B, pl.C, pl.D), [w])[0]
        except (np.linalg.LinAlgError, ValueError):
            continue
        if not np.all(np.isfinite(G)):
            continue
        for i, M in enumerate((G[:nz, :nw], G[:nz, nw:], G[nz:, :nw], G[nz:, nw:])):
            if M.size:
                g[i] = max(g[i], np.linalg.norm(M, 2))
    return g


def _start_scale(plant):
    """The gain scale ``s`` of a random start (``D_K ~ s``, ``B_K C_K ~ s ρ``), from
    quantities every plant has.

    Where the controls reach the measurements (``B2``, ``C2`` non-zero) it is
    ``max(‖A‖, 1e-3) / (‖B2‖ ‖C2‖)``, a loop gain of order one at the plant's
    frequency scale ``‖A‖``.  Otherwise (a static plant, ``B2 = 0`` or ``C2 = 0``: a
    measured-disturbance feedforward, a loop closed only through ``D22``) the loop
    gain is ``1/σ̄(P_yu)`` sampled at ``ω ∈ {0.1ρ, ρ, 10ρ}``, or, where ``P_yu ≡ 0``
    (nothing loops back), the feedforward's scale ``σ̄(P_zw)/(σ̄(P_zu) σ̄(P_yw))`` — the
    size of ``K = −P_zu⁺ P_zw P_yw⁺`` that cancels the disturbance —, and 1 where
    neither exists.
    """
    A, B2, C2 = plant.A, plant.B2, plant.C2
    na = np.linalg.norm(A, 2) if A.size else 1.0
    rho = max(na, 1e-3)
    bc = (np.linalg.norm(B2, 2) * np.linalg.norm(C2, 2)) if B2.size and C2.size else 0.0
    if bc > 0 and np.isfinite(rho / bc) and rho / bc < 1e150:
        return rho / bc
    g11, g12, g21, g22 = _block_gains(plant, [0.1 * rho, rho, 10 * rho])
    if g22 > 0 and 1.0 / g22 < 1e150:
        return 1.0 / g22
    if g12 > 0 and g21 > 0:
        s = (g11 if g11 > 0 else 1.0) / (g12 * g21)
        if np.isfinite(s) and 0 < s < 1e150:
            return s
    return 1.0


def _random_start(rng, plant, order):
    """A random stable-looking controller of the given order at the plant's gain scale
    (:func:`_start_scale`)."""
    na = np.linalg.norm(plant.A, 2) if plant.A.size else 1.0
    s = _start_scale(plant)
    rho = max(na, 1e-3)
    Ak = -rho * (np.eye(order) + 0.3 * rng.standard_normal((order, order)))
    Bk = np.sqrt(s * rho) * rng.standard_normal((order, plant.ny))
    Ck = np.sqrt(s * rho) * rng.standard_normal((plant.nu, order))
    Dk = s * rng.standard_normal((plant.nu, plant.ny))
    return Ak, Bk, Ck, Dk


def _decay_floor(problem, max_abscissa):
    """The abscissa constraint of a tune on ``problem``: ``max_abscissa`` or the problem's
    own pole region's decay rate (``Poles(min_decay=...)``), the stricter; ``None``: none."""
    a = max_abscissa
    if problem.poles is not None and problem.poles.min_decay > 0:
        a = -problem.poles.min_decay if a is None else min(a, -problem.poles.min_decay)
    return a


def _run_start(problems, structure, K0, blocks0, label, opts):
    # the closed loop's kernels on one BLAS thread where it is small (h2hinf._threads)
    n = problems[0].plant.A.shape[0] + np.asarray(K0[0]).shape[0]
    with one_blas_thread(n):
        return _run_start_threads(problems, structure, K0, blocks0, label, opts)


def _run_start_threads(problems, structure, K0, blocks0, label, opts):
    t0 = time.perf_counter()
    cmaps = [ClosedLoopMap(p, structure, K0, blocks0) for p in problems]
    cmap = cmaps[0]
    x = cmap.x0()
    evs = [_GoalEvaluator(m, opts["eps"], a) for m, a in zip(cmaps, opts["max_abscissa"])]
    obj = evs[0] if len(evs) == 1 else _ModelSetEvaluator(evs)
    stab_info = None
    E0 = obj(x, False)
    if not E0.ok:
        x, ok, stab_info = _stabilise(cmaps, x)
        if not ok:
            return {"start": label, "status": UNSTABLE, "success": False, "x": x,
                    "message": "stabilisation phase found no stabilising point "
                               f"(spectral abscissa {stab_info['E'].f:.3g})",
                    "nit": stab_info["nit"], "history": [], "seconds": time.perf_counter() - t0,
                    "cmap": cmap}
        # the stabilised point may still be marginal, or a goal infinite: require admissibility
        E0 = obj(x, False)
        if not E0.ok:
            return {"start": label, "status": UNSTABLE, "success": False, "x": x,
                    "message": _inadmissible(cmaps, x), "nit": 0,
                    "history": [], "seconds": time.perf_counter() - t0, "cmap": cmap}
    maxiter, phase1, n1 = opts["maxiter"], None, 0
    every = opts.get("verbose", 0)
    say = _Progress(problems, opts["max_abscissa"][0], label) if every else None
    if say:
        say.begin(E0)
    if opts.get("margin"):
        return _run_margin(obj, x, cmap, label, opts, say, stab_info, t0)
    if E0.cmax > 0 and maxiter > 0:
        # phase 1: the worst violation minimised, until every constraint holds with a margin
        p1 = progress_descent(_FeasibilityPhase(obj), x, cmap.lower, cmap.upper,
                              maxiter=maxiter, tol=opts["tol"], eps=opts["eps"],
                              target=-FEASIBILITY_MARGIN,
                              callback=say.feasibility(every) if say else None)
        phase1 = {"nit": p1["nit"], "cmax": float(p1["E"].f), "status": p1["status"],
                  "message": p1["message"]}
        if p1["E"].ok and p1["E"].f < E0.cmax:
            x = p1["x"]
        n1 = p1["nit"]
        maxiter = max(maxiter - n1, 0)
    out = progress_descent(obj, x, cmap.lower, cmap.upper, maxiter=maxiter,
                           tol=opts["tol"], eps=opts["eps"], ftol=opts.get("ftol", 0.0),
                           target=opts.get("target"), vtol=_value_accuracy(problems),
                           callback=say.iteration(every, n1) if say else None)
    E = out["E"]
    message = out["message"]
    if phase1 is not None:
        message = (f"feasibility phase {n1} iterations (worst constraint "
                   f"{phase1['cmax']:+.3g} relative), then " + message)
    if say:
        say.end(E, out["status"], out["nit"] + n1, message)
    return {"start": label, "status": _STATUS[out["status"]], "message": message,
            "x": out["x"], "f": E.f, "cmax": E.cmax,
            "nit": out["nit"] + n1, "nfev": out["nfev"],
            "history": out["history"], "seconds": time.perf_counter() - t0, "cmap": cmap,
            "stabilised": stab_info is not None, "stationarity": out["stationarity"],
            "convergence": out["convergence"], "best_iteration": out["best_iteration"],
            "feasibility_phase": phase1}


def _value_accuracy(problems):
    """The relative accuracy of the objective's values (``progress_descent``'s ``vtol``): an
    H∞ objective's level set is certain to ``2·HINF_TOL`` (γ ≤ ‖G‖∞ ≤ (1 + 2 tol)γ); other
    objectives' values (Gramians, to rounding) get no such test."""
    return 2 * HINF_TOL if all(isinstance(p.goals[0], Hinf) for p in problems) else 0.0


def _run_margin(obj, x, cmap, label, opts, say, stab_info, t0):
    """``tune(margin=True)``: one phase, the worst share of a bound minimised (_MarginPhase)."""
    target = opts["target"]
    out = progress_descent(_MarginPhase(obj, target), x, cmap.lower, cmap.upper,
                           maxiter=opts["maxiter"], tol=opts["tol"], eps=opts["eps"],
                           ftol=opts.get("ftol", 0.0),
                           callback=say.margin(opts["verbose"]) if say else None)
    E = obj(out["x"], False)              # the objective and constraints at the point kept
    share = float(out["E"].f)
    message = (f"worst share of a bound {share:.6g} (objective against its target "
               f"{E.f / target:.6g}): " + out["message"])
    if say:
        say.end(E, out["status"], out["nit"], message)
    return {"start": label, "status": _STATUS[out["status"]], "message": message,
            "x": out["x"], "f": E.f, "cmax": E.cmax, "nit": out["nit"], "nfev": out["nfev"],
            "history": out["history"], "seconds": time.perf_counter() - t0, "cmap": cmap,
            "stabilised": stab_info is not None, "stationarity": out["stationarity"],
            "convergence": out["convergence"], "best_iteration": out["best_iteration"],
            "feasibility_phase": None, "worst_share": share}


def _h2_feedthrough_mask(problem):
    """The entries of D_K that would give an H2 goal a feedthrough (H2 = ∞).

    On an H2 channel with ``D12 ≠ 0`` and ``D21 ≠ 0`` the closed loop has the
    feedthrough ``D11 + D12 D_K D21``; the tuner holds those entries of ``D_K``
    at zero (whatever the structure or the start says) instead of letting a
    step make the objective infinite.  Returns ``None`` when nothing needs fixing.
    """
    pl = problem.plant
    free = np.ones((pl.nu, pl.ny), bool)
    for _, through in _feedthrough_paths(problem):
        free &= ~through
    return None if free.all() else {"D": free}


def _feedthrough_paths(problem):
    """``(j, through)`` for each goal ``j`` that needs a zero feedthrough: ``through[k, l]``
    where control ``k`` reaches the goal's outputs directly (``D12``) and measurement ``l``
    carries its inputs directly (``D21``), so that ``D_K[k, l]`` would give it a direct term."""
    pl = problem.plant
    for j, (g, (iw, iz, wi, wo)) in enumerate(zip(problem.goals, problem.channels)):
        if g.needs_zero_feedthrough:
            E_ = np.abs(pl.D12[iz]).sum(axis=0) > 0      # controls reaching z_j directly
            F_ = np.abs(pl.D21[:, iw]).sum(axis=1) > 0   # measurements with w_j directly
            yield j, np.outer(E_, F_)


def _model_set(problem):
    """``[Problem, ...]`` from one problem or a model set, checked to share the controller's
    dimensions and the tunable blocks (names, sizes, bounds)."""
    if isinstance(problem, Problem):
        return [problem]
    if not isinstance(problem, (list, tuple)) or not problem:
        raise ArgumentError(f"tune takes an h2hinf.Problem or a non-empty list of them (a model "
                            f"set); got {type(problem).__name__}")
    for i, p in enumerate(problem):
        if not isinstance(p, Problem):
            raise ArgumentError(f"model {i} of the model set is a {type(p).__name__}, not an "
                                "h2hinf.Problem")
    p0 = problem[0]
    for i, p in enumerate(problem[1:], start=1):
        if (p.ncon, p.nmeas) != (p0.ncon, p0.nmeas):
            raise DimensionError(f"model {i} has {p.ncon} controls and {p.nmeas} measurements; "
                                 f"model 0 has {p0.ncon} and {p0.nmeas} (one controller for all)")
        sig = [(b.name, b.size, b.copies, b.log) for b in p.blocks]
        sig0 = [(b.name, b.size, b.copies, b.log) for b in p0.blocks]
        if sig != sig0:
            raise GoalError(f"model {i}'s tunable blocks {sig} differ from model 0's {sig0}: the "
                            "models share the blocks (name, size, copies, log)")
        for b, b0 in zip(p.blocks, p0.blocks):
            if not (np.array_equal(b.lower, b0.lower) and np.array_equal(b.upper, b0.upper)):
                raise GoalError(f"block {b.name!r} has other bounds in model {i} than in model 0; "
                                "the models share one block: give it the same bounds")
    return list(problem)


def _model_prefix(models, i):
    return f"model {i}: " if len(models) > 1 else ""


def _run_start_packed(args):
    # a worker process: one BLAS thread whatever the order (the cores go to the processes)
    with one_blas_thread():
        return _run_start(*args)


#: random starts of ``tune`` without a warm start (several, as HIFOO)
DEFAULT_STARTS = 8

#: default relative-progress test of ``tune`` (``ftol``): off.  1e-6 stopped two starts of
#: COMPleib AC12's default tune at 1.99 that reach 0.35 and 0.16 without it, and the result
#: at 0.315 instead of 0.161 (while it cut AC6's 60 s to 12 s at its value to 3e-7)
DEFAULT_FTOL = 0.0


#: default ``min_decay`` [rad/s] of :func:`tune`: systune's default minimum decay rate
#: of the closed-loop poles (systuneOptions ``MinDecay``); without it an H2 objective that an
#: integrator does not help drove the integrator gain to 2e-11, a closed-loop pole to -8e-12
DEFAULT_MIN_DECAY = 1e-7


#: the default of a deprecated keyword: "not given"
_UNSET = object()


def _decay_floor_of(min_decay=DEFAULT_MIN_DECAY, max_abscissa=_UNSET, caller="tune"):
    """The tuner's abscissa bound ``-min_decay`` (``None``: stability only), from
    ``min_decay`` or the deprecated ``max_abscissa`` (``= -min_decay``)."""
    if max_abscissa is not _UNSET:
        warnings.warn(f"{caller}(max_abscissa=a) is deprecated: give the decay floor as "
                      "min_decay=-a (every movable closed-loop pole at Re λ <= -min_decay), "
                      "or in the problem, Problem(poles=Poles(min_decay=...))",
                      DeprecationWarning, stacklevel=3)
        a = check_float(max_abscissa, "max_abscissa", high=0.0, high_open=True, allow_none=True)
        return a
    d = check_float(min_decay, "min_decay", low=0.0, low_open=True, allow_none=True)
    return None if d is None else -d


def tune(problem: Problem | Sequence[Problem], order: int | None = None,
         start: System | SynthesisResult | PIDF | None = None, *, starts: int | None = None,
         seed: int | None = None, structure: dict[str, ArrayLike] | None = None,
         min_decay: float | None = DEFAULT_MIN_DECAY, max_abscissa: Any = _UNSET,
         maxiter: int = 500, tol: float = 1e-7, eps: float = 0.1, n_jobs: int | None = None,
         block_start: Sequence[ArrayLike] | None = None, ftol: float = DEFAULT_FTOL,
         target: float | None = None, margin: bool = False, strictly_proper: bool = False,
         realization: str = "given", verbose: bool | int = False,
         agree: int | None = 3) -> SynthesisResult:
    r"""Tune a fixed-order (or structured) controller and the problem's plant blocks.

    Minimises the objective's norm subject to every constraint as a hard
    constraint and closed-loop stability, by the non-smooth progress-function
    method of :mod:`nonsmooth._optimizer` (Apkarian–Noll), with exact norms and
    subgradients at every active peak.

    Parameters
    ----------
    problem : h2hinf.Problem or list of h2hinf.Problem
        Possibly with :class:`h2hinf.TunableGain` blocks.  A list is a *model set*
        (systune's model array: parameter variations, operating points): one controller
        and one set of blocks for all of them; the objective is the worst model's,
        :math:`\max_m f_m`, and every model's constraints and pole region hold.  The
        models share ``ncon``, ``nmeas`` and the blocks (names, sizes, bounds); the
        first is the nominal one (random starts, ``values``).  (The LMI has no
        counterpart: a common controller for several plants is not convex in its
        variables; start it from the nominal model.)
    order : int, optional
        Controller states (0 = static output feedback).  Default: the start's order.
    start : control.StateSpace, SynthesisResult or PIDF, optional
        Warm start (e.g. ``lmi.synthesize(problem)``): reduced to ``order`` by
        balanced truncation that keeps its unstable part, or padded.  A
        :class:`nonsmooth.PIDF` is a tunable PID block: its start gains, its
        structure and order, and ``result.gains`` (``Kp``, ``Ki``, ``Kd``, ``Tf``).
    starts : int, optional
        Number of random starts (each with a stabilisation phase) besides
        ``start``.  Default: 8 without a ``start`` (one random start returned
        an unstable loop on COMPleib AC2, HE4 and ROC1 and 14× the optimum on
        AC4; with 5 all four were within 0.2 % of the best known, as HIFOO's
        several-start default), none beside a warm start.  The result says
        which start won (``best_start``).
    seed : int, optional
        Seed of the random starts; results are deterministic for a given seed.
    structure : dict, optional
        Masks of tunable entries ``{"A", "B", "C", "D"}``, each an array or one
        ``True``/``False`` for the whole matrix (see :class:`nonsmooth.Structure`);
        fixed entries keep the start's values in every start (random starts take them from
        the warm start, or zero without one; a PIDF by hand: ``{"A": False, "B": False}``).
    realization : {"given", "modal"}
        Coordinates of the warm start's states, in which its entries are tuned:
        ``"given"`` (default) as reduced or passed; ``"modal"`` its real modal form with
        each mode's input and output rows balanced (where the poles are not nearly
        defective), far better conditioned than a balanced truncation's basis on stiff
        loops.  Only for a fully tunable ``A_K``, ``B_K``, ``C_K``.
    max_abscissa : float or None, optional
        Deprecated: ``min_decay = -max_abscissa`` (a ``DeprecationWarning``).
    strictly_proper : bool, optional
        Hold the controller's feedthrough at ``D_K = 0`` in every start (the start's ``D``
        is zeroed; systune's strictly proper ``tunableSS``).  Not with a PIDF start.
    min_decay : float or None, optional
        Decay floor [rad/s]: every closed-loop pole at :math:`\mathrm{Re}\,\lambda \le
        -` ``min_decay`` (``min_decay > 0``), a hard constraint, the same as
        ``Problem(poles=Poles(min_decay=...))``.  Default ``1e-7`` rad/s
        (:data:`DEFAULT_MIN_DECAY`), systune's ``MinDecay``: a loop "stable" with a pole at
        ``-1e-12`` is not, in practice.  ``None``: stability only.
        The problem's own region (``Problem(poles=h2hinf.Poles(...))``) is imposed too:
        its decay rate here (the stricter of the two), its damping and frequency
        limits as further hard constraints on the closed-loop spectrum; its
        ``controller_poles`` region as hard constraints on ``eig(A_K)``.  Pole constraints
        apply to the poles the tunable elements move: a fixed mode (uncontrollable from
        the controls and blocks, or unobservable from the measurements and blocks, such
        as a disturbance model's own poles; :attr:`h2hinf.Problem.fixed_modes`) is no
        design's to place and is only required stable (``NotStabilizableError`` at once
        otherwise); the result reports them as ``fixed_poles``.
    maxiter, tol, eps : optional
        Iteration limit per start, stationarity tolerance, activity threshold.
    ftol : float
        Relative-progress stopping test: a start ends when its objective
        fell by at most ``ftol`` (relative) over its last 10 feasible steps
        (``convergence="relative_progress"``; systune's ``SoftTol`` in spirit, whose
        default is 1e-3).  ``0``, the default: off — a slow stretch of a descent is not
        its end (on COMPleib AC12 even 1e-6 stops starts far above their minimum).  An H∞
        objective's start also ends where it fell by less than the accuracy of its values
        (the level set's, 2e-8 relative) over 30 feasible steps: no step there can be told
        from standing still (``convergence="accuracy"``).
    target : float, optional
        A start ends at its first point that meets every constraint with an objective
        ``≤ target`` (systune's ``SoftTarget``; ``convergence = "target"``): the objective's
        requirement reached, the design is not driven further.  Default: minimise.
    margin : bool
        With ``target``: the objective becomes the constraint :math:`f \le` ``target``, and
        each start minimises the worst share of a bound,
        :math:`\max(f/f_t, v_1/b_1, \dots, v_m/b_m)` (the pole constraints alike), to
        convergence — the smallest relative margin of every requirement maximised, the
        design at the centre of its requirements.  Its result does not depend on the path
        that reached the feasible set (a stop at the target does) and its status is a
        convergence test's, not the target's; ``worst_share`` (≤ 1: every requirement met
        with the objective at or below its target) is in each ``starts`` record.
    n_jobs : int or None
        Starts run in that many processes (``1``: one after the other).  ``None``
        (default): on Linux, one forked process per usable core that no other process
        keeps busy (the load average); in this process with ``verbose``, inside a worker
        process and on other systems.
        The result does not depend on it (the starts are read in their order).
    agree : int or None
        Stop once this many starts have reached the best point found (feasible, objective
        within 1e-4 relative of the best: the same local minimum reached from ``agree``
        different starts, as HIFOO's and systune's practice of several starts means it);
        the starts after them are not run and the message says so.  The starts are read in
        their order whatever ``n_jobs`` (runs past the agreeing prefix are discarded), so the
        result does not depend on it.
        ``None``: run every start.
    verbose : bool or int
        Progress on standard output: a line when each start begins and ends, and one every
        ``verbose`` iterations (``True``: 10) with the objective, the worst constraint as
        value against bound with its goal's name, the step length and the stationarity
        measure.
    block_start : list of array_like, optional
        Start values of the blocks (projected into their bounds); default their ``initial``.

    Returns
    -------
    h2hinf.SynthesisResult
        ``K``, ``blocks`` (dict name → values), ``values`` (recomputed with
        ``problem.evaluate``), ``success`` (stable, a finite objective, every constraint
        met and every movable closed-loop pole at Re ≤ -min_decay), ``abscissa`` (the
        achieved max Re λ over them), ``fixed_poles`` (the fixed modes), ``goals_met`` (stable, finite objective and every constraint met, the
        pole constraint aside),
        ``status``, ``message``, ``starts`` (per start: status, objective,
        violation, iterations, history, time), ``nit``, ``time``.  For a model set,
        ``values`` is the nominal model's, ``abscissa`` the largest, and
        ``models`` holds each model's ``values``, ``stable``, ``violations``,
        ``abscissa``, ``goals_met``, ``poles_met``; ``worst_objective`` is
        :math:`\max_m f_m`.

    Examples
    --------
    An order-1 controller for ``1/(s+1)³`` (H2 of ``[d, n] → [y, 0.1 u]`` subject to
    ``‖S‖∞ ≤ 1.5`` and ``‖KS‖∞ ≤ 5``), warm-started from the LMI controller reduced:

    >>> import lmi, nonsmooth
    >>> from h2hinf import reduce_controller
    >>> from h2hinf.models import third_order_mixed
    >>> problem, P = third_order_mixed()
    >>> K0 = reduce_controller(problem, lmi.synthesize(problem).K, 1)
    >>> r = nonsmooth.tune(problem, start=K0)
    >>> r.success, r.order, r.K.nstates
    (True, 1, 1)
    >>> bool(r.values[1] <= 1.5 and r.values[2] <= 5.0)
    True
    """
    models: list[Problem] = _model_set(problem)
    problem = models[0]
    if isinstance(order, (ct.StateSpace, ct.TransferFunction, SynthesisResult, tuple)):
        raise DimensionError(f"order must be an integer; got a {type(order).__name__}: pass a "
                             "warm-start controller as start=...")
    order = check_int(order, "order", low=0, allow_none=True, exc=DimensionError)
    starts = check_int(starts, "starts", low=0, allow_none=True)
    seed = check_int(seed, "seed", low=0, allow_none=True)
    n_jobs = check_int(n_jobs, "n_jobs", low=1, allow_none=True)
    agree = check_int(agree, "agree", low=1, allow_none=True)
    if realization not in ("given", "modal"):
        raise ArgumentError(f"realization must be 'given' or 'modal'; got {realization!r}")
    opts = _tune_options(maxiter, tol, eps, ftol, target, margin, verbose)
    opts["max_abscissa"] = floors = [_decay_floor(p, _decay_floor_of(min_decay, max_abscissa))
                                     for p in models]
    _check_fixed_modes(models)
    if block_start is not None:
        if len(block_start) != len(problem.blocks):
            raise DimensionError(f"block_start has {len(block_start)} entries; the problem has "
                                 f"{len(problem.blocks)} blocks")
        for b, v in zip(problem.blocks, block_start):
            b._vec(v, "block_start")
    t0 = time.perf_counter()
    pid, structure, order, start, block_start = _the_start(problem, start, structure, order,
                                                           strictly_proper, block_start)
    _check_h2_channels(models)
    st, held = _tuning_structure(models, order, structure, strictly_proper)
    jobs = _start_jobs(models, st, held, start, order, starts, seed, realization, block_start)
    jobs = [j + (opts,) for j in jobs]
    if n_jobs is None and opts["verbose"]:
        n_jobs = 1              # progress lines in start order, from this process
    runs = _run_starts(jobs, n_jobs, agree)
    res = _tune_result(models, runs, floors, pid, order, t0)
    if len(runs) < len(jobs):
        res.message += (f"; {agree} of the {len(runs)} starts run reached the best point, "
                        f"the other {len(jobs) - len(runs)} were not run (agree={agree})")
    note = _held_note(models, held, strictly_proper, structure, pid is not None)
    if note:
        res.message += "; " + note
        res.held_feedthrough = ~held["D"]
    return res


#: relative distance of objectives that counts as one point, for ``agree``
AGREE_RTOL = 1e-4


def _agreed(runs, agree):
    """True when ``agree`` of ``runs`` reached the best feasible objective among them."""
    if not agree:
        return False
    keys = [_best_run_key(r) for r in runs]
    feasible = [w for k, w in keys if k == 0]
    if len(feasible) < agree:
        return False
    v = min(feasible)
    same = sum(1 for k, w in keys if k == 0 and w <= v + AGREE_RTOL * abs(v))
    return same >= agree


def auto_jobs() -> int:
    """The processes of ``n_jobs=None``: on Linux (forked workers, nothing to import) the
    cores this process may use less those other processes keep busy (the 1-minute load
    average, this process counted out, as ``make -l`` reads it); 1 elsewhere and inside a
    worker process (no pool inside a pool)."""
    if not sys.platform.startswith("linux") or multiprocessing.parent_process() is not None:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
        busy = int(max(os.getloadavg()[0] - 1.0, 0.0))
    except (AttributeError, OSError):                # pragma: no cover - not Linux
        return 1
    return max(1, cores - busy)


def _run_starts(jobs, n_jobs, agree):
    """The runs of ``jobs`` in order, up to the first prefix on which ``agree`` starts agree
    (:func:`_agreed`).

    With ``n_jobs`` processes every start is submitted at once (a free worker takes the
    next) and the results are read in start order; once a prefix agrees the workers are
    terminated (the starts running past it are discarded).  ``n_jobs=None``:
    :func:`auto_jobs` forked processes.  Either way the runs are the sequential ones.
    """
    runs = []
    procs = auto_jobs() if n_jobs is None else n_jobs
    if multiprocessing.current_process().daemon:
        procs = 1                            # a daemonic worker may not start processes
    procs = min(procs, len(jobs))
    if procs > 1:
        ctx = multiprocessing.get_context("fork" if n_jobs is None else None)
        with warnings.catch_warnings():
            # Python >= 3.12 warns at a fork beside threads: here OpenBLAS's idle pool, which
            # its own fork handlers make safe
            warnings.simplefilter("ignore", DeprecationWarning)
            pool = ctx.Pool(procs)
        try:
            pending = [pool.apply_async(_run_start_packed, (j,)) for j in jobs]
            for a in pending:
                runs.append(a.get())
                if _agreed(runs, agree):
                    break
        finally:
            pool.terminate()                 # the starts past the agreeing prefix, if any
            pool.join()
        return runs
    for j in jobs:
        runs.append(_run_start(*j))
        if _agreed(runs, agree):
            break
    return runs


def _held_note(models, held, strictly_proper, structure, pidf=False):
    """What the tuner held at zero that the caller did not ask for (said in the message):
    the entries of D_K that would give an H2 goal a direct term (a PIDF's ``Kp + Kd/Tf``, a
    start's ``D``), unless the structure or ``strictly_proper`` held them already."""
    if held is None or strictly_proper:
        return ""
    asked = np.asarray(structure["D"], bool) if structure is not None and "D" in structure \
        else np.ones_like(held["D"])
    pinned = asked & ~held["D"]
    if not pinned.any():
        return ""
    goals = sorted({p.goal_label(j) for p in models
                    for j, through in _feedthrough_paths(p) if np.any(through & pinned)})
    where = ", ".join(f"D_K[{i}, {j}]" for i, j in zip(*np.nonzero(pinned)))
    return (f"{where} held at 0 (the controller's feedthrough there would give "
            f"{', '.join(goals)} a direct term, an infinite H2 norm): the controller is "
            "strictly proper in those channels"
            + (" (the PIDF's Kp + Kd/Tf is 0 there: a PI with a lag)" if pidf else ""))


def _tune_options(maxiter, tol, eps, ftol, target, margin, verbose):
    """The checked options of each start's run (:func:`_run_start`)."""
    maxiter = check_int(maxiter, "maxiter", low=0)
    if not isinstance(verbose, (bool, int, np.integer)) or verbose < 0:
        raise ArgumentError(f"verbose must be a bool or a number of iterations >= 0; got "
                            f"{verbose!r}")
    every = (10 if verbose is True else int(verbose)) if verbose else 0
    tol = check_float(tol, "tol", low=0.0, low_open=True)
    eps = check_float(eps, "eps", low=0.0, low_open=True)
    ftol = check_float(ftol, "ftol", low=0.0)
    target = check_float(target, "target", low=0.0, low_open=True, allow_none=True)
    if margin and target is None:
        raise ArgumentError("margin=True maximises the margins with the objective held at or "
                            "below its target: give target=...")
    return {"maxiter": maxiter, "tol": tol, "eps": eps, "ftol": ftol, "target": target,
            "margin": bool(margin), "verbose": every}


def _check_fixed_modes(models):
    """A fixed mode (moved by no tunable element) is outside every pole constraint but must
    be stable: otherwise no design exists."""
    for i, p in enumerate(models):
        fixed = p.fixed_modes.poles
        if fixed.size and not stable_eigs(fixed):
            bad = ", ".join(f"{z:.4g}" for z in fixed if not stable_eigs(np.array([z])))
            raise NotStabilizableError(
                f"{_model_prefix(models, i)}the closed loop has fixed unstable mode(s) {bad}: "
                "no controller and no block value reaches or sees them (uncontrollable from "
                "the controls and blocks, or unobservable from the measurements and blocks); "
                "stabilise the disturbance or weight model, or add actuators/sensors")


def _the_start(problem, start, structure, order, strictly_proper, block_start):
    """The start as a controller: a PIDF sets the structure and the order, a result gives its
    controller and blocks; the order from the start where not given.
    Returns ``(pid, structure, order, start, block_start)``."""
    pid = None
    if isinstance(start, PIDF):
        if structure is not None:
            raise ArgumentError("a PIDF start sets the structure (its masks); give a PIDF or a "
                                "structure, not both")
        if order is not None and order != start.order:
            raise DimensionError(f"order={order} but the PIDF has {start.order} states")
        if strictly_proper:
            raise ArgumentError("strictly_proper=True with a PIDF start: a PIDF has the "
                                "feedthrough Kp + Kd/Tf; give a state-space start instead")
        pid, structure, order = start, start.structure, start.order
        start = pid.ss()
    if start is not None and isinstance(start, SynthesisResult):
        if start.get("K") is None:
            raise H2HinfError("the start result holds no controller (its synthesis failed); "
                              "pass start=None to use random starts")
        if start.get("blocks") and block_start is None:
            block_start = [start["blocks"][b.name] for b in problem.blocks]
        start = start.K
    if order is None:
        if start is None:
            raise DimensionError("give order=... (or a start controller to take it from)")
        order = controller_matrices(start, problem.ncon, problem.nmeas)[0].shape[0]
    return pid, structure, order, start, block_start


def _check_h2_channels(models):
    for i, p in enumerate(models):
        for j, (g, (iw, iz, _, _)) in enumerate(zip(p.goals, p.channels)):
            if g.needs_zero_feedthrough and np.any(p.plant.D11[np.ix_(iz, iw)]):
                raise GoalError(
                    f"{_model_prefix(models, i)}{p.goal_label(j)}: the channel has a direct term "
                    "D11 ≠ 0; the tuner holds "
                    "the controller feedthrough Dk at zero on H2 channels, so this H2 norm would be "
                    "infinite: remove the direct term, use an Hinf goal, or lmi.synthesize (which "
                    "can cancel D11 with Dk)")


def _tuning_structure(models, order, structure, strictly_proper):
    """The free entries and the entries of D_K held at zero in every start (False in
    ``held["D"]``): all of them (strictly proper), and those that would give an H2 goal a
    feedthrough.  Returns ``(Structure, held or None)``."""
    nu, ny = models[0].ncon, models[0].nmeas
    st = Structure(order, nu, ny, free=structure)
    held = {"D": np.zeros((nu, ny), bool)} if strictly_proper else None
    for p in models:
        m = _h2_feedthrough_mask(p)
        if m is not None:
            held = m if held is None else {"D": held["D"] & m["D"]}
    if held is not None:         # never free (always zero)
        st = Structure(order, nu, ny, free={**st.masks, "D": st.masks["D"] & held["D"]})
    return st, held


def _start_jobs(models, st, held, start, order, starts, seed, realization, block_start):
    """``(models, structure, K0, block_start, label)`` of every start: the warm start (in its
    modal coordinates with ``realization="modal"``), then the seeded random ones."""
    problem = models[0]
    nu, ny = problem.ncon, problem.nmeas
    rng = np.random.default_rng(seed)
    jobs = []
    K_warm = None
    if start is not None:
        K0 = _reduced_start(start, order, nu, ny)
        if realization == "modal" and all(st.masks[k].all() for k in "ABC"):
            K0 = _modal_realization(*K0)
        if held is not None:
            Dk = np.array(K0[3], float)
            Dk[~held["D"]] = 0.0          # strictly proper, or an H2 goal would be infinite
            K0 = (K0[0], K0[1], K0[2], Dk)
        K_warm = K0
        jobs.append((models, st, K0, block_start, "warm"))
    nrand = (0 if start is not None else DEFAULT_STARTS) if starts is None else \
        (starts if (starts or start is not None) else 1)
    for i in range(nrand):
        K0 = _random_start(np.random.default_rng([0 if seed is None else seed, i]) if seed is not None
                           else rng, problem.plant, order)
        # the structure holds for every start: fixed entries take the warm start's values (a
        # PIDF's A_K, B_K), or zero without one
        for M, key, W in zip(K0, "ABCD", K_warm if K_warm is not None else (None,) * 4):
            fixed = ~st.masks[key]
            M[fixed] = 0.0 if W is None else np.asarray(W, float)[fixed]
        jobs.append((models, st, K0, block_start, f"random{i}"))
    return jobs


def _best_run_key(r):
    """The best start: feasible with the lowest objective (worst share in the margin phase),
    else the least violation."""
    if "f" not in r:
        return (2, np.inf)
    return (0, r.get("worst_share", r["f"])) if r["cmax"] <= 0 else (1, r["cmax"])


def _best_run(runs, rtol=1e-6):
    """The best start (:func:`_best_run_key`); among feasible ones whose value is within
    ``rtol`` (relative) of the best, the first that ended on a convergence test: points that
    agree to the norms' accuracy are one answer, and the converged run certifies it."""
    keys = [_best_run_key(r) for r in runs]
    best = min(range(len(runs)), key=keys.__getitem__)
    kind, v = keys[best]
    if kind != 0:
        return runs[best]
    return next((r for r, (k, w) in zip(runs, keys)
                 if k == 0 and w <= v + rtol * abs(v) and r.get("convergence") is not None),
                runs[best])


def _tune_result(models, runs, floors, pid, order, t0):
    """The result of the best start, every goal and pole constraint recomputed on each model."""
    problem = models[0]
    best = _best_run(runs)
    cmap = best["cmap"]
    K, blocks = cmap.unpack(best["x"])
    Kss = problem.plant.controller(K["A"], K["B"], K["C"], K["D"])
    evs = [p.evaluate(Kss, block_values=blocks if p.blocks else None) for p in models]
    ev = evs[0]
    res = SynthesisResult(K=Kss, values=ev["values"], stable=all(e["stable"] for e in evs),
                          blocks={b.name: v for b, v in zip(problem.blocks, blocks)},
                          nit=sum(r["nit"] for r in runs), time=time.perf_counter() - t0,
                          starts=[{k: v for k, v in r.items() if k not in ("x", "cmap")} for r in runs],
                          best_start=best["start"], order=order,
                          convergence=best.get("convergence"),
                          stationarity=best.get("stationarity", np.nan))
    res.abscissa = max(e["abscissa"] for e in evs)
    res.fixed_poles = ev["fixed_poles"]
    if pid is not None:
        res.gains = pid.gains(Kss)
    checks = []
    for e, a in zip(evs, floors):
        ab_ok = (a is None or e["abscissa"] <= a) and e["poles_ok"] and e["controller_poles_ok"]
        finite = bool(np.isfinite(e["values"][0]))
        checks.append({"values": e["values"], "stable": e["stable"], "violations": e["violations"],
                       "abscissa": e["abscissa"], "fixed_poles": e["fixed_poles"],
                       "finite": finite,
                       "goals_met": bool(e["feasible"]) and finite,
                       "poles_met": ab_ok, "controller_poles_ok": e["controller_poles_ok"]})
    if len(models) > 1:
        res.models = checks
        res.worst_objective = max(c["values"][0] for c in checks)
    res.goals_met = all(c["goals_met"] for c in checks)   # stable, f finite, constraints met
    res.success = res.goals_met and all(c["poles_met"] for c in checks)
    res.status, res.message = _tune_status(models, checks, floors, best)
    return res


def _tune_status(models, checks, floors, best):
    """``(status, message)`` of the best point: the first of unstable, infinite objective,
    violated goals, violated pole constraint, else the best start's own."""
    bad = next((i for i, c in enumerate(checks) if not c["stable"]), None)
    if bad is not None:
        return UNSTABLE, (f"{_model_prefix(models, bad)}no stabilising controller found: "
                          + best["message"])
    bad = next((i for i, c in enumerate(checks) if not c["finite"]), None)
    if bad is not None:
        return (UNSTABLE if "f" not in best else best["status"],
                f"{_model_prefix(models, bad)}the objective is infinite at the best point: "
                f"{best['message']}")
    viol = [(i, j) for i, c in enumerate(checks) for j in c["violations"]]
    if viol:
        names = ", ".join(_model_prefix(models, i) + models[i].goal_label(j) for i, j in viol)
        return CONSTRAINTS_VIOLATED, f"best point violates {names} ({best['message']})"
    bad = next((i for i, c in enumerate(checks) if not c["poles_met"]), None)
    if bad is not None:
        c, a = checks[bad], floors[bad]
        if a is not None and c["abscissa"] > a:
            region = (f"spectral abscissa {c['abscissa']:.3g} > {a:g} (decay floor "
                      f"min_decay = {-a:g} rad/s)")
        elif not c["controller_poles_ok"]:
            region = f"controller poles outside {models[bad].controller_poles!r}"
        else:
            region = f"closed-loop poles outside {models[bad].poles!r}"
        return CONSTRAINTS_VIOLATED, (f"best point violates the pole constraint: "
                                      f"{_model_prefix(models, bad)}{region} ({best['message']})")
    return best["status"], (f"{best['start']} start: {best['message']}; constraints met, loop "
                            "stable" + (f" on all {len(models)} models" if len(models) > 1 else ""))
