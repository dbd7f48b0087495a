"""Exact simulation keeps tiny and huge gains (the state-space conversion must not drop them)."""

import control as ct
import numpy as np
import pytest

from morbench.core.signals import simulate


@pytest.mark.parametrize("k", [1.0, 1e-30, 1e-95, 1e95])
def test_simulation_is_linear_in_the_gain(k):
    t = np.arange(2000) * 0.01
    u = np.sin(t)
    ref = simulate(ct.tf([0.43, 2.06], [1.0, 1.22, 1.02]), t, u)
    got = simulate(ct.tf([0.43 * k, 2.06 * k], [1.0, 1.22, 1.02]), t, u)
    np.testing.assert_allclose(got / k, ref, rtol=1e-10, atol=1e-12)
