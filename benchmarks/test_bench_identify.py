"""Identification speed on Shen §2.4 (256 samples, NSR 12.7 %): one fit per identifier (the
peers a user would pick for this problem: awls against oe, the efficient reference, and srivc,
the CONTSID/tfest method), and the Monte Carlo harness on a few runs.  Ratios are taken
within one run by ``morbench.benchreport`` / the closing note; no timing asserts here."""

import numpy as np
import pytest

import morbench
from morbench.identification import cases
from morbench.identification.experiment import Experiment
from morbench.identification.runner import run_case


@pytest.fixture(scope="module")
def record():
    e = Experiment(cases.get("shen24-x0random"))
    _, y = e.record(0, np.random.default_rng(0))
    return e.t, e.u[:, 0], y[:, 0]


@pytest.mark.parametrize("method", ["ls", "wls", "awls", "srivc", "oe"])
def test_bench_identify_one_fit(benchmark, record, method):
    t, u, y = record
    kw = {"fb": 0.4} if method in ("ls", "wls", "awls") else {"intersample": "foh"}
    m = benchmark(morbench.fit, t, u, y, 2, method, num_degree=0, **kw)
    np.testing.assert_allclose(m.info.params, [8, 3, 5], rtol=0.1)


def test_bench_identify_harness(benchmark):
    # every built-in identifier, 5 levels x 4 runs (make results runs 200 per level)
    df = benchmark.pedantic(run_case, args=("shen24-x0zero",),
                            kwargs=dict(identifiers=["ls", "wls", "awls", "srivc", "oe"],
                                        runs=4), rounds=1, iterations=1)
    assert len(df) == 5 * 5 * 3 and (df["failed"] == 0).all()
