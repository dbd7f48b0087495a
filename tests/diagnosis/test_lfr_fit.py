"""The grey-box fitter on records made by solve_ivp: the structure known, the start 20-30 % off.

The records come from ``tests/diagnosis/test_lfr_simulate.py``'s reference (the equations of
motion written from the physics, integrated by ``solve_ivp``, DOP853, rtol 1e-10, sample
interval by sample interval, with the friction's and Bouc-Wen's events), not from the
simulator the fitter uses.  Seeded white noise of 1 % of the output's standard deviation is
added.  Each case asserts: the fit succeeds, every physical parameter within 5 % of the truth,
and the final SER within 1 dB of the noise ceiling (the SER of the true model's noise-free
output on the noisy record).  The Monte Carlo checks (20 seeds) count how often the
``+-1.96`` standard-error intervals cover the truth.  Run with ``-s`` to see the numbers
(``docs/greybox.md``, "Fitting").
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy import signal
from test_lfr_simulate import Physics, reference

from morbench.core.errors import MorbenchError
from morbench.core.record import Record
from morbench.core.score import ser_db
from morbench.diagnosis.lfr import (
    BoucWen,
    CoulombFriction,
    CubicSpring,
    InputBias,
    OutputOffset,
    Saturation,
    SensorLag,
)
from morbench.diagnosis.lfr.fit import fit_greybox, fit_record
from morbench.diagnosis.lfr.fit_parts import LinearSpec

NOISE = 0.01  # of the output's standard deviation
WITHIN = 0.05  # parameters within 5 % of the truth
CEILING_DB = 1.0  # the final SER within 1 dB of the noise ceiling
M_BW = 2.0  # the Bouc-Wen benchmark's mass (Noel & Schoukens 2016)


@dataclass
class Case:
    """A record's physics and input, the fitter's start and the truth it should find."""

    physics: Physics
    n: int
    dt: float
    band: float  # the input's low-pass corner, a fraction of Nyquist
    scale: float  # the input's standard deviation
    start: tuple  # (LinearSpec, effects)
    truth: dict[str, float]
    fixed: tuple[str, ...] = ()
    #: parameters the record determines to worse than 5 %: asserted within 3 standard errors
    loose: tuple[str, ...] = ()


def _bouc_wen(sensor: bool) -> Case:
    m = M_BW
    p = {"alpha": 5e4 / m, "beta": 1e3, "gamma": 0.8, "delta": -1.1, "nu": 1.0}
    eff = [BoucWen(alpha=1.25 * 5e4 / m, beta=1e3, gamma=0.8 * 0.75, delta=-1.1 * 1.25,
                   nu=1.0)]
    truth = {"lin.b0": 1 / m, "lin.a1": 10 / m, "lin.a0": 5e4 / m, "bouc_wen.alpha": 5e4 / m,
             "bouc_wen.gamma": 0.8, "bouc_wen.delta": -1.1}
    if sensor:
        p["sensor"] = 300.0
        eff.append(SensorLag(pole=0.75 * 300.0))
        truth["sensor_lag.pole"] = 300.0
    # beta and nu held: at nu = 1 the record sets beta gamma and beta delta, not beta apart;
    # the viscous damping c/m, small beside the hysteresis' dissipation, has a standard error
    # of 3-4 % on these 0.4 s (a record long enough for 5 % is too slow on the numpy sweep)
    return Case(Physics((1.0, 10 / m, 5e4 / m), 1 / m, p=p), 300, 1 / 750, 150 / 375, 50.0,
                (LinearSpec.mass(1.25 * 10 / m, 0.8 * 5e4 / m, 1.2 / m), eff), truth,
                ("bouc_wen.beta", "bouc_wen.nu"), ("lin.a1",))


CASES = {
    # input bias + cubic stiffness on the mass b0 / (s^2 + a1 s + a0)
    "bias_cubic": Case(
        Physics((1.0, 0.8, 4.0), 4.0, p={"bias": 0.15, "k3": 2.0}), 600, 0.2, 0.3, 1.0,
        (LinearSpec.mass(0.8 * 1.25, 4.0 * 0.8, 4.0 * 1.2),
         [InputBias(b=0.15 * 0.7), CubicSpring(k3=2.0 * 1.3)]),
        {"lin.b0": 4.0, "lin.a1": 0.8, "lin.a0": 4.0, "input_bias.b": 0.15,
         "cubic_spring.k3": 2.0}),
    # Coulomb friction + a force bias on a free mass (force in, position out, a0 = 0 held)
    "free_coulomb_bias": Case(
        Physics((1.0, 0.5, 0.0), 1.0, p={"fc": 0.6, "bias": 0.2}), 600, 0.2, 0.3, 1.0,
        (LinearSpec.mass(0.5 * 1.25, 0.0, 1.0 * 0.8),
         [InputBias(b=0.2 * 1.3), CoulombFriction(fc=0.6 * 0.75)]),
        {"lin.b0": 1.0, "lin.a1": 0.5, "input_bias.b": 0.2, "coulomb_friction.fc": 0.6},
        ("lin.a0",)),
    # saturation + cubic spring on a fourth-order base: the mass beside a flexible mode
    "saturation_cubic_mode": Case(
        Physics((1.0, 0.8, 4.0), 4.0, mode=(7.0, 0.05, 3.0, 0.2),
                p={"level": 0.6, "k3": 2.0}), 800, 0.1, 0.4, 1.0,
        (LinearSpec.mass(0.8 * 1.25, 4.0 * 0.8, 4.0 * 1.2).parallel(
            [0.2 * 1.3, 3.0 * 0.8], [1.0, 0.7 * 1.25, 49.0 * 0.9]),
         [Saturation(level=0.6 * 1.25), CubicSpring(k3=2.0 * 0.75)]),
        {"lin.b0": 4.0, "lin.a1": 0.8, "lin.a0": 4.0, "lin1.b1": 0.2, "lin1.b0": 3.0,
         "lin1.a1": 0.7, "lin1.a0": 49.0, "saturation.level": 0.6, "cubic_spring.k3": 2.0}),
    # Bouc-Wen hysteresis on the benchmark's mass (m = 2, c = 10, k = 5e4, 750 Hz), 0.4 s
    "bouc_wen": _bouc_wen(False),
    # ... and behind a sensor lag
    "bouc_wen_sensor": _bouc_wen(True),
}
SLOW = {"bouc_wen", "bouc_wen_sensor"}  # Bouc-Wen runs the pure-Python sweep (its kinks)


@functools.cache
def noise_free(name: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The case's input (low-passed white noise) and solve_ivp's output under ZOH."""
    c = CASES[name]
    rng = np.random.default_rng(seed)
    b, a = signal.butter(4, c.band)
    u = signal.lfilter(b, a, rng.standard_normal(c.n + 100))[100:]
    u = c.scale * u / np.std(u)
    return u, reference(c.physics, u, c.dt, "zoh")


