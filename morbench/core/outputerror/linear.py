"""The linear output-error problem with a free initial state (variable projection).

Data ``u[k], y[k]`` (k = 0..N-1, interval ``dt``, the input's inter-sample hold ZOH or FOH) and
the model ``y(t) = B(s)/D(s) u(t)`` plus the free response of an unknown initial state.  With
``D`` in the stable parameterization (:mod:`morbench.core.outputerror.stable`, ``theta``) the
sampled output is linear in the numerator ``b_0..b_m`` and the initial state::

    yhat[k] = sum_{j<=min(m, n-1)} b_j x_j[k] + b_n (w[k] - sum_i a_i x_i[k])
              + sum_i c_i f_i[k]                                                        (1)

where ``x_j`` are the states of the companion realization of ``1/D(s)`` driven by the held
input (``s^j / D(s) u``; exact under the hold, :func:`morbench.core.outputerror.simulate.
linear_response`), ``w`` the input at the samples (the feedthrough of a biproper model, when
``m = n``) and ``f_i`` the ``n`` free-response sequences ``Re/Im lambda_i^k`` of the discrete
modes (:func:`~morbench.core.outputerror.simulate.mode_basis`), which span every ``C Phi^k x0``.
So ``yhat = M(theta) c`` and the fit minimizes the projected residual
``||(I - M M^+) y||^2`` over ``theta`` alone (:mod:`morbench.core.outputerror.varpro`, eq. 2):
Denery's (1971, sec. 2.2) response-curve fit, with the initial state solved, not iterated.

Pole frequencies are bounded between 1/100 of the record's fundamental ``2 pi / T`` and 20x
the Nyquist frequency (damping of a quadratic factor down to 1e-4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.outputerror.simulate import check_hold, companion, linear_response, mode_basis
from morbench.core.outputerror.stable import den_from, factor_poles
from morbench.core.outputerror.varpro import bic, lsq, solve_varpro

__all__ = ["LinearFit", "OutputErrorProblem", "design_matrix", "fit_linear", "inside"]


def design_matrix(u: np.ndarray, dt: float, den: np.ndarray, n_num: int,
                  hold: str = "zoh") -> tuple[np.ndarray, int]:
    """``M`` of (1) for a monic ``den``: the ``n_num`` numerator columns (ascending powers),
    then the free-response columns; also their number ``n``."""
    A, B = companion(den)
    X, w, Phi = linear_response(A, B, u, dt, hold=check_hold(hold))
    n = A.shape[0]
    a_asc = np.asarray(den, dtype=float)[::-1][:-1]
    cols = [X[:, j] if j < n else w - X @ a_asc for j in range(n_num)]
    F = mode_basis(Phi, u.size)
    return np.column_stack(cols + [F[:, i] for i in range(F.shape[1])]), F.shape[1]


def inside(t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``t`` moved strictly inside finite bounds (by 1e-6 of the bound's size + 1)."""
    fin_lo = np.isfinite(lo)
    fin_hi = np.isfinite(hi)
    out = t.copy()
    pad_lo = np.where(fin_lo, 1e-6 * (np.abs(np.where(fin_lo, lo, 0)) + 1), 0)
    pad_hi = np.where(fin_hi, 1e-6 * (np.abs(np.where(fin_hi, hi, 0)) + 1), 0)
    out = np.where(fin_lo, np.maximum(out, np.where(fin_lo, lo, 0) + pad_lo), out)
    out = np.where(fin_hi, np.minimum(out, np.where(fin_hi, hi, 0) - pad_hi), out)
    return out


@dataclass
class LinearFit:
    """A linear output-error fit: ``num/den`` (descending), the fitted output and residual."""

    num: np.ndarray
    den: np.ndarray
    yhat: np.ndarray
    residual: np.ndarray
    rss: float
    n_params: int
    bic: float
    nfev: int
    converged: bool
    hold: str
    coef: np.ndarray  # the linear parameters c of (1): numerator (ascending), free response
    jac: np.ndarray | None = None  # least_squares' Jacobian of the projected residual

    @property
    def sigma(self) -> float:
        return math.sqrt(self.rss / max(1, self.residual.size - self.n_params))


