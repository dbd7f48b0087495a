"""Long records: ``fit`` and ``diagnose`` on 10^6 samples, and the CSV reader.

Targets: ``fit --order 1`` under 10 s and 2 GB, ``diagnose`` under 120 s (two cores).  Peak
memory is measured with :mod:`tracemalloc` (numpy's buffers are traced) and asserted below
2 GB; the time is pytest-benchmark's.  The CSV reader is timed beside the peer a user would
pick, :func:`numpy.loadtxt` (same file, same run).

Under ``make test`` (``--benchmark-disable``) every function runs once on 2e4 samples, and
the diagnose at 2e4 takes the long-record path through lowered limits, so nothing rots.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from scipy import signal

from morbench.diagnosis import diagnose, from_arrays, load_csv, longrecord
from morbench.identification.fit import fit

NUM, DEN = [-1.5358, -0.2435], [1, 0.5095, 0.3579]
DT = 0.02
FULL, SMALL = 1_000_000, 20_000


def _record(n: int, shift: int = 5):
    rng = np.random.default_rng(106)
    b, a = signal.butter(4, 12.0 * DT / np.pi)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    u /= np.std(u)
    t = np.arange(n) * DT
    shifted = np.r_[np.zeros(shift), u[:u.size - shift]]  # 0.1 s delay, exact under FOH
    y = signal.lsim((NUM, DEN), shifted, t)[1]
    return t, u, y + 0.03 * np.std(y) * rng.standard_normal(n)


def _peak(f, *args, **kw):
    tracemalloc.start()
    try:
        out = f(*args, **kw)
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("order", [1, 2])
def test_bench_fit_1e6(benchmark, order):
    n = SMALL if benchmark.disabled else FULL
    t, u, y = _record(n, shift=0)
    model = benchmark.pedantic(fit, args=(t, u, y, order), rounds=1, iterations=1)
    _, peak = _peak(fit, t, u, y, order)
    benchmark.extra_info["peak_MB"] = peak / 1e6
    assert peak < 2e9, f"peak {peak / 1e9:.2f} GB"
    assert model.info.info["M"] > 0.02 * n  # the energy band: wide, the case that was dense
    if order == 2:
        np.testing.assert_allclose(model.info.info["den"], DEN, rtol=0.02)


@pytest.mark.parametrize("reader", ["morbench.load_csv", "numpy.loadtxt"])
def test_bench_read_csv_1e6(benchmark, reader, tmp_path):
    n = SMALL if benchmark.disabled else FULL
    t, u, y = _record(n)
    p = tmp_path / "big.csv"
    np.savetxt(p, np.c_[t, u, y], delimiter=",", header="t,u,y", comments="", fmt="%.17g")
    if reader == "numpy.loadtxt":
        arr = benchmark(np.loadtxt, p, delimiter=",", skiprows=1)
        assert arr.shape == (n, 3)
    else:
        data = benchmark(load_csv, p)
        assert np.array_equal(data.y[:, 0], np.loadtxt(p, delimiter=",", skiprows=1)[:, 2])


def test_bench_diagnose_1e6(benchmark, monkeypatch):
    n = FULL
    if benchmark.disabled:  # the long-record path at 2e4 samples
        n = SMALL
        monkeypatch.setattr(longrecord, "WHOLE_LIMIT", 5_000)
        monkeypatch.setattr(longrecord, "RANK_SAMPLES", 4_000)
    t, u, y = _record(n)
    data = from_arrays(u, y, t=t)
    res = benchmark.pedantic(diagnose, args=(data, {"num": NUM, "den": DEN}), rounds=1,
                             iterations=1)
    lr = res["long_record"]
    benchmark.extra_info.update(lr["seconds"])
    assert res["candidates"][0]["kind"] == "delay" and res["candidates"][0]["significant"]
    assert res["intersample"]["chosen"] == "foh"
    tau = lr["whole_record"]["model"]["effects"][0]["params"]["tau"]
    assert abs(tau - 0.1) < 0.1 * DT
