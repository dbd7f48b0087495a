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


def _c8_records(runs=20):
    """The C-8 doublets case's own noisy records (20 Hz, coloured noise of sigma 0.0707, the
    case's seeds), its true parameters and its Cramer-Rao bound."""
    from morbench.identification.cases import get
    from morbench.identification.experiment import Experiment, crlb
    from morbench.identification.runner import run_rng

    case = get("c8")
    e = Experiment(case)
    ys = [e.record(0, run_rng(case, 0, r))[1][:, 0] for r in range(runs)]
    return e.t, e.u[:, 0], ys, np.asarray(case.theta), np.diag(crlb(e, 0))


def _a_from_poles(z, dt):
    return np.real(np.poly(np.log(np.asarray(z, dtype=complex)) / dt))[1:][::-1]


def test_subspace_is_near_the_bound_on_the_c8_doublets():
    # was 1e4 x the bound (nfoursid's N4SID state step, 10 block rows) with 4 of 20 runs
    # failed; measured now on the case's 20 runs: MSE/CRLB 1.27, 0.96, 1.10, 2.89 (a0, a1,
    # b0, b1; Monte Carlo se 0.3, 0.3, 0.3, 0.9; 1.9, 1.6, 1.7, 2.9 on 200 runs)
    t, u, ys, truth, bound = _c8_records()
    est = np.array([morbench.fit(t, u, y, 2, "subspace", num_degree=1,
                                 intersample="foh").info.params for y in ys])
    ratio = ((est - truth) ** 2).mean(axis=0) / bound
    assert np.all(ratio[:3] < 3.0) and ratio[3] < 4.5, ratio


def test_nfoursids_own_state_step_is_what_failed_on_c8():
    # the same R32 (nfoursid's QR step) through nfoursid's N4SID state-sequence regression:
    # poles on the negative real axis in every run at 50 block rows, 1e3 x the bound at 20
    import pandas as pd
    from nfoursid.nfoursid import NFourSID

    t, u, ys, truth, bound = _c8_records()
    dt = t[1] - t[0]
    errs, negative = [], 0
    for y in ys:
        sid = NFourSID(pd.DataFrame({"u": u, "y": y}), output_columns=["y"],
                       input_columns=["u"], num_block_rows=20)
        sid.subspace_identification()
        z = np.linalg.eigvals(sid.system_identification(rank=2)[0].a)
        if np.any((np.abs(z.imag) < 1e-12) & (z.real <= 0)):
            negative += 1
            continue
        errs.append(_a_from_poles(z, dt) - truth[:2])
    ratio = (np.array(errs) ** 2).mean(axis=0) / bound[:2]
    assert np.all(ratio > 100), ratio  # measured 2294, 1876


def test_an_independent_subspace_implementation_agrees_on_c8():
    # SIPPY (sippy-unipi, University of Pisa; not a dependency: skipped without it) on the same
    # records: its PARSIM-K with 40 past and future rows is near the bound too (measured
    # MSE/CRLB of a0, a1: 0.84, 3.07), and its N4SID (the weighting of nfoursid's state step)
    # is 2e3 x the bound at 20 rows, as nfoursid's is: the N4SID step, not the data, failed
    sippy = pytest.importorskip("sippy_unipi")
    t, u, ys, truth, bound = _c8_records()
    dt = t[1] - t[0]

    def ratio(method, rows):
        est = []
        for y in ys:
            m = sippy.system_identification(y, u, method, SS_fixed_order=2, SS_f=rows,
                                            SS_p=rows, tsample=dt)
            est.append(_a_from_poles(np.linalg.eigvals(m.A), dt))
        return ((np.array(est) - truth[:2]) ** 2).mean(axis=0) / bound[:2]

    assert np.all(ratio("PARSIM-K", 40) < 3.5)
    assert np.all(ratio("N4SID", 20) > 100)  # measured 2306, 1885