class OutputErrorProblem:
    """The projected residual of (1) as a function of the denominator parameters ``theta``.

    ``den`` is the start (any leading coefficient; its unstable factors are kept fixed),
    ``n_num`` the number of numerator coefficients (at most ``deg den + 1``).  Subclasses (the
    diagnosis' effects, :mod:`morbench.diagnosis.oefit`) append parameters after the
    denominator's ``n_den_t`` and override :meth:`design`.
    """

    def __init__(self, u: np.ndarray, y: np.ndarray, dt: float, den: np.ndarray, n_num: int,
                 hold: str = "zoh"):
        self.u, self.y, self.dt = u, y, dt
        self.hold = check_hold(hold)
        self.N = y.size
        den = np.asarray(den, dtype=float)
        self.n = den.size - 1
        self.n_num = n_num
        if n_num > self.n + 1:
            raise MorbenchError("the numerator degree exceeds the denominator degree")
        roots = np.roots(den) if den.size > 1 else np.array([])
        self.fkinds, self.t_den0, self.fixed = factor_poles(roots, odd="fastest",
                                                            unstable="keep")
        self.n_den_t = self.t_den0.size
        self.ctx = {"umax": float(np.max(np.abs(u))), "ymax": float(np.max(np.abs(y))),
                    "dt": dt, "T": self.N * dt}

    def den_bounds(self) -> tuple[list[float], list[float]]:
        """Bounds of the denominator parameters (widened to contain the start)."""
        wl = math.log(0.01 * 2 * math.pi / self.ctx["T"])
        wh = math.log(20 * math.pi / self.ctx["dt"])
        dlo: list[float] = []
        dhi: list[float] = []
        for k in self.fkinds:  # poles between 1/100 of the record frequency and 20x Nyquist
            if k == "r":
                dlo, dhi = dlo + [wl], dhi + [wh]
            else:
                dlo, dhi = dlo + [math.log(2e-4) + wl, 2 * wl], dhi + [math.log(2) + wh, 2 * wh]
        t0 = self.t_den0
        dlo = [min(a, t - 1e-6) for a, t in zip(dlo, t0, strict=True)]
        dhi = [max(a, t + 1e-6) for a, t in zip(dhi, t0, strict=True)]
        return dlo, dhi

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.den_bounds()
        return np.array(lo), np.array(hi)

    def den(self, theta: np.ndarray) -> np.ndarray:
        return den_from(theta, self.fkinds, self.fixed)

    def design(self, theta: np.ndarray):
        """``(M, den, n_free)`` of (1) at ``theta``."""
        den = self.den(theta)
        M, nf = design_matrix(self.u, self.dt, den, self.n_num, self.hold)
        return M, den, nf

    def solve(self, theta: np.ndarray):
        M, den, nf = self.design(theta)
        coef = lsq(M, self.y)
        r = self.y - np.einsum("ij,j->i", M, coef)
        return r, coef, M, den, nf

    def residual(self, theta: np.ndarray) -> np.ndarray:
        """The projected residual (a constant 1e6 where the model cannot be simulated)."""
        try:
            r = self.solve(theta)[0]
        except (np.linalg.LinAlgError, ValueError, OverflowError):
            return np.full(self.N, 1e6)
        if not np.all(np.isfinite(r)):
            return np.full(self.N, 1e6)
        return r

    def result(self, theta: np.ndarray, jac: np.ndarray | None, nfev: int,
               converged: bool = True) -> LinearFit:
        r, coef, M, den, nf = self.solve(theta)
        num = np.trim_zeros(coef[: self.n_num][::-1].copy(), "f")
        if num.size == 0:
            num = np.array([0.0])
        rss = float(r @ r)
        k = theta.size + coef.size
        return LinearFit(num, den, self.y - r, r, rss, k, bic(rss, self.N, k), nfev, converged,
                         self.hold, coef, jac)


def fit_linear(u: np.ndarray, y: np.ndarray, dt: float, den0: np.ndarray, n_num: int, *,
               hold: str = "zoh", max_nfev: int = 120) -> LinearFit:
    """Output-error fit (1) of ``n_num`` numerator coefficients over the start ``den0``.

    Parameters
    ----------
    u, y : 1-D arrays
        The sampled input and output (one length ``N``).
    dt : float
        The sample interval.
    den0 : 1-D array
        The start denominator (descending); its stable factors are iterated in the stable
        parameterization (moved inside the bounds), its unstable ones kept.
    n_num : int
        Numerator coefficients, ``b_0 .. b_{n_num - 1}`` (at most ``deg den0 + 1``).
    hold : ``"zoh"`` or ``"foh"``
        The input's inter-sample behaviour; the simulation is exact under it.
    max_nfev : int
        The solver's limit of residual evaluations.

    Returns
    -------
    LinearFit
        ``num``/``den``, fitted output and residual, RSS, BIC, the linear coefficients and the
        solver's Jacobian; ``converged`` is ``least_squares``' ``status > 0``.
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    prob = OutputErrorProblem(u, y, dt, den0, n_num, hold)
    lo, hi = prob.bounds()
    t0 = inside(prob.t_den0, lo, hi)
    if t0.size == 0:
        return prob.result(t0, None, 1)
    sol = solve_varpro(prob, t0, max_nfev, lo, hi, widen=False, x_scale="jac", xtol=1e-10,
                       ftol=1e-10, gtol=1e-8)
    return prob.result(sol.x, sol.jac, int(sol.nfev), bool(sol.status > 0))
