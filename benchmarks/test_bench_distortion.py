"""compare on 1e5 samples with the noise told from nonlinear distortion (``noise_method="auto"``:
the cross-validated polynomial NFIR) against today's peer, the best-linear floor alone
(``noise_method="linear"``), same data, same run.  Under ``make test`` each runs once on a
record 50 times shorter."""

import pytest
from test_bench_diagnose import DEN, NUM, _data

from morbench.diagnosis import compare


@pytest.mark.parametrize("method", ["linear", "auto"])
def test_bench_compare_levels_100k(benchmark, method):
    n = 2_000 if benchmark.disabled else 100_000
    data, _, _, _ = _data(n)
    s = benchmark.pedantic(compare, args=(data, {"num": NUM, "den": DEN}),
                           kwargs={"noise_method": method}, rounds=1, iterations=1).summary
    # the data are linear (3 % noise: SNR 30.5 dB): no distortion, the noise at the true SNR
    assert s["distortion_over_noise_db"] < 1.0
    assert abs(s["noise_ceiling_db"] - 30.46) < 1.5
