"""Scale: the public ``morbench.reduce(plant, r, "awls")`` (and ``"flbt"``, low-rank
band Gramians) on sparse heat rods of 2,000, 10,000, 50,000 and 100,000 states and on a damped
mass-spring chain, against what a user with a large plant would run: pyMOR's low-rank balanced
truncation and IRKA, measured in the same run.

The plant is :func:`morbench_cases.scale.heat_rod` (1-D heat equation, 10 cm aluminium bar,
heat flux in at x = 0, temperature at x = L/2) as a :class:`morbench.plants.SparsePlant`;
order r = 6, band [0.01, 1] rad/s.  Methods (each timed from the sparse matrices to the
reduced model, one BLAS thread):

* ``api_awls``: ``morbench.reduce(SparsePlant(A, B, C, D), 6, "awls", band=(0.01, 1))`` -- the
  documented API; the AWLS line path: H at the 106 modulating lines by banded LAPACK solves
  (:mod:`morbench.plants`), then AWLS/MFT on those values;
* ``lines_awls``: the previous benchmark path (one SuperLU factorization per line,
  :func:`morbench_cases.scale.frequency_response_sparse`, then
  :func:`morbench.core.mft.lines.fit_lines`) -- the issue's target is api <= 1.2 x this;
* ``api_flbt``: ``morbench.reduce(plant, 6, "flbt", band=(0.01, 1))`` -- frequency-limited BT
  from band Gramians by quadrature of sparse solves (:mod:`morbench.core.lowrank`), never dense;
* ``pymor_bt``: :class:`pymor.reductors.bt.BTReductor` on the sparse ``LTIModel`` (low-rank
  ADI Gramian factors), ``reduce(6)``;
* ``pymor_irka``: :class:`pymor.reductors.h2.IRKAReductor`, ``reduce(6, tol=1e-4)`` (the
  issue's setting), random start seeded by pyMOR's default.

Every model is scored by SER_f in the band (eq. 3.2, 100 log-spaced points, the plant's
response from the sparse model), stored in ``extra_info``; ``make bench`` reports each median
as a ratio to ``pymor_irka`` of the same size (``results/benchmarks.md``).

Sizes: 2e3, 1e4, 5e4, 1e5 states when benchmarking (``make bench``); under
``--benchmark-disable`` (``make test``) every benchmark runs once on 300 states.  The chain
(:func:`morbench_cases.scale.mass_spring_chain`, 1,000 masses = 2,000 states, descriptor form;
r = 10, band [0.02, 0.5] rad/s, five modes; also under ``--benchmark-disable``) runs api_awls,
api_flbt and the two pyMOR peers (group ``scale-mass-spring``; there pyMOR's IRKA starts from
pyMOR's BT of the same order, since its seeded random start gives an unstable model of the
chain with pyMOR 2026.1.1).  The pyMOR
rows skip without ``morbench[peers]``.  ``docs/make_scale_doc.py`` writes the same comparison
(plus H-inf errors) to ``docs/scale.md``.
"""

from __future__ import annotations

import importlib.util
from functools import cache

import pytest
from morbench_cases.scale import frequency_response_sparse, heat_rod, mass_spring_chain

import morbench
from morbench.core.mft.lines import fit_lines
from morbench.core.mft.reduction import settings_for_band
from morbench.core.plants import SparsePlant
from morbench.core.score import frequency_grid, frequency_response, ser_db
from morbench.core.systems import is_stable
from morbench.core.threads import single_threaded_blas

ORDER = 6
BAND = (0.01, 1.0)
SIZES_FULL, SIZE_SMALL = (2000, 10_000, 50_000, 100_000), 300
#: SER_f floors (dB) in the band; measured (n = 300 .. 50,000): awls 123.4-123.8, flbt 158.9,
#: pyMOR BT 101.5, pyMOR IRKA 103.7 (tol 1e-4).
FLOORS = {"api_awls": 115.0, "lines_awls": 115.0, "api_flbt": 150.0, "pymor_bt": 95.0,
          "pymor_irka": 95.0}
