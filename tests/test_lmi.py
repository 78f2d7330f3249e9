"""lmi.synthesize against Riccati optima, published values and its own certificates."""

import re

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla

import lmi
from h2hinf import (H2, INFEASIBLE, NotStabilizableError, OPTIMAL, OPTIMAL_INACCURATE, Problem,
                    Hinf, GoalError, ArgumentError, DimensionError)
from h2hinf.models import compleib_names, load_compleib, scherer_ex7

from conftest import data_file, reference_case

slycot = pytest.importorskip("slycot")
from oracles import (riccati_h2_achieved, riccati_hinf_achieved,  # noqa: E402
                     riccati_hinf_bisection)



def case_plant(cid):
    c = reference_case(cid)
    return ct.ss(c["A"], c["B"], c["C"], c["D"]), c


def _data_sensitivity(A, B, C, D, w):
    """κ(ω) = (‖C‖‖(jωI − A)⁻¹‖‖B‖ + ‖D‖) / ‖G(jω)‖ after an exact (powers of two) state
    balancing: how much rounding of the realisation's data can move σ_max G(jω), relatively."""
    d = 2.0 ** np.round(np.log2(sla.matrix_balance(A, permute=False, separate=True)[1][0]))
    A, B, C = A / d[:, None] * d[None, :], B / d[:, None], C * d[None, :]
    R = np.linalg.inv(1j * w * np.eye(A.shape[0]) - A)
    top = np.linalg.norm(C, 2) * np.linalg.norm(R, 2) * np.linalg.norm(B, 2) + np.linalg.norm(D, 2)
    return top / np.linalg.norm(C @ R @ B + D, 2) if top > 0 else 0.0


def _exact_sigma(A, B, C, D, w, dps=60):
    """σ_max G(jω) of the realisation's exact (binary) data, in dps-digit arithmetic."""
    import mpmath as mp
    with mp.workdps(dps):
        Am, Bm, Cm, Dm = (mp.matrix(M.tolist()) for M in (A, B, C, D))
        G = Cm * mp.inverse(mp.mpc(0, w) * mp.eye(A.shape[0]) - Am) * Bm + Dm
        Gn = np.array([[complex(G[i, j]) for j in range(G.cols)] for i in range(G.rows)])
    return np.linalg.svd(Gn, compute_uv=False)[0]


def check_verified(prob, r):
    """The result's claims, recomputed independently of the solver and of our norms."""
    assert r.success, r.message
    cl = prob.closed_loop(r.K)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    for i, (g, ch) in enumerate(zip(prob.goals, prob.goal_channels(r.K))):
        A, B, C, D = (np.asarray(M) for M in (ch.A, ch.B, ch.C, ch.D))
        if g.kind == "Hinf":
            ref, w_pk = slycot.ab13dd("C", "I", "S", "D", A.shape[0], B.shape[1], C.shape[0],
                                      A, np.eye(A.shape[0]), B, C, D, 1e-10)[:2]
            # agreement to what the data allow: rounding of the loop's data moves σ_max G
            # by eps·κ relatively (COMPleib AC12's LMI loop: κ ~ 1e18, the 60-digit value of
            # its binary data 4.0e-7, AB13DD 5.2e-7, ours 6.7e-7)
            kappa = _data_sensitivity(A, B, C, D, w_pk)
            acc = max(1e-6, 10 * np.finfo(float).eps * kappa)
            if acc > 1e-2:
                # no digit is determined by double precision: the certificate must still hold
                # for the exact data (60 digits on a grid through the peaks)
                ws = np.unique(np.r_[0.0, w_pk, np.logspace(-4, 8, 61)])
                exact = max(_exact_sigma(A, B, C, D, w) for w in ws)
                assert exact <= r.bounds[i]
            elif r.values[i] != pytest.approx(ref, rel=acc):
                # AB13DD and ours disagree: the 60-digit σ_max at both peak frequencies
                # decides (COMPleib ROC10's LMI loop, flat to 1e-7 from 0.02 to 25 rad/s:
                # AB13DD 1.5e-4 above the exact value at its own frequency)
                from h2hinf import hinfnorm
                w_ours = hinfnorm(ch)[1]
                assert r.values[i] == pytest.approx(_exact_sigma(A, B, C, D, w_ours), rel=acc)
                assert _exact_sigma(A, B, C, D, w_pk) <= r.values[i] * (1 + acc)
        else:
            assert np.max(np.abs(D), initial=0.0) <= 1e-12   # strictly proper to rounding
            Pc = sla.solve_continuous_lyapunov(A, -B @ B.T)
            ref = np.sqrt(np.trace(C @ Pc @ C.T))
            acc = max(1e-6, 10 * np.finfo(float).eps * np.linalg.cond(A))
            assert r.values[i] == pytest.approx(ref, rel=acc)
        assert r.values[i] <= r.bounds[i]          # a certificate: no tolerance


# -- regular problems: within 0.5 % of the Riccati / published optimum -----------------

HINF_CASES = [  # id, published optimum (source in reference_cases.json)
    ("sgc97_ex7_hinf", 9.5081),
    ("zdg_ex19_1_hinf_extra", 2 + np.sqrt(6)),
    ("sp_ex2_11_mixsyn", 1.37),
    ("dyad_difficult_hinf", 0.806),
]


@pytest.mark.parametrize("cid,published", HINF_CASES)
def test_hinf_reference_cases(cid, published):
    P, c = case_plant(cid)
    prob = Problem(P, c["nmeas"], c["ncon"], objective=Hinf())
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    ric = riccati_hinf_achieved(P, c["nmeas"], c["ncon"])
    opt = min(published, ric)
    assert r.values[0] <= 1.005 * opt
    # one goal: the LMI is exact, so the certificate is tight (a certificate inflated by
    # 0.5 % passed every other test)
    assert r.bounds[0] <= r.values[0] * (1 + 1e-3)
    # never below the true optimum (published to 3–5 digits)
    assert r.values[0] >= published * (1 - 5e-3)


H2_CASES = [("sgc97_ex7_h2", 7.748350599360575), ("zdg_ex19_1_h2", 8.9582),
            ("forbes_ex4_2", 1.2375684), ("matlab_h2syn_doc", None)]


@pytest.mark.parametrize("cid,published", H2_CASES)
def test_h2_reference_cases(cid, published):
    P, c = case_plant(cid)
    nz = P.noutputs - c["nmeas"]
    prob = Problem(P, c["nmeas"], c["ncon"], objective=H2())
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    ric = riccati_h2_achieved(P, c["nmeas"], c["ncon"], H2())
    assert r.values[0] <= 1.005 * ric
    assert r.values[0] >= ric * (1 - 1e-6)          # the Riccati controller is H2-optimal
    assert r.bounds[0] <= r.values[0] * (1 + 1e-3)  # one goal: a tight certificate
    if published is not None:
        assert r.values[0] == pytest.approx(published, rel=5e-3)
    assert nz > 0


