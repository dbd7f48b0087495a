import doctest

import control as ct
import numpy as np
import pytest

import morbench
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.core.plugins import Reducer, available, get_reducer
from morbench.core.score import hankel_bound, hinf_error
from morbench.core.systems import is_stable
from morbench.reduction import api, cases

NAMES = ["H1", "H2", "H3", "H4", "H5", "H6"]


def test_builtins_are_registered_as_entry_points():
    eps = available()
    assert {"bt", "bt-matchdc"} <= set(eps)
    assert eps["bt"].group == "morbench.reducers"
    for name in ("bt", "bt-matchdc"):
        r = get_reducer(name)
        assert isinstance(r, Reducer)
        assert r.name == name and r.needs == "plant" and r.description


@pytest.mark.parametrize("name", NAMES)
def test_balanced_error_bounds_on_every_plant(name):
    # sigma_{r+1} <= ||G - Gr||_inf <= 2 * sum_{k>r} sigma_k for truncation and residualization.
    c = cases.get(name)
    hsv = np.asarray(ct.hsvd(ct.ss(c.plant)))
    tail = 2 * hsv[c.order :].sum()
    for method in ("bt", "bt-matchdc"):
        red = morbench.reduce(c.plant, c.order, method)
        assert red.nstates == c.order
        assert is_stable(red)
        err = hinf_error(c.plant, red)
        assert hankel_bound(c.plant, c.order) * (1 - 1e-6) <= err <= tail * (1 + 1e-6), method


@pytest.mark.parametrize("name", NAMES)
def test_matchdc_matches_dc_gain_and_truncation_matches_infinity(name):
    c = cases.get(name)
    red = morbench.reduce(c.plant, c.order, "bt-matchdc")
    assert float(red.dcgain()) == pytest.approx(float(c.plant.dcgain()), rel=1e-9)
    tr = morbench.reduce(c.plant, c.order, "bt")
    d_plant = float(ct.ss(c.plant).D[0, 0])
    assert float(tr.D[0, 0]) == pytest.approx(d_plant, abs=1e-12)


@pytest.mark.parametrize("order", [0, 6, 7, -1])
def test_order_out_of_range(order):
    with pytest.raises(MorbenchError, match="between 1 and 5"):
        morbench.reduce(cases.get("H3").plant, order, "bt")


def test_unstable_plant_is_refused_unless_asked():
    g = ct.tf([1, 2], [1, 1, -2, 1])  # unstable
    with pytest.raises(MorbenchError, match="allow_unstable"):
        morbench.reduce(g, 2, "bt")
    red = morbench.reduce(g, 2, "bt", allow_unstable=True)
    assert not is_stable(red)


def test_unknown_reducer_and_option():
    with pytest.raises(UnknownNameError, match="bt, bt-matchdc"):
        morbench.reduce(cases.get("H3").plant, 3, "nope")
    with pytest.raises(MorbenchError, match="takes no option"):
        morbench.reduce(cases.get("H3").plant, 3, "bt", typo=1)


def test_plant_given_by_the_user_is_not_modified():
    c = cases.get("H2")
    plant = ct.ss(c.plant)
    before = [m.copy() for m in (plant.A, plant.B, plant.C, plant.D)]
    morbench.reduce(plant, 3, "bt-matchdc")
    for a, b in zip(before, (plant.A, plant.B, plant.C, plant.D), strict=True):
        np.testing.assert_array_equal(a, b)


def test_api_doctest():
    assert doctest.testmod(api).failed == 0
