"""The sampled loop's poles in the delta operator (h2hinf.models.etlf_design): z = 1 + T·δ, formed without
the e^{AT} − I cancellation, against python-control's z-domain discretisations where those
are accurate, and against the continuous poles where they are not."""

import control as ct
import numpy as np
import pytest

from h2hinf.models.etlf_design import _delta_tustin, _delta_zoh


def _loop(G, K, T, wc):
    Gd = ct.c2d(G, T, method="zoh")
    Kd = ct.c2d(K, T, method="tustin", prewarp_frequency=wc)
    z = np.linalg.eigvals(ct.feedback(Gd * Kd, 1).A)
    d = np.linalg.eigvals(ct.feedback(_delta_zoh(G, T) * _delta_tustin(K, T, wc), 1).A)
    return z, d


def test_delta_poles_match_the_z_domain_at_a_moderate_rate():
    G = ct.ss(ct.tf([1.0], [1.0, 0.4, 4.0]) * ct.tf([1.0], [1.0, 3.0]))
    K = -ct.ss(ct.tf([2.0, 1.0], [1.0, 5.0]))
    T = 1 / 50.0
    z, d = _loop(G, K, T, wc=2.0)
    np.testing.assert_allclose(np.sort_complex(1 + T * d), np.sort_complex(z), atol=1e-12)


def test_slow_poles_keep_their_digits_at_a_high_rate():
    """A continuous closed-loop pole at −0.01 rad/s sampled at 16384 Hz: |z| = 1 − 6e-7. The
    delta form gives the pole to ~1e-9 rad/s (the continuous loop's, as T → 0)."""
    s = ct.tf("s")
    G = ct.ss(1.0 / (s + 0.01) / (s / 300 + 1))          # a slow plant pole, a fast one
    K = -ct.ss(ct.tf([1e-6], [1.0]))                     # a weak loop: the slow pole stays slow
    T = 1 / 16384.0
    cont = np.linalg.eigvals(ct.feedback(G * K, 1).A)
    _, d = _loop(G, K, T, wc=1.0)
    slow_c = cont[np.argmin(np.abs(cont))]
    slow_d = d[np.argmin(np.abs(d))]
    assert slow_d.real == pytest.approx(slow_c.real, rel=1e-4)
    assert 0.5 * np.log1p(2 * T * slow_d.real + T * T * abs(slow_d) ** 2) < 0