@pytest.mark.parametrize("cid,kind", [("sgc97_ex7_hinf", Hinf), ("dyad_difficult_hinf", Hinf),
                                      ("sgc97_ex7_h2", H2), ("forbes_ex4_2", H2)])
def test_split_lmi_matches_the_full_sgc_lmi(cid, kind):
    """One goal: K̂ eliminated (two half-size LMIs, K̂ in closed form) vs the full SGC97 LMI.

    The projection lemma says both have the same optimum; each controller is
    verified against slycot/Lyapunov, and the split form's K̂ must reproduce
    a controller within its certificate.
    """
    P, c = case_plant(cid)
    prob = Problem(P, c["nmeas"], c["ncon"], objective=kind())
    from lmi._synthesis import _LMI, _Scaled
    S = _Scaled(prob, [1.0])
    assert _LMI(S, [kind()], (), 1e-6, None).Kh is None                 # the split form …
    assert _LMI(S, [kind()], (), 1e-6, None, eliminate=False).Kh is not None   # … and not
    split = lmi.synthesize(prob)
    full = lmi.synthesize(prob, eliminate=False)
    check_verified(prob, split)
    check_verified(prob, full)
    assert split.bounds[0] == pytest.approx(full.bounds[0], rel=1e-4)


def compleib_params(regular, max_nx):
    try:
        path = data_file("compleib.json")
    except BaseException:  # skipped/failed at collection: let the test report it
        return ["<data missing>"]
    names = []
    for name in compleib_names(path=path, max_nx=max_nx):
        _, info = load_compleib(name, path=path)
        if (info["D12_full_column_rank"] and info["D21_full_row_rank"]) == regular:
            names.append(name)
    return names


def synthesize_compleib(name):
    """LMI H∞ synthesis on a COMPleib plant; r is None for a non-stabilisable plant,
    after checking that synthesize raises before any solve."""
    P, info = load_compleib(name, path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    try:
        prob.check_assumptions()
    except NotStabilizableError:
        with pytest.raises(NotStabilizableError):
            lmi.synthesize(prob)
        return P, info, prob, None
    return P, info, prob, lmi.synthesize(prob)


@pytest.mark.slow
@pytest.mark.parametrize("name", compleib_params(True, 30))
def test_compleib_regular_matches_riccati(name):
    P, info, prob, r = synthesize_compleib(name)
    if r is None:
        return
    check_verified(prob, r)
    ric = riccati_hinf_achieved(P, info["nmeas"], info["ncon"])
    # independent γ-bisection with SB10FD, bracketed from above by a feasible γ
    gam, ach = riccati_hinf_bisection(P, info["nmeas"], info["ncon"],
                                      hi=min(ric, 2 * r.values[0]) * 1.001)
    opt = min(ric, ach)
    assert np.isfinite(opt), "no Riccati controller found to compare with"
    assert r.values[0] <= 1.005 * opt
    assert r.values[0] >= gam * (1 - 5e-3)  # no better than the Riccati optimum


#: badly scaled COMPleib plants (COMPleib's own note) that the previous coordinates lost:
#: 'infeasible' from Clarabel's infeasible_inaccurate, SolverErrors, unstable reconstructions
BADLY_SCALED = ["HF2D10", "HF2D12", "HF2D14", "HF2D16", "HF2D17", "HF2D_IS5", "TF2"]


#: the singular plants whose LMI takes over 10 s on a 2-core machine: in the slow set
SLOW_SINGULAR = ("ROC3", "AC9", "AC7", "NN6", "ROC4", "NN10", "NN7")   # each over ~10 s here


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_SINGULAR
                                  else n for n in compleib_params(False, 12)
                                  if n not in BADLY_SCALED])
def test_compleib_singular_verified(name):
    P, info, prob, r = synthesize_compleib(name)
    if r is not None:
        check_verified(prob, r)


@pytest.mark.parametrize("name", BADLY_SCALED)
def test_badly_scaled_compleib_verified_and_below_the_best_static_gain(name):
    """Full order can do no worse than order 0: the LMI controller, verified against AB13DD,
    is at or below the best static gain that nonsmooth.tune finds (3 starts)."""
    import nonsmooth
    P, info, prob, r = synthesize_compleib(name)
    check_verified(prob, r)
    sof = nonsmooth.tune(prob, order=0, starts=3, seed=0)
    assert sof.success, sof.message
    assert r.values[0] <= sof.values[0] * (1 + 1e-6)


def _ill_conditioned_seeds(k=10):
    return [int(s) for s in np.random.default_rng(2026).integers(0, 2 ** 31, k)]


@pytest.mark.slow
@pytest.mark.parametrize("seed", _ill_conditioned_seeds())
def test_ill_conditioned_random_plants_match_sb10fd_bisection(seed):
    """Optimal γ from 1 to 1e6, stiff spectra, poor realisations: one verified controller within
    1 % of an SB10FD γ-bisection (scored by AB13DD on python-control's own lft), never
    'infeasible', and the bound a certificate of the AB13DD value."""
    from h2hinf.models import ill_conditioned_plant
    from oracles import sb10fd_bisection, scored_hinf
    P, ny, nu = ill_conditioned_plant(np.random.default_rng(seed))
    gam, _ = sb10fd_bisection(P, ny, nu)
    assert np.isfinite(gam)
    prob = Problem(P, ny, nu, objective=Hinf())
    r = lmi.synthesize(prob)
    assert r.success, r.message
    value = scored_hinf(P, ny, nu, r.K)
    assert value <= 1.01 * gam
    assert value <= r.bounds[0] * (1 + 1e-9)
    assert r.bounds[0] <= value * (1 + 1e-3)        # one goal: a tight certificate
    assert r.values[0] == pytest.approx(value, rel=1e-6)


#: plants of the widened lmi-hard study (n ≤ 20, γ_opt up to ~1e7) whose LMI optimum lay
#: where I - XY is nearly singular and whose verified controllers had ended 1-4 % above the
#: SB10FD bisection (a margin-bound first solve, unstable and unverified reconstructions)
HARD_WIDE = [2012929073, 980177294, 680473885, 2114292751, 1129700872, 1861316565, 1818791472,
             418918790]


