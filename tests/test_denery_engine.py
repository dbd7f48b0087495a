"""Denery's canonical form, sensitivity functions and the three schedules, checked against what
they were not built from: scipy's lsim/dlsim/solve_ivp data, python-control transfer functions,
finite differences."""

import control as ct
import numpy as np
import pytest
import scipy.signal as sig
from scipy.integrate import solve_ivp

from morbench.core.canonical import (
    denery_canonical,
    denery_structure,
    observability_structure,
    passeri_canonical,
    ss_theta,
)
from morbench.core.errors import MorbenchError
from morbench.identification import quasilin
from morbench.identification.registry import get_identifier
from morbench.identification.sensitivity import simulate, transition, unit_responses

C8 = ([-1.913, -1.82], [1.0, 2.276, 2.558])  # Denery eq. 6.3
C8_THETA = np.array([2.558, 2.276, -1.82, -1.913])  # a0, a1, b0, b1


def _record(seed=0, T=10.0, dt=0.05):
    t = np.arange(0.0, T + dt / 2, dt)
    u = 0.1 * np.random.default_rng(seed).standard_normal(t.size)
    return t, u


def test_canonical_form_example_3_2_pattern_and_transfer_function():
    # a random 4th-order 2-output system whose c2 A depends on (c1, c2, c1 A): p = (3, 1)
    rng = np.random.default_rng(3)
    F0 = np.array([[-0.7, 1, 0, 0], [-1.3, 0, 1, 0], [-0.4, 0, 0, 0.5], [0.2, 0, 0, -2.0]])
    H0 = np.array([[1.0, 0, 0, 0], [0.6, 0, 0, 1.0]])
    G0 = rng.standard_normal((4, 1))
    U = rng.standard_normal((4, 4)) + 3 * np.eye(4)  # hide it in other coordinates
    A, B, C = U @ F0 @ np.linalg.inv(U), U @ G0, H0 @ np.linalg.inv(U)
    assert observability_structure(A, C) == (3, 1)
    F, G, H, st = denery_canonical(A, B, C)
    # fixed entries (figure 1, 3.11-3.12) hold; f14 = f24 = 0 as example 3.2 says
    np.testing.assert_allclose(F[~st.F_free], st.F_fixed[~st.F_free], atol=1e-9)
    np.testing.assert_allclose(H[~st.H_free], st.H_fixed[~st.H_free], atol=1e-9)
    assert not st.F_free[0, 3] and not st.F_free[1, 3] and st.H_free[1, 0]
    np.testing.assert_allclose(F, F0, atol=1e-9)  # the canonical realization is unique (3.39)
    g1 = ct.ss2tf(ct.ss(A, B, C, 0))
    g2 = ct.ss2tf(ct.ss(F, G, H, 0))
    w = 1j * np.array([0.3, 1.0, 4.0])
    np.testing.assert_allclose(g1(w), g2(w), rtol=1e-9)


def test_special_case_structure_example_3_3():
    st = denery_structure((2, 2))
    assert st.F_fixed[0, 1] == 1 and st.F_fixed[2, 3] == 1
    assert st.F_free[:, 0].all() and st.F_free[:, 2].all() and not st.H_free.any()
    assert st.count() + 4 <= 4 * (2 + 1)  # at most n (m + p) parameters (section 3.1)


def test_transition_matrix_foh_matches_lsim():
    F = np.array([[-2.276, 1.0], [-2.558, 0.0]])
    Bm = np.array([[-1.913], [-1.82]])
    t, u = _record()
    _, y, _ = sig.lsim((F, Bm, [[1.0, 0.0]], [[0.0]]), u, t)  # lsim interpolates linearly
    x = simulate(F, Bm, u, 0.05, None, "foh")
    np.testing.assert_allclose(x[:, 0], y, atol=1e-12)
    Phi, G0, _ = transition(F, 0.05)
    d = sig.cont2discrete((F, Bm, [[1.0, 0.0]], [[0.0]]), 0.05, "zoh")
    np.testing.assert_allclose(Phi, d[0], rtol=1e-12)
    np.testing.assert_allclose(G0 @ Bm, d[1], rtol=1e-12)


