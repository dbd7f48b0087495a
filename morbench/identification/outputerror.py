"""Output-error maximum likelihood with a free initial state, for the identifiers.

A front end to the suite's one output-error engine, :func:`morbench.core.outputerror.fit_linear`
(variable projection: numerator and initial-state coefficients solved inside every step, the
denominator iterated in a stable parameterization), plus what an identifier must report: the
parameters in the :mod:`morbench.identifiers` convention and their Gauss-Newton covariance.

The fit is exact under the record's hold: the engine simulates the input held between samples
(``intersample="zoh"``) or linear between them (``"foh"``, ``scipy.signal.lsim``'s
interpolation) by its exact discretization (:func:`morbench.core.outputerror.simulate.hold_taps`).
(Before, FOH was approximated by holding the interval's mean ``(u_k + u_{k+1}) / 2``, exact to
O(dt^2) only: 1e-3 off on the noise-free C-8 record.)  :func:`held_input` is that
approximation, kept for callers that want it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold
from morbench.core.outputerror import design_matrix, fit_linear
from morbench.identification.registry import IdentificationResult, param_names

__all__ = ["held_input", "output_error_fit"]


def held_input(u: np.ndarray, intersample: str) -> np.ndarray:
    """The piecewise-constant input the ZOH fitter sees (see the module docstring)."""
    if intersample == "zoh":
        return u
    check_hold(intersample, auto=False)
    nxt = np.r_[u[1:], 2 * u[-1] - u[-2]]
    return 0.5 * (u + nxt)


def _design(v: np.ndarray, dt: float, den: np.ndarray, n_num: int,
            hold: str = "zoh") -> np.ndarray:
    """Columns of the output linear in the numerator (ascending) and the free response (the
    engine's design, :func:`morbench.core.outputerror.design_matrix`, under the hold)."""
    return design_matrix(v, dt, den, n_num, hold)[0]


def _covariance(v: np.ndarray, y: np.ndarray, dt: float, theta: np.ndarray, n: int,
                n_num: int, hold: str = "zoh") -> tuple[np.ndarray, float]:
    """Gauss-Newton covariance ``s^2 (J^T P J)^-1`` of ``theta = [a, b]``, the initial state
    projected out (``P``, the projector off the free responses).  The output is linear in ``b``,
    so its columns of ``J`` are the design's; the ``a`` columns are forward differences of the
    whole simulated output, forced and free (the free response at the fitted initial state
    depends on the poles too; step 1e-6 relative: a relative error ~1e-6 of the covariance
    with n + 1 simulations instead of the 2 (n + m + 1) + 1 of central differences)."""
    def design(a: np.ndarray) -> np.ndarray:
        return _design(v, dt, np.r_[1.0, a[::-1]], n_num, hold)

    a, b = theta[:n], theta[n:]
    D = design(a)
    Fr = D[:, n_num:]
    c = np.linalg.lstsq(Fr, y - D[:, :n_num] @ b, rcond=None)[0]
    coef = np.r_[b, c]
    full = D @ coef
    J = np.empty((y.size, theta.size))
    J[:, n:] = D[:, :n_num]
    for i in range(n):
        h = 1e-6 * max(abs(a[i]), 1.0)
        ap = a.copy()
        ap[i] += h
        J[:, i] = (design(ap) @ coef - full) / h
    r = y - full
    k = theta.size + n  # + the initial state
    s2 = float(r @ r) / max(1, y.size - k)
    Q, _ = np.linalg.qr(Fr)
    PJ = J - Q @ (Q.T @ J)
    return s2 * np.linalg.pinv(PJ.T @ PJ), s2


def output_error_fit(t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int,
                     num_degree: int, start: Any, *, intersample: str = "zoh",
                     max_nfev: int = 200) -> IdentificationResult:
    """Output-error ML of ``b(s)/a(s)`` (degrees ``num_degree``/``order``) with a free
    initial state, started at ``start`` (a SISO transfer function)."""
    from morbench.core.systems import coefficients

    t = np.asarray(t, dtype=float).reshape(-1)
    u = np.asarray(u, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if not (t.size == u.size == y.size) or t.size < 3 * (order + num_degree + 1):
        raise MorbenchError("t, u and y must be 1-D arrays of one length, a few samples per "
                            "parameter")
    dt = float(t[1] - t[0])
    hold = check_hold(intersample, auto=False)
    v = u
    _, den0 = coefficients(start)  # the numerator is solved, not iterated: no start needed
    if not np.all(np.real(np.roots(den0)) < 0):  # the fitter's parameterization is stable
        r = np.roots(den0)
        den0 = np.real(np.poly(np.where(r.real >= 0, -np.abs(r.real) - 1e-3, r.real)
                               + 1j * r.imag))
    res = fit_linear(v, y, dt, den0, num_degree + 1, hold=hold, max_nfev=max_nfev)
    den = np.asarray(res.den, dtype=float)
    den = den / den[0]
    num = np.asarray(res.num, dtype=float) / res.den[0]
    b = np.zeros(num_degree + 1)
    asc = num[::-1][: num_degree + 1]
    b[: asc.size] = asc
    theta = np.r_[den[1:][::-1], b]
    cov, s2 = None, math.nan
    try:
        cov, s2 = _covariance(v, y, dt, theta, order, num_degree + 1, hold)
    except (np.linalg.LinAlgError, ValueError):
        pass
    import control as ct

    return IdentificationResult(
        model=ct.tf(b[::-1], den), params=theta, param_names=param_names(order, num_degree),
        covariance=cov, converged=bool(res.converged), iterations=int(res.nfev),
        info=dict(rss=res.rss, sigma2=s2, intersample=intersample, nfev=int(res.nfev)),
    )
