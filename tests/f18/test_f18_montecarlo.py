"""The F-18 Monte Carlo: reproducible whatever the workers, a CRLB checked against finite
differences of an independent simulation, and the printed Table 5.1 pattern at small counts."""

import numpy as np
import pytest
from scipy import signal

from morbench.identification.f18.case import load_case
from morbench.identification.f18.montecarlo import PRINTED, STUDIES, crlb, param_labels, run_study


def test_same_tables_serial_and_parallel():
    a = run_study("longitudinal", runs=3, levels=[100, 628], workers=1)
    b = run_study("longitudinal", runs=3, levels=[100, 628], workers=2)
    assert a.equals(b)


def test_crlb_against_finite_differences():
    # Fisher information from finite-difference sensitivities of scipy's lsim of the whole
    # transfer function (not the sensitivity filters crlb uses), within 1 %
    st = STUDIES["longitudinal"]
    c = load_case(st.case)
    df = c.data()
    t, u = df.t.to_numpy(), df["delta_h"].to_numpy()
    den0, num0 = c.published_den(), c.published_num()
    theta0 = np.concatenate([num0.reshape(-1), den0[1:]])
    sig = c.unit_sigma() * 1.0

    def sim(th):
        num = th[:4].reshape(2, 2)
        den = np.concatenate([[1.0], th[4:]])
        return np.stack([signal.lsim((num[k], den), u, t)[1] for k in range(2)], axis=1)

    J = []
    for i in range(theta0.size):
        d = np.zeros_like(theta0)
        d[i] = 1e-6 * max(1.0, abs(theta0[i]))
        J.append((sim(theta0 + d) - sim(theta0 - d)) / (2 * d[i]))
    J = np.stack(J, axis=-1)  # (N, p, n_par)
    F = sum(J[:, k].T @ J[:, k] / sig[k] ** 2 for k in range(2))
    fd = np.sqrt(np.diag(np.linalg.inv(F)))
    assert np.allclose(crlb(st, 100), fd, rtol=0.01)


def test_table51_pattern_small_count():
    # 10 runs: bias small against std, std grows with NNSR, S/E falls with NNSR (as printed)
    df = run_study("longitudinal", runs=10, levels=[63, 628])
    par = df[~df.param.str.startswith("S/E")]
    assert np.all(np.abs(par["bias/std"]) < 1.5)
    s63 = par[par.nnsr == 63]["std"].to_numpy()
    s628 = par[par.nnsr == 628]["std"].to_numpy()
    assert np.all(s628 > 3 * s63)
    se = df[df.param.str.startswith("S/E")]
    assert np.all(se[se.nnsr == 63]["mean"].to_numpy() > se[se.nnsr == 628]["mean"].to_numpy() + 5)
    # MSE within a small factor of the Cramer-Rao bound (measured 2-3 at 50 runs)
    assert np.all(par["mse/crlb"] < 10)


@pytest.mark.parametrize("name", list(STUDIES))
def test_printed_tables_have_the_labelled_shape(name):
    n_lab = len(param_labels(STUDIES[name]))
    for lv, (m, s) in PRINTED[name].items():
        assert len(m) == len(s), (name, lv)
        want = (n_lab if name == "longitudinal" else 4) + len(STUDIES[name].outputs)
        assert len(m) == want


def test_reported_standard_errors_cover_the_truth():
    # the fit's own +/- 1.96 se should cover the true parameter about 95 % of the time;
    # 40 runs at NNSR 100 %: measured 0.85-0.98 per parameter (binomial sd ~0.035)
    df = run_study("longitudinal", runs=40, levels=[100])
    par = df[~df.param.str.startswith("S/E")]
    assert 0.85 <= par["coverage_95"].mean() <= 1.0
    assert par["coverage_95"].min() >= 0.75
