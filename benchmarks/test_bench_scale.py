"""Scale (issue 12): the public ``morbench.reduce(plant, r, "awls")`` on sparse heat rods of
2,000, 10,000 and 50,000 states, against what a user with a large plant would run: pyMOR's
low-rank balanced truncation and IRKA, measured in the same run.

The plant is :func:`morbench_cases.scale.heat_rod` (1-D heat equation, 10 cm aluminium bar,
heat flux in at x = 0, temperature at x = L/2) as a :class:`morbench.plants.SparsePlant`;
order r = 6, band [0.01, 1] rad/s.  Methods (each timed from the sparse matrices to the
reduced model, one BLAS thread):

* ``api_awls``: ``morbench.reduce(SparsePlant(A, B, C, D), 6, "awls", band=(0.01, 1))`` -- the
  documented API; the AWLS line path: H at the 106 modulating lines by banded LAPACK solves
  (:mod:`morbench.plants`), then AWLS/MFT on those values;
* ``lines_awls``: the previous benchmark path (one SuperLU factorization per line,
  :func:`morbench_cases.scale.frequency_response_sparse`, then
  :func:`morbench.mft.lines.fit_lines`) -- the issue's target is api <= 1.2 x this;
* ``pymor_bt``: :class:`pymor.reductors.bt.BTReductor` on the sparse ``LTIModel`` (low-rank
  ADI Gramian factors), ``reduce(6)``;
* ``pymor_irka``: :class:`pymor.reductors.h2.IRKAReductor`, ``reduce(6, tol=1e-4)`` (the
  issue's setting), random start seeded by pyMOR's default.

Every model is scored by SER_f in the band (eq. 3.2, 100 log-spaced points, the plant's
response from the sparse model), stored in ``extra_info``; ``make bench`` reports each median
as a ratio to ``pymor_irka`` of the same size (``results/benchmarks.md``).

Sizes: 2e3, 1e4, 5e4 states when benchmarking (``make bench``); under
``--benchmark-disable`` (``make test``) every benchmark runs once on 300 states.  The pyMOR
rows skip without ``morbench[peers]``.  ``docs/make_scale_doc.py`` writes the same comparison
(plus H-inf errors) to ``docs/scale.md``.
"""

from __future__ import annotations

import importlib.util
from functools import cache

import pytest
from morbench_cases.scale import frequency_response_sparse, heat_rod

import morbench
from morbench.mft.lines import fit_lines
from morbench.mft.reduction import settings_for_band
from morbench.plants import SparsePlant
from morbench.score import frequency_grid, frequency_response, ser_db
from morbench.systems import is_stable
from morbench.threads import single_threaded_blas

ORDER = 6
BAND = (0.01, 1.0)
SIZES_FULL, SIZE_SMALL = (2000, 10_000, 50_000), 300
#: SER_f floors (dB) in the band; measured (n = 300 .. 50,000): awls 123.5-123.8,
#: pyMOR BT 101.5, pyMOR IRKA 103.7 (tol 1e-4).
FLOORS = {"api_awls": 115.0, "lines_awls": 115.0, "pymor_bt": 95.0, "pymor_irka": 95.0}
HAVE_PYMOR = importlib.util.find_spec("pymor") is not None


@cache
def _plant(n: int):
    a, b, c, d = heat_rod(n)
    plant = SparsePlant(a, b, c, d)
    w = frequency_grid(BAND)
    return (a, b, c, d), plant, w, plant(1j * w)


def _sizes(config) -> tuple[int, ...]:
    return (SIZE_SMALL,) if config.getoption("benchmark_disable") else SIZES_FULL


@pytest.fixture(params=range(3), ids=["2e3", "1e4", "5e4"])
def n_states(request) -> int:
    sizes = _sizes(request.config)
    if request.param >= len(sizes):
        pytest.skip("one size under --benchmark-disable")
    return sizes[request.param]


def _single_threaded(fn, *args, **kwargs):
    with single_threaded_blas():
        return fn(*args, **kwargs)


def _score(name: str, n: int, model, benchmark) -> float:
    _, _, w, h0 = _plant(n)
    ser = ser_db(h0, h0 - frequency_response(model, w))
    benchmark.extra_info.update(ser_f_db=ser, n_states=n, order=ORDER, band=list(BAND))
    assert is_stable(model), f"{name} returned an unstable model"
    assert ser >= FLOORS[name], f"{name}: SER_f {ser:.2f} dB below {FLOORS[name]} dB"
    return ser


def api_awls(plant):
    return morbench.reduce(plant, ORDER, "awls", band=BAND)


def lines_awls(a, b, c, d):
    model, _ = fit_lines(lambda w: frequency_response_sparse(a, b, c, d, w), ORDER,
                         settings_for_band(*BAND))
    return model


def pymor_bt(a, b, c, d):
    from pymor.reductors.bt import BTReductor

    from morbench.pymor_bridge import to_statespace

    return to_statespace(BTReductor(SparsePlant(a, b, c, d).to_pymor()).reduce(ORDER))


def pymor_irka(a, b, c, d):
    from pymor.reductors.h2 import IRKAReductor

    from morbench.pymor_bridge import to_statespace

    return to_statespace(IRKAReductor(SparsePlant(a, b, c, d).to_pymor()).reduce(ORDER,
                                                                                 tol=1e-4))


def test_scale_api_awls(benchmark, n_states):
    _, plant, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark.pedantic(_single_threaded, (api_awls, plant), rounds=3)
    _score("api_awls", n_states, model, benchmark)


def test_scale_lines_awls(benchmark, n_states):
    abcd, _, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark.pedantic(_single_threaded, (lines_awls, *abcd), rounds=3)
    _score("lines_awls", n_states, model, benchmark)


@pytest.mark.skipif(not HAVE_PYMOR, reason="pyMOR not installed: pip install 'morbench[peers]'")
def test_scale_pymor_bt(benchmark, n_states):
    abcd, _, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark.pedantic(_single_threaded, (pymor_bt, *abcd), rounds=2)
    _score("pymor_bt", n_states, model, benchmark)


@pytest.mark.skipif(not HAVE_PYMOR, reason="pyMOR not installed: pip install 'morbench[peers]'")
def test_scale_pymor_irka(benchmark, n_states):
    abcd, _, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark.pedantic(_single_threaded, (pymor_irka, *abcd), rounds=2)
    _score("pymor_irka", n_states, model, benchmark)
