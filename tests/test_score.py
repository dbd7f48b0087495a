import math

import control as ct
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from morbench.core import score
from morbench.core.errors import MorbenchError

G = ct.tf([1], [1, 1])


def test_identical_models_have_infinite_ser():
    assert score.ser_f(G, G, (0.1, 10)) == math.inf
    assert score.ser_t(G, G, 5.0) == math.inf
    assert score.hinf_error(G, G) == 0.0


def test_analytic_case_scaled_model_gives_exactly_20_db():
    # Gr = 0.9 G: the error is 0.1 G at every frequency and time, so SER = 20 log10(10) = 20 dB.
    gr = ct.tf([0.9], [1, 1])
    assert score.ser_f(G, gr, (0.01, 100)) == pytest.approx(20.0, abs=1e-12)
    assert score.ser_t(G, gr, 5.0) == pytest.approx(20.0, abs=1e-9)
    assert score.ser_t(G, gr, 5.0, response="impulse") == pytest.approx(20.0, abs=1e-9)
    assert score.hinf_error(G, gr) == pytest.approx(0.1, rel=1e-6)
    assert score.dc_gain_error(G, gr) == pytest.approx(0.1)


def test_zero_model_gives_0_db_and_hinf_is_the_peak_gain():
    zero = ct.tf([0], [1])
    assert score.ser_f(G, zero, (0.1, 10)) == pytest.approx(0.0, abs=1e-12)
    res = ct.tf([1], [1, 0.2, 1])  # resonant: peak gain 1/(2 zeta sqrt(1-zeta^2)) = 5.025
    assert score.hinf_error(res, zero) == pytest.approx(1 / (0.2 * math.sqrt(1 - 0.01)), rel=1e-6)


def test_ser_f_against_a_hand_computed_sum():
    w = np.logspace(-1, 1, 100)
    gr = ct.tf([1], [1, 1.5])
    h0 = 1 / (1j * w + 1)
    hr = 1 / (1j * w + 1.5)
    expect = 20 * np.log10(np.linalg.norm(h0) / np.linalg.norm(h0 - hr))
    assert score.ser_f(G, gr, "0.1:10") == pytest.approx(expect, rel=1e-12)
    lin = np.linspace(0.1, 10, 50)
    h0, hr = 1 / (1j * lin + 1), 1 / (1j * lin + 1.5)
    expect_lin = 20 * np.log10(np.linalg.norm(h0) / np.linalg.norm(h0 - hr))
    got = score.ser_f(G, gr, "0.1:10", n_points=50, spacing="linear")
    assert got == pytest.approx(expect_lin, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    k=st.floats(1e-3, 1e3),
    a=st.floats(0.1, 10),
    b=st.floats(0.1, 10),
)
def test_ser_is_invariant_to_scaling_both_systems(k, a, b):
    assume(abs(a - b) > 1e-3)  # beyond ~300 dB the error is rounding noise, not a score
    g = ct.tf([1], [1, a])
    gr = ct.tf([1], [1, b])
    kg, kgr = ct.tf([k], [1, a]), ct.tf([k], [1, b])
    for f in (lambda x, y: score.ser_f(x, y, (0.01, 100)), lambda x, y: score.ser_t(x, y, 10.0)):
        v1, v2 = f(g, gr), f(kg, kgr)
        assert v2 == pytest.approx(v1, abs=1e-8)


def test_unstable_model_has_infinite_hinf_error_but_finite_ser():
    bad = ct.tf([1], [1, -0.1])
    assert score.hinf_error(G, bad) == math.inf
    assert math.isfinite(score.ser_f(G, bad, (0.1, 10)))


def test_hankel_bound_first_order():
    # 1/(s+1): controllability = observability Gramian = 1/2, so sigma_1 = 1/2.
    assert score.hankel_bound(G, 0) == pytest.approx(0.5)
    with pytest.raises(MorbenchError, match="order"):
        score.hankel_bound(G, 1)


def test_impulse_response_leaves_out_the_dirac_part():
    with_d = ct.tf([2, 3], [1, 1])  # 2 + 1/(s+1)
    t = np.linspace(0, 3, 31)
    np.testing.assert_allclose(score.time_response(with_d, "impulse", t), np.exp(-t), atol=1e-9)


def test_bad_grid_requests():
    with pytest.raises(MorbenchError):
        score.frequency_grid((1, 10), n_points=1)
    with pytest.raises(MorbenchError):
        score.frequency_grid((1, 10), spacing="cubic")
    with pytest.raises(MorbenchError):
        score.ser_t(G, G, -1.0)
    with pytest.raises(MorbenchError):
        score.time_response(G, "ramp", np.linspace(0, 1, 3))
