"""Synthetic records with several hidden effects, generated without morbench's simulator.

Each generator returns (Data, the linear model to start from, the truth).  The outputs come from
scipy: ``scipy.signal.lsim`` (linear parts; its default interpolation is first-order hold, so
the records declare ``foh``) and ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10, interval by
interval, for the restoring-force oscillator).  Noise: white, seeded, a given fraction of the
output's standard deviation.
"""

from __future__ import annotations

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.diagnosis import from_arrays

DT = 0.05


def _input(n: int, seed: int, wmax: float = 6.0, amp: float = 1.0) -> np.ndarray:
    """A random-phase multisine on [0.1, wmax] rad/s, unit peak times ``amp``."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    w = np.linspace(0.1, wmax, 40)
    u = np.sum(np.sin(np.outer(t, w) + rng.uniform(0, 2 * np.pi, w.size)), axis=1)
    return amp * u / np.max(np.abs(u))


def _noisy(y: np.ndarray, noise: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed + 1000)
    return y + noise * float(np.std(y)) * rng.standard_normal(y.size)


def delay_offset(n: int = 3000, seed: int = 1, noise: float = 0.01):
    """2/(s^2 + 0.8 s + 4) behind a 0.3 s delay (6 samples), output offset 0.2."""
    u = _input(n, seed)
    t = np.arange(n) * DT
    ud = np.r_[np.zeros(6), u[:-6]]
    _, y, _ = signal.lsim(([2.0], [1.0, 0.8, 4.0]), ud, t)
    y = _noisy(y + 0.2, noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source="delay+offset")
    return data, {"num": [2.0], "den": [1.0, 0.8, 4.0]}, {"delay": {"tau": 0.3},
                                                          "offset": {"output": 0.2}}


def saturation_lag(n: int = 3000, seed: int = 2, noise: float = 0.01):
    """clip(u, -0.7, 0.7) -> 2/(s^2 + 0.8 s + 4) -> a sensor lag 3/(s + 3)."""
    u = _input(n, seed)
    t = np.arange(n) * DT
    # clipping a linearly interpolated input: evaluate on a 20x finer grid, lsim there
    tf = np.arange((n - 1) * 20 + 1) * DT / 20
    uf = np.clip(np.interp(tf, t, u), -0.7, 0.7)
    sys = signal.lti(*signal.zpk2tf([], [-3.0], 3.0))
    num, den = np.polymul([2.0], sys.num), np.polymul([1.0, 0.8, 4.0], sys.den)
    _, yf, _ = signal.lsim((num, den), uf, tf)
    y = _noisy(yf[::20], noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source="saturation+lag")
    return data, {"num": [2.0], "den": [1.0, 0.8, 4.0]}, {"saturation": {"level": 0.7},
                                                          "lag": {"pole": 3.0}}


def oscillator(n: int = 3000, seed: int = 3, noise: float = 0.01, k2: float = 1.5,
               k3: float = 3.0, offset: float = 0.1, amp: float = 2.0):
    """y'' + 0.8 y' + 4 y + k2 y^2 + k3 y^3 = 4 u(t) (u linear between samples), y + offset."""
    u = _input(n, seed, wmax=4.0, amp=amp)
    t = np.arange(n) * DT

    def f(tt, x):
        v = np.interp(tt, t, u)
        return [x[1], 4.0 * v - 0.8 * x[1] - 4.0 * x[0] - k2 * x[0] ** 2 - k3 * x[0] ** 3]

    y = np.empty(n)
    x = np.zeros(2)
    y[0] = 0.0
    for k in range(n - 1):  # interval by interval: the input is linear inside each
        sol = solve_ivp(f, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        y[k + 1] = x[0]
    y = _noisy(y + offset, noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source="oscillator")
    truth = {"quadratic_stiffness": {"k2": k2}, "cubic_stiffness": {"k3": k3},
             "offset": {"output": offset}}
    return data, {"num": [4.0], "den": [1.0, 0.8, 4.0]}, truth
