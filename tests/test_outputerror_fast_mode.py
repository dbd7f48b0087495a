"""A mode much faster than the sampling: ``eigvals(expm(A dt))`` returns it as exactly 0, and
its free response must be the unit sample at k = 0, not NaN (the diagnosis'
``LinAlgError`` "Eigenvalues did not converge" in the least-squares step, seed 7 of
``iterate_cases.delay_offset`` at 4e3 samples, ranked on 1e3, where a refit had left the linear
part at poles -2074 and -1.8e-7 rad/s, dt = 0.05 s)."""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy import signal

from morbench.core.outputerror import design_matrix, fit_linear, mode_basis

DT, N = 0.05, 1000
FAST_DEN = [1.0, 2073.9541, 3.70494416e-4]  # the degenerate start the loop met


def _record(seed: int = 7):
    """2/(s^2 + 0.8 s + 4) by scipy.signal.lsim (FOH), 1 % white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(N))
    y = signal.lsim(([2.0], [1.0, 0.8, 4.0]), u, t)[1]
    return u, y + 0.01 * np.std(y) * rng.standard_normal(N)


def test_a_mode_rounded_to_zero_is_the_unit_sample():
    A = np.array([[0.0, 1.0], [-FAST_DEN[2], -FAST_DEN[1]]])
    Phi = sla.expm(A * DT)
    lam = np.linalg.eigvals(Phi)
    assert np.min(np.abs(lam)) == 0.0  # the premise: LAPACK rounds e^{-103.7} to 0
    B = mode_basis(Phi, N)
    assert np.all(np.isfinite(B))
    fast = B[:, np.argmin(np.abs(B[1:]).max(axis=0))]
    np.testing.assert_array_equal(fast, np.r_[1.0, np.zeros(N - 1)])
    # the other column is the slow mode's lambda^k (to 1e-12)
    slow = B[:, np.argmax(np.abs(B[1:]).max(axis=0))]
    np.testing.assert_allclose(slow, np.max(lam.real) ** np.arange(N), rtol=1e-12)


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_fit_from_a_start_with_a_mode_beyond_the_sampling(hold):
    u, y = _record()
    M, nf = design_matrix(u, DT, np.array(FAST_DEN), 1, hold)
    assert nf == 2 and np.all(np.isfinite(M))
    res = fit_linear(u, y, DT, np.array(FAST_DEN), 1, hold=hold, max_nfev=200)
    assert np.isfinite(res.rss) and np.all(np.isfinite(res.den))
