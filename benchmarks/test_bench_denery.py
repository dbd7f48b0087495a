"""Denery's combined algorithm and Passeri's estimator against the peers a user would pick.

Peers (measured in the same run): for output error, ``scipy.optimize.least_squares`` on the
exact ZOH simulation of the transfer-function coefficients (what one writes without morbench);
for Passeri, plain least squares of the same regression (``numpy.linalg.lstsq``, no noise
compensation).  Report ratios from ``make bench`` (results/benchmarks.md).  Kept small so that
``make test`` runs each once, untimed.
"""

import numpy as np
import pytest
import scipy.signal as sig
from scipy.optimize import least_squares

from morbench.core.threads import single_threaded_blas
from morbench.identification.bench import C8_THETA, record
from morbench.identification.passeri import PasseriSetup, estimate
from morbench.identification.registry import get_identifier
from morbench.studies import passeri_study as ps


@pytest.fixture(scope="module")
def c8():
    t, u, y, _ = record(1500, 0.005)
    return t, u, y


def _sim(theta, u, dt):
    a0, a1, b0, b1 = theta  # observer form: no transfer-function normalization warnings
    A = np.array([[-a1, 1.0], [-a0, 0.0]])
    d = sig.cont2discrete((A, np.array([[b1], [b0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                          dt, "zoh")
    return sig.dlsim((*d[:4], dt), u)[1].ravel()


def _scipy_oe(t, u, y):
    start = np.array([1.0, 2.0, 0.0, 0.0])  # poles at -1 (Denery's nominal start)
    dt = t[1] - t[0]
    return least_squares(lambda th: _sim(th, u, dt) - y, start).x


def test_bench_combined(benchmark, c8):
    t, u, y = c8
    with single_threaded_blas():
        r = benchmark(get_identifier("combined").identify, t, u, y, 2, intersample="zoh")
    np.testing.assert_allclose(r.params, C8_THETA, rtol=0.2)


def test_bench_peer_scipy_output_error(benchmark, c8):
    t, u, y = c8
    with single_threaded_blas():
        th = benchmark(_scipy_oe, t, u, y)
    np.testing.assert_allclose(th, C8_THETA, rtol=0.2)


def _passeri_data():
    F, G, H = ps.longitudinal()
    z, w, R, Q = ps.simulate(F, G, H, 207, 40.0, np.random.default_rng(3))
    return z, w, R, Q


def test_bench_passeri(benchmark):
    z, w, R, Q = _passeri_data()
    setup = PasseriSetup.make(4, 3, 1, R=R, Q=Q)
    with single_threaded_blas():
        out = benchmark(estimate, setup, z, w, [200])
    assert out[200][0] is not None


def test_bench_peer_plain_least_squares(benchmark):
    z, w, _, _ = _passeri_data()
    # the same regression S zbar(k+1) on [S zbar(k); wbar(k)], no compensation
    target = np.hstack([z[1:-1], z[2:, :1]])
    reg = np.hstack([z[:-2], z[1:-1, :1], w[:-2], w[1:-1]])

    def plain():
        return np.linalg.lstsq(reg, target, rcond=None)[0]

    with single_threaded_blas():
        sol = benchmark(plain)
    assert sol.shape == (6, 4)
