"""Variable projection (Golub and Pereyra 1973): the separable least-squares core of the engine.

A separable problem's residual is linear in some parameters ``c`` and nonlinear in the others
``theta`` (here: the stable denominator's, :mod:`morbench.core.outputerror.stable`)::

    r(theta, c) = y - M(theta) c                                                       (1)

For fixed ``theta`` the optimal ``c`` is the linear least-squares solution
``c*(theta) = M(theta)^+ y``, so the problem reduces to the *projected* residual of ``theta``
alone::

    r_p(theta) = (I - M M^+) y = P_perp(M(theta)) y,    min_theta ||r_p(theta)||^2     (2)

with the same minimizers as (1) (Golub and Pereyra 1973, Theorem 2.1) and a smaller, better
conditioned search.  ``scipy.optimize.least_squares`` (trust-region reflective, bounds on
``theta``) minimizes (2) with its own finite-difference Jacobian of ``r_p``
(:func:`solve_varpro`); the Kaufman / Golub-Pereyra analytic Jacobian is not used: the
forward-difference one costs ``len(theta)`` extra residuals of a few ms each here, and keeps
every ``M`` (with delays, holds and effects) a black box.

Hand-written because SciPy has no variable projection solver (``least_squares`` and
``curve_fit`` iterate every parameter); the linear solves are NumPy's.

* :class:`VarPro`: ``M(theta)`` from a basis function of the denominator (impulse/step
  responses of ``s^j / D(s)`` in ``timefit``, frequency responses in ``oracle``), an optional
  feedthrough column and an equality constraint on the DC gain (:func:`morbench.core.rational.
  lsq_eq`: ``c`` solves (1) subject to ``C c = g``).
* :mod:`morbench.core.outputerror.linear`: ``M(theta)`` the simulated responses to a sampled input
  plus the free initial-state responses (output error of measured data).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np
from scipy.optimize import least_squares

from morbench.core.outputerror.stable import den_from_params
from morbench.core.rational import lsq_eq

__all__ = ["VarPro", "bic", "lsq", "r2", "solve_varpro"]


def lsq(M: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least squares ``argmin ||M c - y||`` by scaled normal equations, without multi-threaded
    BLAS calls (the inner solve of (2) for the output-error problems).

    (A threaded BLAS on a shared 2-core machine made each 10000 x 10 solve ~30x slower; the
    Gram matrix is formed by ``einsum``, which does not call BLAS.)  The Gram matrix is
    column-scaled to unit diagonal and inverted on its eigenvalues above ``1e-13`` of the
    largest (a minimum-norm solution when the columns are nearly dependent).
    """
    G = np.einsum("ij,ik->jk", M, M)
    d = np.sqrt(np.diag(G))
    d[d == 0] = 1.0
    Gs = G / np.outer(d, d)
    b = np.einsum("ij,i->j", M, y) / d
    w, V = np.linalg.eigh(Gs)
    keep = w > 1e-13 * w.max()
    c = V[:, keep] @ ((V[:, keep].T @ b) / w[keep])
    return c / d


def r2(z: np.ndarray, X: np.ndarray) -> float:
    """Uncentred R^2 of ``z`` regressed on the columns of ``X`` (how well X can stand in for z)."""
    zz = float(z @ z)
    if zz == 0 or X.shape[1] == 0:
        return 0.0
    e = z - X @ lsq(X, z)
    return float(max(0.0, 1.0 - float(e @ e) / zz))


def bic(rss: float, N: int, k: int) -> float:
    """Schwarz's information criterion ``N log(rss / N) + k log N`` of a Gaussian fit."""
    return N * math.log(max(rss, 1e-300) / N) + k * math.log(N)


