"""Variable projection over stable denominators: the shared engine of the time- and
frequency-domain least-squares fits (``timefit``, ``oracle``).

* **Stable parametrization**: the monic denominator is a product of quadratics
  ``s^2 + a1 s + a0`` (plus one ``s + c`` when the order is odd) with ``a1 = ws e^p``,
  ``a0 = ws^2 e^q``, ``c = ws e^u``; every such polynomial is Hurwitz and every Hurwitz
  polynomial has this form, so a search over ``theta`` is over stable models only.
* **Variable projection**: for given poles the model is linear in the numerator (and a
  feedthrough ``d``), solved exactly inside the residual; ``scipy.optimize.least_squares``
  (trust-region reflective) works on the pole parameters alone (:func:`solve_varpro`).

(The output-error fitter of measured data, :mod:`morbench.diagnosis.oefit`, has its own
engine for now; unifying the two is deferred.)
"""

from __future__ import annotations

import math
from typing import Any

import control as ct
import numpy as np
from scipy.optimize import least_squares

from .errors import MorbenchError
from .rational import lsq_eq

__all__ = ["VarPro", "den_from_params", "params_from_poles", "random_params", "solve_varpro"]


def den_from_params(theta: np.ndarray, order: int, ws: float) -> np.ndarray:
    """Monic Hurwitz denominator (descending) from the log-parameters ``theta``."""
    theta = np.asarray(theta, dtype=float)
    den = np.array([1.0])
    for i in range(order // 2):
        a1, a0 = ws * math.exp(theta[2 * i]), ws**2 * math.exp(theta[2 * i + 1])
        den = np.polymul(den, [1.0, a1, a0])
    if order % 2:
        den = np.polymul(den, [1.0, ws * math.exp(theta[-1])])
    return den


def params_from_poles(p: np.ndarray, order: int, ws: float) -> np.ndarray:
    """Log-parameters of the stable denominator with poles ``p`` (unstable ones reflected).

    Complex pairs form the quadratic factors first; the real poles are paired in order of
    magnitude and, for odd orders, the smallest-magnitude real pole is the first-order factor.
    """
    p = np.asarray(p, dtype=complex)
    if p.size != order:
        raise MorbenchError(f"a start model must have {order} poles, got {p.size}")
    p = np.where(p.real > 0, -p.real + 1j * p.imag, p)
    # nudge poles on the imaginary axis (or at 0) into the open left half plane
    mag = np.maximum(np.abs(p), 1e-6 * ws)
    p = np.where(p.real >= -1e-9 * mag, -1e-6 * mag + 1j * p.imag, p)
    cplx = p[p.imag > 1e-12 * np.abs(p)]
    real = np.sort(p[np.abs(p.imag) <= 1e-12 * np.abs(p)].real)[::-1]  # nearest 0 first
    quads = [(-2 * z.real, abs(z) ** 2) for z in cplx]
    theta: list[float] = []
    lin = None
    if order % 2:
        if real.size:
            lin, real = real[0], real[1:]
        else:  # cannot happen for a real polynomial of odd degree
            lin = -ws
    for i in range(0, real.size - 1, 2):
        quads.append((-(real[i] + real[i + 1]), real[i] * real[i + 1]))
    for a1, a0 in quads:
        theta += [math.log(a1 / ws), math.log(a0 / ws**2)]
    if lin is not None:
        theta.append(math.log(-lin / ws))
    return np.asarray(theta, dtype=float)


def random_params(rng: np.random.Generator, order: int, w1: float, w2: float, ws: float):
    """Random stable start: natural frequencies log-uniform in [w1/3, 3 w2], damping 0.05..1.2."""
    theta = []
    lo, hi = math.log(w1 / 3.0), math.log(3.0 * w2)
    for _ in range(order // 2):
        wn = math.exp(rng.uniform(lo, hi))
        zeta = rng.uniform(0.05, 1.2)
        theta += [math.log(2 * zeta * wn / ws), math.log(wn**2 / ws**2)]
    if order % 2:
        theta.append(math.log(math.exp(rng.uniform(lo, hi)) / ws))
    return np.asarray(theta)



class VarPro:
    """Residuals of the separable problem: poles nonlinear, numerator (+ d) linear.

    ``target`` is the vector to match, ``basis_fn(den)`` the regressors of ``s^j / D(s)``
    (j = 0..r-1, in time or frequency) for the monic denominator of :func:`den_from_params`,
    ``d_column`` the regressor of a feedthrough ``d`` (used when ``num_degree >= order``),
    ``dc_gain`` an optional equality constraint on the model's DC gain, ``weight`` a row
    weight.  For given poles the numerator is the (equality-constrained) linear least-squares
    solution (:func:`morbench.rational.lsq_eq`): variable projection (Golub and Pereyra 1973).
    """

    def __init__(self, target, basis_fn, order, num_degree, ws, d_column, dc_gain, weight=1.0):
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


def solve_varpro(vp: VarPro, theta0: np.ndarray, max_nfev: int, lo: Any = -25.0, hi: Any = 25.0):
    """least_squares on the pole parameters; the bounds are widened to contain the start."""
    lb = np.minimum(lo, theta0 - 1.0)
    ub = np.maximum(hi, theta0 + 1.0)
    return least_squares(
        vp.residual,
        theta0,
        bounds=(lb, ub),
        method="trf",
        x_scale=1.0,
        max_nfev=max_nfev,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-10,
    )