@pytest.mark.slow
@pytest.mark.parametrize("seed", HARD_WIDE + _ill_conditioned_seeds(4))
def test_widened_ill_conditioned_plants_match_sb10fd_bisection(seed):
    """The widened class (2-20 states, disturbance and performance blocks up to 10^3.5):
    verified, within 1 % of the SB10FD bisection (AB13DD on python-control's lft), and the
    bound, whichever its certificate, at or above that AB13DD value."""
    from h2hinf.models import ill_conditioned_plant
    from oracles import sb10fd_bisection, scored_hinf
    P, ny, nu = ill_conditioned_plant(np.random.default_rng(seed), n_range=(2, 20),
                                      gamma_decades=(0.0, 3.5))
    gam, _ = sb10fd_bisection(P, ny, nu)
    r = lmi.synthesize(Problem(P, ny, nu, objective=Hinf()))
    assert r.success, r.message
    value = scored_hinf(P, ny, nu, r.K)
    assert value <= 1.01 * gam
    assert value <= r.bounds[0]
    assert r.certificate in ("lmi", "analysis")


def test_mixed_third_order_problem_is_solved():
    """1/(s+1)³, H2 objective, ‖S‖∞ ≤ 1.5 and ‖KS‖∞ ≤ 5: SolverError on every attempt of the
    previous coordinates; now a verified controller meeting both constraints (AB13DD)."""
    from h2hinf.models import third_order_mixed
    from oracles import scored_hinf
    prob, P = third_order_mixed()
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    assert scored_hinf(P, 1, 1, r.K, [2], [2]) <= 1.5
    assert scored_hinf(P, 1, 1, r.K, [2], [3]) <= 5.0


def test_robust_siso_design2_within_one_percent():
    """python-control's robust_siso design 2: the weight's double pole at -1e-3 (DC gain 1e8)
    makes λ(XY) of every certificate span ~1e15, so no state basis scales X and Y at once; the
    refinement (corrections of the last certificate, one congruence per side) reaches the
    optimum, control.hinfsyn's γ (SB10AD), within 1 %; scored by AB13DD and a dense LFT grid."""
    from h2hinf.models import robust_siso_design2
    from oracles import grid_hinf, scored_hinf
    P = robust_siso_design2()
    _, _, gam, _ = ct.hinfsyn(P, 1, 1)
    prob = Problem(P, 1, 1, objective=Hinf())
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    # the route: the Riccati-anchored solve, then re-solves at each certificate, numbered
    routes = [a["route"] for a in r.attempts]
    assert routes[:2] == ["riccati-anchor", "lmi-anchor-1"] and len(routes) <= 8
    value = scored_hinf(P, 1, 1, r.K)
    assert value <= 1.01 * gam
    assert gam * (1 - 1e-4) <= grid_hinf(P, 1, 1, r.K) <= r.bounds[0]


# -- mixed H2/H∞: Scherer Ex. 7 trade-off ----------------------------------------------

@pytest.mark.parametrize("gamma0", [10, 12, 15, 20, 30])
def test_scherer_ex7_tradeoff(gamma0):
    P, part = scherer_ex7()
    prob = Problem(P, part["nmeas"], part["ncon"], objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=gamma0)])
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    assert r.values[1] <= gamma0
    # cannot beat the unconstrained H2 optimum (Riccati)
    assert r.values[0] >= 7.748350599 * (1 - 1e-6)
    if gamma0 == 15:
        assert r.bounds[0] == pytest.approx(11.4, rel=0.05)


# -- bad input and failure reporting ------------------------------------------------------

def test_infeasible_bound_names_the_goal():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=5.0, name="Hinf w->zinf")])
    r = lmi.synthesize(prob)                  # γ_opt = 9.508 > 5
    # the diagnosis explains the failure; the status stays the solver's (issue 33: a
    # solver_error is not turned into a certificate)
    assert not r.success and r.status != "optimal" and r.infeasible_goals == [1]
    assert "Hinf w->zinf" in r.message and "constraint 1" in r.message
    # the whole tail: the proof, then the attempts (nothing appended between them)
    assert re.search(r"constraint 1 Hinf w->zinf is impossible: no controller gets it below "
                     r"[0-9.]+ \(proven lower bound\) > bound 5 \(best of \d+ solves, see "
                     r"result\.attempts\)$", r.message), r.message


