"""``morbench.fit``'s default modulating bandwidth follows the data (99 % output energy)."""

from pathlib import Path

import numpy as np
import pytest

import morbench
from morbench.core.signals import energy_bandwidth

DEMOS = Path(morbench.__file__).resolve().parents[1] / "cases" / "demos"


def load(name):
    t, u, y = np.loadtxt(DEMOS / f"{name}.csv", delimiter=",", skiprows=1).T
    return t, u, y


def test_energy_bandwidth_of_a_sine_is_its_frequency():
    t = np.arange(4000) * 0.01
    w = energy_bandwidth(np.sin(3.0 * t), 0.01, 0.99)
    assert w == pytest.approx(3.0, abs=2 * np.pi / 5.0)  # two Welch bins (segments of 5 s)
    assert np.isnan(energy_bandwidth(np.ones(100), 0.01))


def test_output_noise_does_not_widen_the_coherent_band():
    import control as ct

    rng = np.random.default_rng(5)
    t = np.arange(4000) * 0.01
    u = rng.standard_normal(t.size)
    y0 = ct.forced_response(ct.tf([10.0], [1.0, 1.0, 10.0]), T=t, U=u).outputs
    clean = energy_bandwidth(y0, 0.01, 0.995, u=u)
    noisy = y0 + 0.2 * np.std(y0) * rng.standard_normal(t.size)
    # measured: 8.8 rad/s clean, 10.1 with 20 % output noise; the raw output spectrum: 274
    assert energy_bandwidth(noisy, 0.01, 0.995, u=u) < 1.5 * clean
    assert energy_bandwidth(noisy, 0.01, 0.995) > 10 * clean


@pytest.mark.parametrize("name, order, den", [
    # the demo's true systems (cases/demos/make_demos.py); measured relative errors of the
    # denominator with the default: 0.002 and 0.022 (the former rule, M = 4 (n + m + 1): 0.97,
    # 0.32 — its band stopped below the 9 rad/s mode and the 4 rad/s actuator pole)
    ("structural_mode", 4, np.polymul([1.0, 2.0, 10.0], [1.0, 2 * 0.02 * 9.0, 81.0])),
    ("f18_actuator", 3, np.polymul([1.0, 0.5095, 0.3579], [1.0, 4.0])),
])
def test_default_band_recovers_the_demo_systems(name, order, den):
    t, u, y = load(name)
    m = morbench.fit(t, u, y, order, "awls", stable=True)
    got = m.den[0][0] / m.den[0][0][0]
    assert np.linalg.norm(got - den) / np.linalg.norm(den) < 0.05
    assert m.info.bandwidth_rule == "99.5 % coherent output-energy bandwidth"


def test_given_bandwidth_is_kept_and_labelled():
    t, u, y = load("clean")
    m = morbench.fit(t, u, y, 2, "awls", wb=2.0)
    assert m.info.bandwidth_rule == "given"
    assert m.info.M == int(np.floor(2.0 / m.info.w0 + 1e-9))
