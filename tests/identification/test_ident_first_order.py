"""The first-order ML errors of the records and the control-variate MSE
(`experiment.first_order_errors`, `experiment.control_variate_mse`), checked against what
they do not use: sensitivities by central differences of `solve_ivp`, the `oe` identifier's
actual errors, and synthetic data with a known mean."""

import numpy as np
import pytest

from morbench.identification import cases
from morbench.identification.experiment import (
    Experiment,
    control_variate_mse,
    crlb,
    first_order_errors,
)
from morbench.identification.runner import run_rng


def _design_by_solve_ivp(e, x0):
    # d y / d theta and d y / d x0 by central differences of the exact simulator (solve_ivp,
    # DOP853, rtol 1e-11), in the case's own state coordinates; step 1e-5
    th, h = e.case.theta, 1e-5

    def y(theta, x):
        return e.simulate(theta, x).ravel(order="F")

    S = np.column_stack([(y(th + h * d, x0) - y(th - h * d, x0)) / (2 * h)
                         for d in np.eye(th.size)])
    if x0 is None:
        return S
    X = np.column_stack([(y(th, x0 + h * d) - y(th, x0 - h * d)) / (2 * h)
                         for d in np.eye(x0.size)])
    return np.column_stack([S, X])


@pytest.mark.parametrize("name", ["shen24-x0zero", "shen24-x0random"])
def test_first_order_errors_are_the_noise_fitted_on_solve_ivp_sensitivities(name):
    # delta = the theta part of the least-squares fit of the noise on [dy/dtheta, dy/dx0]
    # (X0 a nuisance only when it is random); its bound diag sigma^2 (W^T W)^-1; to 1e-5
    e = Experiment(cases.get(name))
    rng = np.random.default_rng(11)  # not the harness' seeds
    sig = e.sigma(0)[0]
    noise = sig * rng.standard_normal((3, e.t.size, 1))
    random = e.case.initial_state.random
    x0s = np.array([[0.3, -0.2], [-0.5, 0.4], [0.1, 0.9]]) if random else None
    delta, bound = first_order_errors(e, 0, noise, x0s)
    k = e.case.theta.size
    W = None if random else _design_by_solve_ivp(e, None)
    for i in range(3):
        if random:
            W = _design_by_solve_ivp(e, x0s[i])
        want = np.linalg.lstsq(W, noise[i, :, 0], rcond=None)[0][:k]
        np.testing.assert_allclose(delta[i], want, rtol=1e-5, atol=1e-6 * np.abs(want).max())
        np.testing.assert_allclose(bound[i], sig**2 * np.diag(np.linalg.inv(W.T @ W))[:k],
                                   rtol=1e-5)
    # the harness' bound is the mean of the runs' bounds
    np.testing.assert_allclose(bound.mean(0), np.diag(crlb(e, 0, x0s)), rtol=1e-12)


def test_first_order_error_is_the_oe_error_to_a_few_percent_at_nsr_12_7():
    # 20 harness records of Shen 2.4 (X0 = 0): oe's actual error against its linearization;
    # on the 1000 records E|err - delta|^2 / CRLB = 0.002-0.003, so the rms difference is
    # about 5 % of the bound's std; allowed 15 %, and correlation > 0.99
    from morbench.identification.registry import get_identifier

    c = cases.get("shen24-x0zero")
    e = Experiment(c)
    oe = get_identifier("oe")
    noise, err = [], []
    for r in range(20):
        clean, y = e.record(0, run_rng(c, 0, r))
        noise.append(y - clean)
        res = oe.identify(e.t, e.u[:, 0], y[:, 0], 2, num_degree=0, intersample="foh")
        err.append(res.params - c.theta)
    delta, bound = first_order_errors(e, 0, np.array(noise))
    err = np.array(err)
    rms = np.sqrt(((err - delta) ** 2).mean(0) / bound.mean(0))
    corr = [np.corrcoef(err[:, j], delta[:, j])[0, 1] for j in range(3)]
    assert np.all(rms < 0.15) and np.all(np.array(corr) > 0.99), (rms, corr)


