"""Shared helpers for the MFT tests: exact simulation of small LTI systems."""

from __future__ import annotations

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp


def simulate(num, den, t, ufun):
    """Noise-free response from rest of num/den to the smooth input ``ufun`` (rtol 1e-12)."""
    A, B, C, D = signal.tf2ss(num, den)

    def rhs(tt, x):
        return A @ x + B[:, 0] * ufun(tt)

    sol = solve_ivp(
        rhs, (t[0], t[-1]), np.zeros(A.shape[0]), t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14
    )
    assert sol.success
    return (C @ sol.y).ravel() + D[0, 0] * ufun(t)
