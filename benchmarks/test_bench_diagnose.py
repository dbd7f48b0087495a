"""diagnose on 10,000 samples with the full catalogue: must take under 60 s on 2 cores."""

import time

import numpy as np

from morbench.diagnosis import diagnose, from_arrays, model_from_spec


def _data(n=10_000):
    rng = np.random.default_rng(10_000)
    dt = 0.02
    t = np.arange(n) * dt
    w = np.geomspace(0.05, 15.0, 50)
    u = np.sin(np.outer(t, w) + rng.uniform(0, 2 * np.pi, w.size)).sum(axis=1)
    u /= np.std(u)
    true = model_from_spec({"num": [-1.5358, -0.2435], "den": [1, 0.5095, 0.3579],
                            "effects": [{"kind": "delay", "params": {"tau": 0.1}}]})
    y = true.simulate(u, dt)[0][:, 0]
    y = y + 0.03 * np.std(y) * rng.standard_normal(n)
    return from_arrays(u, y, dt=dt)


def test_bench_diagnose_10k(benchmark):
    data = _data()
    model = {"num": [-1.5358, -0.2435], "den": [1, 0.5095, 0.3579]}
    t0 = time.perf_counter()
    res = benchmark.pedantic(diagnose, args=(data, model), kwargs={"add": ["delay"]},
                             rounds=1, iterations=1)
    elapsed = time.perf_counter() - t0
    assert res["candidates"][0]["kind"] == "delay"
    assert elapsed < 60.0
