"""The F-18 cases: the printed NASA polynomials against the state-space models, and the stored
data against an independent simulation (solve_ivp of the printed model)."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from morbench.core.errors import MorbenchError
from morbench.identification.f18.case import load_case, nsr_at_unit_noise, pilot_stick


@pytest.mark.parametrize("name", ["f18-longitudinal", "f18-lateral"])
def test_printed_polynomials_match_state_space(name):
    # A.3-A.4 / B.3-B.5 are A.1 / B.1 brought to one denominator, printed to 4 decimals:
    # they must agree to half a unit of the last printed digit (plus rounding of A.1/B.1 itself)
    c = load_case(name)
    sys = c.state_space()
    den = np.poly(sys.A)
    # B.1 itself is rounded to 4 decimals (its trace gives 0.4979, B.3 prints 0.4978): 3e-4
    assert np.max(np.abs(den - c.published_den())) < 3e-4
    H = ct.ss2tf(sys)
    num = c.published_num()
    for k in range(sys.noutputs):
        for j in range(sys.ninputs):
            got = np.asarray(H.num[k][j], float) / np.asarray(H.den[k][j], float)[0]
            d = np.asarray(H.den[k][j], float)
            # bring to the common 4th/2nd-order denominator (ss2tf may cancel)
            q = np.polydiv(den, d / d[0])[0]
            full = np.polymul(got, q)
            full = np.concatenate([np.zeros(num.shape[2] - full.size), full])
            assert np.max(np.abs(full - num[k, j])) < 5e-4, (k, j)


@pytest.mark.parametrize("name", ["f18-longitudinal", "f18-lateral"])
def test_stored_data_match_solve_ivp(name):
    # the stored outputs re-simulated with a different integrator (DOP853 on a cubic spline of
    # the stored input) from the printed transfer functions' state-space realization
    c = load_case(name)
    df = c.data()
    t = df.t.to_numpy()
    U = df[c.inputs].to_numpy()
    spl = CubicSpline(t, U)
    for out in c.outputs:
        sys = ct.ss(c.published_tf([out]))
        A, B, C = (np.asarray(x) for x in (sys.A, sys.B, sys.C))

        def rhs(tt, x, A=A, B=B):
            return A @ x + B @ spl(tt)

        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(A.shape[0]),
                        t_eval=t, method="DOP853", rtol=1e-10, atol=1e-14)
        y = (C @ sol.y).ravel()
        ref = df[out].to_numpy()
        assert np.max(np.abs(y - ref)) < 1e-4 * np.max(np.abs(ref)), out


def test_input_is_pilot_like(longitudinal):
    c, df = longitudinal
    assert len(df) == 900 and abs(df.t.iloc[1] - 0.02) < 1e-12  # 18 s at 50 Hz
    u = df["delta_h"].to_numpy()
    assert abs(u[0]) < 1e-12  # at rest at t = 0 (trim subtracted)
    # energy mostly below the modulating bandwidth Fb = 0.5 Hz (§5.2.3)
    U = np.abs(np.fft.rfft(u)) ** 2
    f = np.fft.rfftfreq(u.size, 0.02)
    assert U[f <= 0.5].sum() > 0.9 * U.sum()  # measured 0.94


def test_noise_levels_as_printed(longitudinal, lateral):
    # the amplitude is set so NSR_alpha = 32 % at sigma_alpha = 0.1 deg; NSR_q then comes out
    # near the printed 15 % (a check on the input's spectrum, not a fit)
    nsr = nsr_at_unit_noise(longitudinal[0])
    assert abs(nsr["alpha"] - 0.32) < 1e-6
    assert abs(nsr["q"] - 0.15) < 0.01
    lat = nsr_at_unit_noise(lateral[0])
    assert abs(lat["phi"] - 0.01) < 0.002  # the others: docs/f18.md (two amplitudes, 4 targets)


def test_pilot_stick_shape():
    t = np.linspace(0, 10, 10001)
    eta = pilot_stick(t, [["3211", 1.0, 1.0, 2.0]], 0.2)
    assert eta[t < 1.0].max() == 0 and abs(eta[(t > 2) & (t < 3.9)] - 2).max() < 1e-12
    assert abs(eta[(t > 4.3) & (t < 5.9)] + 2).max() < 1e-12 and eta[t > 8.3].max() == 0
    with pytest.raises(MorbenchError, match="unknown pulse kind"):
        pilot_stick(t, [["square", 1.0, 1.0, 1.0]], 0.2)


def test_unknown_case_refused():
    with pytest.raises(MorbenchError, match="unknown F-18 case"):
        load_case("f18-vertical")


def test_channel_selection_refusals(longitudinal):
    c, _ = longitudinal
    t, U, Y = c.arrays(outputs=["q"])
    assert U.shape == (900, 1) and Y.shape == (900, 1)
    with pytest.raises(MorbenchError, match="has no input delta_a"):
        c.arrays(inputs=["delta_h", "delta_a"])  # more inputs than the case allows
    with pytest.raises(MorbenchError, match="named twice"):
        c.arrays(outputs=["q", "q"])
