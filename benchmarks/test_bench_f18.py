"""F-18 identification speed (Shen ch. 5).

* One Algorithm 7 fit on the lateral case (2I4O, n = 4, M = 10; the thesis: about 3 minutes on
  a 486/33), against the peer a user would pick without the pole constraint: Algorithm 2 on each
  of the 8 input-output channels separately (8 SISO AWLS fits, 8 different denominators).
* The 50-run Monte Carlo at one level with ``workers=2`` (2I4O, NNSR 100 %); under
  ``--benchmark-disable`` (``make test``) 4 runs, so that it only checks it still works.
"""

import pytest

from morbench.f18.case import load_case
from morbench.f18.montecarlo import run_study
from morbench.mft.constrained import constrained_awls
from morbench.mft.estimate import mft_estimate

LAT = load_case("f18-lateral")
DF = LAT.data()
T, U, Y = DF["t"].to_numpy(), DF[LAT.inputs].to_numpy(), DF[LAT.outputs].to_numpy()


def _siso_per_channel():
    # the unconstrained peer (a cost peer only: with both inputs acting, a SISO fit of one
    # channel is not a model of the data, so its accuracy is not compared here)
    out = []
    for k in range(Y.shape[1]):
        for j in range(U.shape[1]):
            out.append(mft_estimate(T, U[:, j], Y[:, k], 4, method="awls", M=10))
    return out


def test_algorithm7_lateral_fit(benchmark):
    benchmark.group = "f18-lateral-fit"
    r = benchmark(constrained_awls, T, U, Y, 4, M=10, nu=1.0)
    assert r.converged


def test_siso_awls_per_channel_peer(benchmark):
    benchmark.group = "f18-lateral-fit"
    out = benchmark(_siso_per_channel)
    assert len(out) == 8


@pytest.mark.parametrize("workers", [2])
def test_montecarlo_50_runs(benchmark, request, workers):
    benchmark.group = "f18-montecarlo"
    runs = 4 if request.config.getoption("benchmark_disable") else 50
    df = benchmark.pedantic(run_study, args=("lateral-2I4O",),
                            kwargs={"runs": runs, "levels": [100], "workers": workers},
                            rounds=1, iterations=1)
    assert (df["runs"] == runs).all()
