"""The compiled sweep of the grey-box simulator and its pure-Python (numpy) sweep agree.

``simulate(..., compiled=True)`` runs the knot intervals in
:func:`morbench.diagnosis.lfr.compiled.sweep_smooth` (numba, or its source uncompiled under
``NUMBA_DISABLE_JIT=1``) when every internal effect offers a compiled force and none has events;
``compiled=False`` runs the engine's numpy sweep.  The same ETDRK4 stages in the same order,
with the products by ``N`` over its nonzero columns only: they differ by rounding.  Tolerance
1e-12 of the output peak (measured about 1e-14).  Cases: springs on a mass; springs behind an
actuator lag, read through a sensor lag (four states); a saturation's kinks under FOH (knot
intervals of many lengths); an input bias and an output offset.
"""

import numpy as np
import pytest

from morbench.diagnosis.lfr import (
    ActuatorLag,
    CubicSpring,
    GreyBox,
    InputBias,
    LinearPart,
    OutputOffset,
    QuadraticSpring,
    Saturation,
    SensorLag,
    simulate,
)

CASES = {
    "springs": [QuadraticSpring(k2=0.4), CubicSpring(k3=2.0)],
    "lag+springs+sensor": [ActuatorLag(pole=7.0), CubicSpring(k3=2.0),
                           QuadraticSpring(k2=-1.2), SensorLag(pole=9.0)],
    "saturation+cubic": [Saturation(level=0.3), CubicSpring(k3=2.0)],
    "bias+cubic+offset": [InputBias(b=0.15), CubicSpring(k3=2.0), OutputOffset(c=0.2)],
}


def _input():
    t = np.arange(600) * 0.1
    return 1.5 * np.sin(1.1 * t) + 0.6 * np.cos(4.3 * t)  # many crossings of the saturation


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("case", list(CASES))
def test_compiled_and_pure_python_sweeps_agree(case, hold):
    model = GreyBox(LinearPart.mass(0.8, 4.0, 4.0), CASES[case])
    u = _input()
    x0 = np.zeros(model.order)
    x0[model.path.pos] = 0.2
    fast = simulate(model, u, 0.1, hold, x0=x0)
    pure = simulate(model, u, 0.1, hold, x0=x0, compiled=False)
    peak = np.max(np.abs(pure))
    assert peak > 0.1
    assert np.max(np.abs(fast - pure)) < 1e-12 * peak
