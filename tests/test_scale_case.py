"""The scale case: the sparse heat rod generator and AWLS from its line values."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from morbench_cases.scale import (
    ALUMINIUM,
    RodConstants,
    dense_plant,
    frequency_response_sparse,
    heat_rod,
    heat_rod_eigenvalues,
    heat_rod_exact_response,
    output_node,
)

from morbench.core.errors import MorbenchError
from morbench.core.mft.lines import fit_lines, line_frequencies
from morbench.core.mft.reduction import MFTSettings, fit_frequency_samples, settings_for_band
from morbench.core.score import frequency_grid, frequency_response, ser_db
from morbench.core.systems import is_stable

BAND = (0.01, 1.0)


def test_matrices_are_sparse_of_the_stated_size():
    a, b, c, d = heat_rod(2000)
    assert all(sp.issparse(m) for m in (a, b, c, d))
    assert a.shape == (2000, 2000) and b.shape == (2000, 1)
    assert c.shape == (1, 2000) and d.shape == (1, 1)
    assert a.nnz == 3 * 2000 - 2 and b.nnz == 1 and c.nnz == 1 and d.nnz == 0
    assert output_node(2000) == 1000  # x_out = L/2


def test_deterministic():
    m1, m2 = heat_rod(50), heat_rod(50)
    assert all((x != y).nnz == 0 for x, y in zip(m1, m2, strict=True))


def test_analytic_eigenvalues_match_dense_for_small_n():
    a, *_ = heat_rod(40)
    lam = np.sort(np.linalg.eigvals(a.toarray()).real)[::-1]
    np.testing.assert_allclose(lam, heat_rod_eigenvalues(40), rtol=1e-9)


def test_stable_at_full_size():
    a, *_ = heat_rod(2000)
    lam = heat_rod_eigenvalues(2000)
    assert np.all(lam < 0) and lam[0] == pytest.approx(-ALUMINIUM.alpha * (math.pi / 2 / 0.1) ** 2,
                                                        rel=1e-6)
    # the slowest eigenvalues by shift-invert ARPACK agree with the closed form
    vals = spla.eigs(a.tocsc(), k=3, sigma=0.0, which="LM", return_eigenvectors=False)
    np.testing.assert_allclose(np.sort(vals.real)[::-1], lam[:3], rtol=1e-8)
    assert np.max(np.abs(vals.imag)) < 1e-8 * abs(lam[0])
    # and A v = lambda v for the closed-form eigenvector of the fastest mode
    j, n = 2000, 2000
    v = np.cos((j - 0.5) * math.pi * np.arange(n) / n)
    np.testing.assert_allclose(a @ v, lam[-1] * v, atol=1e-8 * abs(lam[-1]))


def test_sparse_response_equals_dense_formula():
    n = 60
    a, b, c, d = heat_rod(n)
    w = np.logspace(-3, 2, 17)
    h = frequency_response_sparse(a, b, c, d, w)
    ad, bd, cd, dd = (m.toarray() for m in (a, b, c, d))
    dense = np.array([(cd @ np.linalg.solve(1j * wi * np.eye(n) - ad, bd))[0, 0] + dd[0, 0]
                      for wi in w])
    np.testing.assert_allclose(h, dense, rtol=1e-10)
    np.testing.assert_allclose(h, frequency_response(dense_plant(n), w), rtol=1e-8)


def test_discretization_converges_to_the_pde():
    w = frequency_grid(BAND, 20)
    exact = heat_rod_exact_response(w)
    errs = [np.max(np.abs(frequency_response_sparse(*heat_rod(n), w) - exact) / np.abs(exact))
            for n in (100, 200)]
    assert errs[1] < 1e-3
    assert 3.5 < errs[0] / errs[1] < 4.5  # second order in h
    dc = (ALUMINIUM.length - ALUMINIUM.x_out) / ALUMINIUM.k
    assert abs(frequency_response_sparse(*heat_rod(200), [1e-7])[0]) == pytest.approx(dc, rel=1e-4)


def test_bad_arguments():
    with pytest.raises(ValueError):
        heat_rod(2)
    with pytest.raises(ValueError):
        heat_rod(10, RodConstants(x_out=0.2))
    a, b, c, d = heat_rod(10)
    with pytest.raises(ValueError):
        frequency_response_sparse(a, c, b, d, [1.0])


@pytest.fixture(scope="module")
def small_rod():
    a, b, c, d = heat_rod(200)
    w = frequency_grid(BAND)
    return (a, b, c, d), w, frequency_response_sparse(a, b, c, d, w)


def test_awls_from_lines_scores_on_a_small_rod(small_rod):
    (a, b, c, d), w, h0 = small_rod
    s = settings_for_band(*BAND)
    model, res = fit_lines(lambda x: frequency_response_sparse(a, b, c, d, x), 6, s)
    assert res.M == 100 and is_stable(model)
    # measured 123.64 dB at n = 200 (123.6 at n = 300 and 2000; bt: 101.5 dB, flbt: 158.9 dB)
    assert ser_db(h0, h0 - frequency_response(model, w)) > 115.0
    # order 3: measured 50.24 dB
    m3, _ = fit_lines(lambda x: frequency_response_sparse(a, b, c, d, x), 3, s)
    assert is_stable(m3) and ser_db(h0, h0 - frequency_response(m3, w)) > 45.0


def test_fit_lines_equals_the_bode_data_path(small_rod):
    (a, b, c, d), w, h0 = small_rod
    s = settings_for_band(*BAND)
    wl = line_frequencies(s, 4)
    hl = frequency_response_sparse(a, b, c, d, wl)
    m1, _ = fit_lines(hl, 4, s)
    m2, _ = fit_frequency_samples(wl, hl, 4, s)
    np.testing.assert_allclose(frequency_response(m1, w), frequency_response(m2, w), rtol=1e-6)


def test_fit_lines_refuses_wrong_line_count():
    s = MFTSettings(fs=1.0, n_samples=64, wb=1.0)
    with pytest.raises(MorbenchError, match="lines"):
        fit_lines(np.ones(3, dtype=complex), 2, s)