def test_a_solver_infeasibility_claim_on_one_goal_is_not_reported_as_infeasible(monkeypatch):
    """One goal, no region: the LMI is feasible for every stabilisable plant (any stabilising
    controller at a large enough bound), so a solver's 'infeasible' there (Clarabel on ET-LF's
    pure H2 with a diagonal Riccati state scaling) is a numerical failure: never INFEASIBLE.
    With a constraint the claim stays the LMI's (and is explained); see the test above."""
    import lmi._synthesis as syn
    from h2hinf import NUMERICAL_ERROR
    calls = []

    def claims_infeasible(prob, solver, options=None, verbose=False, dense=False):
        calls.append(solver)
        return INFEASIBLE, "infeasible", 0.0

    monkeypatch.setattr(syn, "solve", claims_infeasible)
    P, part = scherer_ex7()
    for goal in (H2(0, part["h2_outputs"]), Hinf(0, part["hinf_outputs"])):
        r = lmi.synthesize(Problem(P, 1, 1, objective=goal))
        assert not r.success and r.status == NUMERICAL_ERROR, r.status
        assert "numerical failure" in r.message and "'infeasible'" in r.message
        assert len(r.attempts) > 1                     # the ladder ran: the claim is not taken
    # a norm cap X, Y ≼ max_norm·I can make the LMI infeasible: the claim is then kept
    r = lmi.synthesize(Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"])), max_norm=1e-3)
    assert r.status == INFEASIBLE


def test_goals_achievable_alone_are_reported_with_their_verified_values():
    """H∞ ≤ 9.6 and H2 ≤ 7.76 on Scherer Ex. 7, each just above its own optimum (9.5081 and
    7.74835, the reference values of the tests above): the diagnosis reports each goal
    alone as achievable with its verified value, without claiming joint infeasibility."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=9.6),
                                H2(0, part["h2_outputs"], bound=7.76)])
    r = lmi.synthesize(prob)
    if r.success:                                  # solved jointly: nothing to diagnose
        check_verified(prob, r)
        return
    assert r.status != INFEASIBLE or "proven" in r.message
    for j, (val, bound) in enumerate([(9.5081, "9.6"), (7.74835, "7.76")], start=1):
        m = re.search(rf"constraint {j} .+? alone is achievable \(([0-9.]+) ≤ {bound}, verified\)",
                      r.message)
        assert m, r.message
        assert float(m.group(1)) == pytest.approx(val, rel=2e-4)


def test_not_stabilisable_raises_before_solve():
    A = np.diag([1.0, -1.0])
    P = ct.ss(A, [[1.0, 0.0], [1.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]], np.zeros((2, 2)))
    with pytest.raises(NotStabilizableError, match="not stabilisable"):
        lmi.synthesize(Problem(P, 1, 1, objective=Hinf()))


def test_h2_goal_with_uncancellable_feedthrough():
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(GoalError, match="feedthrough"):
        lmi.synthesize(Problem(P, 1, 1, objective=H2()))


def test_inaccurate_status_is_reported_and_verified():
    # AC3 ends 'optimal_inaccurate' in Clarabel: reported, and the controller still verified
    P, info = load_compleib("AC3", path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    r = lmi.synthesize(prob)
    assert r.status in (OPTIMAL, OPTIMAL_INACCURATE)
    assert r.solver_status in ("optimal", "optimal_inaccurate")
    assert r.values == prob.evaluate(r.K)["values"]
    check_verified(prob, r)


def test_decay_rate_region():
    """Problem(poles=Poles(min_decay=...)) is the one spelling (issue 35); the LMI-region
    spelling of the same region still works, with a DeprecationWarning, to the same bound."""
    from h2hinf import Poles
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]), poles=Poles(min_decay=2.0))
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    poles = np.linalg.eigvals(prob.closed_loop(r.K).A)
    assert np.all(poles.real < -2.0)
    unconstrained = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    with pytest.warns(DeprecationWarning, match="poles=Poles"):
        r2 = lmi.synthesize(unconstrained, regions=[lmi.DecayRate(2.0)])
    assert r2.bounds[0] == pytest.approx(r.bounds[0], rel=1e-6)
    free = lmi.synthesize(unconstrained)
    assert r.values[0] >= free.values[0] * (1 - 1e-3)   # a region costs performance


def test_infeasibility_diagnosis_with_signal_names():
    # goals given by signal name: the per-constraint diagnosis must resolve them too
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2("w", ["z20", "z21", "z22"]),
                   constraints=[Hinf("w", ["zinf0", "zinf1"], bound=5.0)])
    r = lmi.synthesize(prob)
    assert not r.success and "constraint 1" in r.message
    assert r.infeasible_goals == [1]


@pytest.mark.parametrize("cid", ["sgc97_ex7_h2", "zdg_ex19_1_h2", "forbes_ex4_2"])
def test_riccati_state_scaling_route_matches_the_plain_lmi(cid):
    """The Riccati-diagonal scaling route (issue: ET-LF LMI) against the plain LMI and the
    Riccati optimum on small, well-conditioned problems where every route solves."""
    P, c = case_plant(cid)
    prob = Problem(P, c["nmeas"], c["ncon"], objective=H2())
    iw, iz = prob.channels[0][0], prob.channels[0][1]
    s = lmi.riccati_state_scaling(prob, iw, iz)
    assert s.shape == (prob.plant.nx,) and np.all(np.log2(s) == np.round(np.log2(s)))
    plain, scaled = lmi.synthesize(prob), lmi.synthesize(prob, scale=s)
    check_verified(prob, scaled)
    ric = riccati_h2_achieved(P, c["nmeas"], c["ncon"], H2())
    assert scaled.values[0] == pytest.approx(plain.values[0], rel=5e-3)
    assert ric * (1 - 1e-6) <= scaled.values[0] <= 1.005 * ric


def test_scale_array_is_validated():
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]))
    from h2hinf import DimensionError
    with pytest.raises(DimensionError, match="positive finite state factors"):
        lmi.synthesize(prob, scale=np.ones(prob.plant.nx + 1))
    with pytest.raises(DimensionError):
        lmi.synthesize(prob, scale=-np.ones(prob.plant.nx))


@pytest.mark.parametrize("mixed", [False, True])
def test_multiprecision_sdp_route_matches_clarabel(mixed):
    """The multiprecision route (CVXPY's SDPA interface on the GMP build of SDPA, the one that
    solves the ET-LF LMI) against Clarabel on Scherer Ex. 7, where both solve."""
    pytest.importorskip("sdpap")
    P, part = scherer_ex7()
    cons = [Hinf(0, part["hinf_outputs"], bound=15.0)] if mixed else []
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]), constraints=cons)
    opts = dict(epsilonStar=1e-12, epsilonDash=1e-12, lambdaStar=1e4, print="no", numThreads=1)
    mp = lmi.synthesize(prob, solver="SDPA", solver_options=opts, retry=False)
    ref = lmi.synthesize(prob)
    check_verified(prob, mp)
    assert mp.status == OPTIMAL
    assert mp.bounds[0] == pytest.approx(ref.bounds[0], rel=1e-3)
    # the certificate of the pure H2 problem is the Riccati optimum 7.748350599
    if not mixed:
        assert 7.748350599 * (1 - 1e-6) <= mp.values[0] <= mp.bounds[0] <= 7.748350599 * 1.001


@pytest.mark.parametrize("d22", [0.5, -2.0])
def test_hinf_with_d22_matches_the_d22_free_optimum(d22):
    """D22 leaves the full-order H∞ optimum unchanged (K ↦ K(I + D22 K)⁻¹ is a bijection of the
    stabilising controllers); Scherer Ex. 7 H∞ is 9.5081 (published).  With the sign of the
    D22 loop transformation flipped the LMI returned success at 11.03."""
    P, part = scherer_ex7()
    D = np.array(P.D, float)
    D[-1, -1] = d22
    P2 = ct.ss(P.A, P.B, P.C, D)
    prob = Problem(P2, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    assert 9.5081 * (1 - 5e-3) <= r.values[0] <= 9.5081 * 1.005


def test_weighted_three_goal_mixed_problem_against_its_own_channels():
    """Three goals with input and output weights: every returned value (and bound) refers to
    the weighted channel, checked against AB13DD / Lyapunov on that channel."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"], output_weight=[1.0, 2.0, 0.5]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=30.0, input_weight=2.0),
                                H2(0, part["h2_outputs"][:1], bound=50.0, output_weight=3.0)])
    r = lmi.synthesize(prob)
    check_verified(prob, r)
    assert r.values[1] <= 30.0 and r.values[2] <= 50.0


def test_infeasibility_message_claims_only_what_is_proven():
    """With a pole region the old text called a solver figure 'best achievable' (26.62 > 20)
    while a verified controller reached 15.89.  Now: 'impossible' only from a proven lower
    bound, otherwise verified goal-alone values, with the regions in force."""
    P, part = scherer_ex7()
    from h2hinf import Poles
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=5.0, name="Hinf w->zinf")],
                   poles=Poles(min_decay=0.5))
    r = lmi.synthesize(prob)
    assert not r.success
    assert "best achievable" not in r.message
    assert "scal" not in r.message                      # no rescaling advice for an infeasible spec
    assert "proven lower bound" in r.message            # γ_opt 9.508 > 5: proven impossible
    assert r.infeasible_goals == [1]                    # (the status stays the solver's)


