"""docs/greybox.md "Writing an effect": the example effect, written outside the package, runs
in the one simulator and matches solve_ivp (DOP853, rtol 1e-10, the input held, restarted at
every sample and at every velocity zero, where |y'| bends) within 1e-6 of the peak."""

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.diagnosis.lfr import Effect, GreyBox, LinearPart, simulate


class QuadraticDamper(Effect):
    """Quadratic (turbulent) damping on the mass: ``w = cq |y'| y'`` per unit mass."""

    kind = "quadratic_damper"
    place = "internal"
    names = ("cq",)
    start = {"cq": 0.0}
    neutral = {"cq": 0.0}
    limits = {"cq": (0.0, math.inf)}
    switches = True  # |y'| bends where the velocity changes sign: written s y' (s frozen)

    def force(self, pos, vel, xi, s):
        return self.params["cq"] * s * vel * vel


def _reference(u, dt, cq):
    def f(t, x):
        return [x[1], 4.0 * uk - 0.2 * x[1] - 4.0 * x[0] - cq * abs(x[1]) * x[1]]

    def vzero(t, x):
        return x[1]
    vzero.terminal = True
    x = np.zeros(2)
    y = np.zeros(u.size)
    for k in range(u.size - 1):
        uk, t = u[k], 0.0
        while t < dt:
            if x[1] == 0.0:  # at a velocity zero: leave it without events
                t1 = min(t + 1e-6 * dt, dt)
                x = solve_ivp(f, (t, t1), x, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
                t = t1
            sol = solve_ivp(f, (t, dt), x, method="DOP853", rtol=1e-10, atol=1e-13,
                            events=vzero)
            x = sol.y[:, -1]
            if sol.status != 1:
                break
            t = float(sol.t_events[0][0])
            x = sol.y_events[0][0].copy()
            x[1] = 0.0
        y[k + 1] = x[0]
    return y


@pytest.mark.parametrize("dt", [2 * math.pi / 2 / 8, 2 * math.pi / 2 / 50])
def test_the_example_effect_matches_solve_ivp(dt):
    rng = np.random.default_rng(2)
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(80))
    u /= np.std(u)
    model = GreyBox(LinearPart.mass(0.2, 4.0, 4.0), [QuadraticDamper(cq=0.5)])
    got = simulate(model, u, dt, "zoh")
    ref = _reference(u, dt, 0.5)
    assert np.max(np.abs(got - ref)) < 1e-6 * np.max(np.abs(ref))
    lin = simulate(GreyBox(LinearPart.mass(0.2, 4.0, 4.0)), u, dt, "zoh")
    assert np.max(np.abs(lin - ref)) > 0.02 * np.max(np.abs(ref))  # the damper matters