def record(name: str, seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    """``(u, y, ceiling)``: the noisy record and the true model's SER on it."""
    u, y0 = noise_free(name, seed)
    y = y0 + NOISE * np.std(y0) * np.random.default_rng(seed + 1000).standard_normal(y0.size)
    return u, y, ser_db(y, y - y0)


def run(name: str, seed: int = 1):
    c = CASES[name]
    u, y, ceiling = record(name, seed)
    lin, eff = c.start
    fit = fit_greybox(lin, eff, u, y, c.dt, "zoh", fixed=c.fixed)
    return fit, ceiling


def check(name: str, seed: int = 1) -> None:
    fit, ceiling = run(name, seed)
    c = CASES[name]
    assert fit.success, fit.failure
    errs = {k: fit.params[k] / v - 1.0 for k, v in c.truth.items()}
    worst = max(errs, key=lambda k: abs(errs[k]))
    print(f"\n{name}: SER {fit.ser_db:.2f} dB, ceiling {ceiling:.2f} dB, start "
          f"{fit.ser_start_db:.2f} dB, largest error {worst} {100 * errs[worst]:+.2f} %, "
          f"nfev {fit.nfev}, simulations {fit.nsim}")
    for k, v in c.truth.items():
        print(f"  {k:22s} true {v:10.5g} fit {fit.params[k]:10.5g} se {fit.se[k]:9.3g} "
              f"({100 * errs[k]:+.2f} %)")
    assert all(abs(e) <= WITHIN for k, e in errs.items() if k not in c.loose), errs
    assert all(abs(fit.params[k] - c.truth[k]) <= 3.0 * fit.se[k] for k in c.loose)
    assert abs(fit.ser_db - ceiling) <= CEILING_DB


@pytest.mark.parametrize("name", sorted(set(CASES) - SLOW))
def test_fit_recovers_the_parameters_at_the_noise_ceiling(name):
    check(name)


#: the Bouc-Wen case with a sensor lag runs from its own file
#: (``test_lfr_fit_hysteresis_sensor.py``), so that the two long fits land on different workers
SENSOR_CASE = "bouc_wen_sensor"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SLOW - {SENSOR_CASE}))
def test_fit_recovers_bouc_wen(name):
    check(name)