def test_objective_estimate_of_an_h2_goal_with_a_cancellable_feedthrough():
    """The SDP's objective scale comes from an H2 Riccati design with D_K = 0; when that leaves
    the feedthrough D11 = 3 (cancellable only by D_K = −3), its H2 value is infinite and the
    estimate is the channel's H∞ norm instead — at least σ_max(D11) = 3, not the fallback 1."""
    from lmi._synthesis import _objective_estimate
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[3.0, 1.0], [1.0, 0.0]])
    prob = Problem(P, 1, 1, objective=H2())
    est = _objective_estimate(prob)
    assert np.isfinite(est) and est >= 3.0 * (1 - 1e-9)


@pytest.mark.parametrize("damage", ["destabilised", "overflowed"])
def test_a_bad_reconstruction_is_reported_not_returned_as_success(monkeypatch, damage):
    """The reconstruction from (X, Y) is checked, never trusted: a controller made unstable
    (A_K + 50 I, its loop's poles checked by numpy) or non-finite ends ``unstable`` with a
    message that says which, through one solve and through the retry ladder alike."""
    import lmi._synthesis as syn
    from h2hinf import UNSTABLE
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    orig = syn._reconstruct

    def bad(S, v, how="svd"):
        (Ak, Bk, Ck, Dk), cond = orig(S, v, how)
        Ak = Ak + 50.0 * np.eye(Ak.shape[0]) if damage == "destabilised" else Ak * np.inf
        return (Ak, Bk, Ck, Dk), cond
    monkeypatch.setattr(syn, "_reconstruct", bad)
    for retry in (False, True):
        r = lmi.synthesize(prob, retry=retry)
        assert not r.success and r.status == UNSTABLE
        assert ("does not stabilise" if damage == "destabilised" else "overflowed") in r.message
        if damage == "destabilised":
            assert np.max(np.linalg.eigvals(prob.closed_loop(r.K).A).real) > 0


@pytest.mark.parametrize("seed", range(3))
def test_reconstruction_inverts_the_change_of_variables(seed):
    """SGC97's change of variables, built from a known controller with one factorisation
    N Mᵀ = I − XY (N = I − XY, M = I): ``_reconstruct``, with its own (SVD) factorisation,
    returns a controller with the same transfer function (a state similarity apart;
    python-control's frequency response) and cond(I − XY) of numpy's ``cond``."""
    from types import SimpleNamespace
    from lmi._synthesis import _reconstruct
    rng = np.random.default_rng(40 + seed)
    n, nu, ny = 4, 2, 1
    A, B, C = rng.standard_normal((n, n)), rng.standard_normal((n, nu)), rng.standard_normal((ny, n))
    spd = lambda: (lambda R: R @ R.T + 0.5 * np.eye(n))(rng.standard_normal((n, n)))
    X, Y = spd(), spd()
    Ak, Bk = rng.standard_normal((n, n)) - 3 * np.eye(n), rng.standard_normal((n, ny))
    Ck, Dk = rng.standard_normal((nu, n)), rng.standard_normal((nu, ny))
    N, M = np.eye(n) - X @ Y, np.eye(n)
    v = {"X": X, "Y": Y, "Nh": Dk, "Lh": N @ Bk + X @ B @ Dk, "Mh": Ck @ M.T + Dk @ C @ Y,
         "Kh": N @ Ak @ M.T + N @ Bk @ C @ Y + X @ B @ Ck @ M.T + X @ (A + B @ Dk @ C) @ Y}
    (Ar, Br, Cr, Dr), cond = _reconstruct(SimpleNamespace(n=n, A=A, B2=B, C2=C), v)
    assert cond == pytest.approx(np.linalg.cond(np.eye(n) - X @ Y), rel=1e-10)
    w = np.array([0.0, 0.3, 1.0, 7.0])
    ref = ct.frequency_response(ct.ss(Ak, Bk, Ck, Dk), w).complex
    got = ct.frequency_response(ct.ss(Ar, Br, Cr, Dr), w).complex
    np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())


def test_attempts_name_their_routes():
    """``result.attempts`` names each solve's coordinates: on a regular plant the first is
    anchored at the Riccati solutions; with ``scale=False`` every solve is in the plant's
    own coordinates (no anchor)."""
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    r = lmi.synthesize(prob)
    assert r.success and r.attempts[0]["route"] == "riccati-anchor"
    keys = {"route", "obj_scale", "margin", "condition", "status", "solver_status", "bound",
            "value", "success", "seconds", "input_scales"}
    assert all(set(a) == keys for a in r.attempts)
    assert r.attempts[0]["bound"] >= r.attempts[0]["value"] > 0
    r = lmi.synthesize(prob, scale=False)
    assert r.success and r.attempts[0]["route"] == "balanced"
    # a given objective scale is the first solve's (instead of the Riccati estimate)
    r = lmi.synthesize(prob, obj_scale=3.0)
    assert r.success and r.attempts[0]["obj_scale"] == 3.0


def test_max_norm_bounds_every_solve(monkeypatch):
    """``max_norm`` reaches every SDP built, the conditioning solve's too (the LMI class
    records what it was given)."""
    import lmi._synthesis as syn
    seen = []
    orig = syn._LMI.__init__

    def record(self, S, kinds, regions, margin, max_norm, *a, **k):
        seen.append(max_norm)
        orig(self, S, kinds, regions, margin, max_norm, *a, **k)
    monkeypatch.setattr(syn._LMI, "__init__", record)
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    r = lmi.synthesize(prob, retry=False, condition=True, max_norm=1e6)
    assert r.success and len(seen) == 2 and seen == [1e6, 1e6]


def test_h2_goals_whose_feedthroughs_no_single_dk_cancels():
    """Two H2 goals, each cancellable on its own (D11 = 1 by D_K = −1, D11 = 2 by D_K = −2,
    D12 = D21 = 1) but not by one D_K: a GoalError before any solve, naming the goal."""
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0], [1.0]], [[1.0, 1.0], [2.0, 1.0], [1.0, 0.0]])
    prob = Problem(P, 1, 1, objective=H2(outputs=[0]), constraints=[H2(outputs=[1], bound=10.0)])
    with pytest.raises(GoalError, match="no controller feedthrough D_K makes"):
        lmi.synthesize(prob)
    for out, dk in ((0, -1.0), (1, -2.0)):          # alone, each is solved with that D_K
        r = lmi.synthesize(Problem(P, 1, 1, objective=H2(outputs=[out])))
        assert r.success and float(np.asarray(r.K.D)[0, 0]) == pytest.approx(dk, rel=1e-13)


