"""The small dense kernels run on one BLAS thread (issue 36): hinfnorm, h2norm and tune set
it for systems up to h2hinf._threads.SMALL states, and leave larger ones alone."""

import numpy as np
import pytest
from threadpoolctl import ThreadpoolController

import h2hinf
from h2hinf import _norms, _threads


def _blas_threads():
    return max(i["num_threads"] for i in ThreadpoolController().info() if i["user_api"] == "blas")


def _stable(n, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 1.0) * np.eye(n)
    return A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), np.zeros((2, 2))


@pytest.mark.parametrize("norm, where, kernel", [("hinfnorm", _norms.PreparedSystem, "hamiltonian_eigs"),
                                                 ("h2norm", _norms, "lyap")])
def test_norm_kernels_run_on_one_blas_thread_for_small_systems(monkeypatch, norm, where, kernel):
    import control as ct
    outside = _blas_threads()
    if outside < 2:
        with ThreadpoolController().limit(limits=2, user_api="blas"):
            if _blas_threads() < 2:
                pytest.skip("this BLAS cannot run two threads here")
    seen = []
    real = getattr(where, kernel)

    def spy(*a, **k):
        seen.append(_blas_threads())
        return real(*a, **k)
    monkeypatch.setattr(where, kernel, spy)
    with ThreadpoolController().limit(limits=2, user_api="blas"):
        getattr(h2hinf, norm)(ct.ss(*_stable(20)))
        assert _blas_threads() == 2                    # restored on the way out
    assert seen and set(seen) == {1}


def test_large_systems_keep_the_machines_threads():
    with ThreadpoolController().limit(limits=2, user_api="blas"):
        with _threads.one_blas_thread(_threads.SMALL + 1):
            assert _blas_threads() == 2
        with _threads.one_blas_thread(_threads.SMALL):
            assert _blas_threads() == 1
