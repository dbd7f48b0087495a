"""The noise ceiling against the true one ("ends within 1 dB of the noise ceiling").

For a synthetic record the true ceiling is known: the SER of the true model on the noisy
record, ``20 log10(||y|| / ||noise||)``.  ``compare``'s estimate must be within 1 dB of it on
records it was not tuned on: white and coloured (AR(1), pole 0.9) noise, outputs from
``scipy.signal.lsim`` (FOH), ``scipy.signal.dlsim`` of the ZOH-discretized plant and
``scipy.integrate.solve_ivp``, with and without an output offset, several seeds; and on the
must-show records of ``iterate_cases`` with the true model.

Before the fix the estimate was 4.6 dB under the truth on the delay + offset record: 4.1 dB
from the output's power taken about its mean (the SER takes it about zero) and 0.5 dB from the
FIR floor's degrees-of-freedom correction counting every tap of a fit that a 40-line multisine
drives through about 80 directions only.
"""

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.core.score import ser_db
from morbench.diagnosis import from_arrays
from morbench.diagnosis.compare import compare
from morbench.diagnosis.iterate_cases import delay_offset, saturation_lag, true_ceiling_db

TOL_DB = 1.0  # the must-show tolerance
NUM, DEN = [3.0], [1.0, 1.2, 9.0]


def _record(seed: int, colour: bool, how: str, offset: float, n: int = 3000, dt: float = 0.05):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    if how == "lsim":  # smooth input, FOH
        u = signal.lfilter([0.2], [1, -0.8], rng.standard_normal(n))
        y = signal.lsim((NUM, DEN), u, t)[1]
        hold = "foh"
    elif how == "dlsim":  # held input, ZOH-exact discretization
        u = np.repeat(rng.standard_normal(n // 10 + 1), 10)[:n]
        a, b, c, d, _ = signal.cont2discrete(signal.tf2ss(NUM, DEN), dt, method="zoh")
        y = signal.dlsim((a, b, c, d, dt), u)[1][:, 0]
        hold = "zoh"
    else:  # solve_ivp of the state equations, input held, interval by interval
        u = np.repeat(rng.uniform(-1, 1, n // 20 + 1), 20)[:n]
        y, x = np.zeros(n), np.zeros(2)
        for k in range(n - 1):
            sol = solve_ivp(lambda _, s, v=u[k]: [s[1], NUM[0] * v - DEN[1] * s[1] - DEN[2] * s[0]],
                            (t[k], t[k + 1]), x, method="DOP853", rtol=1e-10, atol=1e-12)
            x = sol.y[:, -1]
            y[k + 1] = x[0]
        hold = "zoh"
    w = rng.standard_normal(n)
    if colour:
        w = signal.lfilter([1.0], [1.0, -0.9], w)
    noise = 0.02 * np.std(y) * w / np.std(w)
    ym = y + offset + noise
    spec = {"num": NUM, "den": DEN}
    if offset:
        spec["effects"] = [{"kind": "offset", "params": {"output": offset}}]
    return from_arrays(u, ym, t=t, intersample=hold), spec, ser_db(ym, noise)


@pytest.mark.parametrize("seed, colour, how, offset", [
    (1, False, "lsim", 0.0), (2, True, "lsim", 0.3), (3, True, "dlsim", 0.0),
    (4, False, "dlsim", 0.3), (5, True, "solve_ivp", 0.2),
])
def test_ceiling_within_1_db_of_the_truth_on_independent_records(seed, colour, how, offset):
    data, spec, true = _record(seed, colour, how, offset)
    s = compare(data, spec).summary
    assert abs(s["noise_ceiling_db"] - true) <= TOL_DB, (s["noise_ceiling_db"], true)
    # the true model reaches the true ceiling (its residual is the noise, x0 free)
    assert abs(s["ser_db"] - true) < 0.1
    # and is not above the estimate by more than the tolerance (a ceiling is not beaten)
    assert s["ser_db"] <= s["noise_ceiling_db"] + TOL_DB


@pytest.mark.parametrize("make, effects", [
    (delay_offset, [{"kind": "delay", "params": {"tau": 0.3}},
                    {"kind": "offset", "params": {"output": 0.2}}]),
    (saturation_lag, [{"kind": "saturation", "params": {"level": 0.7}},
                      {"kind": "lag", "params": {"pole": 3.0}}]),
])
def test_ceiling_on_the_must_show_records(make, effects):
    data, model, _ = make()
    true = true_ceiling_db(make)
    s = compare(data, {**model, "effects": effects}).summary
    assert abs(s["noise_ceiling_db"] - true) <= TOL_DB, (s["noise_ceiling_db"], true)


def test_true_ceiling_is_the_true_models_ser():
    """The reference itself: the seeded noise is exactly what was added."""
    data, _, _ = delay_offset()
    clean = delay_offset(noise=0.0)[0]
    e = data.y[:, 0] - clean.y[:, 0]
    drawn = 0.01 * np.std(clean.y[:, 0]) * np.random.default_rng(1001).standard_normal(data.n)
    np.testing.assert_allclose(e, drawn, rtol=0, atol=1e-12)
    assert true_ceiling_db(delay_offset) == pytest.approx(ser_db(data.y[:, 0], e), abs=1e-12)