def test_closed_loop_anchor_is_the_closed_loop_gramian_certificate():
    """The fallback anchor of the refinement, ``(X0, Y0)`` from a verified controller's
    closed loop: Y0 = P11 and X0 = (P⁻¹)11 of the controllability Gramian P of the loop
    driven by the goals' normalised inputs — against SciPy's Lyapunov solver on
    python-control's LFT (states ordered plant, then controller)."""
    from lmi._synthesis import _closed_loop_anchor
    from h2hinf.models import random_plant
    # two disturbances into a 3-state plant: a well-conditioned Gramian (the anchor
    # regularises a nearly singular one at 1e-12 of its largest eigenvalue)
    P = random_plant(np.random.default_rng(6), 3, nw=2, nu=1, nz=2, ny=1)
    prob = Problem(P, 1, 1, objective=Hinf())
    r = lmi.synthesize(prob)
    g = 1.7                                             # the objective's scale
    X0, Y0 = _closed_loop_anchor(prob, r.K, [g])
    cl = P.lft(r.K, nu=1, ny=1)
    Bw = np.asarray(cl.B) / np.sqrt(g)
    Pg = sla.solve_continuous_lyapunov(np.asarray(cl.A), -Bw @ Bw.T)
    assert np.linalg.cond(Pg) < 1e8
    n = P.nstates
    np.testing.assert_allclose(Y0, Pg[:n, :n], rtol=1e-7, atol=1e-12 * np.abs(Pg).max())
    np.testing.assert_allclose(X0, np.linalg.inv(Pg)[:n, :n], rtol=1e-6)


def test_objective_estimate_of_a_regular_h2_goal_is_the_riccati_optimum():
    """On a regular plant the estimate is the H2 objective under the H2 Riccati controller,
    i.e. the H2 optimum: python-control's h2syn (SB10HD) controller scored by SLICOT AB13BD,
    with measurement and control scales far from 1 (the estimate normalises both)."""
    from conftest import ab13bd
    from h2hinf.models import random_plant
    from lmi._synthesis import _objective_estimate
    P = random_plant(np.random.default_rng(12), 4, nw=2, nu=1, nz=2, ny=1)
    B, C, D = np.array(P.B), np.array(P.C), np.array(P.D)
    B[:, 2] *= 30.0                                  # control input 30× stronger
    C[2], D[2] = C[2] / 40.0, D[2] / 40.0            # measurement in other units
    P = ct.ss(P.A, B, C, D)
    est = _objective_estimate(Problem(P, 1, 1, objective=H2()))
    K = ct.h2syn(P, 1, 1)
    assert est == pytest.approx(ab13bd(P.lft(K, nu=1, ny=1)), rel=1e-6)


def test_riccati_state_scaling_balances_the_riccati_diagonals():
    """``lmi.riccati_state_scaling``'s factors s (powers of two), applied on top of the
    balancing D of ``synthesize`` (x = D S x̃), make the diagonals of the H2 Riccati solutions
    equal within the rounding: X̃_ii / Ỹ_ii ∈ [1/4, 4] — X and Y from SciPy's CARE solver on
    a plant whose states span six decades (before: up to 38)."""
    from h2hinf import balance_states
    from h2hinf.models import random_plant
    P = random_plant(np.random.default_rng(3), 5, nw=2, nu=1, nz=2, ny=1)
    t = np.logspace(-3, 3, 5)
    P = ct.ss(np.diag(1 / t) @ P.A @ np.diag(t), np.diag(1 / t) @ P.B, P.C @ np.diag(t), P.D)
    s = lmi.riccati_state_scaling(Problem(P, 1, 1, objective=H2()), [0, 1], [0, 1])
    assert np.all(np.log2(s) == np.round(np.log2(s)))
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    B1, B2, C1, C2, D12, D21 = B[:, :2], B[:, 2:], C[:2], C[2:], D[:2, 2:], D[2:, :2]
    X = sla.solve_continuous_are(A, B2, C1.T @ C1, D12.T @ D12, s=C1.T @ D12)
    Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, s=B1 @ D21.T)
    T = balance_states(A, B, C) * s
    ratio = np.diag(X) * T ** 2 / (np.diag(Y) / T ** 2)
    assert np.all((ratio >= 0.25) & (ratio <= 4.0)), ratio


class _ForcedAttempts:
    """A stand-in for ``_attempt`` that records each call and fails the calls ``fail(i, kw)``
    picks (the real solve's result, with its solution and verification taken away)."""

    def __init__(self, monkeypatch, fail, nan_bound=()):
        import lmi._synthesis as syn
        self.calls, self.fail, self.nan_bound, self.orig = [], fail, nan_bound, syn._attempt
        monkeypatch.setattr(syn, "_attempt", self)

    def __call__(self, problem, kinds, **kw):
        from h2hinf import SOLVER_ERROR
        i = len(self.calls)
        self.calls.append(kw)
        r = self.orig(problem, kinds, **kw)
        if i in self.nan_bound:             # a solution whose bound came out non-finite
            r.bounds = [np.nan] + list(r.bounds[1:])
            r.success, r.status = False, OPTIMAL_INACCURATE
        elif self.fail(i, kw):
            r.X = r.Y = r.K = None
            r.bounds = [np.nan] * len(r.bounds)
            r.values = [np.inf] * len(r.values)
            r.success, r.status, r.message = False, SOLVER_ERROR, "forced failure"
        return r


