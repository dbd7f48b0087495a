"""F-18 identification speed (Shen ch. 5).

* One Algorithm 7 fit on the lateral case (2I4O, n = 4, M = 10; the thesis: about 3 minutes on
  a 486/33), against the peer a user would pick without the pole constraint: Algorithm 2 on each
  of the 8 input-output channels separately (8 SISO AWLS fits, 8 different denominators).
* ``compare`` with Appendix C's observer initial state against its default least-squares one
  (F-18 longitudinal A.1, 900 samples, two outputs).
* The 50-run Monte Carlo at one level with ``workers=2`` (2I4O, NNSR 100 %); under
  ``--benchmark-disable`` (``make test``) 4 runs, so that it only checks it still works.
"""

import pytest

from morbench.core.mft.constrained import constrained_awls
from morbench.core.mft.estimate import mft_estimate
from morbench.identification.f18.case import load_case
from morbench.identification.f18.montecarlo import run_study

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


def _x0_record():
    # the F-18 longitudinal A.1 (SIMO) from a nonzero initial state, scipy lsim (FOH)
    import numpy as np
    from scipy import signal

    from morbench.diagnosis import from_arrays

    lon = load_case("f18-longitudinal")
    df = lon.data()
    sys = lon.state_space()
    t, u = df["t"].to_numpy(), df["delta_h"].to_numpy()
    y = signal.lsim((sys.A, sys.B, sys.C, sys.D), u, t, X0=[0.01, -0.02])[1]
    spec = {k: np.asarray(getattr(sys, k)).tolist() for k in "ABCD"}
    return from_arrays(u, y, t=t, intersample="foh"), spec


@pytest.mark.parametrize("x0", ["lstsq", "observer"])
def test_compare_initial_state(benchmark, x0):
    # compare with Appendix C's observer against the default least-squares initial state
    from morbench.diagnosis import compare

    benchmark.group = "f18-compare-x0"
    data, spec = _x0_record()
    res = benchmark(compare, data, spec, x0=x0, windows=1)
    assert res.summary["ser_db"] > 50
