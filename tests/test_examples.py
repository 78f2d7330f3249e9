"""Every script in examples/ runs, and its numbers are the ones it claims (small sizes)."""

import runpy
from pathlib import Path


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == ["mixed_h2_hinf_tradeoff.py",
                                                              "robust_siso.py"]


def test_robust_siso_example_reaches_hinfsyn():
    r, gam = _load("robust_siso.py")["main"]()
    assert r.success and r.values[0] <= 1.01 * gam


def test_mixed_tradeoff_example():
    rows = _load("mixed_h2_hinf_tradeoff.py")["main"](gammas=(15.0,), order=1, maxiter=30)
    g0, r, s = rows[0]
    assert r.success and r.values[1] <= g0
    assert s.success and s.values[1] <= g0
    # neither beats the unconstrained H2 optimum 7.748350599 (Riccati, published)
    assert min(r.values[0], s.values[0]) >= 7.748350599 * (1 - 1e-6)
