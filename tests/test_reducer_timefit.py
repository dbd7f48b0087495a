"""timefit (reducers/timefit.py): H6 against Sakr-Bahgat, the H2 equivalence, OE fitting."""

import math

import control as ct
import numpy as np
import pytest
from morbench_reducers.timefit import (
    TimeFit,
    den_from_params,
    fit_output_error,
    h2_error,
    impulse_ise,
    params_from_poles,
)

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.plugins import get_reducer
from morbench.core.score import ser_t
from morbench.core.systems import is_stable

TF = TimeFit()


@pytest.fixture(scope="module")
def h6_model():
    c = morbench.cases.get("H6")
    return c, TF.reduce(c.plant, c.order, case=c)


def test_h6_beats_sakr_bahgat_with_steady_state_constraint(h6_model):
    c, m = h6_model
    score = ser_t(c.plant, m, c.horizon, response=c.response)
    sb = ser_t(c.plant, c.published["SB"].system, c.horizon, response=c.response)
    assert score >= sb
    assert (
        score
        >= ser_t(
            c.plant, get_reducer("bt-matchdc").reduce(c.plant, 2), c.horizon, response="impulse"
        )
        - 1e-9
    )
    assert m.info["converged"] and m.info["stable"] and is_stable(m)
    assert m.info["steady_state"] and m.info["response"] == "impulse"
    assert complex(m(0j)).real == pytest.approx(complex(c.plant(0j)).real, rel=1e-8)
    assert len(m.num[0][0]) == 3  # non-strictly proper, degree-2 numerator like eq. 3.27
    assert m.info["ser_t_final_db"] == pytest.approx(score, abs=1e-6)


def test_impulse_ise_is_h2_error(h6_model):
    c, m = h6_model
    h2 = h2_error(c.plant, m)
    e = ct.ss(c.plant) - ct.ss(m)
    assert h2 == pytest.approx(ct.norm(ct.ss(e.A, e.B, e.C, 0 * e.D), 2), rel=1e-8)
    assert impulse_ise(c.plant, m, 60.0) == pytest.approx(h2**2, rel=1e-4)
    assert impulse_ise(c.plant, m, 15.0) < h2**2  # [0, Ts] is part of [0, inf)


def test_h2_of_strictly_proper_pair():
    g = ct.tf([1.0, 3.0], [1.0, 2.0, 5.0])
    gr = ct.tf([0.8], [1.0, 1.5])
    assert impulse_ise(g, gr, 40.0) == pytest.approx(h2_error(g, gr) ** 2, rel=1e-4)
    assert h2_error(g, ct.tf([1.0, -1.0], [1.0, -1.0, 2.0])) == math.inf


@pytest.mark.parametrize("name", ["H2", "H5"])
def test_step_cases_improve_on_the_start(name):
    c = morbench.cases.get(name)
    m = TF.reduce(c.plant, c.order, case=c)
    start = get_reducer("bt-matchdc").reduce(c.plant, c.order)
    assert ser_t(c.plant, m, c.horizon) >= ser_t(c.plant, start, c.horizon) - 1e-9
    assert m.info["ser_t_final_db"] >= m.info["ser_t_initial_db"] - 1e-9
    assert m.info["converged"]


def test_options_strictly_proper_unconstrained_and_given_init():
    c = morbench.cases.get("H3")
    m = TF.reduce(c.plant, 3, case=c, num_degree=2, steady_state=False, init="bt")
    assert len(m.num[0][0]) <= 3 and m.info["init"] == "bt"
    m2 = TF.reduce(c.plant, 3, response="impulse", horizon=40.0, init=m)
    assert m2.info["init"] == "given model" and m2.info["response"] == "impulse"


def test_parametrization_round_trip():
    p = np.array([-1.0 + 2j, -1.0 - 2j, -0.5, -3.0, -7.0])
    den = den_from_params(params_from_poles(p, 5, 2.0), 5, 2.0)
    assert np.allclose(np.sort_complex(np.roots(den)), np.sort_complex(p))


def test_output_error_fit_recovers_a_system():
    true = ct.tf([2.0, 3.0], [1.0, 1.2, 4.0])
    rng = np.random.default_rng(1)
    t = np.arange(0, 20.0, 0.01)
    u = np.repeat(rng.standard_normal(t.size // 20), 20)
    # the data: an exact ZOH simulation
    y = ct.forced_response(ct.c2d(ct.ss(true), 0.01), T=t, U=u).outputs
    m = fit_output_error(t, u, y, 1, 2)
    num, den = m.num[0][0], m.den[0][0]
    assert np.allclose(den / den[0], [1.0, 1.2, 4.0], rtol=1e-4)
    assert np.allclose(num / den[0], [2.0, 3.0], rtol=1e-4)
    assert m.info["converged"] and m.info["fit_db"] > 60
    with pytest.raises(MorbenchError, match="uniformly"):
        fit_output_error(t[::-1], u, y, 1, 2)
    with pytest.raises(MorbenchError, match="num_degree"):
        fit_output_error(t, u, y, 3, 2)
    with pytest.raises(MorbenchError, match="finite"):
        fit_output_error(t, u, np.r_[y[:-1], np.nan], 1, 2)
    with pytest.raises(MorbenchError, match="poles but den_degree"):
        fit_output_error(t, u, y, 1, 2, init=ct.tf([1.0], [1.0, 1.0]))


def test_output_error_fit_estimates_the_initial_state_and_mirrors_an_unstable_start():
    true = ct.tf([2.0, 3.0], [1.0, 1.2, 4.0])
    rng = np.random.default_rng(2)
    t = np.arange(0, 20.0, 0.01)
    u = np.repeat(rng.standard_normal(t.size // 20), 20)
    sys_d = ct.c2d(ct.ss(true), 0.01)
    y = ct.forced_response(sys_d, T=t, U=u, X0=[0.5, -0.3]).outputs  # not from rest
    m = fit_output_error(t, u, y, 1, 2, init=ct.tf([1.0], [1.0, -0.5, 2.0]))  # unstable start
    den = m.den[0][0]
    assert np.allclose(den / den[0], [1.0, 1.2, 4.0], rtol=1e-4)
    assert m.info["fit_db"] > 60


def test_errors():
    c = morbench.cases.get("H3")
    with pytest.raises(MorbenchError, match="unstable"):
        TF.reduce(ct.tf([1.0], [1.0, -1.0, 2.0, 1.0]), 2, horizon=5.0)
    with pytest.raises(MorbenchError, match="order"):
        TF.reduce(c.plant, 6, case=c)
    with pytest.raises(MorbenchError, match="horizon"):
        TF.reduce(c.plant, 3)
    with pytest.raises(MorbenchError, match="response"):
        TF.reduce(c.plant, 3, case=c, response="ramp")
    with pytest.raises(MorbenchError, match="takes no option"):
        TF.reduce(c.plant, 3, case=c, steadystate=True)
    with pytest.raises(MorbenchError, match="init"):
        TF.reduce(c.plant, 3, case=c, init=3.0)
