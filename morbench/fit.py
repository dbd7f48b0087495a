"""``morbench.fit``: identify a continuous-time transfer function from sampled I/O data."""

from __future__ import annotations

import math
import numbers
from dataclasses import replace
from typing import Any

import control as ct
import numpy as np

from .errors import MorbenchError
from .mft.estimate import mft_estimate
from .mft.modulation import modulation_grid
from .signals import energy_bandwidth
from .threads import single_threaded_blas

__all__ = ["fit"]

#: Share of the output's coherent power the default band holds.  Measured on the demos with
#: known systems and on a 2nd-order system under white output noise: 0.99 stops below
#: structural_mode's 9 rad/s mode (denominator error 0.46), 0.995 catches it (0.002) and keeps
#: the band at the dynamics up to 20 % output noise; 0.998 lets 20 % noise widen it 2x.
ENERGY_FRACTION = 0.995


def fit(
    t: Any,
    u: Any,
    y: Any,
    order: int,
    method: str = "awls",
    *,
    fb: float | None = None,
    wb: float | None = None,
    M: int | None = None,
    stable: bool = False,
    num_degree: int | None = None,
    **options: Any,
) -> ct.TransferFunction:
    """Fit ``y^(n) + a1 y^(n-1) + ... = b_m u^(m) + ...`` to data by LS/WLS/AWLS-MFT.

    Parameters
    ----------
    t, u, y : array_like
        Uniformly sampled time (s), input and output.
    order : int
        Denominator degree n.
    method : {"awls", "wls", "ls"}
        Shen's Algorithm 2, Algorithm 1, or plain least squares.
    fb, wb, M : optional
        The modulating bandwidth, as Fb in Hz, wB in rad/s, or the index M directly; give at
        most one.  Default: wB below which 99.5 % of the output's *coherent* power lies (the
        part the input explains, :func:`morbench.signals.energy_bandwidth` with ``u``; output
        noise does not widen it), with at least 4 (n + m + 1) lines (8 real equations per
        parameter) and at most what the record's Nyquist index allows.
        ``info.bandwidth_rule`` says which applied.
    stable : bool
        Algorithm 3: mirror unstable poles each iteration.
    num_degree : int, optional
        Numerator degree m (default n - 1; n for a non-strictly-proper model).
    **options
        Any keyword of :func:`morbench.mft.estimate.mft_estimate` (``w0``, ``mod_order``,
        ``exact_weights``, ``noise``, ``variance_ratio``, ``max_iter``, ``tol``...).

    Returns
    -------
    control.TransferFunction
        With ``.info``, the :class:`~morbench.mft.estimate.MFTResult` (iterations, history,
        cost, M, w0, chi-square p-value).
    """
    from .mimo_fit import fit_mimo, is_multichannel  # (N, m) / (N, p) data: Algorithms 6-7

    if is_multichannel(u, y):
        return fit_mimo(t, u, y, order, method, fb=fb, wb=wb, M=M, num_degree=num_degree,
                        stable=stable, **options)
    given = [k for k, v in (("fb", fb), ("wb", wb), ("M", M)) if v is not None]
    if len(given) > 1:
        raise MorbenchError(f"give at most one of fb, wb and M, got {', '.join(given)}")
    if fb is not None:
        if not (fb > 0 and math.isfinite(fb)):
            raise MorbenchError(f"fb must be a positive frequency in Hz, got {fb}")
        wb = 2 * math.pi * fb
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise MorbenchError("t must be a 1-D array with at least 2 samples")
    rule = "given"
    if wb is None and M is None:
        M, rule = _default_index(tt, u, y, order, num_degree, options)
    with single_threaded_blas():
        res = mft_estimate(
            t, u, y, order, method=method, M=M, wb=wb, stable=stable, num_degree=num_degree,
            **options,
        )
    res = replace(res, bandwidth_rule=rule)
    model = res.to_tf()
    model.info = res
    return model


def _default_index(
    t: np.ndarray, u: Any, y: Any, order: int, num_degree: int | None, options: dict[str, Any]
) -> tuple[int | None, str]:
    """The default M: the coherent 99.5 % output-energy bandwidth, within [4 (n + m + 1), the
    Nyquist limit].  ``(None, ...)`` when the data or options are not usable: the estimator
    then reports what is wrong."""
    m = order - 1 if num_degree is None else num_degree
    floor_m = 4 * (order + m + 1)
    uu = np.asarray(u, dtype=float).reshape(-1)
    yy = np.asarray(y, dtype=float).reshape(-1)
    w0_opt, p = options.get("w0"), options.get("mod_order") or order
    usable = (
        yy.size == t.size == uu.size and t.size >= 8
        and np.all(np.isfinite(t)) and np.all(np.isfinite(uu)) and np.all(np.isfinite(yy))
        and (w0_opt is None or (isinstance(w0_opt, numbers.Real) and w0_opt > 0))
        and isinstance(p, numbers.Integral) and p >= 1
    )
    if not usable:
        return floor_m, "4 (n + m + 1) lines"
    h = float(t[1] - t[0])
    grid = modulation_grid(t.size, h, w0=w0_opt, quadrature=options.get("quadrature", "gregory"))
    kmax = (grid.L - 1) // 2 - int(p)
    wb = energy_bandwidth(yy, h, ENERGY_FRACTION, u=uu)
    if not math.isfinite(wb):
        return min(floor_m, kmax), "4 (n + m + 1) lines"
    M = int(math.ceil(wb / grid.w0 - 1e-9))
    if M > kmax or floor_m > kmax:
        return kmax, "Nyquist limit"
    if M < floor_m:
        return floor_m, "4 (n + m + 1) lines"
    return M, "99.5 % coherent output-energy bandwidth"
