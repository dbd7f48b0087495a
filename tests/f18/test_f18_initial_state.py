"""Appendix C (reversed-time observer) against least squares: agreement without noise, and
their variances under noise (Monte Carlo, seeded)."""

import control as ct
import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.identification.initial_state import lstsq_initial_state, observer_initial_state

X0 = np.array([0.01, -0.02, 0.005, 0.03])


@pytest.fixture(scope="module")
def record(lateral):
    c, df = lateral
    sys = c.state_space()
    t = df.t.to_numpy()
    U = df[c.inputs].to_numpy()
    y = signal.lsim((sys.A, sys.B, sys.C, sys.D), U, t, X0=X0)[1]
    return sys, t, U, y


def test_noise_free_agreement(record):
    # decay 10: the observer's start error shrinks by |e^{-(A+LC)T}| ~ 4.5e-5; both within
    # 1e-3 relative of the true x0 and of each other
    sys, t, U, y = record
    ob = observer_initial_state(sys, t, U, y)
    ls = lstsq_initial_state(sys, t, U, y)
    assert ob.residual_decay < 1e-4
    assert np.max(np.abs(ls.x0 - X0)) < 1e-9
    assert np.max(np.abs(ob.x0 - X0)) < 1e-3 * np.max(np.abs(X0))
    assert np.max(np.abs(ob.x0 - ls.x0)) < 1e-3 * np.max(np.abs(X0))


def test_faster_observer_converges_further(record):
    sys, t, U, y = record
    e10 = np.abs(observer_initial_state(sys, t, U, y, decay=10).x0 - X0).max()
    e20 = np.abs(observer_initial_state(sys, t, U, y, decay=20).x0 - X0).max()
    assert e20 < e10


def test_transfer_function_model_and_single_output(longitudinal):
    # through a TransferFunction (minimal realization by control.ss): both agree with each other
    c, df = longitudinal
    H = c.published_tf(["q"])
    sys = ct.ss(H)
    t = df.t.to_numpy()
    u = df["delta_h"].to_numpy()
    x0 = np.array([0.3, -0.1])
    y = signal.lsim((sys.A, sys.B, sys.C, sys.D), u, t, X0=x0)[1]
    ob = observer_initial_state(H, t, u, y)
    ls = lstsq_initial_state(H, t, u, y)
    assert np.allclose(ob.x0, ls.x0, atol=1e-3 * np.abs(ls.x0).max())


def test_variance_under_noise(record):
    # 100 seeded runs at sigma = 0.1 deg on every state: least squares is the minimum-variance
    # linear unbiased estimate, the observer is not -- its variance is larger (measured ~2-30x)
    sys, t, U, y = record
    rng = np.random.default_rng(14)
    sig = 0.1 * np.pi / 180
    ob, ls = [], []
    for _ in range(100):
        yn = y + sig * rng.standard_normal(y.shape)
        ob.append(observer_initial_state(sys, t, U, yn).x0)
        ls.append(lstsq_initial_state(sys, t, U, yn).x0)
    ob, ls = np.array(ob), np.array(ls)
    # both unbiased within 3 standard errors
    for est in (ob, ls):
        assert np.all(np.abs(est.mean(0) - X0) < 3 * est.std(0) / 10 + 1e-12)
    assert np.all(ls.var(0) <= ob.var(0))


def test_refusals(record):
    sys, t, U, y = record
    with pytest.raises(MorbenchError, match="input"):
        observer_initial_state(sys, t, U[:, :1], y)
    with pytest.raises(MorbenchError, match="negative real parts"):
        observer_initial_state(sys, t, U, y, poles=[1, -1, -2, -3])
    with pytest.raises(MorbenchError, match="StateSpace"):
        lstsq_initial_state("model", t, U, y)
