"""The output-error engine (morbench/core/outputerror) against what it did not build.

The simulator against ``scipy.signal.lsim`` and ``solve_ivp``; the basis responses against
``scipy.signal.step``/``impulse``; the stable parameterization by round trips and Routh-Hurwitz;
the linear output-error fit on data simulated by ``solve_ivp`` (FOH) and ``scipy.signal.dlsim``
of ``cont2discrete`` (ZOH), with an initial state; the diagnosis fitter without effects and the
``oe`` front end as the same engine.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig
from scipy.integrate import solve_ivp

from morbench.core.errors import MorbenchError
from morbench.core.outputerror import (
    basis_responses,
    companion,
    den_from,
    den_from_params,
    factor_poles,
    fit_linear,
    linear_response,
    mode_basis,
    params_from_poles,
    random_params,
)

DEN = np.real(np.poly([-0.3 + 2.0j, -0.3 - 2.0j, -1.5, -4.0]))  # order 4, a resonance
NUM = np.array([0.5, 2.0, 3.0])  # (0.5 s^2 + 2 s + 3) / DEN


def _input(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.repeat(rng.standard_normal(n // 10 + 1), 10)[:n] + 0.3 * rng.standard_normal(n)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_linear_response_matches_lsim(hold):
    A, B = companion(DEN)
    dt, N = 0.02, 3000
    u = _input(N, 1)
    X, w, Phi = linear_response(A, B, u, dt, hold=hold)
    t = np.arange(N) * dt
    ref = sig.lsim((A, B, np.eye(4), np.zeros((4, 1))), u, t, interp=(hold == "foh"))[2]
    scale = np.abs(ref).max(axis=0)
    assert np.max(np.abs(X - ref) / scale) < 1e-10  # both exact: rounding only
    assert np.allclose(w, u)
    assert np.allclose(Phi, sig.cont2discrete((A, B, np.eye(4), 0 * B), dt)[0], atol=1e-13)


def test_linear_response_with_a_fractional_delay_matches_solve_ivp_under_foh():
    A, B = companion(DEN)
    dt, N, tau = 0.05, 400, 0.137  # 2.74 samples
    u = _input(N, 2)
    X, _, _ = linear_response(A, B, u, dt, tau=tau, hold="foh")
    t = np.arange(N) * dt

    def rhs(s, x):
        # u(t) linear between samples, from u[-1] = 0 (the engine's convention) to u[0]
        v = np.interp(s - tau, np.r_[-dt, t], np.r_[0.0, u], left=0.0)
        return A @ x + B[:, 0] * v

    knots = np.unique(np.r_[t, t[t + tau <= t[-1]] + tau])
    ref = solve_ivp(rhs, (0, t[-1]), np.zeros(4), t_eval=t, rtol=1e-11, atol=1e-13,
                    max_step=dt / 4, first_step=1e-4, method="DOP853").y.T
    assert knots.size > N  # the delay puts kinks inside the intervals
    assert np.max(np.abs(X - ref)) < 1e-7 * np.abs(ref).max()


@pytest.mark.parametrize("kind", ["step", "impulse"])
def test_basis_responses_match_scipy(kind):
    t = np.linspace(0.0, 15.0, 1501)
    got = basis_responses(DEN, t, kind)
    fn = sig.step if kind == "step" else sig.impulse
    for j in range(4):
        ref = fn((np.r_[1.0, np.zeros(j)], DEN), T=t)[1]
        assert np.max(np.abs(got[:, j] - ref)) < 1e-9 * np.abs(ref).max(), j


def test_mode_basis_spans_every_free_response():
    A, B = companion(DEN)
    dt, N = 0.05, 600
    Phi = sig.cont2discrete((A, B, np.eye(4), 0 * B), dt)[0]
    F = mode_basis(Phi, N)
    rng = np.random.default_rng(3)
    for _ in range(3):
        x0, c = rng.standard_normal(4), rng.standard_normal(4)
        t = np.arange(N) * dt
        free = sig.lsim((A, B, c[None, :], [[0.0]]), np.zeros(N), t, X0=x0)[1]
        coef = np.linalg.lstsq(F, free, rcond=None)[0]
        assert np.max(np.abs(F @ coef - free)) < 1e-10 * np.abs(free).max()


# --- the stable parameterization ------------------------------------------------------------
@pytest.mark.parametrize("odd", ["slowest", "fastest"])
def test_factor_poles_round_trips_and_policies(odd):
    p = np.array([-0.3 + 2j, -0.3 - 2j, -1.5, -4.0, -9.0])
    kinds, theta, fixed = factor_poles(p, ws=2.0, odd=odd)
    assert kinds == ["q", "q", "r"] and not fixed
    assert np.allclose(den_from(theta, kinds, fixed, ws=2.0), np.poly(p), rtol=1e-12)
    lin = 2.0 * np.exp(theta[-1])  # the first-order factor's pole
    assert lin == pytest.approx(1.5 if odd == "slowest" else 9.0, rel=1e-12)


def test_unstable_start_poles_are_reflected_or_kept():
    p = np.array([0.0, 2.0, -1.0 + 1j, -1.0 - 1j])  # an integrator and an unstable pole
    kinds, theta, fixed = factor_poles(p, unstable="keep")
    assert kinds == ["q"] and len(fixed) == 2
    assert np.allclose(den_from(theta, kinds, fixed), np.poly(p), atol=1e-12)
    theta = params_from_poles(p, 4, 1.0)
    r = np.roots(den_from_params(theta, 4, 1.0))
    assert np.all(r.real < 0) and np.min(np.abs(r + 2.0)) < 1e-9  # 2 mirrored to -2
    with pytest.raises(MorbenchError, match="4 poles"):
        params_from_poles(p[:3], 4, 1.0)


def test_every_parameter_vector_is_hurwitz():
    rng = np.random.default_rng(4)
    for order in (1, 2, 5, 8):
        for _ in range(20):
            theta = rng.uniform(-6, 6, size=order)
            assert np.all(np.roots(den_from_params(theta, order, 3.0)).real < 0)
        th = random_params(rng, order, 0.1, 10.0, 1.0)
        assert th.size == order


# --- the linear output-error fit ------------------------------------------------------------
def test_fit_linear_recovers_a_model_from_solve_ivp_data_with_an_initial_state():
    A, B = companion(DEN)
    c = np.r_[NUM[::-1], 0.0]  # y = c x for the companion states (strictly proper, deg 2)
    dt, N = 0.02, 2500
    u = _input(N, 5)
    t = np.arange(N) * dt
    x0 = np.array([0.4, -0.2, 0.1, 0.3])
    sol = solve_ivp(lambda s, x: A @ x + B[:, 0] * np.interp(s, t, u), (0, t[-1]), x0,
                    t_eval=t, rtol=1e-11, atol=1e-13, max_step=dt)
    y = c @ sol.y
    start = np.real(np.poly([-0.5 + 1.5j, -0.5 - 1.5j, -1.0, -6.0]))
    res = fit_linear(u, y, dt, start, 3, hold="foh")
    assert res.converged
    assert np.allclose(res.den, DEN, rtol=2e-6)
    assert np.allclose(res.num, NUM, rtol=2e-6)
    assert res.rss < 1e-12 * float(y @ y)


def test_fit_linear_under_zoh_against_dlsim_biproper():
    num = np.array([0.2, 0.5, 2.0, 3.0, 1.0])  # degree 4 over 4: a feedthrough
    dt, N = 0.05, 1500
    u = _input(N, 6)
    sysd = sig.cont2discrete((num, DEN), dt, method="zoh")
    y = sig.dlsim((sysd[0], sysd[1], dt), u)[1][:, 0]
    res = fit_linear(u, y, dt, np.real(np.poly([-0.4 + 2.2j, -0.4 - 2.2j, -1, -5])), 5)
    assert np.allclose(res.num, num, rtol=1e-6) and np.allclose(res.den, DEN, rtol=1e-6)


def test_the_diagnosis_fitter_without_effects_is_the_engine():
    from morbench.diagnosis.model import Model
    from morbench.diagnosis.oefit import fit

    dt, N = 0.05, 800
    u = _input(N, 7)
    y = sig.lsim((NUM, DEN), u, np.arange(N) * dt)[1]
    y = y + 1e-3 * np.random.default_rng(8).standard_normal(N)
    start = np.real(np.poly([-0.5 + 1.5j, -0.5 - 1.5j, -1.0, -6.0]))
    a = fit(u, y, dt, Model(num=np.array([1.0, 1.0, 1.0]), den=start), hold="foh")
    b = fit_linear(u, y, dt, start, 3, hold="foh")
    assert np.array_equal(a.model.den, b.den) and np.array_equal(a.model.num, b.num)
    assert a.rss == b.rss and a.nfev == b.nfev and a.bic == b.bic
