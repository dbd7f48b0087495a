"""The SLICOT collection: morbench's bt, irka, flbt and awls against pyMOR's reductors, timed in
the same run, on iss (270 states, 3 x 3) and beam (348 states, SISO).

Methods, each from the dense matrices to the reduced model (one BLAS thread):

* ``mb_bt``: ``morbench.reduce(plant, r, "bt")`` (SLICOT AB09AD through python-control);
* ``mb_irka``: ``morbench.reduce(plant, r, "irka")`` (pyMOR's IRKA from AB09AD's truncation);
* ``mb_flbt``: ``morbench.reduce(plant, r, "flbt", band=<the case's dominant band>)``;
* ``mb_awls``: ``morbench.reduce(plant, r, "awls", band=<dominant>)`` -- beam only (awls is
  SISO; on iss it is not run);
* ``pymor_bt``: :class:`pymor.reductors.bt.BTReductor` ``.reduce(r)`` on the dense
  ``LTIModel``;
* ``pymor_irka``: :class:`pymor.reductors.h2.IRKAReductor` ``.reduce(r, tol=1e-6)`` (pyMOR's
  own seeded start).

Orders: iss r = 10, beam r = 5 (the first order of each case; IRKA converges there in a few
iterations).  Each model's band SER over all channels (Frobenius, eq. 3.2) in the case's
dominant band goes to ``extra_info`` and is asserted above a floor set below the measured
value (iss 16.9-18.6 dB, beam 25.4-39.9 dB).  Under ``--benchmark-disable`` each runs once.
The pyMOR rows and ``mb_irka`` skip without ``morbench[peers]``; everything skips without
``../shared/data/mor``.  The ratios measured are in docs/slicot.md.
"""

from __future__ import annotations

import importlib.util
from functools import cache

import numpy as np
import pytest

import morbench
from morbench.core.mimo_score import ser_f_mimo
from morbench.core.systems import system_order
from morbench.core.threads import single_threaded_blas
from morbench.reduction.matrixcase import data_folder, get_matrix_case
from morbench.reduction.pymor_bridge import to_statespace

HAVE_PYMOR = importlib.util.find_spec("pymor") is not None
ORDERS = {"iss": 10, "beam": 5}
METHODS = ["mb_bt", "mb_irka", "mb_flbt", "mb_awls", "pymor_bt", "pymor_irka"]
#: SER_f floors (dB, dominant band), a few dB below the values measured (docs/slicot.md)
FLOORS = {"iss": 12.0, "beam": 20.0}


@cache
def _plant(name: str):
    c = get_matrix_case(name)
    return c, c.load().statespace()


def _run(method: str, case, plant, r: int):
    band = case.band("dominant")
    if method.startswith("mb_"):
        return morbench.reduce(plant, r, method[3:], band=band)
    from pymor.models.iosys import LTIModel
    from pymor.reductors.bt import BTReductor
    from pymor.reductors.h2 import IRKAReductor

    from morbench.reduction.pymor_bridge import pymor_warnings

    fom = LTIModel.from_matrices(np.asarray(plant.A), np.asarray(plant.B), np.asarray(plant.C))
    with pymor_warnings(method):
        rom = (BTReductor(fom).reduce(r) if method == "pymor_bt"
               else IRKAReductor(fom).reduce(r, tol=1e-6))
    return to_statespace(rom)


@pytest.mark.filterwarnings("ignore::morbench.core.errors.MorbenchWarning")
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", list(ORDERS))
def test_bench_slicot(benchmark, name, method):
    if not get_matrix_case(name).available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    if (method.startswith("pymor") or method == "mb_irka") and not HAVE_PYMOR:
        pytest.skip("pyMOR not installed: pip install 'morbench[peers]'")
    if method == "mb_awls" and name == "iss":
        pytest.skip("awls is SISO only; iss is 3 x 3")
    case, plant = _plant(name)
    r = ORDERS[name]
    benchmark.group = f"slicot-{name}"
    with single_threaded_blas():
        model = benchmark.pedantic(_run, args=(method, case, plant, r), rounds=1, iterations=1)
    ser = ser_f_mimo(plant, model, case.band("dominant"))
    benchmark.extra_info.update(order=r, ser_f_dominant_db=round(float(ser), 2))
    assert system_order(model) == r and ser > FLOORS[name], (name, method, ser)
