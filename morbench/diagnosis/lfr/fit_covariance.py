"""The covariance of an output-error fit from its Jacobian, and the forward-difference Jacobian.

At the minimum of ``||r(p)||^2`` (``N`` residuals, ``p`` estimated parameters) the
Gauss-Newton covariance of the estimate is::

    cov(p) = sigma^2 (J^T J)^{-1},    sigma^2 = RSS / (N - p),    J = dr/dp             (1)

(Seber and Wild, *Nonlinear Regression*, 1989, sec. 2.1; the standard errors are the square
roots of its diagonal).  ``J`` is the Jacobian of the *full* residual, every estimated
parameter a column: the projected ones of variable projection too (their columns are ``-M``),
so the iterated parameters' block of (1) equals the Schur complement that the projected
problem's Jacobian gives (Golub and Pereyra 1973), and the projected parameters get their own
standard errors.  ``J^T J`` is column-scaled to unit diagonal and inverted on its eigenvalues;
a direction with eigenvalue below ``1e-13`` of the largest is not determined by the record, and
every parameter with weight in it gets an infinite standard error.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["covariance", "forward_jacobian"]


def covariance(J: np.ndarray, rss: float) -> tuple[np.ndarray, np.ndarray, float]:
    """``(cov, stderr, sigma2)`` of (1) for the ``N x p`` Jacobian ``J`` and the fit's RSS."""
    N, p = J.shape
    if p == 0:
        return np.zeros((0, 0)), np.zeros(0), rss / max(1, N)
    sigma2 = float(rss) / max(1, N - p)
    d = np.sqrt(np.einsum("ij,ij->j", J, J))
    d[d == 0] = 1.0
    Js = J / d
    w, V = np.linalg.eigh(Js.T @ Js)
    keep = w > 1e-13 * max(float(w.max()), 1e-300)
    inv = (V[:, keep] / w[keep]) @ V[:, keep].T
    cov = sigma2 * inv / np.outer(d, d)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if not keep.all():
        loose = np.any(np.abs(V[:, ~keep]) > 1e-6, axis=1)
        se[loose] = np.inf
    return cov, se, sigma2


def forward_jacobian(fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray, f0: np.ndarray,
                     steps: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``dF/dx`` by forward differences ``(F(x + h_i e_i) - F(x)) / h_i`` (``h_i`` reversed
    where the forward point would leave the bounds)."""
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        h = float(steps[i])
        if x[i] + h > hi[i] and x[i] - h >= lo[i]:
            h = -h
        xp = x.copy()
        xp[i] += h
        J[:, i] = (fun(xp) - f0) / h
    return J