class VarPro:
    """The projected residual (2) of a basis-function model: poles nonlinear, numerator linear.

    Parameters
    ----------
    target : 1-D array
        The vector to match (a sampled response, or stacked real and imaginary parts).
    basis_fn : callable ``den -> (len(target), r)`` array
        The regressors of ``s^j / D(s)``, j = 0..r-1 (in time or frequency), for the monic
        denominator ``D`` of :func:`~morbench.core.outputerror.stable.den_from_params`.
    order, num_degree : int
        ``r = deg D`` and ``m = deg N``; ``m >= r`` adds the feedthrough ``d``.
    ws : float
        The frequency scale of the parameterization.
    d_column : 1-D array or None
        The regressor of the feedthrough ``d``.
    dc_gain : float or None
        An equality constraint ``N(0)/D(0) + d = dc_gain`` on the numerator (``C c = g`` in
        :func:`morbench.core.rational.lsq_eq`).
    weight : float or 1-D array
        A row weight of (1).

    Notes
    -----
    For given poles the numerator is the (equality-constrained) linear least-squares solution,
    so :meth:`residual` is (2) and :meth:`model` the model at ``c*(theta)``.
    """

    def __init__(self, target: np.ndarray, basis_fn: Callable[[np.ndarray], np.ndarray],
                 order: int, num_degree: int, ws: float, d_column: np.ndarray | None,
                 dc_gain: float | None, weight: Any = 1.0):
        self.target = target
        self.basis_fn = basis_fn
        self.order = order
        self.m = num_degree
        self.ws = ws
        self.d_column = d_column  # regressor of the feedthrough d (None: no d)
        self.dc_gain = dc_gain  # None: no steady-state constraint
        self.weight = weight

    def design(self, theta):
        den = den_from_params(theta, self.order, self.ws)
        basis = self.basis_fn(den)  # columns for s^0..s^{r-1}
        cols = [basis[:, : min(self.m, self.order - 1) + 1]]
        has_d = self.m >= self.order
        if has_d:
            cols.append(self.d_column[:, None])
        return den, np.hstack(cols), has_d

    def solve(self, theta):
        den, mat, has_d = self.design(theta)
        c = g = None
        if self.dc_gain is not None:
            c = np.zeros((1, mat.shape[1]))
            c[0, 0] = 1.0 / den[-1]
            if has_d:
                c[0, -1] = 1.0
            g = np.array([self.dc_gain])
        x = lsq_eq(mat * self.weight, self.target * self.weight, c, g)
        return den, mat, x, has_d

    def residual(self, theta):
        _, mat, x, _ = self.solve(theta)
        return (self.target - mat @ x) * self.weight

    def model(self, theta) -> ct.TransferFunction:
        den, _, x, has_d = self.solve(theta)
        r = self.order
        n_strict = x[:r] if not has_d else x[:-1]
        num = np.zeros(r + 1)
        num[r - np.arange(n_strict.size)] = n_strict  # descending: s^j at index r - j
        if has_d:
            num = num + x[-1] * den
        return ct.tf(np.trim_zeros(num, "f") if np.any(num) else [0.0], den)


def solve_varpro(vp: Any, theta0: np.ndarray, max_nfev: int, lo: Any = -25.0, hi: Any = 25.0,
                 *, widen: bool = True, x_scale: Any = 1.0, xtol: float = 1e-12,
                 ftol: float = 1e-12, gtol: float = 1e-10):
    """Minimize the projected residual (2) ``vp.residual(theta)`` over the pole parameters.

    ``scipy.optimize.least_squares`` (trust-region reflective) within the bounds
    ``[lo, hi]``, widened by 1 around the start when ``widen`` (the reduction fits), taken as
    given otherwise (the output-error fits, whose start is already inside).  Returns SciPy's
    ``OptimizeResult``.
    """
    lb = np.minimum(lo, theta0 - 1.0) if widen else lo
    ub = np.maximum(hi, theta0 + 1.0) if widen else hi
    return least_squares(
        vp.residual,
        theta0,
        bounds=(lb, ub),
        method="trf",
        x_scale=x_scale,
        max_nfev=max_nfev,
        xtol=xtol,
        ftol=ftol,
        gtol=gtol,
    )
