"""``morbench.fit``: identify a continuous-time transfer function from sampled I/O data."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import control as ct
import numpy as np

from .errors import MorbenchError
from .mft.estimate import mft_estimate
from .signals import energy_bandwidth
from .threads import single_threaded_blas

__all__ = ["fit"]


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
        most one.  Default: wB where the output has 99 % of its energy
        (:func:`morbench.signals.energy_bandwidth`: the band that carries the dynamics the data
        show), with at least 4 (n + m + 1) lines (8 real equations per parameter) and at most
        what the record's Nyquist index allows.  ``info.bandwidth_rule`` says which applied.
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
        M, rule = _default_index(tt, y, order, num_degree, options)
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
    t: np.ndarray, y: Any, order: int, num_degree: int | None, options: dict[str, Any]
) -> tuple[int, str]:
    """The default M: 99 % output-energy bandwidth, within [4 (n + m + 1), Nyquist limit]."""
    m = order - 1 if num_degree is None else num_degree
    floor_m = 4 * (order + m + 1)
    yy = np.asarray(y, dtype=float).reshape(-1)
    if yy.size != t.size or not np.all(np.isfinite(yy)) or not np.all(np.isfinite(t)):
        return floor_m, "4 (n + m + 1) lines"  # the estimator reports what is wrong with the data
    h = float(t[1] - t[0])
    w0 = options.get("w0") or 2.0 * math.pi / (h * (t.size - 1))
    wb = energy_bandwidth(yy, h, 0.99)
    if not math.isfinite(wb):
        return floor_m, "4 (n + m + 1) lines"
    p = options.get("mod_order") or order
    kmax = (t.size - 2) // 2 - int(p)
    M = int(math.floor(wb / w0 + 1e-9))
    if M < floor_m:
        return min(floor_m, max(kmax, 0)) or floor_m, "4 (n + m + 1) lines"
    if M > kmax:
        return kmax, "Nyquist limit"
    return M, "99 % output-energy bandwidth"