def test_control_variate_mse_is_unbiased_and_its_se_is_right():
    # synthetic: delta ~ N(0, 1) (known E delta^2 = 1), err = delta + 0.2 z + 0.1, so
    # E err^2 = 1.05; 400 replications of 500 runs: the estimates' mean within 3 se of the
    # mean of 1.05, their spread the reported se within 15 %, 95 % intervals cover
    # 0.92-0.98 of the time; the se is under a third of the raw MSE's
    rng = np.random.default_rng(3)
    est, se, raw_se = [], [], []
    for _ in range(400):
        d = rng.standard_normal(500)
        err = d + 0.2 * rng.standard_normal(500) + 0.1
        m, s, beta = control_variate_mse(err**2, d**2, 1.0)
        est.append(m)
        se.append(s)
        raw_se.append((err**2).std(ddof=1) / np.sqrt(500))
    est, se = np.array(est), np.array(se)
    assert abs(est.mean() - 1.05) < 3 * est.std() / np.sqrt(400)
    assert est.std() == pytest.approx(se.mean(), rel=0.15)
    cover = np.mean(np.abs(est - 1.05) <= 1.96 * se)
    assert 0.92 <= cover <= 0.98
    assert se.mean() < np.mean(raw_se) / 3  # measured 0.020 against 0.066


def test_control_variate_mse_needs_runs():
    m, s, b = control_variate_mse(np.array([1.0, 2.0]), np.array([1.0, 2.0]), 1.0)
    assert np.isnan(m) and np.isnan(s) and np.isnan(b)


def test_linearized_covariance_of_the_linearized_ml_estimator_is_the_bound():
    # a linear estimator with a known covariance: theta + pinv(S) (y - y0) has covariance
    # sigma^2 (S^T S)^-1 = the CRLB (X0 known zero), exactly up to rounding
    from morbench.identification.experiment import linearized_covariance

    e = Experiment(cases.get("shen24-x0zero"))
    S = e.sensitivities()
    y0 = e.y0[:, 0]
    V = linearized_covariance(e, 0, lambda y: e.case.theta + np.linalg.lstsq(
        S, y - y0, rcond=None)[0])
    np.testing.assert_allclose(V, crlb(e, 0), rtol=1e-8)


def test_awls_at_fb_0_4_is_at_its_own_small_noise_covariance():
    # Shen 2.4, X0 = 0, Fb = 0.4 Hz (M = 4): awls' small-noise covariance (delta method, 512
    # fits) is 1.209 / 1.127 / 1.156 x CRLB — the structure of 5 modulated equations, not the
    # noise; the 1000-run control-variate MSE/CRLB of results/ident_targets.csv is within
    # 2.5 of its se (0.028-0.034) of it (so nothing finite-noise is left to remove)
    from pathlib import Path

    import pandas as pd

    from morbench.identification.experiment import linearized_covariance
    from morbench.identification.registry import get_identifier

    e = Experiment(cases.get("shen24-x0zero"))
    aw = get_identifier("awls")
    V = linearized_covariance(e, 0, lambda y: aw.identify(
        e.t, e.u[:, 0], y, 2, num_degree=0, intersample="foh", fb=0.4).params)
    ratio = np.diag(V) / np.diag(crlb(e, 0))
    np.testing.assert_allclose(ratio, [1.209, 1.127, 1.156], atol=0.002)
    p = Path(__file__).resolve().parents[2] / "results" / "ident_targets.csv"
    if not p.is_file():
        pytest.skip(f"{p} not generated (make results)")
    df = pd.read_csv(p)
    rows = df[(df["case"] == "shen24-x0zero") & (df["identifier"] == "awls")
              & (df["settings"] == "fb=0.4")].set_index("param").loc[["a0", "a1", "b0"]]
    z = (rows["mse_over_crlb_cv"].to_numpy() - ratio) / rows["mse_over_crlb_cv_se"].to_numpy()
    assert np.all(np.abs(z) < 2.5), z
