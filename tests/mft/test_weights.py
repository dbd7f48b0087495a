"""Banded covariances of Lemmas 2-4 and their banded solves."""

from __future__ import annotations

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.core.mft.modulation import binomial_coefficients
from morbench.core.mft.weights import (
    BandedSPD,
    banded_from_spectrum,
    equation_error_covariance,
    lemma2_element,
    lemma4_solve,
    measurement_noise_covariance,
    measurement_noise_spectrum,
    real_imag_covariances,
)


def _dense_CDC(D, p, M, scale=1.0):
    c = binomial_coefficients(p)
    C = np.zeros((M + 1, M + p + 1))
    for m in range(M + 1):
        C[m, m : m + p + 1] = c
    return scale * C @ np.diag(D) @ C.T


def test_lemma2_closed_form_toeplitz():
    p, M = 4, 12
    W = equation_error_covariance(p, M, sigma2=0.3, T=7.0).to_dense()
    for i in range(M + 1):
        for j in range(M + 1):
            assert W[i, j] == pytest.approx(lemma2_element(p, j - i, 0.3, 7.0), abs=1e-14)
    assert (
        lemma2_element(2, 0) == 6.0 and lemma2_element(2, 1) == -4.0 and lemma2_element(2, 3) == 0.0
    )


def test_lemma3_matches_dense_definition():
    den, num = np.array([1.0, 3.0, 8.0]), np.array([5.0])
    p, M, w0 = 3, 9, 0.6
    W = measurement_noise_covariance(
        den, num, w0, p, M, noise="both", variance_ratio=0.5, sigma2=2.0, T=10.0
    )
    k = np.arange(M + p + 1) * w0
    D = np.abs(np.polyval(den, 1j * k)) ** 2 + 0.5 * np.abs(np.polyval(num, 1j * k)) ** 2
    assert np.allclose(W.to_dense(), _dense_CDC(D, p, M, 0.2), rtol=1e-13)
    assert W.bandwidth == p


def test_banded_cholesky_solve_equals_dense_solve():
    rng = np.random.default_rng(3)
    p, M = 3, 15
    D = rng.uniform(0.1, 5.0, M + p + 1)
    W = banded_from_spectrum(D, p, M)
    Wd = _dense_CDC(D, p, M)
    B = rng.standard_normal((M + 1, 4))
    assert np.allclose(W.solve(B), np.linalg.solve(Wd, B), rtol=1e-10, atol=1e-12)
    z = W.whiten(B[:, 0])
    assert z @ z == pytest.approx(B[:, 0] @ np.linalg.solve(Wd, B[:, 0]), rel=1e-10)
    assert W.logdet() == pytest.approx(np.linalg.slogdet(Wd)[1], rel=1e-12)
    U = W.cholesky()
    assert U.shape == (p + 1, M + 1)


def test_lemma4_exact_weights_and_sherman_morrison():
    rng = np.random.default_rng(4)
    p, M, s = 2, 8, 0.7
    D = rng.uniform(0.5, 3.0, M + p + 1)
    W = banded_from_spectrum(D, p, M, s)
    WR, WI = real_imag_covariances(D, p, M, s, exact=True)
    delta = np.sqrt(s * D[0])  # c_0^2 = 1
    eta = np.zeros(M + 1)
    eta[0] = delta
    Wd = W.to_dense()
    assert np.allclose(WR.to_dense(), 0.5 * (Wd + np.outer(eta, eta)))  # eq. 2.82
    assert np.allclose(WI.to_dense(), 0.5 * (Wd - np.outer(eta, eta)))  # eq. 2.83
    b = rng.standard_normal(M + 1)
    assert np.allclose(lemma4_solve(W, delta, b, "R"), WR.solve(b), rtol=1e-10)  # eq. 2.104
    assert np.allclose(lemma4_solve(W, delta, b, "I"), WI.solve(b), rtol=1e-10)  # eq. 2.105
    A1, A2 = real_imag_covariances(D, p, M, s, exact=False)
    assert np.allclose(A1.to_dense(), 0.5 * Wd) and A1 is A2


def test_lemma4_real_imag_covariance_by_simulation():
    # Monte Carlo check of Lemma 4 on modulated discrete white noise (trapezoid grid)
    from morbench.core.mft.modulation import modulated_derivatives, modulation_grid

    rng = np.random.default_rng(5)
    L, p, M, h = 256, 2, 6, 0.05
    grid = modulation_grid(L + 1, h, quadrature="trapezoid")
    X = rng.standard_normal((1500, L + 1))  # unit per-sample variance -> intensity h
    eps = modulated_derivatives(X, grid, p, M, 0)[:, 0, :]  # (runs, M+1)
    WR, WI = real_imag_covariances(np.ones(M + p + 1), p, M, h / grid.T, exact=True)
    CR = np.cov(eps.real.T)
    CI = np.cov(eps.imag.T)
    assert np.allclose(CR, WR.to_dense(), atol=0.12 * WR.to_dense()[0, 0])
    assert np.allclose(CI, WI.to_dense(), atol=0.12 * WR.to_dense()[0, 0])
    assert (
        np.abs(np.mean(eps.real[:, :, None] * eps.imag[:, None, :], axis=0)).max()
        < 0.12 * WR.to_dense()[0, 0]
    )


def test_bad_inputs():
    with pytest.raises(MorbenchError):
        banded_from_spectrum(np.ones(3), 2, 5)
    with pytest.raises(MorbenchError):
        banded_from_spectrum(-np.ones(8), 2, 5)
    with pytest.raises(MorbenchError):
        measurement_noise_spectrum([1, 2], [1], np.arange(3.0), noise="colored")
    with pytest.raises(MorbenchError):
        BandedSPD(np.array([[0.0, 5.0], [1.0, -1.0]]))
    with pytest.raises(MorbenchError):
        lemma4_solve(equation_error_covariance(2, 3), 1.0, np.ones(4), "X")