def test_cyclic_sensitivities_equal_direct_ones_and_finite_differences():
    F = np.array([[-2.0, 1.0, 0.0], [-3.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    t, u = _record(1, T=5.0)
    s = np.column_stack([u, np.sin(t)])
    cyc = unit_responses(F, s, 0.05, "average", method="cyclic")
    dirr = unit_responses(F, s, 0.05, "average", method="direct")
    np.testing.assert_allclose(cyc, dirr, atol=1e-10)  # (p + m + 1) solutions suffice (5.32)
    h0 = unit_responses(F, s, 0.05, homogeneous=True)
    h1 = unit_responses(F, s, 0.05, homogeneous=True, method="direct")
    np.testing.assert_allclose(h0, h1, atol=1e-10)
    # the gamma columns are derivatives of the model response: check one by differences
    st = denery_structure((3,))
    model = quasilin.nominal_model(st, 1, 1.5)
    model.G[:] = [[0.3], [-0.2], [1.0]]
    lay = quasilin._gamma_layout(st, np.ones((3, 1), bool), True, True, 1)
    for reading in ("foh", "zoh", "average"):
        for exact in (True, False):
            _, A = quasilin._jacobian(model, lay, u[:, None], np.zeros((u.size, 1)), 0.05, "oe",
                                      reading, "cyclic", exact)
            for j in range(len(lay)):
                e = np.zeros(len(lay))
                e[j] = 1e-6
                yp = quasilin._apply(model, lay, e).response(u[:, None], 0.05, reading)
                ym = quasilin._apply(model, lay, -e).response(u[:, None], 0.05, reading)
                fd = (yp - ym) / 2e-6
                # exact: every column; Denery's (4.16) driven by the sampled y_N: the K
                # columns are O(dt^2) off (measured <= 4 % of the column's peak here)
                approx = lay[j][0] == "K" and not exact
                tol = 5e-2 * np.max(np.abs(fd)) if approx else 1e-6
                np.testing.assert_allclose(fd, A[:, :, j], atol=tol)


@pytest.mark.parametrize("name", ["equation-error", "output-error", "combined"])
@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_noise_free_recovery_of_c8_to_1e6(name, hold):
    t, u = _record()
    if hold == "foh":
        _, y, _ = sig.lsim(C8, u, t)
    else:
        d = sig.cont2discrete(sig.tf2ss(*C8), 0.05, "zoh")
        _, y, _ = sig.dlsim((*d[:4], 0.05), u)
        y = y.ravel()
    r = get_identifier(name).identify(t, u, y, 2, intersample=hold)
    assert r.converged
    np.testing.assert_allclose(r.params, C8_THETA, rtol=1e-6)
    assert r.param_names == ["a0", "a1", "b0", "b1"]


def test_noise_free_recovery_from_solve_ivp_with_initial_state_and_bias():
    # truth from an adaptive ODE solver, input linear between samples, x0 != 0 and a bias
    dt = 0.05
    t = np.arange(0.0, 8.0 + dt / 2, dt)
    u = np.where((t > 0.5) & (t < 1.5), 0.1, 0.0) - np.where((t > 1.5) & (t < 2.5), 0.1, 0.0)
    b, x0 = 0.01, np.array([0.02, -0.05])
    F = np.array([[-2.276, 1.0], [-2.558, 0.0]])
    G = np.array([-1.913, -1.82])

    def rhs(tt, x):
        return F @ x + G * (np.interp(tt, t, u) + b)

    sol = solve_ivp(rhs, (0, t[-1]), x0, t_eval=t, rtol=1e-12, atol=1e-14, max_step=dt / 4)
    y = sol.y[0]
    r = get_identifier("combined").identify(t, u, y, 2, intersample="foh", estimate_x0=True,
                                            estimate_bias=True)
    np.testing.assert_allclose(r.params, C8_THETA, rtol=1e-6)
    np.testing.assert_allclose(r.info["bias"], [b], rtol=1e-5)
    np.testing.assert_allclose(r.info["x0"], x0, rtol=1e-5)


def test_noise_free_two_output_fourth_order_from_the_nominal_start():
    # Denery example 3.3 structure p = (2, 2), data from python-control
    F = np.array([[-1.0, 1, 0.3, 0], [-2.0, 0, 0.1, 0], [0.2, 0, -1.5, 1], [0.1, 0, -3.0, 0]])
    G = np.array([[0.5], [1.0], [-0.3], [0.8]])
    H = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    t, u = _record(2, T=20.0)
    out = ct.forced_response(ct.ss(F, G, H, 0), t, u)
    y = np.asarray(out.outputs).T
    r = get_identifier("combined").identify(t, u, y, 4, intersample="foh", structure=[2, 2],
                                            max_iter=60, num_degree=3)  # as the harness asks
    assert r.converged
    theta, _ = ss_theta(F, G, H)
    np.testing.assert_allclose(r.params, theta, rtol=1e-6, atol=1e-9)


def test_passeri_canonical_is_a_similarity():
    F = np.array([[0.9, 0.1, 0.3], [0.0, 0.8, 0.2], [0.1, 0.0, 0.7]])
    G = np.array([[1.0], [0.5], [0.2]])
    H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    Fc, Gc, Hc = passeri_canonical(F, G, H)
    np.testing.assert_allclose(Hc, np.eye(2, 3), atol=1e-12)
    np.testing.assert_allclose(Fc[0], [0, 0, 1], atol=1e-12)  # first n rows of O are I (3.20)
    np.testing.assert_allclose(np.poly(Fc), np.poly(F), atol=1e-12)


def test_refusals():
    t, u = _record()
    y = np.column_stack([u, u])
    with pytest.raises(MorbenchError, match="has 1 entries but the data have 2 output channels"):
        get_identifier("combined").identify(t, u, y, 2, structure=[2])
    with pytest.raises(MorbenchError, match="switch iteration must be a whole number >= 0"):
        get_identifier("combined").identify(t, u, u, 2, switch=-1)
    with pytest.raises(MorbenchError, match="not uniformly sampled"):
        get_identifier("output-error").identify(t ** 1.1, u, u, 2)
    with pytest.raises(MorbenchError, match="intersample 'bl'"):
        get_identifier("equation-error").identify(t, u, u, 2, intersample="bl")


def test_step_control_never_raises_the_output_error_cost():
    t, u = _record(5, T=6.0)
    _, y, _ = sig.lsim(C8, u, t)
    y = y + 0.3 * np.std(y) * np.random.default_rng(5).standard_normal(y.size)
    st = denery_structure((2,))
    r = quasilin.fit(0.05, u, y, st, schedule="output-error", start=quasilin.nominal_model(st, 1),
                     step_control=True, max_iter=15)
    costs = [h["cost"] for h in r.history]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(costs, costs[1:], strict=False))
