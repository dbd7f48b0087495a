"""Hankel singular values by the square-root method (morbench.core.balanced): never NaN, and equal
to independent computations on seeded random stable plants of orders 10-60."""

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla

from morbench.core.balanced import balanced_realization, hankel_singular_values
from morbench.core.score import hankel_bound

ORDERS = [10, 20, 30, 40, 50, 60]


def random_plant(n, seed):
    """python-control's rss (poles near the imaginary axis, wide HSV spread), seeded."""
    np.random.seed(1000 * n + seed)  # noqa: NPY002 - control.rss draws from the global RNG
    return ct.rss(n, 1, 1)


def hsv_bartels_stewart(sys):
    """Independent: Gramians by Bartels-Stewart (SciPy), PSD parts factored by eigh."""
    a, b, c = sys.A, sys.B, sys.C
    p = sla.solve_continuous_lyapunov(a, -b @ b.T)
    q = sla.solve_continuous_lyapunov(a.T, -c.T @ c)

    def factor(x):
        lam, u = np.linalg.eigh(0.5 * (x + x.T))
        return u * np.sqrt(np.clip(lam, 0, None))

    return np.linalg.svd(factor(q).T @ factor(p), compute_uv=False)


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_never_nan_sorted_and_equal_to_bartels_stewart(n, seed):
    sys = random_plant(n, seed)
    hsv = hankel_singular_values(sys)
    assert hsv.shape == (n,)
    assert np.all(np.isfinite(hsv)) and np.all(hsv >= 0)
    assert np.all(np.diff(hsv) <= 0)
    ref = hsv_bartels_stewart(sys)
    # two Lyapunov solvers, two factorizations: agree to 1e-7 of sigma_1 on every value
    # (measured: <= 3e-10 over these 24 plants)
    np.testing.assert_allclose(hsv, ref, rtol=0, atol=1e-7 * hsv[0])
    # and hankel_bound indexes them as sigma_{r+1}
    assert hankel_bound(sys, 3) == hsv[3]


def test_control_hsvd_gives_nan_where_the_square_root_method_does_not():
    # control.hsvd takes square roots of rounding-level negative eigenvalues
    nan_plants = 0
    for n, seed in [(10, 2), (10, 3)]:
        sys = random_plant(n, seed)
        with np.errstate(invalid="ignore"):
            nan_plants += bool(np.isnan(np.asarray(ct.hsvd(sys), dtype=float)).any())
        assert np.all(np.isfinite(hankel_singular_values(sys)))
    assert nan_plants >= 1  # (if python-control fixes hsvd, drop this line)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equal_to_mpmath_at_50_digits_on_small_plants(seed):
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 50
    n = 6
    sys = random_plant(n, seed)
    a, b, c = (mp.matrix(np.asarray(m).tolist()) for m in (sys.A, sys.B, sys.C))
    eye = mp.eye(n)

    def kron(x, y):
        out = mp.zeros(n * n, n * n)
        for i in range(n):
            for j in range(n):
                for k in range(n):
                    for m in range(n):
                        out[i * n + k, j * n + m] = x[i, j] * y[k, m]
        return out

    def lyap(aa, rhs):  # aa X + X aa^T = -rhs, column-stacked: (I (x) aa + aa (x) I) vec X
        big = kron(eye, aa) + kron(aa, eye)
        vec = mp.matrix([-rhs[i, j] for j in range(n) for i in range(n)])
        x = mp.lu_solve(big, vec)
        return mp.matrix([[x[j * n + i] for j in range(n)] for i in range(n)])

    p = lyap(a, b * b.T)
    q = lyap(a.T, c.T * c)
    ev = mp.eig(p * q, left=False, right=False)
    ref = sorted((float(mp.sqrt(abs(mp.re(e)))) for e in ev), reverse=True)
    hsv = hankel_singular_values(sys)
    np.testing.assert_allclose(hsv, ref, rtol=0, atol=1e-9 * ref[0])
    big = [k for k in range(n) if ref[k] > 1e-6 * ref[0]]
    np.testing.assert_allclose(hsv[big], np.array(ref)[big], rtol=1e-7)


def test_balanced_realization_balances():
    sys = random_plant(20, 0)
    bal, hsv = balanced_realization(sys)
    p = sla.solve_continuous_lyapunov(bal.A, -bal.B @ bal.B.T)
    q = sla.solve_continuous_lyapunov(bal.A.T, -bal.C.T @ bal.C)
    k = bal.nstates
    np.testing.assert_allclose(np.diag(p), hsv[:k], rtol=1e-5, atol=1e-9 * hsv[0])
    np.testing.assert_allclose(np.diag(q), hsv[:k], rtol=1e-5, atol=1e-9 * hsv[0])
