"""Each new effect kind ranked first where it is the only hidden effect, its parameter within
5 % of the truth (the piecewise-linear map: its shape within 5 % in L2).  Data made by scipy
(``cont2discrete``/``dlsim`` under ZOH; for the springs and lags, DOP853 at rtol 1e-10 interval by
interval, :func:`_dop853_zoh`), not by morbench."""

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import ode

from morbench.diagnosis import diagnose, from_arrays

DT, N = 0.05, 3000


def _u(seed):
    rng = np.random.default_rng(seed)
    return signal.lfilter([0.3], [1, -0.7], rng.standard_normal(N)), rng


def _dop853_zoh(rhs, u, n_states, out):
    """The record of ``rhs(t, x, u_k)`` from rest under a held input, state ``out`` sampled:
    scipy's DOP853 (``scipy.integrate.ode``, Hairer's Fortran code: the method of
    ``solve_ivp(method="DOP853")`` without its per-call set-up, ~100x faster here), rtol 1e-10,
    restarted at every sample (the input jumps there)."""
    r = ode(rhs).set_integrator("dop853", rtol=1e-10, atol=1e-12, nsteps=100_000)
    y, x = np.zeros(len(u)), np.zeros(n_states)
    for k in range(len(u) - 1):
        x = r.set_initial_value(x, k * DT).set_f_params(u[k]).integrate((k + 1) * DT)
        assert r.successful()
        y[k + 1] = x[out]
    return y


def _pwl_truth(lo, hi, t):
    s = np.exp(np.r_[t, -np.sum(t)])
    h = (hi - lo) / 4
    x = lo + h * np.arange(5)
    c = x[2]
    v = np.array([c - (s[0] + s[1]) * h, c - s[1] * h, c, c + s[2] * h, c + (s[2] + s[3]) * h])
    return x, v


@pytest.mark.parametrize("t, shape", [((-0.7, 0.5, 0.6), "saturating, asymmetric"),
                                      ((0.8, 0.3, -0.3), "concave (square-root-like)")])
def test_hammerstein_first_and_its_shape(t, shape):
    u, rng = _u(5)
    x, v = _pwl_truth(u.min(), u.max(), np.array(t))
    num, den = [2.0, 4.0], [1.0, 0.8, 4.0]
    sysd = signal.cont2discrete(signal.tf2ss(num, den), DT, method="zoh")
    y = signal.dlsim(sysd, np.interp(u, x, v))[1][:, 0]
    y = y + 0.01 * np.std(y) * rng.standard_normal(N)
    d = diagnose(from_arrays(u, y, dt=DT, intersample="zoh"), {"num": num, "den": den})
    best = d["candidates"][0]
    assert best["kind"] == "hammerstein" and best["significant"]
    assert f"fitted shape: {shape}" in best["evidence"]
    e = d.fits["hammerstein"].model.effect("hammerstein")
    g = np.linspace(u.min(), u.max(), 400)
    ref = np.interp(g, x, v)
    err = np.linalg.norm(e.input_map(g) - ref) / np.linalg.norm(ref - ref.mean())
    assert err < 0.05, err


def test_quadratic_stiffness_first():
    u, rng = _u(8)
    k2 = 1.5

    def f(tt, x, uk):  # ZOH input: constant inside each interval
        return [x[1], 4.0 * uk - 0.8 * x[1] - 4.0 * x[0] - k2 * x[0] ** 2]

    y = _dop853_zoh(f, u, 2, 0)
    y = y + 0.01 * np.std(y) * rng.standard_normal(N)
    d = diagnose(from_arrays(u, y, dt=DT, intersample="zoh"),
                 {"num": [4.0], "den": [1.0, 0.8, 4.0]})
    best = d["candidates"][0]
    assert best["kind"] == "quadratic_stiffness" and best["significant"]
    assert best["params"]["k2"] == pytest.approx(k2, rel=0.05)
    assert math.isfinite(best["uncertainty"]["k2"])


def _three_states(f, u, out, rng):
    """:func:`_dop853_zoh` of three states; state ``out`` sampled, 1 % noise."""
    y = _dop853_zoh(f, u, 3, out)
    return y + 0.01 * np.std(y) * rng.standard_normal(len(u))


def test_sensor_lag_first_on_a_restoring_force_model():
    """A Duffing oscillator read through a first-order sensor (DOP853, 3 states): the model
    with its cubic spring misses the sensor; the default diagnosis ranks sensor_lag first, its
    pole within 5 %."""
    u, rng = _u(9)
    n = 1500  # (a three-state Runge-Kutta in every evaluation: kept short)
    u = u[:n]
    k3, pole = 2.0, 6.0

    def f(tt, x, uk):
        return [x[1], 4.0 * uk - 0.8 * x[1] - 4.0 * x[0] - k3 * x[0] ** 3,
                pole * (x[0] - x[2])]

    y = _three_states(f, u, 2, rng)
    model = {"num": [4.0], "den": [1.0, 0.8, 4.0],
             "effects": [{"kind": "cubic_stiffness", "params": {"k3": k3}}]}
    d = diagnose(from_arrays(u, y, dt=DT, intersample="zoh"), model)  # the default catalogue
    best = d["candidates"][0]
    assert best["kind"] == "sensor_lag" and best["significant"], d["candidates"][:3]
    assert best["params"]["pole"] == pytest.approx(pole, rel=0.05)
    # the actuator lag, offered beside the spring too, explains it less well (it filters the
    # force, not the measurement)
    lag = next(c for c in d["candidates"] if c["kind"] == "lag")
    assert lag.get("screened") or lag["bic"] > best["bic"] + 10, lag


def test_actuator_lag_first_beside_a_restoring_force():
    """A Duffing oscillator driven through a first-order actuator (DOP853, 3 states): the
    model with its cubic spring misses the actuator; the default diagnosis ranks lag first (the
    actuator lag, now combined with the spring), its pole within 5 %, ahead of the sensor lag."""
    u, rng = _u(10)
    n = 1200
    u = u[:n]
    k3, pole = 2.0, 4.0

    def f(tt, x, uk):
        return [x[1], 4.0 * x[2] - 0.8 * x[1] - 4.0 * x[0] - k3 * x[0] ** 3,
                pole * (uk - x[2])]

    y = _three_states(f, u, 0, rng)
    model = {"num": [4.0], "den": [1.0, 0.8, 4.0],
             "effects": [{"kind": "cubic_stiffness", "params": {"k3": k3}}]}
    d = diagnose(from_arrays(u, y, dt=DT, intersample="zoh"), model)
    best = d["candidates"][0]
    assert best["kind"] == "lag" and best["significant"], d["candidates"][:3]
    assert best["params"]["pole"] == pytest.approx(pole, rel=0.05)
    sensor = next(c for c in d["candidates"] if c["kind"] == "sensor_lag")
    assert sensor.get("screened") or sensor["bic"] > best["bic"] + 10, sensor
