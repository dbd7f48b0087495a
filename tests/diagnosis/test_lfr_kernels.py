"""The grey-box engine's spring path against the existing special kernel on the same record.

``morbench.diagnosis.simulate.restoring_response`` (the restoring-force kernel of the current
diagnosis, ETDRK4 on ``y'' + a1 y' + a0 y + k2 y^2 + k3 y^3 = b0 u``) and
``morbench.diagnosis.lfr.simulate`` (the one simulator, ETDRK4 on the LFR form) on the same
record: with the substeps per sample held equal (both at their cap) they are the same scheme and
agree to rounding (1e-10 of the peak asserted); each with its own substep rule
(``|lambda| h <= 0.05`` on the loop, evaluated at the largest output or at the extreme states)
they agree within 1e-8 of the peak.
"""

import numpy as np
import pytest

from morbench.diagnosis.lfr import CubicSpring, GreyBox, LinearPart, QuadraticSpring, simulate
from morbench.diagnosis.simulate import restoring_response

A1, A0, B0, K2, K3 = 0.8, 4.0, 4.0, 0.4, 2.0


def _record(n=400, dt=0.2, seed=5):
    rng = np.random.default_rng(seed)
    from scipy import signal
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(n))
    return u / np.std(u), dt


def _kernel(u, dt, hold, cap=2000):
    A = np.array([[0.0, 1.0], [-A0, -A1]])
    B = np.array([[0.0], [B0]])
    bf = np.array([0.0, 1.0])
    X, _ = restoring_response(A, B, np.array([1.0, 0.0]), (K2, K3), u, dt, hold=hold,
                              bf=bf, max_substeps=cap)
    return X[:, 0]


def _engine(u, dt, hold, cap=2000):
    model = GreyBox(LinearPart.mass(A1, A0, B0), [QuadraticSpring(k2=K2), CubicSpring(k3=K3)])
    return simulate(model, u, dt, hold, max_substeps=cap)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_same_substeps_same_result(hold):
    u, dt = _record()
    a, b = _kernel(u, dt, hold, cap=12), _engine(u, dt, hold, cap=12)
    assert np.max(np.abs(a - b)) < 1e-10 * np.max(np.abs(a))  # measured 1.3e-15


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_own_substep_rules_agree(hold):
    u, dt = _record()
    a, b = _kernel(u, dt, hold), _engine(u, dt, hold)
    assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(a))  # measured 5.3e-9