def test_the_retry_ladder_runs_its_rungs_in_order(monkeypatch):
    """Every solve failing: the ladder's rungs in the documented order, each named, and a
    result that is not success (its message the first solve's and the count of solves)."""
    forced = _ForcedAttempts(monkeypatch, lambda i, kw: True)
    P, part = scherer_ex7()
    r = lmi.synthesize(Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"])))
    assert not r.success
    assert [a["route"] for a in r.attempts] == [
        "riccati-anchor", "conditioned", "balanced", "plain", "plain-rescaled",
        "plain-riccati-anchor", "larger-margin"]
    assert re.fullmatch(r"forced failure \(best of 7 solves, see result\.attempts\)", r.message)
    assert len(forced.calls) == 7


def test_a_refinement_that_fails_falls_back_to_the_closed_loop_certificate(monkeypatch):
    """The first solve verified at a bound far from its scale (obj_scale = 100, so it is
    refined), the refinement's solve failing: the next rung is anchored at the verified
    controller's closed-loop certificate (its Lyapunov pair passed to the solve), and when
    that fails too, the coordinates-only re-solve; the first solve's controller is kept."""
    forced = _ForcedAttempts(monkeypatch, lambda i, kw: i in (1, 2))
    P, part = scherer_ex7()
    r = lmi.synthesize(Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"])), obj_scale=100.0)
    routes = [a["route"] for a in r.attempts]
    assert routes[:4] == ["riccati-anchor", "lmi-anchor-1", "lmi-anchor-closed-loop-1",
                          "lmi-anchor-coordinates-1"]
    assert forced.calls[1]["lyap"] is not None and forced.calls[2]["lyap"] is not None
    assert forced.calls[3]["lyap"] is None
    assert r.success


def test_a_first_solve_with_a_non_finite_bound_is_not_refined(monkeypatch):
    """A solution whose bound is not finite is no certificate to anchor at: the ladder goes on
    to the conditioning solve instead of a refinement."""
    _ForcedAttempts(monkeypatch, lambda i, kw: False, nan_bound=(0,))
    P, part = scherer_ex7()
    r = lmi.synthesize(Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"])))
    assert [a["route"] for a in r.attempts][:2] == ["riccati-anchor", "conditioned"]


def test_a_diagnosis_with_nothing_to_report_adds_nothing(monkeypatch):
    """Two goals, every solve failing (the goal-alone solves of the diagnosis too) and the
    H∞ constraint loose (not provably impossible): the message is the first solve's and the
    count of solves, nothing between them."""
    _ForcedAttempts(monkeypatch, lambda i, kw: True)
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=1e3)])
    r = lmi.synthesize(prob)
    assert not r.success
    assert re.fullmatch(r"forced failure \(best of \d+ solves, see result\.attempts\)", r.message), \
        r.message


# -- per-goal input factors (matched_input_scales) ---------------------------------------

