"""Scale (issue 5): bt, flbt and AWLS-from-frequency-samples on a 2000-state sparse heat rod.

The plant is :func:`morbench_cases.scale.heat_rod` (1-D heat equation, aluminium bar 10 cm long,
heat flux into the Neumann end x = 0, x = L at ambient, temperature at x = L/2; see that module).
Reduction order r = 6; band [0.01, 1] rad/s, which holds the rod's dominant dynamics: the slowest
pole is at 0.024 rad/s and the magnitude falls by 45 dB across the band (60 dB by ~4 rad/s).

* ``bt``: morbench's ``bt`` reducer (python-control ``balred``, SLICOT AB09AD) on the dense
  ``control.ss`` of the same matrices;
* ``flbt``: morbench's ``flbt`` reducer in the band, same dense model;
* ``awls-lines``: H(j k w0) evaluated from the *sparse* model at the estimator's lines
  k = 1..M + r (one sparse LU per line, :func:`morbench_cases.scale.frequency_response_sparse`),
  then AWLS/MFT on those exact values (:func:`morbench.mft.lines.fit_lines`), settings
  :func:`morbench.mft.reduction.settings_for_band` (w0 = 0.01 rad/s, wB = 1 rad/s, M = 100,
  N = 800).  The timed call includes the line evaluations.

Every model is scored by SER_f (eq. 3.2, 100 log-spaced points in the band), with the plant's
response from the sparse model, and the score is stored in ``extra_info["ser_f_db"]``.  All
three run with one BLAS thread (:func:`morbench.threads.single_threaded_blas`; the AWLS path
does so anyway) so that the ratios do not depend on how busy the machine's other cores are.

Size: **n = 2000 states only when benchmarking** (``make bench``; bt took 49 s a call there on
one core, so bt and flbt are timed over 2 rounds).  Under ``--benchmark-disable``
(``make test``) each benchmark runs once on **n = 300** states (the file takes a few seconds).
``docs/make_scale_doc.py`` writes the n = 2000 comparison to ``docs/scale.md``.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from morbench_cases.scale import dense_plant, frequency_response_sparse, heat_rod

from morbench.mft.lines import fit_lines
from morbench.mft.reduction import settings_for_band
from morbench.plugins import get_reducer
from morbench.score import frequency_grid, frequency_response, ser_db
from morbench.systems import is_stable
from morbench.threads import single_threaded_blas

ORDER = 6
BAND = (0.01, 1.0)
N_FULL, N_SMALL = 2000, 300
#: SER_f floors (dB); measured at n = 300 / 2000: bt 101.49 / 101.47, flbt 158.89 / 158.89,
#: awls-lines 123.62 / 123.51.
FLOORS = {"bt": 95.0, "flbt": 150.0, "awls-lines": 115.0}

_scores: dict[tuple[str, int], float] = {}


@cache
def _plant(n: int):
    a, b, c, d = heat_rod(n)
    w = frequency_grid(BAND)
    return (a, b, c, d), dense_plant(n), w, frequency_response_sparse(a, b, c, d, w)


@pytest.fixture
def n_states(request) -> int:
    return N_SMALL if request.config.getoption("benchmark_disable") else N_FULL


def awls_from_lines(a, b, c, d, order: int = ORDER, band: tuple[float, float] = BAND):
    """Evaluate the sparse model at the AWLS lines and fit: the whole timed AWLS path."""
    s = settings_for_band(*band)
    model, _ = fit_lines(lambda w: frequency_response_sparse(a, b, c, d, w), order, s)
    return model


def _single_threaded(fn, *args, **kwargs):
    with single_threaded_blas():
        return fn(*args, **kwargs)


def _score(name: str, n: int, model, benchmark) -> float:
    _, _, w, h0 = _plant(n)
    ser = ser_db(h0, h0 - frequency_response(model, w))
    _scores[(name, n)] = ser
    benchmark.extra_info.update(ser_f_db=ser, n_states=n, order=ORDER, band=list(BAND))
    assert is_stable(model), f"{name} returned an unstable model"
    assert ser >= FLOORS[name], f"{name}: SER_f {ser:.2f} dB below {FLOORS[name]} dB"
    return ser


def test_scale_bt(benchmark, n_states):
    _, plant, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    bt = get_reducer("bt")
    model = benchmark.pedantic(_single_threaded, (bt.reduce, plant, ORDER), rounds=2)
    _score("bt", n_states, model, benchmark)


def test_scale_flbt(benchmark, n_states):
    _, plant, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    flbt = get_reducer("flbt")
    model = benchmark.pedantic(
        _single_threaded, (flbt.reduce, plant, ORDER), {"band": BAND}, rounds=2
    )
    _score("flbt", n_states, model, benchmark)


def test_scale_awls_lines(benchmark, n_states):
    (a, b, c, d), _, _, _ = _plant(n_states)
    benchmark.group = f"scale-heat-rod-n{n_states}"
    model = benchmark(awls_from_lines, a, b, c, d)
    _score("awls-lines", n_states, model, benchmark)
    bt = _scores.get(("bt", n_states))
    if bt is not None:  # the target: equal or better band SER than bt
        assert _scores[("awls-lines", n_states)] >= bt
    assert np.isfinite(_scores[("awls-lines", n_states)])