#: The chain: order, band, and floors (measured at 2,000 states: awls 24.2, flbt 30.9, pyMOR
#: BT 28.9, IRKA 27.6 dB).
CHAIN_ORDER, CHAIN_BAND = 10, (0.02, 0.5)
CHAIN_FLOORS = {"api_awls": 20.0, "api_flbt": 25.0, "pymor_bt": 25.0, "pymor_irka": 20.0}
HAVE_PYMOR = importlib.util.find_spec("pymor") is not None


@cache
def _plant(n: int):
    a, b, c, d = heat_rod(n)
    plant = SparsePlant(a, b, c, d)
    w = frequency_grid(BAND)
    return (a, b, c, d), plant, w, plant(1j * w)


def _sizes(config) -> tuple[int, ...]:
    return (SIZE_SMALL,) if config.getoption("benchmark_disable") else SIZES_FULL


@pytest.fixture(params=range(4), ids=["2e3", "1e4", "5e4", "1e5"])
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


def api_flbt(plant):
    return morbench.reduce(plant, ORDER, "flbt", band=BAND)


def lines_awls(a, b, c, d):
    model, _ = fit_lines(lambda w: frequency_response_sparse(a, b, c, d, w), ORDER,
                         settings_for_band(*BAND))
    return model


def pymor_bt(a, b, c, d):
    from pymor.reductors.bt import BTReductor

    from morbench.reduction.pymor_bridge import to_statespace

    return to_statespace(BTReductor(SparsePlant(a, b, c, d).to_pymor()).reduce(ORDER))


def pymor_irka(a, b, c, d):
    from pymor.reductors.h2 import IRKAReductor

    from morbench.reduction.pymor_bridge import to_statespace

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


def test_scale_api_flbt(benchmark, n_states):
    _, plant, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark.pedantic(_single_threaded, (api_flbt, plant), rounds=2)
    _score("api_flbt", n_states, model, benchmark)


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


@cache
def _chain(masses: int):
    e, a, b, c, d = mass_spring_chain(masses)
    plant = SparsePlant(a, b, c, d, e)
    w = frequency_grid(CHAIN_BAND)
    return plant, w, plant(1j * w)


def _chain_run(name: str, masses: int):
    plant, _, _ = _chain(masses)
    if name == "api_awls":
        return morbench.reduce(plant, CHAIN_ORDER, "awls", band=CHAIN_BAND)
    if name == "api_flbt":
        return morbench.reduce(plant, CHAIN_ORDER, "flbt", band=CHAIN_BAND)
    from pymor.reductors.bt import BTReductor
    from pymor.reductors.h2 import IRKAReductor

    from morbench.reduction.pymor_bridge import to_statespace

    fom = plant.to_pymor()
    bt = BTReductor(fom).reduce(CHAIN_ORDER)
    if name == "pymor_bt":
        return to_statespace(bt)
    # from pyMOR's own balanced truncation: its seeded random start (pyMOR 2026.1.1) returns an
    # unstable order-10 model of the chain (IRKA does not guarantee stability)
    return to_statespace(IRKAReductor(fom).reduce(bt, tol=1e-4))


@pytest.mark.parametrize("name", ["api_awls", "api_flbt", "pymor_bt", "pymor_irka"])
def test_scale_mass_spring(benchmark, name):
    if name.startswith("pymor") and not HAVE_PYMOR:
        pytest.skip("pyMOR not installed: pip install 'morbench[peers]'")
    masses = 1000  # the same under --benchmark-disable: fewer masses leave the band empty
    plant, w, h0 = _chain(masses)
    benchmark.group = "scale-mass-spring"
    model = benchmark.pedantic(_single_threaded, (_chain_run, name, masses), rounds=2)
    ser = ser_db(h0, h0 - frequency_response(model, w))
    benchmark.extra_info.update(ser_f_db=ser, n_states=plant.nstates, order=CHAIN_ORDER,
                                band=list(CHAIN_BAND))
    assert is_stable(model), f"{name} returned an unstable model"
    assert ser >= CHAIN_FLOORS[name], f"{name}: SER_f {ser:.2f} dB below {CHAIN_FLOORS[name]}"
