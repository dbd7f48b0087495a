"""``subspace`` (nfoursid's PO-MOESP, poles to continuous time, numerator by least squares under
the hold) on data made by scipy's ZOH discretization, and its refusals."""

import sys

import numpy as np
import pytest
from scipy import signal

import morbench
from morbench.core.errors import MorbenchError

pytest.importorskip("nfoursid")
from morbench_identifiers.subspace import MAX_INPUT_CONDITION, input_condition  # noqa: E402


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



def _shen24_record(nsr=0.0, seed=0):
    """The Shen 2.4 experiment (its quadratic chirp, 256 samples at 25.6 Hz) through the
    case's own simulator, with white output noise of ``nsr`` times its rms."""
    from morbench.identification.cases import get
    from morbench.identification.experiment import Experiment

    e = Experiment(get("shen24-x0zero"))
    y = e.y0[:, 0] + nsr * np.std(e.y0) * np.random.default_rng(seed).standard_normal(e.t.size)
    return e.t, e.u[:, 0], y


def test_the_shen24_chirp_is_refused_as_not_persistently_exciting():
    # the chirp's energy lies below 1.1 Hz of the 12.8 Hz band: its 20-row Hankel matrix has a
    # condition number of 1e16 (1e7 at 6 rows), a white input's is about 1.5
    t, u, y = _shen24_record(0.127)
    with pytest.raises(MorbenchError, match="not persistently exciting of order 20"):
        morbench.fit(t, u, y, 2, "subspace", num_degree=0, intersample="foh")
    rng = np.random.default_rng(0)
    assert input_condition(rng.standard_normal(256), 20) < 3
    assert input_condition(u, 20) > MAX_INPUT_CONDITION


def test_an_independent_realization_fails_on_the_same_records():
    # the evidence that the records, not nfoursid, are at fault: python-control's ERA
    # (eigensys_realization) on Markov parameters estimated from the noise-free shen24 record
    # by control.markov misses the poles exp(s dt) of s^2 + 3 s + 8 by far, as nfoursid's do
    import control as ct

    t, u, y = _shen24_record()
    dt = t[1] - t[0]
    h = np.asarray(ct.markov(y, u, 60, dt=dt, transpose=False)).reshape(1, 1, -1)
    era, _ = ct.eigensys_realization(h, 2, m=20, n=20, dt=dt)
    z = np.sort_complex(np.linalg.eigvals(era.A))
    truth = np.sort_complex(np.exp(np.roots([1.0, 3.0, 8.0]) * dt))
    assert np.max(np.abs(z - truth)) > 0.5  # measured: poles near z = -1
    # on a white held input the same ERA recovers them (the method works where the data do;
    # 60 Markov parameters: the impulse response truncated at 3 % of its peak, measured 4e-4)
    t, u, y = _held_white_record(dt, 256)
    h = np.asarray(ct.markov(y, u, 60, dt=dt, transpose=False)).reshape(1, 1, -1)
    era, _ = ct.eigensys_realization(h, 2, m=20, n=20, dt=dt)
    z = np.sort_complex(np.linalg.eigvals(era.A))
    assert np.max(np.abs(z - truth)) < 2e-3
