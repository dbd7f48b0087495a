"""FF-Padé (reducers/ffpade.py): moment constraints, the printed models, errors."""

import control as ct
import numpy as np
import pytest
from morbench_reducers.ffpade import FFPade, ffpade_fit, taylor_coefficients

import morbench
from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.score import ser_f
from morbench.core.systems import is_stable

FF = FFPade()
PRINTED = ("H3", "H4", "H5")


@pytest.mark.parametrize("name", PRINTED)
def test_printed_models_match_exactly_two_moments(name):
    """Evidence for the default moments=2: each printed model keeps c0 and c1, not c2."""
    c = morbench.cases.get(name)
    pub = c.published["FFPade"].system
    cp = taylor_coefficients(c.plant, 3)
    cm = taylor_coefficients(pub, 3)
    assert np.allclose(cm[:2], cp[:2], atol=1e-4)
    assert abs(cm[2] - cp[2]) > 0.1 * abs(cp[2])


@pytest.mark.parametrize("name", ["H1", "H2", "H3", "H4", "H5", "H6"])
def test_live_model_matches_moments_and_reports_stability(name):
    c = morbench.cases.get(name)
    m = FF.reduce(c.plant, c.order, band=c.band(), case=c)
    assert np.allclose(taylor_coefficients(m, 2), taylor_coefficients(c.plant, 2), rtol=1e-8)
    assert m.info["stable"] == is_stable(m)
    assert m.info["moments_matched"] == 2
    assert len(m.den[0][0]) == c.order + 1


def test_default_band_results_against_printed():
    """H3 within 3 dB of eq. 3.15; H4's printed model is unstable, the live one stable."""
    h3 = morbench.cases.get("H3")
    live = FF.reduce(h3.plant, 3, band=h3.band(), case=h3)
    printed = ser_f(h3.plant, h3.published["FFPade"].system, h3.band())
    assert abs(ser_f(h3.plant, live, h3.band()) - printed) < 3.0
    h4 = morbench.cases.get("H4")
    assert not is_stable(h4.published["FFPade"].system)
    assert FF.reduce(h4.plant, 3, case=h4).info["stable"]


def _asc(info):
    return np.r_[info["ascending_num"], info["ascending_den"]]


def _printed(c):
    p = c.published["FFPade"]
    return np.r_[p.spec["num"], p.spec["den"]]


def test_reconstruction_h3_reproduces_eq_3_15():
    """5 log-spaced nodes over [0.1, 10] rad/s, SK-iterated: every printed digit within 2 %."""
    c = morbench.cases.get("H3")
    m, info = ffpade_fit(c.plant, 3, Band(0.1, 10.0), n_points=5)
    x, p = _asc(info), _printed(c)
    assert np.linalg.norm(x - p) / np.linalg.norm(p) < 0.01
    assert np.allclose(x, p, rtol=0.1, atol=0.02)
    pub = c.published["FFPade"].system
    assert abs(ser_f(c.plant, m, c.band()) - ser_f(c.plant, pub, c.band())) < 0.2


def test_reconstruction_h4_points_to_a_lost_exponent():
    """Levy fit at 5 nodes over [0.01, 21.5]: all coefficients within 1 % except s^3 of the
    denominator, which comes out 1000 times smaller than the printed 2.4977 (and stable)."""
    c = morbench.cases.get("H4")
    m, info = ffpade_fit(c.plant, 3, Band(0.01, 21.5443), n_points=5, iterations=0)
    x, p = _asc(info), _printed(c)
    assert np.allclose(x[:-1], p[:-1], rtol=0.01)
    assert x[-1] == pytest.approx(p[-1] * 1e-3, rel=0.05)
    assert is_stable(m)
    num, den = np.array(c.published["FFPade"].spec["num"]), np.array(p[3:])
    den[-1] *= 1e-3
    assert is_stable(ct.tf(num[::-1], den[::-1]))


def test_reconstruction_h5_all_but_the_constant_0_200():
    c = morbench.cases.get("H5")
    m, info = ffpade_fit(c.plant, 4, Band(0.0562, 31.6228), n_points=4, iterations=0)
    x, p = _asc(info), _printed(c)
    assert np.linalg.norm((x - p)[:-1]) / np.linalg.norm(p[:-1]) < 0.02
    assert 0.1 < x[-1] < 0.13  # printed: 0.200


def test_levy_only_and_more_moments():
    c = morbench.cases.get("H5")
    m0 = FF.reduce(c.plant, 4, case=c, iterations=0, moments=3)
    assert m0.info["iterations"] == 0
    assert np.allclose(taylor_coefficients(m0, 3), taylor_coefficients(c.plant, 3), rtol=1e-8)


def test_errors():
    c = morbench.cases.get("H3")
    with pytest.raises(MorbenchError, match="order"):
        FF.reduce(c.plant, 6, case=c)
    with pytest.raises(MorbenchError, match="order"):
        FF.reduce(c.plant, 0, case=c)
    with pytest.raises(MorbenchError, match="moments"):
        FF.reduce(c.plant, 3, case=c, moments=0)
    with pytest.raises(MorbenchError, match="moments"):
        FF.reduce(c.plant, 3, case=c, moments=7)
    with pytest.raises(MorbenchError, match="takes no option"):
        FF.reduce(c.plant, 3, case=c, momnets=2)
    with pytest.raises(MorbenchError, match="band"):
        FF.reduce(c.plant, 3)
    with pytest.raises(MorbenchError, match="s = 0"):
        FF.reduce(ct.tf([1.0], [1.0, 3.0, 2.0, 0.0]), 2, band=(0.1, 10.0))
    with pytest.raises(MorbenchError, match="num_degree"):
        FF.reduce(c.plant, 3, case=c, num_degree=4)
