import math

import pytest

from morbench.core.bands import Band, parse_band
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.reduction import cases


def test_explicit_band():
    b = parse_band("0.01:1000")
    assert (b.w1, b.w2) == (0.01, 1000.0)
    assert b.name == "0.01:1000"
    assert parse_band((1, 2)).edges == (1.0, 2.0)


def test_named_and_default_bands_of_a_case():
    h1 = cases.get("H1")
    low = parse_band(None, h1)
    assert low.name == "low"
    assert low.w1 == pytest.approx(0.125 * math.pi) and low.w2 == pytest.approx(10 * math.pi)
    assert parse_band("default", h1) == low
    high = h1.band("high")
    assert high.w1 == pytest.approx(8 * math.pi) and high.w2 == pytest.approx(100 * math.pi)
    assert h1.band("full").edges == (0.1, 1e4)


@pytest.mark.parametrize("spec", ["1:", "a:b", "1:2:3", ":5", "1e3:1"])
def test_malformed_bands(spec):
    with pytest.raises(MorbenchError):
        parse_band(spec)


@pytest.mark.parametrize("w1, w2", [(0, 1), (-1, 1), (2, 1), (1, 1), (1, math.inf)])
def test_band_edges_must_be_ordered_positive_finite(w1, w2):
    with pytest.raises(MorbenchError):
        Band(w1, w2)


def test_unknown_band_name_lists_the_bands():
    with pytest.raises(UnknownNameError, match="low, high, full"):
        parse_band("middle", cases.get("H1"))
    with pytest.raises(MorbenchError, match="name a case"):
        parse_band("low")
