"""The default AWLS band (no fb/wb/M) at high noise: the coherent-energy band capped where the
output spectrum meets its noise floor ."""

import numpy as np
import pytest

from morbench.identification import cases
from morbench.identification.experiment import Experiment, crlb
from morbench.identification.fit import mft_fit, snr_bandwidth


def test_snr_bandwidth_finds_a_sine_in_noise_and_nothing_in_noise_alone():
    rng = np.random.default_rng(0)
    dt = 0.01
    t = np.arange(4096) * dt
    noise = 0.3 * rng.standard_normal(t.size)
    w = snr_bandwidth(np.sin(2 * np.pi * 3.0 * t) + noise, dt)
    # Welch bins of 100 / 512 Hz: the 3 Hz line within two bins
    assert w / (2 * np.pi) == pytest.approx(3.0, abs=0.4)
    assert np.isnan(snr_bandwidth(noise, dt))


@pytest.mark.parametrize("level", [3, 4])  # NSR 76.3 and 102.9 %
def test_default_awls_converges_at_high_noise(level):
    # before the cap: the coherent band reached the Nyquist limit, a third of the runs diverged
    # (a0 outliers in the hundreds, MSE/CRLB 1e4-1e5).  30 seeded records: every run converges
    # and MSE/CRLB stays below 3 (measured 1.5-2.0 over 60 records; the errors-in-variables
    # bias of the equation-error regression, not divergence)
    e = Experiment(cases.get("shen24-x0zero"))
    C = np.diag(crlb(e, level))
    th, rules = [], set()
    for i in range(30):
        _, y = e.record(level, np.random.default_rng(2000 + i))
        r = mft_fit(e.t, e.u[:, 0], y[:, 0], 2, "awls", num_degree=0)
        assert r.converged
        th.append(r.params)
        rules.add(r.info["bandwidth_rule"])
    mse = ((np.array(th) - e.case.theta) ** 2).mean(axis=0)
    assert np.all(mse / C < 3.0), mse / C
    assert any("noise floor" in s for s in rules) or rules == {"4 (n + m + 1) lines"}