def test_matched_input_scales_give_a_constraint_the_objectives_input_and_are_coordinate_free():
    """1/(s+1)³ with S and KS from r: r enters the measurement as the noise n does, at 1 against
    −0.1 (the plant's data), so both H∞ constraints get 0.1; a state transformation leaves
    them; inputs in no objective direction keep 1."""
    from h2hinf.models import third_order_mixed
    prob, P = third_order_mixed()
    assert lmi.matched_input_scales(prob) == pytest.approx([1.0, 0.1, 0.1], rel=1e-12)
    T = np.random.default_rng(3).standard_normal((3, 3)) + 3 * np.eye(3)
    Ti = np.linalg.inv(T)
    Pt = ct.ss(Ti @ P.A @ T, Ti @ P.B, P.C @ T, P.D, inputs=P.input_labels,
               outputs=P.output_labels)
    prob_t = Problem(Pt, 1, 1, objective=prob.objective, constraints=prob.constraints)
    assert lmi.matched_input_scales(prob_t) == pytest.approx([1.0, 0.1, 0.1], rel=1e-9)
    # Scherer Ex. 7: both goals driven by the same w: nothing to match
    S, part = scherer_ex7()
    pe = Problem(S, 1, 1, objective=H2(0, part["h2_outputs"]),
                 constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    assert np.all(lmi.matched_input_scales(pe) == 1.0)
    with pytest.raises(DimensionError, match="one per goal"):
        lmi.synthesize(pe, input_scales=[1.0])
    with pytest.raises(ArgumentError, match="input_scales"):
        lmi.synthesize(pe, input_scales="auto")


@pytest.mark.parametrize("a", [0.8, 2.0])
def test_any_input_factor_gives_certificates_with_its_own_conservatism(a):
    """(a B_j, C_j / a) is the same transfer function: every factor gives a sufficient condition,
    so the bounds are certificates (AB13DD and Lyapunov, check_verified) — but not the same
    bound: at 1, Scherer Ex. 7 (H2 s.t. H∞ ≤ 15) is the published 11.4."""
    S, part = scherer_ex7()
    prob = Problem(S, 1, 1, objective=H2(0, part["h2_outputs"]),
                   constraints=[Hinf(0, part["hinf_outputs"], bound=15.0)])
    r1 = lmi.synthesize(prob)
    ra = lmi.synthesize(prob, input_scales=[1.0, a])
    check_verified(prob, r1)
    check_verified(prob, ra)
    assert ra.attempts[0]["input_scales"] == [1.0, a]
    assert abs(ra.bounds[0] - r1.bounds[0]) > 1e-3 * r1.bounds[0]
    assert ra.values[0] >= 7.748350599 * (1 - 1e-6)        # the unconstrained H2 optimum


def _etlf_start_problem():
    """The pipeline's LMI problem (h2hinf.models.etlf_design.start_lmi_problem): the start model (ε = 1e-13)
    at the Riccati start's DAC-balanced Ka; and that Riccati start, balanced."""
    from dataclasses import replace
    from h2hinf.models.etlf_design import _riccati_start, balance_actuators, sized_gains, start_lmi_problem
    from h2hinf.models import ETLFParams, etlf_problem
    path = data_file("gwinc0.6.2_seismic_models.json")
    E = etlf_problem(replace(ETLFParams(), eps=1e-13), path=path)
    Ka0 = sized_gains(E)[0]
    K0, Ka, _ = balance_actuators(E, _riccati_start(E, Ka0)[0], Ka0)
    prob, Ka_lmi = start_lmi_problem(E, Ka0)
    assert np.array_equal(Ka, Ka_lmi)
    return E, Ka, prob, K0


@pytest.mark.parametrize("how", ["svd", "balanced"])
def test_both_reconstructions_invert_the_change_of_variables_on_spread_pairs(how):
    """SGC97 eq. (27) forward from a known controller and a known (X, Y) (an oracle that does
    not use the inverse formulas): both reconstructions return that controller's transfer
    function, also with X, Y ten decades apart and I - XY far from a multiple of I."""
    from lmi._synthesis import _reconstruct
    rng = np.random.default_rng(7)
    n, nu, ny = 6, 2, 2
    for spread in (0.0, 5.0):
        A = rng.standard_normal((n, n))
        B, C = rng.standard_normal((n, nu)), rng.standard_normal((ny, n))
        Ak, Bk = rng.standard_normal((n, n)), rng.standard_normal((n, ny))
        Ck, Dk = rng.standard_normal((nu, n)), rng.standard_normal((nu, ny))
        d = 10.0 ** rng.uniform(-spread, spread, n)
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        Y = (Q * d) @ Q.T
        X = np.linalg.inv(Y) + np.diag(10.0 ** rng.uniform(-1, 1, n))   # X > Y⁻¹
        N, Mt = np.eye(n), np.eye(n) - X @ Y                              # any N Mᵀ = I - XY
        v = {"X": X, "Y": Y, "Nh": Dk,
             "Kh": N @ Ak @ Mt + N @ Bk @ C @ Y + X @ B @ Ck @ Mt + X @ (A + B @ Dk @ C) @ Y,
             "Lh": N @ Bk + X @ B @ Dk, "Mh": Ck @ Mt + Dk @ C @ Y}

        class S:
            pass
        S.n, S.A, S.B2, S.C2 = n, A, B, C
        (Ak2, Bk2, Ck2, Dk2), cond = _reconstruct(S, v, how)
        assert np.isfinite(cond) and cond >= 1
        for w in (0.01, 1.0, 100.0):
            G = Ck @ np.linalg.solve(1j * w * np.eye(n) - Ak, Bk) + Dk
            G2 = Ck2 @ np.linalg.solve(1j * w * np.eye(n) - Ak2, Bk2) + Dk2
            assert np.abs(G2 - G).max() <= 1e-6 * max(1.0, np.abs(G).max())


def test_unverified_controller_is_certified_by_analysis(monkeypatch):
    """A reconstruction that misses the LMI's bound by 0.1 % (every attempt's) is not
    returned as 'unverified' behind a worse route, nor as a success at the LMI's bound: its
    own value is the bound (≥ AB13DD on python-control's lft), certificate 'analysis'."""
    import lmi._synthesis as syn
    from oracles import scored_hinf
    orig = syn._reconstruct

    def off(S, v, how="svd"):
        (Ak, Bk, Ck, Dk), cond = orig(S, v, how)
        return (Ak, Bk, 1.001 * Ck, 1.001 * Dk), cond     # 0.1 % more control effort
    monkeypatch.setattr(syn, "_reconstruct", off)
    P = ct.ss(ct.augw(ct.tf(1, [1, 0.2, 1]), ct.tf([1, 2], [1, 0.02]), ct.tf(0.1, 1)))
    prob = Problem(P, 1, 1, objective=Hinf())
    r = lmi.synthesize(prob)
    assert r.success and r.certificate == "analysis", r.message
    assert any(a["status"] == "unverified" for a in r.attempts)
    assert r.bounds[0] == pytest.approx(r.values[0] * (1 + syn.ANALYSIS_RTOL), rel=1e-12)
    assert r.lmi_bound < r.values[0]
    assert scored_hinf(P, 1, 1, r.K) <= r.bounds[0]
    assert "certified by analysis" in r.message
    monkeypatch.undo()
    r0 = lmi.synthesize(prob)
    assert r0.certificate == "lmi" and r0.bounds[0] <= r.bounds[0]


def test_every_sdp_of_the_package_gets_the_solver_defaults(monkeypatch):
    """Clarabel's settings are lmi._solve's: one thread for every SDP (synthesize and
    hinf_lower_bound alike), no chordal decomposition for the dense synthesis LMIs only, and
    a caller's option overrides one of them (the kwargs cvxpy's solve receives)."""
    import cvxpy as cp
    seen = []
    orig = cp.Problem.solve

    def spy(self, *a, **kw):
        seen.append(kw)
        return orig(self, *a, **kw)
    monkeypatch.setattr(cp.Problem, "solve", spy)
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    lmi.synthesize(prob, retry=False)
    assert seen and all(kw["chordal_decomposition_enable"] is False and kw["max_threads"] == 1
                        for kw in seen)
    seen.clear()
    lmi.hinf_lower_bound(prob.plant)
    assert seen and all(kw["max_threads"] == 1 and "chordal_decomposition_enable" not in kw
                        for kw in seen)
    seen.clear()
    lmi.synthesize(prob, retry=False, solver_options={"max_threads": 2})
    assert all(kw["max_threads"] == 2 for kw in seen)


def test_an_objective_at_the_rounding_level_is_certified_at_that_floor():
    """A plant whose H∞ optimum is zero to double precision (seeded ill_conditioned_plant):
    the LMI's bound 1.1e-13 was below SLICOT AB13DD's 2.3e-13 and the grid's 4.5e-13 of the
    same loop — rounding, not a certificate.  The bound is now lifted to 1e-12 of the
    objective channel's open-loop size (AB13DD on P11 here, the oracle), above both, and the
    message says so."""
    from h2hinf.models import ill_conditioned_plant
    from oracles import grid_hinf, scored_hinf, _ab13dd
    P, ny, nu = ill_conditioned_plant(np.random.default_rng(1633503582))
    prob = Problem(P, ny, nu, objective=Hinf())
    r = lmi.synthesize(prob)
    assert r.success
    nz, nw = P.noutputs - ny, P.ninputs - nu
    p11 = _ab13dd(np.asarray(P.A), np.asarray(P.B)[:, :nw], np.asarray(P.C)[:nz],
                  np.asarray(P.D)[:nz, :nw])
    assert r.bounds[0] == pytest.approx(lmi._synthesis.ROUNDING_FLOOR * p11, rel=1e-6)
    assert scored_hinf(P, ny, nu, r.K) <= r.bounds[0] and grid_hinf(P, ny, nu, r.K) <= r.bounds[0]
    assert "rounding level" in r.message


@pytest.mark.parametrize("seed", range(3))
def test_the_dense_lmi_default_factorisation_gives_qdldls_bound(seed):
    """Issue 36: the synthesis LMIs are solved with Clarabel's faer factorisation where the
    installed Clarabel has it (lmi._solve.dense_defaults); the bound is QDLDL's (the other
    factorisation of the same KKT systems) and the controller is scored by SLICOT."""
    from lmi._solve import _has_faer, dense_defaults
    from h2hinf.models import random_plant
    assert ("direct_solve_method" in dense_defaults("CLARABEL")) == _has_faer()
    assert "direct_solve_method" not in dense_defaults("SCS")
    prob = Problem(random_plant(np.random.default_rng([7, seed]), 8), 1, 1, objective=Hinf())
    r = lmi.synthesize(prob)
    q = lmi.synthesize(prob, solver_options={"direct_solve_method": "qdldl"})
    assert r.success and q.success
    assert r.bounds[0] == pytest.approx(q.bounds[0], rel=1e-6)
    # the bound holds for the returned controller, by AB13DD on its closed loop
    Pcl = prob.goal_channels(r.K)[0]
    A, B, C, D = (np.asarray(M, float) for M in (Pcl.A, Pcl.B, Pcl.C, Pcl.D))
    g = slycot.ab13dd("C", "I", "S", "D", A.shape[0], B.shape[1], C.shape[0], A,
                      np.eye(A.shape[0]), B, C, D)[0]
    assert g <= r.bounds[0] * (1 + 1e-7)
