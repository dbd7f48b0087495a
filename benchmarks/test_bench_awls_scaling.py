"""AWLS/MFT cost against record length N (Shen's estimator is one FFT per signal).

H3 with the thesis' w0 = 0.0625 pi and wB = 5 pi fixed (so M = 80 equations fixed) and the
sampling rate raised with N: the cost must grow about linearly in N (FFT: N log N; exact
simulation: N).  N = 1e6 runs only in `make bench` (it takes seconds, not a test's job).
"""

import math

import pytest

from morbench.core.mft.reduction import MFTSettings, reduce_plant
from morbench.reduction import cases

H3 = cases.get("H3")
T = 32.0  # s, so w0 = 2 pi / T = 0.0625 pi


@pytest.mark.parametrize("n", [1_000, 10_000, 100_000, 1_000_000])
def test_awls_cost_vs_n(benchmark, request, n):
    if n >= 1_000_000 and request.config.getoption("benchmark_disable"):
        pytest.skip("N = 1e6 only when benchmarking (make bench)")
    benchmark.group = "awls-scaling-H3"
    s = MFTSettings(fs=n / T, n_samples=n, wb=5 * math.pi)
    model, res = benchmark(reduce_plant, H3.plant, 3, s)
    assert res.M == 80
