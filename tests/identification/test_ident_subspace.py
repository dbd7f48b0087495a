"""``subspace`` (nfoursid's PO-MOESP, poles to continuous time, numerator by least squares under
the hold) on data made by scipy's ZOH discretization, and its refusals."""

import sys

import numpy as np
import pytest
from scipy import signal

import morbench
from morbench.errors import MorbenchError

pytest.importorskip("nfoursid")


def _held_white_record(dt, N, seed=0):
    """y of 5 / (s^2 + 3 s + 8) for a white input held over each sample: scipy cont2discrete
    (ZOH) and dlsim, independent of the identifier's lsim columns."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(N)
    A, B, C = np.array([[-3.0, -8.0], [1.0, 0.0]]), np.array([[1.0], [0.0]]), [[0.0, 5.0]]
    sysd = signal.cont2discrete((A, B, C, [[0.0]]), dt, method="zoh")
    _, y, _ = signal.dlsim(sysd, u)
    return np.arange(N) * dt, u, y.ravel()


def test_subspace_recovers_a_held_input_system_without_noise():
    t, u, y = _held_white_record(0.2, 400)
    m = morbench.fit(t, u, y, 2, "subspace", num_degree=0, intersample="zoh")
    # exact data of an order-2 discrete system: only rounding (measured 1e-9)
    np.testing.assert_allclose(m.info.params, [8.0, 3.0, 5.0], rtol=1e-6)
    assert m.info.covariance is None and m.info.param_names == ["a0", "a1", "b0"]


def test_subspace_is_consistent_under_white_output_noise():
    # 12 records of 1500 samples, NSR 12.7 %: the mean within 4 standard errors of the truth
    est = []
    for seed in range(12):
        t, u, y = _held_white_record(0.2, 1500, seed)
        yn = y + 0.127 * np.std(y) * np.random.default_rng(100 + seed).standard_normal(y.size)
        est.append(morbench.fit(t, u, yn, 2, "subspace", num_degree=0,
                                intersample="zoh").info.params)
    est = np.array(est)
    se = est.std(axis=0, ddof=1) / np.sqrt(len(est))
    assert np.all(np.abs(est.mean(axis=0) - [8.0, 3.0, 5.0]) < 4 * se + 1e-3), est.mean(axis=0)


def test_subspace_refusals(monkeypatch):
    t, u, y = _held_white_record(0.2, 400)
    with pytest.raises(MorbenchError, match="num_block_rows"):
        morbench.fit(t, u, y, 2, "subspace", num_block_rows=150)
    monkeypatch.setitem(sys.modules, "nfoursid.nfoursid", None)  # the package not installed
    with pytest.raises(MorbenchError, match=r"morbench\[subspace\]"):
        morbench.fit(t, u, y, 2, "subspace")
