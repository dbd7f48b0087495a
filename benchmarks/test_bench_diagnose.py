"""diagnose with the full catalogue on 1e4 and 1e5 samples (target: under 30 s at 1e5 on two
cores), and the exact FOH simulator against its peer, ``scipy.signal.lsim``, on the same input.

``make bench`` times them; under ``make test`` (``--benchmark-disable``) each runs once on a
record 50 times shorter so that it cannot rot without costing minutes.
"""

import numpy as np
import pytest
from scipy import signal

from morbench.diagnosis import diagnose, from_arrays, model_from_spec

NUM, DEN = [-1.5358, -0.2435], [1, 0.5095, 0.3579]


def _data(n: int):
    rng = np.random.default_rng(10_000)
    dt = 0.02
    b, a = signal.butter(4, 12.0 * dt / np.pi)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    u /= np.std(u)
    true = model_from_spec({"num": NUM, "den": DEN,
                            "effects": [{"kind": "delay", "params": {"tau": 0.1}}]})
    y = true.simulate(u, dt, "foh")[0][:, 0]
    y = y + 0.03 * np.std(y) * rng.standard_normal(n)
    return from_arrays(u, y, dt=dt), u, y, dt


@pytest.mark.parametrize("n", [10_000, 100_000])
def test_bench_diagnose(benchmark, n):
    if benchmark.disabled:
        n //= 50
    data, _, _, _ = _data(n)
    res = benchmark.pedantic(diagnose, args=(data, {"num": NUM, "den": DEN}),
                             rounds=1, iterations=1)
    top = res["candidates"][0]
    assert top["kind"] == "delay" and top["significant"]
    assert res["intersample"]["chosen"] == "foh"
    assert abs(top["params"]["tau"] - 0.1) < 0.01


def _ours(u, dt):
    return model_from_spec({"num": NUM, "den": DEN}).simulate(u, dt, "foh")[0][:, 0]


def _lsim(u, dt):
    return signal.lsim(signal.lti(NUM, DEN), u, np.arange(u.size) * dt)[1]


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
@pytest.mark.parametrize("impl", ["morbench", "scipy.lsim"])
def test_bench_foh_simulation_100k(benchmark, impl):
    n = 2_000 if benchmark.disabled else 100_000
    _, u, _, dt = _data(n)
    f = _ours if impl == "morbench" else _lsim
    y = benchmark(f, u, dt)
    ref = _lsim(u, dt) if impl == "morbench" else _ours(u, dt)
    assert np.max(np.abs(y - ref)) < 1e-8 * np.max(np.abs(ref))


def _two_hidden(n: int):
    """The F-18 pitch channel behind a 0.1 s delay (5 samples) with an output offset 0.3, by
    ``scipy.signal.lsim`` (FOH), 3 % noise."""
    rng = np.random.default_rng(20_000)
    dt = 0.02
    b, a = signal.butter(4, 12.0 * dt / np.pi)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    u /= np.std(u)
    t = np.arange(n) * dt
    ud = np.r_[np.zeros(5), u[:-5]]
    y = signal.lsim(signal.lti(NUM, DEN), ud, t)[1] + 0.3
    y = y + 0.03 * np.std(y) * rng.standard_normal(n)
    return from_arrays(u, y, dt=dt, intersample="foh")


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_bench_iterate_40k(benchmark):
    """diagnose --iterate with the full catalogue on 4e4 samples (target: under 60 s)."""
    from morbench.diagnosis import iterate

    n = 40_000 // (50 if benchmark.disabled else 1)
    data = _two_hidden(n)
    res = benchmark.pedantic(iterate, args=(data, {"num": NUM, "den": DEN}),
                             rounds=1, iterations=1)
    kinds = [s["kind"] for s in res["steps"]]
    assert "delay" in kinds
    if not benchmark.disabled:
        assert sorted(kinds) == ["delay", "offset"]
        final = {e["kind"]: e["params"] for e in res["model"]["effects"]}
        assert abs(final["delay"]["tau"] - 0.1) < 0.005
        assert abs(final["offset"]["output"] - 0.3) < 0.015