def coverage(name: str, seeds: range) -> tuple[float, int]:
    """The fraction of (seed, parameter) pairs whose +-1.96 s.e. interval holds the truth."""
    hits = total = 0
    for seed in seeds:
        fit, _ = run(name, seed)
        assert fit.success, fit.failure
        for k, v in CASES[name].truth.items():
            hits += abs(fit.params[k] - v) <= 1.96 * fit.se[k]
            total += 1
    return hits / total, total


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bias_cubic", "saturation_cubic_mode"])
def test_intervals_cover_the_truth_about_as_often_as_claimed(name):
    # nominal 0.95; with 20 seeds x p parameters (100 and 180 pairs, correlated within a
    # seed) a band of 0.85..1.0 holds a correct covariance with room to spare
    frac, total = coverage(name, range(20))
    print(f"\n{name}: coverage {frac:.3f} of {total} (seed, parameter) pairs, nominal 0.95")
    assert 0.85 <= frac <= 1.0


# --- the projection, the failure rule, the refusals (fast: linear models) -----------------
def _linear_record(n: int = 400, seed: int = 5):
    """``2 / (s^2 + 0.6 s + 3)`` by lsim (FOH, with an initial state), plus an offset 0.3."""
    rng = np.random.default_rng(seed)
    dt = 0.1
    u = signal.lfilter(*signal.butter(2, 0.3), rng.standard_normal(n))
    t = np.arange(n) * dt
    sys = signal.StateSpace(*signal.tf2ss([2.0], [1.0, 0.6, 3.0]))
    _, y0, _ = signal.lsim(sys, u, t, X0=[0.4, -0.2], interp=True)
    return u, y0 + 0.3, dt


def test_a_linear_model_projects_numerator_offset_and_initial_state():
    u, y, dt = _linear_record()
    fit = fit_greybox(LinearSpec.mass(0.8, 2.0, 1.0), [OutputOffset(c=0.0)], u, y, dt, "foh")
    assert fit.success
    assert set(fit.projected) == {"lin.b0", "output_offset.c"}
    p = fit.params
    for k, v in {"lin.b0": 2.0, "lin.a1": 0.6, "lin.a0": 3.0, "output_offset.c": 0.3}.items():
        assert abs(p[k] - v) <= 1e-6 * abs(v), (k, p[k])
    assert fit.ser_db > 120.0  # noise-free: the fit reproduces lsim to its rounding


def test_a_stopped_fit_is_a_failure_not_a_number():
    u, y, dt = _linear_record()
    fit = fit_greybox(LinearSpec.mass(3.0, 0.5, 1.0), [OutputOffset(c=0.0)], u, y, dt, "foh",
                      max_nfev=1)
    assert not fit.success and "status 0" in fit.failure
    assert math.isnan(fit.ser_db) and math.isnan(fit.rss) and np.all(np.isnan(fit.stderr))


def test_fit_record_takes_the_declared_hold_and_refuses_auto():
    u, y, dt = _linear_record()
    rec = Record(u, y, dt=dt, intersample="foh")
    fit = fit_record(LinearSpec.mass(0.8, 2.0, 1.0), [OutputOffset(c=0.0)], rec)
    assert fit.hold == "foh" and fit.ser_db > 120.0
    with pytest.raises(MorbenchError, match="declare zoh or foh"):
        fit_record(LinearSpec.mass(0.8, 2.0, 1.0), [], Record(u, y, dt=dt))


def test_bad_input_is_refused_with_the_fix():
    u, y, dt = _linear_record()
    lin = LinearSpec.mass(0.8, 2.0, 1.0)
    with pytest.raises(MorbenchError, match="same length"):
        fit_greybox(lin, [], u, y[:-1], dt)
    with pytest.raises(MorbenchError, match="sample interval"):
        fit_greybox(lin, [], u, y, -1.0)
    with pytest.raises(MorbenchError, match="not parameters"):
        fit_greybox(lin, [], u, y, dt, fixed=("lin.a7",))
    with pytest.raises(MorbenchError, match="finite start or fix it"):
        fit_greybox(lin, [Saturation.at_neutral()], u, y, dt)
    with pytest.raises(MorbenchError, match="x0"):
        fit_greybox(lin, [], u, y, dt, x0="zero")
    with pytest.raises(MorbenchError, match="LinearSpec"):
        fit_greybox(lin.part(), [], u, y, dt)


def test_a_rebuilt_effect_keeps_its_place():
    """The fitter rebuilds effects with new parameter values: an internal force on a chosen
    state (``state``, ``into``) must stay on that state, not fall back to the mass."""
    from morbench.diagnosis.lfr import SqrtOutflow
    from morbench.diagnosis.lfr.fit_problem import _rebuilt

    e = _rebuilt(SqrtOutflow(k=0.5, state=0, into=1), {"k": 0.7})
    assert (e.state, e.into, e.params["k"]) == (0, 1, 0.7)
    assert _rebuilt(CubicSpring(k3=1.0), {"k3": 2.0}).state is None
