"""Quadrature of the modulated quantities (eq. 2.4-2.7, 2.41) against direct integration."""

from __future__ import annotations

import warnings
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad

from morbench.core.errors import MorbenchError
from morbench.core.mft.modulation import (
    _gregory_fractions,
    binomial_coefficients,
    fourier_integrals,
    gregory_end_weights,
    modulated_derivatives,
    modulating_function,
    modulation_grid,
)

T = 2.0


def f(s):
    return np.exp(0.7 * s) + s**3 - 2 * s


def f_deriv(s, i):
    """Analytic i-th derivative of f."""
    poly = np.polyder(np.array([1.0, 0.0, -2.0, 0.0]), i) if i else np.array([1.0, 0.0, -2.0, 0.0])
    return 0.7**i * np.exp(0.7 * s) + np.polyval(poly, s)


def _quad_c(g):
    """Direct adaptive quadrature of a complex integrand (reference values, ~1e-11)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)  # roundoff notice near the 1e-12 floor
        return _quad_c_raw(g)


def _quad_c_raw(g):
    re = quad(lambda s: g(s).real, 0, T, limit=400, epsabs=1e-12, epsrel=1e-11)[0]
    im = quad(lambda s: g(s).imag, 0, T, limit=400, epsabs=1e-12, epsrel=1e-11)[0]
    return re + 1j * im


@pytest.fixture(scope="module")
def reference():
    n, M = 3, 5
    # direct integration of int f^{(i)} phi_{m,n} dt with the analytic derivative
    E = np.array(
        [
            [
                _quad_c(lambda s, i=i, m=m: f_deriv(s, i) * modulating_function(s, m, n, T))
                for m in range(M + 1)
            ]
            for i in range(n + 1)
        ]
    )
    return n, M, E


def test_binomial_and_end_conditions():
    assert np.array_equal(binomial_coefficients(3), [-1.0, 3.0, -3.0, 1.0])
    n = 4
    for d in range(n):  # phi^{(d)} vanishes at both ends for d < n (eq. 2.2)
        for m in (0, 3):
            v = modulating_function(np.array([0.0, T]), m, n, T, d)
            assert np.max(np.abs(v)) < 1e-9
    assert np.abs(modulating_function(np.array([0.0]), 0, n, T, n)[0]) > 1.0


def test_integration_by_parts_identity(reference):
    # the quadrature of (-1)^i int f phi^(i) equals int f^(i) phi (both by quad)
    n, M, E = reference
    for i in range(n + 1):
        for m in (0, M):
            lhs = (-1) ** i * _quad_c(
                lambda s, m=m, i=i: f(s) * modulating_function(s, m, n, T, i)
            )
            assert abs(lhs - E[i, m]) <= 1e-9 * max(1.0, abs(E[i, m]))


@pytest.mark.parametrize("N,tol", [(257, 5e-5), (513, 5e-7), (1025, 5e-9)])
def test_gregory_matches_direct_integration(reference, N, tol):
    n, M, E = reference
    t = np.linspace(0, T, N)
    Q = modulated_derivatives(f(t), modulation_grid(N, t[1] - t[0]), n, M)
    err = np.max(np.abs(Q - E)) / np.max(np.abs(E))
    assert err < tol


def test_gregory_convergence_order(reference):
    n, M, E = reference
    errs = []
    for N in (257, 513):
        t = np.linspace(0, T, N)
        errs.append(
            np.max(np.abs(modulated_derivatives(f(t), modulation_grid(N, t[1] - t[0]), n, M) - E))
        )
    assert errs[0] / errs[1] > 2**6  # q = 6 Gregory: O(h^7) observed


def test_trapezoid_order_and_lower_derivatives(reference):
    # plain trapezoid: O(h^2) for the regressand (i = n); for i < n the
    # integrand vanishes with n-1-i derivatives at the ends -> O(h^(n-i+1)).
    n, M, E = reference
    rel = []
    for N in (257, 513):
        t = np.linspace(0, T, N)
        Q = modulated_derivatives(
            f(t), modulation_grid(N, t[1] - t[0], quadrature="trapezoid"), n, M
        )
        rel.append(np.abs(Q - E).max(axis=1) / np.max(np.abs(E)))
    ratio = rel[0] / rel[1]
    assert 3.5 < ratio[n] < 4.5  # second order
    assert ratio[0] > 15  # i = 0: fourth order (n - i + 1 = 4)
    assert rel[1][0] < 1e-10


def test_periodic_rule_is_exact_for_periodic_data():
    N, Tp = 128, 3.0
    h = Tp / N
    t = np.arange(N) * h
    w0 = 2 * np.pi / Tp
    x = 0.3 + np.cos(2 * w0 * t) - 0.5 * np.sin(5 * w0 * t)
    g = modulation_grid(N, h, quadrature="periodic")
    assert g.T == pytest.approx(Tp)
    F = fourier_integrals(x, g, 8)
    exact = np.zeros(9, complex)
    exact[0] = 0.3 * Tp
    exact[2] = Tp / 2
    exact[5] = 0.25j * Tp  # int -0.5 sin(5 w0 t) exp(-5j w0 t) dt = 0.25j T
    assert np.max(np.abs(F - exact)) < 1e-12


def test_gregory_weights():
    assert _gregory_fractions(2) == (Fraction(-1, 12), Fraction(1, 12))
    d = gregory_end_weights(6)
    assert d.sum() == pytest.approx(0.0, abs=1e-14)


def test_grid_validation():
    with pytest.raises(MorbenchError):
        modulation_grid(100, 0.1, w0=1.2345)  # not a whole number of samples
    with pytest.raises(MorbenchError):
        modulation_grid(100, 0.1, w0=2 * np.pi / 20.0)  # longer than the record
    with pytest.raises(MorbenchError):
        modulation_grid(100, 0.1, quadrature="simpson")
    g = modulation_grid(101, 0.1, w0=2 * np.pi / 5.0)
    assert g.L == 50 and g.T == pytest.approx(5.0)
    with pytest.raises(MorbenchError):
        modulated_derivatives(np.ones(101), g, 2, 3, max_deriv=3)
