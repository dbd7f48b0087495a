"""The compiled sweep of the grey-box simulator and its pure-Python (numpy) sweep agree.

``simulate(..., compiled=True)`` runs the knot intervals in
:func:`morbench.diagnosis.lfr.compiled.sweep_smooth` (numba, or its source uncompiled under
``NUMBA_DISABLE_JIT=1``) when every internal effect offers a compiled force and none has events,
in :func:`morbench.diagnosis.lfr.compiled_events.sweep_events` with stick-slip events;
``compiled=False`` runs the engine's numpy sweep.  The same ETDRK4 stages in the same order,
with the products by ``N`` over its nonzero columns only: they differ by rounding.  Tolerance
1e-12 of the output peak (measured about 1e-14).  Cases: springs on a mass; springs behind an
actuator lag, read through a sensor lag (four states); a saturation's kinks under FOH (knot
intervals of many lengths); an input bias and an output offset; Coulomb friction with a cubic
spring, and behind an actuator lag read through a sensor lag (stick-slip events).  And the
compiled sweeps against their own source run uncompiled (``NUMBA_DISABLE_JIT=1``, in a
subprocess).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from morbench.diagnosis import jit
from morbench.diagnosis.lfr import (
    ActuatorLag,
    CoulombFriction,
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
    "friction+cubic (stick-slip events)": [CoulombFriction(fc=0.6), CubicSpring(k3=2.0)],
    "lag+friction+sensor (events)": [ActuatorLag(pole=7.0), CoulombFriction(fc=0.6),
                                     SensorLag(pole=9.0)],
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


SCRIPT = """
import json, sys
import numpy as np
from morbench.diagnosis import jit
sys.path.insert(0, {here!r})
import test_lfr_compiled as T
print(json.dumps({{"compiled": jit.COMPILED, "y": T.run_all().tolist()}}))
"""


def run_all() -> np.ndarray:
    """Every case under FOH on a shorter record (what the subprocess runs)."""
    u = _input()[:200]
    return np.array([simulate(GreyBox(LinearPart.mass(0.8, 4.0, 4.0), CASES[c]), u, 0.1, "foh")
                     for c in CASES])


@pytest.mark.skipif(not jit.COMPILED, reason="numba is not installed (or NUMBA_DISABLE_JIT=1)")
def test_compiled_sweep_equals_its_source_uncompiled():
    """The compiled sweep and the same source under ``NUMBA_DISABLE_JIT=1`` (numba's switch,
    what a user without numba gets): 1e-12 of the peak (only floating-point contraction may
    differ)."""
    here = os.path.dirname(os.path.abspath(__file__))
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "OMP_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", SCRIPT.format(here=here)], env=env,
                         capture_output=True, text=True, check=True, timeout=600)
    pure = json.loads(out.stdout.strip().splitlines()[-1])
    assert pure["compiled"] is False
    fast = run_all()
    ref = np.array(pure["y"])
    assert np.max(np.abs(fast - ref)) < 1e-12 * np.max(np.abs(ref))
