"""compare._bounds.hinf_lower_bound: max(γ_FI, γ_FC) ≤ the full-order H∞ optimum."""

import control as ct
import numpy as np
import pytest

import lmi
from h2hinf import Hinf, Plant, Problem
from h2hinf.models import load_compleib

from lmi import hinf_lower_bound
from h2hinf.models import random_plant
from conftest import data_file, reference_case

slycot = pytest.importorskip("slycot")
from oracles import riccati_hinf_bisection

# published full-order optima (reference_cases.json gives the sources)
CASES = [("sgc97_ex7_hinf", 9.5081), ("zdg_ex19_1_hinf_extra", 2 + np.sqrt(6)),
         ("sp_ex2_11_mixsyn", 1.37), ("dyad_difficult_hinf", 0.806)]


@pytest.mark.parametrize("cid,published", CASES)
def test_below_published_optima(cid, published):
    c = reference_case(cid)
    P = ct.ss(c["A"], c["B"], c["C"], c["D"])
    lb = hinf_lower_bound(Plant(P, c["nmeas"], c["ncon"]))
    assert np.isfinite(lb["bound"]) and lb["bound"] > 0
    # published to 3-5 digits: the bound may not exceed it by more than that
    assert lb["bound"] <= published * (1 + 5e-4)


@pytest.mark.parametrize("seed", range(3))
def test_below_the_riccati_optimum_and_tight_under_full_information(seed):
    """Regular random plants: bound ≤ SB10FD bisection's optimum.  With y = [x; w]
    (full information) output feedback *is* the FI problem: the bound is the optimum,
    reached by the output-feedback LMI's controller (recomputed with AB13DD)."""
    rng = np.random.default_rng(seed)
    P = random_plant(rng, 5, nw=2, nu=1, nz=2, ny=1)
    lb = hinf_lower_bound(Plant(P, 1, 1))
    gam, _ = riccati_hinf_bisection(P, 1, 1, hi=1e4, rtol=1e-6)
    assert lb["bound"] <= gam * (1 + 1e-6)
    # full information: measurements x and w
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    n, nw = A.shape[0], 2
    Cfi = np.vstack([C[:2], np.eye(n), np.zeros((nw, n))])
    Dfi = np.vstack([D[:2], np.hstack([np.zeros((n, nw)), np.zeros((n, 1))]),
                     np.hstack([np.eye(nw), np.zeros((nw, 1))])])
    Pfi = ct.ss(A, B, Cfi, Dfi)
    prob = Problem(Pfi, n + nw, 1, objective=Hinf())
    lbfi = hinf_lower_bound(prob.plant)
    r = lmi.synthesize(prob)
    assert r.success, r.message
    ch = prob.goal_channels(r.K)[0]
    Ac, Bc, Cc, Dc = (np.asarray(M) for M in (ch.A, ch.B, ch.C, ch.D))
    ach = slycot.ab13dd("C", "I", "S", "D", Ac.shape[0], Bc.shape[1], Cc.shape[0], Ac,
                        np.eye(Ac.shape[0]), Bc, Cc, Dc, 1e-10)[0]
    assert lbfi["bound"] <= ach * (1 + 1e-6)
    assert lbfi["bound"] >= ach * (1 - 1e-3)


@pytest.mark.parametrize("name", ["AC18", "CSE1", "CM1_IS", "ROC4"])
def test_singular_compleib_bound_reliable_only_below_the_lmi_value(name):
    """D21 (and D12) rank deficient.  A bound flagged reliable lies below the LMI
    controller's value (an achieved full-order value, AB13DD-checked in test_lmi); on ROC4
    (D12 = D21 = 0) the full-control SDP ends optimal_inaccurate at 20.48 while the LMI
    controller achieves 17.92: that bound must be flagged unreliable."""
    P, info = load_compleib(name, path=data_file("compleib.json"))
    prob = Problem(P, info["nmeas"], info["ncon"], objective=Hinf())
    lb = hinf_lower_bound(prob.plant)
    r = lmi.synthesize(prob)
    assert r.success, r.message
    if lb["reliable"]:
        assert lb["bound"] <= r.values[0] * (1 + 1e-6)
    if name == "ROC4":
        # the inaccurate primal (20.48 > 17.92) is never the reported reliable bound: either it
        # is flagged unreliable, or a level certified infeasible below it replaces it
        assert lb["bound"] <= r.values[0] * (1 + 1e-6) or not lb["reliable"]
    if name == "CSE1":                 # both sides optimal: the bound is usable here
        assert lb["reliable"] and lb["bound"] > 0


def test_an_inaccurate_side_is_replaced_by_a_certified_level():
    """Scherer Ex. 7's H∞ channel: the full-control SDP's infimum lies where its Lyapunov
    matrix turns singular, and Clarabel may end it optimal_inaccurate (7.73 on one machine).
    Whatever the solver does, a bound flagged reliable lies below the output-feedback optimum
    (the published 9.5081 and an SB10FD γ-bisection) and above the constraint bound 5 that the
    infeasibility diagnosis must prove impossible."""
    from h2hinf.models import scherer_ex7
    P, part = scherer_ex7()
    prob = Problem(P, 1, 1, objective=Hinf(0, part["hinf_outputs"]))
    lb = hinf_lower_bound(prob.plant)
    assert lb["reliable"], lb
    gam, _ = riccati_hinf_bisection(prob.plant.sys, 1, 1, hi=1e3, rtol=1e-6)
    assert 5.0 < lb["bound"] <= min(9.5081 * (1 + 5e-4), gam * (1 + 1e-6))
