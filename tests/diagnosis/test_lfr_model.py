"""The grey-box model's parts: realizations, composition, the LFR matrices, the input path.

Checked against scipy (``ss2tf`` of the realization against the given transfer function, the
frequency response of a series or parallel connection against the product or sum of the parts'
responses) and against the equations of docs/greybox.md.
"""

import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.diagnosis.lfr import (
    ActuatorLag,
    CubicSpring,
    GreyBox,
    InputBias,
    LinearPart,
    OutputOffset,
    Saturation,
    SensorLag,
)


def _tf(part):
    return signal.ss2tf(part.A, part.B[:, None], part.C[None, :], [[part.D]])


def _resp(part, w):
    s = 1j * w
    n = part.order
    return np.array([part.C @ np.linalg.solve(si * np.eye(n) - part.A, part.B) + part.D
                     for si in s])


@pytest.mark.parametrize("num,den", [([4.0], [1.0, 0.8, 4.0]), ([1.0], [1.0, 0.0, 0.0]),
                                     ([20.0], [1.0, 5.8, 8.0, 20.0]), ([2.0], [1.0, 2.0]),
                                     ([3.0, 1.0], [1.0, 0.4, 9.0]),
                                     ([2.0, 1.0, 5.0], [1.0, 3.0, 2.0])])
def test_from_tf_realizes_the_transfer_function(num, den):
    part = LinearPart.from_tf(num, den)
    b, a = _tf(part)
    w = np.array([0.3, 1.0, 3.7])
    want = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    got = np.polyval(b[0], 1j * w) / np.polyval(a, 1j * w)
    assert np.allclose(got, want, rtol=1e-12)


def test_the_phase_variable_states_are_the_output_and_its_derivatives():
    part = LinearPart.from_tf([20.0], [1.0, 5.8, 8.0, 20.0])
    assert (part.pos, part.vel, part.row) == (0, 1, 2)
    assert np.array_equal(part.A[0], [0, 1, 0]) and np.array_equal(part.A[1], [0, 0, 1])
    assert np.array_equal(part.C, [1, 0, 0]) and part.B[2] == 20.0


def test_series_and_parallel_multiply_and_add_the_responses():
    mass = LinearPart.mass(0.8, 4.0, 4.0)
    lag = LinearPart.lag(6.0)
    mode = LinearPart.from_tf([0.2, 3.0], [1.0, 0.7, 49.0], mass=False)
    w = np.array([0.5, 2.0, 7.0, 20.0])
    s = lag.series(mass)
    assert np.allclose(_resp(s, w), _resp(lag, w) * _resp(mass, w), rtol=1e-12)
    p = mass.parallel(mode)
    assert np.allclose(_resp(p, w), _resp(mass, w) + _resp(mode, w), rtol=1e-12)
    # the mark follows the mass: after the lag's state, and unchanged beside the mode
    assert (s.pos, s.vel, s.row) == (1, 2, 2) and (p.pos, p.vel, p.row) == (0, 1, 1)
    with pytest.raises(MorbenchError, match="both parts"):
        mass.series(mass)


def test_the_lfr_matrices_of_a_lagged_mass_with_a_sensor():
    """``F' = 6 (v - F)``, ``y'' + 0.8 y' + 4 y = 4 F - w``, ``ys' = 30 (y - ys)``."""
    m = GreyBox(LinearPart.mass(0.8, 4.0, 4.0),
                [ActuatorLag(pole=6.0), CubicSpring(k3=2.0), SensorLag(pole=30.0)])
    f = m.lfr()
    A = np.array([[-6, 0, 0, 0], [0, 0, 1, 0], [4, -4, -0.8, 0], [0, 30, 0, -30.0]])
    assert np.allclose(f.A, A) and np.allclose(f.B, [6, 0, 0, 0])
    assert np.allclose(f.C, [0, 0, 0, 1]) and f.D == 0
    assert np.allclose(f.E, [0, 0, -1, 0])
    assert np.allclose(f.G, [[0, 1, 0, 0], [0, 0, 1, 0]])
    assert m.force(1.5, 0.0, np.zeros(0), 1.0) == pytest.approx(2.0 * 1.5**3)


def test_the_input_path_and_its_breakpoints():
    """``v = sat(u + b)`` bends where ``u + b = +-L``: at ``u = +-L - b``."""
    m = GreyBox(LinearPart.mass(0.8, 4.0, 4.0), [InputBias(b=0.3), Saturation(level=1.0)])
    assert m.input_breakpoints() == pytest.approx((-1.3, 0.7))
    u = np.array([-2.0, -1.3, 0.0, 0.7, 2.0])
    assert np.allclose(m.input_map(u), [-1.0, -1.0, 0.3, 1.0, 1.0])
    out = GreyBox(LinearPart.mass(0.8, 4.0, 4.0), [OutputOffset(c=-0.5)])
    assert np.allclose(out.output_map(np.array([1.0, 2.0])), [0.5, 1.5])
