"""srivc with a record that does not start at rest: tested on data made another way
(scipy ``lsim`` of a third-order plant with a zero and a random X0, held and linearly
interpolated inputs), against ``oe`` and an independent output-error ML (scipy
``least_squares`` over the parameters and X0 with ``lsim`` as the model), and for the
calibration of its covariance on Shen §2.4 with a random X0."""

import warnings

import numpy as np
import pytest
from scipy import optimize, signal

from morbench.identification import cases
from morbench.identification.experiment import Experiment, crlb
from morbench.identification.registry import get_identifier
from morbench.identification.runner import run_rng, with_levels

NUM, DEN = [2.0, 6.0], [1.0, 4.0, 6.0, 4.0]  # (2 s + 6) / ((s + 2)(s^2 + 2 s + 2))
TRUTH = np.r_[DEN[1:][::-1], NUM[::-1]]  # a0, a1, a2, b0, b1
DT, N = 0.05, 400


def _record(hold):
    """Input, noise-free output with a random X0 (its free response has 24 % (FOH) and
    390 % (ZOH) of the forced response's norm) and the output from rest, by
    ``scipy.signal.lsim``: a six-tone multisine taken linearly between samples (FOH) or a
    random binary signal held for 8 samples (ZOH)."""
    rng = np.random.default_rng(7 if hold == "foh" else 8)
    t = np.arange(N) * DT
    if hold == "foh":
        w = np.array([0.3, 0.7, 1.2, 2.0, 3.1, 4.7])  # rad/s, around the poles 2, 1 +- 1j
        u = np.sin(np.outer(t, w) + np.arange(6)).sum(axis=1) / 3
    else:
        u = np.repeat(rng.choice([-1.0, 1.0], size=N // 8 + 1), 8)[:N]
    ss = signal.tf2ss(NUM, DEN)
    x0 = rng.standard_normal(3)
    _, y, _ = signal.lsim(ss, u, t, X0=x0, interp=hold == "foh")
    _, y_rest, _ = signal.lsim(ss, u, t, interp=hold == "foh")
    return t, u, y, y_rest, rng


def _srivc(t, u, y, hold, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return get_identifier("srivc").identify(t, u, y, 3, num_degree=1, intersample=hold,
                                                **kw)


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_noise_free_record_with_a_random_initial_state_is_recovered(hold):
    t, u, y, y_rest, _ = _record(hold)
    assert np.linalg.norm(y - y_rest) > 0.1 * np.linalg.norm(y_rest)  # the transient matters
    # exact: the prefilters are exact for these holds (measured 5e-11 FOH, 5e-10 ZOH)
    np.testing.assert_allclose(_srivc(t, u, y, hold).params, TRUTH, rtol=1e-7)
    # the plain method, assuming rest, is wrong on the same record (measured 13 % FOH, 94 % ZOH)
    plain = _srivc(t, u, y, hold, x0="zero").params
    assert np.max(np.abs(plain / TRUTH - 1)) > 0.1


def test_zoh_noisy_records_give_the_oe_estimate():
    # held input: oe's simulation is exact too, so both solve the same ML first-order
    # conditions (module docstring of identifiers/srivc.py); measured max |srivc - oe| = 0.006
    # of oe's std over these records, against 2.8 std with x0="regression" (the method before)
    t, u, y, y_rest, rng = _record("zoh")
    sigma = 0.02 * np.sqrt(np.mean(y_rest**2))
    oe = get_identifier("oe")
    worst_new, worst_old = 0.0, 0.0
    for _ in range(6):
        yn = y + sigma * rng.standard_normal(N)
        ref = oe.identify(t, u, yn, 3, num_degree=1, intersample="zoh")
        new = _srivc(t, u, yn, "zoh")
        old = _srivc(t, u, yn, "zoh", x0="regression")
        worst_new = max(worst_new, np.max(np.abs(new.params - ref.params) / ref.std()))
        worst_old = max(worst_old, np.max(np.abs(old.params - ref.params) / ref.std()))
        # the covariance too (measured 1e-3; 6-21 % off with the filtered instruments in it)
        np.testing.assert_allclose(new.std(), ref.std(), rtol=0.01)
    assert worst_new < 0.05 and worst_old > 1.0, (worst_new, worst_old)


def _lsim_ml(t, u, y, theta0):
    """Output-error ML over (theta, x0) with ``scipy.signal.lsim`` (FOH) as the model: an
    estimator written independently of the suite's fitters."""
    def resid(p):
        a, b, x0 = p[:3], p[3:5], p[5:]
        _, yy, _ = signal.lsim(signal.tf2ss(b[::-1], np.r_[1.0, a[::-1]]), u, t, X0=x0,
                               interp=True)
        return yy - y
    p0 = np.r_[theta0, np.zeros(3)]
    sol = optimize.least_squares(resid, p0, x_scale="jac", xtol=1e-12, ftol=1e-12)
    return sol.x[:5], np.linalg.inv(sol.jac.T @ sol.jac)[:5, :5]


def test_foh_noisy_records_give_the_ml_estimate_of_an_independent_fitter():
    # FOH input: oe approximates it by the interval mean (0.4 % bias here), so the reference is
    # ML written with lsim; srivc's fixed point is the same ML (measured within 0.008 of its
    # std; the method before, 0.6-0.9 std), and its covariance is that ML's Gauss-Newton one
    t, u, y, y_rest, rng = _record("foh")
    sigma = 0.02 * np.sqrt(np.mean(y_rest**2))
    for _ in range(2):
        yn = y + sigma * rng.standard_normal(N)
        res = _srivc(t, u, yn, "foh")
        ml, inv_jtj = _lsim_ml(t, u, yn, res.params)
        assert np.max(np.abs(res.params - ml) / res.std()) < 0.05
        np.testing.assert_allclose(res.std(), np.sqrt(res.info["sigma2"] * np.diag(inv_jtj)),
                                   rtol=0.01)
        old = _srivc(t, u, yn, "foh", x0="regression")
        assert np.max(np.abs(old.params - ml) / res.std()) > 0.5  # the method before


@pytest.mark.parametrize("case_name", ["shen24-x0random", "shen24-x0zero"])
def test_covariance_is_the_bound_of_the_record_by_monte_carlo(case_name):
    # 30 seeded records of the harness at NSR 12.7 %: the predicted variance over the bound of
    # that record's X0 averages 1 (measured 1.015 random X0, 0.99 X0 = 0 over 100 records; the
    # method before averaged 4.8-5.4 with a random X0: its sigma^2 counted the transient), and
    # the errors standardized by the predicted std have variance 1 within Monte Carlo error
    # (sqrt(2/30) = 0.26; the method before: 0.45)
    case, (li,) = with_levels(cases.get(case_name), [12.7])
    exp = Experiment(case)
    ratio, z = [], []
    for r in range(30):
        x0 = exp.draw_x0(run_rng(case, li, r))
        _, y = exp.record(li, run_rng(case, li, r))
        bound = np.diag(crlb(exp, li, None if x0 is None else x0[None]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = get_identifier("srivc").identify(exp.t, exp.u[:, 0], y[:, 0], 2,
                                                   num_degree=0, intersample="foh")
        ratio.append(res.std() ** 2 / bound)
        z.append((res.params - case.theta) / res.std())
    ratio, z = np.mean(ratio, axis=0), np.var(z, axis=0)
    assert np.all(np.abs(ratio - 1) < 0.1), ratio
    assert np.all((z > 0.5) & (z < 1.8)), z
