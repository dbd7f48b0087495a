"""The SLICOT collection against pyMOR's own reductors on the same matrices (peer rows).

morbench's ``bt`` (SLICOT AB09AD through python-control) against pyMOR's ``BTReductor``, and
morbench's ``irka`` (pyMOR's IRKA behind the plugin, started from AB09AD's truncation, MIMO by
tangential interpolation) against pyMOR's ``IRKAReductor`` called directly from pyMOR's own
``BTReductor`` start: for every standard case and order the two H-inf errors agree within 1 %.

The check is cheap and exact: ``| ||G - Ra|| - ||G - Rb|| | <= ||Ra - Rb||`` (triangle
inequality), and every stable order-r model has ``||G - Rb||_inf >= sigma_{r+1}``, so
``||Ra - Rb||_inf <= 0.01 sigma_{r+1}`` (AB13DD on an order-2r system) proves the 1 %.  Where
that sufficient test is not met, both errors are computed (AB13DD on the full error systems)
and compared.  The IRKA runs stop at ``maxit = 30`` on both sides to keep the file near a
minute (the results table runs the plugin's default 100); a run that stops there is compared
iterate for iterate.  Skips without pyMOR and without ``../shared/data/mor``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from morbench.core.errors import MorbenchWarning
from morbench.core.mimo_score import hankel_singular_values_mimo, hinf_error_mimo
from morbench.core.plugins import get_reducer
from morbench.core.reduction_result import run_and_collect
from morbench.reduction.matrixcase import data_folder, get_matrix_case

pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")

STANDARD = ["building", "pde", "cdplayer", "heat", "iss", "beam"]
#: IRKA iterations on both sides (see the module docstring)
MAXIT = 30


def _plant(name: str):
    c = get_matrix_case(name)
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c, c.load().statespace()


def _fom(plant):
    from pymor.models.iosys import LTIModel

    return LTIModel.from_matrices(np.asarray(plant.A), np.asarray(plant.B), np.asarray(plant.C))


def _agree(plant, ours, theirs, lower: float) -> tuple[float, str]:
    """The relative disagreement of the two H-inf errors, at most (the sufficient test) or
    exactly (both computed); and how it was found."""
    d = hinf_error_mimo(ours, theirs)
    if d <= 0.01 * lower:
        return d / lower, "bound"
    e_ours, e_theirs = hinf_error_mimo(plant, ours), hinf_error_mimo(plant, theirs)
    return abs(e_ours - e_theirs) / e_theirs, "exact"


def _pymor(fn):
    from morbench.reduction.pymor_bridge import pymor_warnings, to_statespace

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)  # pyMOR's chatter is not the point here
        with pymor_warnings("peer"):
            return to_statespace(fn())


@pytest.mark.parametrize("name", STANDARD)
def test_bt_agrees_with_pymors_btreductor(name):
    from pymor.reductors.bt import BTReductor

    case, plant = _plant(name)
    hsv = hankel_singular_values_mimo(plant)
    fom = _fom(plant)
    for r in case.orders:
        ours = run_and_collect(lambda r=r: get_reducer("bt").reduce(plant, r, None, {}), "bt")
        theirs = _pymor(lambda r=r: BTReductor(fom).reduce(r))
        rel, how = _agree(plant, ours.model, theirs, hsv[r])
        assert rel <= 0.01, (name, r, rel, how)


@pytest.mark.parametrize("name", STANDARD)
def test_irka_agrees_with_pymors_irkareductor(name):
    from pymor.reductors.bt import BTReductor
    from pymor.reductors.h2 import IRKAReductor

    case, plant = _plant(name)
    hsv = hankel_singular_values_mimo(plant)
    fom = _fom(plant)
    for r in case.orders:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MorbenchWarning)  # a stop at maxit is said, not hidden
            ours = run_and_collect(lambda r=r: get_reducer("irka").reduce(
                plant, r, None, {"maxit": MAXIT}), "irka")
        assert ours.model.nstates == r and ours.model.noutputs == plant.noutputs
        theirs = _pymor(lambda r=r: IRKAReductor(fom).reduce(BTReductor(fom).reduce(r),
                                                              tol=1e-6, maxit=MAXIT))
        rel, how = _agree(plant, ours.model, theirs, hsv[r])
        assert rel <= 0.01, (name, r, rel, how)
