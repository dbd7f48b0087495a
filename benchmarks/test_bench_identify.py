"""Identification speed on Shen §2.4 (256 samples, NSR 12.7 %): one fit per identifier (the
peers a user would pick for this problem: awls against oe, the efficient reference, and srivc,
the CONTSID/tfest method), AWLS and srivc per fit over oe per fit measured in the same test, and the
issue's grid: 200 runs x 5 NSR levels x every SISO identifier with ``--workers 2``.  No timing
asserts; under ``make test`` (``--benchmark-disable``) the grid runs 4 runs per level."""

import time

import numpy as np
import pytest

import morbench
from morbench.identification import cases
from morbench.identification.experiment import Experiment
from morbench.identification.runner import run_case

SISO = ["ls", "wls", "awls", "srivc", "oe", "subspace"]


@pytest.fixture(scope="module")
def record():
    e = Experiment(cases.get("shen24-x0random"))
    _, y = e.record(0, np.random.default_rng(0))
    return e.t, e.u[:, 0], y[:, 0]


def _kw(method):
    return {"fb": 0.4} if method in ("ls", "wls") else (
        {} if method == "awls" else {"intersample": "foh"})


@pytest.mark.benchmark(group="identify-one-fit")
@pytest.mark.parametrize("method", SISO)
def test_bench_identify_one_fit(benchmark, record, method):
    t, u, y = record
    kw = _kw(method)
    if method == "subspace":
        # it refuses the smooth fast-sampled §2.4 chirp (not persistently exciting: docs); it is
        # timed on a held white input of the same length and noise (scipy cont2discrete/dlsim)
        pytest.importorskip("nfoursid")
        with pytest.raises(morbench.MorbenchError, match="not persistently exciting"):
            morbench.fit(t, u, y, 2, method, num_degree=0, **_kw(method))
        t, u, y = _held_white_record(t[1] - t[0], t.size)
        kw = {"intersample": "zoh"}
    m = benchmark(morbench.fit, t, u, y, 2, method, num_degree=0, **kw)
    np.testing.assert_allclose(m.info.params, [8, 3, 5], rtol=0.1)


def _held_white_record(dt, n):
    from scipy import signal

    rng = np.random.default_rng(0)
    u = rng.standard_normal(n)
    A, B, C = np.array([[-3.0, -8.0], [1.0, 0.0]]), np.array([[1.0], [0.0]]), [[0.0, 5.0]]
    _, y, _ = signal.dlsim(signal.cont2discrete((A, B, C, [[0.0]]), dt, method="zoh"), u)
    y = y.ravel()
    return np.arange(n) * dt, u, y + 0.127 * np.std(y) * rng.standard_normal(n)


def _per_fit_over_oe(benchmark, record, name):
    """``name`` and oe measured here, interleaved (the machine's load cancels): the ratio is in
    extra_info."""
    t, u, y = record
    reps = 3 if benchmark.disabled else 30
    spent = {name: 0.0, "oe": 0.0}

    def both():
        for m in (name, "oe"):
            t0 = time.perf_counter()
            morbench.fit(t, u, y, 2, m, num_degree=0, **_kw(m))
            spent[m] += time.perf_counter() - t0

    benchmark.pedantic(lambda: [both() for _ in range(reps)], rounds=1, iterations=1)
    benchmark.extra_info[f"{name}_ms_per_fit"] = 1e3 * spent[name] / reps
    benchmark.extra_info["oe_ms_per_fit"] = 1e3 * spent["oe"] / reps
    benchmark.extra_info[f"{name}_over_oe"] = spent[name] / spent["oe"]
    assert spent[name] > 0 and spent["oe"] > 0


@pytest.mark.benchmark(group="identify-ratio")
def test_bench_identify_awls_over_oe(benchmark, record):
    _per_fit_over_oe(benchmark, record, "awls")


@pytest.mark.benchmark(group="identify-ratio")
def test_bench_identify_srivc_over_oe(benchmark, record):
    # srivc with the initial condition estimated (its default) on a random-X0 record
    _per_fit_over_oe(benchmark, record, "srivc")


@pytest.mark.benchmark(group="identify-grid")
def test_bench_identify_grid_200_runs_5_levels_workers_2(benchmark):
    # the target: 200 runs x 5 levels x every SISO identifier, --workers 2, < 2 min
    runs = 4 if benchmark.disabled else 200
    names = [n for n in SISO if n != "subspace" or _has_nfoursid()]
    df = benchmark.pedantic(run_case, args=("shen24-x0zero",),
                            kwargs=dict(identifiers=names, runs=runs, workers=2),
                            rounds=1, iterations=1)
    benchmark.extra_info["fits"] = runs * 5 * len(names)
    assert len(df) == 5 * len(names) * 3 and (df["runs"] + df["failed"] == runs).all()


def _has_nfoursid():
    try:
        import nfoursid  # noqa: F401
    except ImportError:
        return False
    return True
