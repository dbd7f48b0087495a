"""Figure 13's input readings and the diagnosis' intersample holds are one discretization:
Denery's transition-matrix simulation (morbench.identification.sensitivity) takes its Phi, Gamma0,
Gamma1 from
morbench.diagnosis.simulate.hold_taps, so u(t_j) is the diagnosis' zoh, the linear reading its
foh, and the average / u(t_j + dt) readings are zoh of the averaged / next samples."""

import numpy as np
import pytest
import scipy.linalg as sla

from morbench.diagnosis.simulate import linear_response
from morbench.identification.sensitivity import read_signal, simulate, transition

F = np.array([[0.0, 1.0], [-2.558, -2.276]])  # C-8 short period (eq. 6.3), companion form
G = np.array([[0.0], [1.0]])
DT = 0.05


def _u(n=200):
    rng = np.random.default_rng(13)
    return np.cumsum(rng.standard_normal(n)) * 0.1


def test_transition_is_the_block_exponential():
    # against the independent 3n block exponential [[F, I, 0], [0, 0, I/dt], [0, 0, 0]] dt,
    # on a random 4-state F as well (rtol 1e-12)
    for A in (F, np.random.default_rng(4).standard_normal((4, 4)) - 2 * np.eye(4)):
        n = A.shape[0]
        M = np.zeros((3 * n, 3 * n))
        M[:n, :n] = A * DT
        M[:n, n:2 * n] = np.eye(n) * DT
        M[n:2 * n, 2 * n:] = np.eye(n)
        E = sla.expm(M)
        for ref, got in zip((E[:n, :n], E[:n, n:2 * n], E[:n, 2 * n:]), transition(A, DT),
                            strict=True):
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("reading, hold, shift", [("zoh", "zoh", None), ("foh", "foh", None),
                                                  ("average", "zoh", "average"),
                                                  ("next", "zoh", "next")])
def test_readings_are_the_diagnosis_holds(reading, hold, shift):
    u = _u()
    X = simulate(F, G, u, DT, None, reading)
    v = u if shift is None else read_signal(u, shift)
    Xd, _, _ = linear_response(F, G, v, DT, hold=hold)
    np.testing.assert_allclose(X, Xd, rtol=1e-10, atol=1e-12 * np.abs(Xd).max())
