"""srivc's covariance: an information matrix that does not resolve it gives a NaN covariance and
a ``MorbenchWarning`` naming why, never a silent ``None`` (or digits of a singular inverse)."""

from __future__ import annotations

import warnings

import morbench_identifiers.srivc as srivc_mod
import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchWarning
from morbench.identification.registry import get_identifier


def _regressors(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((200, 4))


def test_a_resolved_information_matrix_gives_the_inverse():
    Z = _regressors()
    cov, why = srivc_mod.information_covariance(Z, 0.5, 3)
    assert why == ""
    ref = 0.5 * np.linalg.inv(Z.T @ Z)[:3, :3]
    np.testing.assert_allclose(cov, ref, rtol=1e-10)


@pytest.mark.parametrize("spoil, reason", [
    (lambda Z: np.column_stack([Z, Z[:, 1]]), "singular to working precision"),
    (lambda Z: np.column_stack([Z, 2.0 * Z[:, 0] - Z[:, 2]]), "singular to working precision"),
    (lambda Z: np.column_stack([Z, np.zeros(Z.shape[0])]), "a sensitivity column is zero"),
    (lambda Z: np.where(np.arange(Z.size).reshape(Z.shape) == 7, np.inf, Z), "not finite"),
])
def test_an_unresolved_information_matrix_gives_nan_and_the_reason(spoil, reason):
    # exactly dependent columns: LAPACK's inverse of Z^T Z would not raise (a pivot of
    # rounding size), it would return digits of noise; the scaled condition number (>= 1e15
    # for an exact dependence, any BLAS) is above the 1e12 bound
    cov, why = srivc_mod.information_covariance(spoil(_regressors()), 0.5, 3)
    assert cov.shape == (3, 3) and np.all(np.isnan(cov))
    assert reason in why


def _record():
    t = np.arange(400) * 0.05
    u = np.random.default_rng(3).standard_normal(t.size)
    _, y, _ = signal.lsim(([5.0], [1.0, 3.0, 8.0]), u, t, interp=False)
    return t, u, y


def test_identify_warns_and_reports_nan_when_the_covariance_is_not_resolved(monkeypatch):
    # before: a LinAlgError of the inverse was swallowed by a bare ``pass`` (covariance None,
    # not a word); the plumbing is checked with the helper made to fail
    def unresolved(Z, sigma2, p):
        return np.full((p, p), np.nan), "the information matrix is singular (test)"

    monkeypatch.setattr(srivc_mod, "information_covariance", unresolved)
    t, u, y = _record()
    with pytest.warns(MorbenchWarning, match="no parameter covariance .*singular"):
        res = get_identifier("srivc").identify(t, u, y, 2, num_degree=0, intersample="zoh")
    assert res.covariance is not None and np.all(np.isnan(res.covariance))
    assert np.all(np.isnan(res.std()))
    assert any("no parameter covariance" in w for w in res.warnings)
    assert "singular" in res.info["covariance"]
    # the estimate itself is unaffected: exact ZOH data, 1e-6 relative
    np.testing.assert_allclose(res.params, [8.0, 3.0, 5.0], rtol=1e-6)


def test_a_resolved_covariance_says_so_and_warns_nothing():
    t, u, y = _record()
    y = y + 1e-3 * np.random.default_rng(4).standard_normal(y.size)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MorbenchWarning)
        res = get_identifier("srivc").identify(t, u, y, 2, num_degree=0, intersample="zoh")
    assert res.info["covariance"] == "resolved" and res.warnings == []
    assert np.all(np.isfinite(res.covariance)) and np.all(np.diag(res.covariance) > 0)
