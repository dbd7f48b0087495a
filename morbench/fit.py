"""``morbench.fit``: identify a continuous-time transfer function from sampled I/O data."""

from __future__ import annotations

import math
from typing import Any

import control as ct
import numpy as np

from .errors import MorbenchError
from .mft.estimate import mft_estimate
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
        most one.  Default: M = 4 (n + m + 1), i.e. 8 real equations per parameter.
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
    if wb is None and M is None:
        m = order - 1 if num_degree is None else num_degree
        M = 4 * (order + m + 1)
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise MorbenchError("t must be a 1-D array with at least 2 samples")
    with single_threaded_blas():
        res = mft_estimate(
            t, u, y, order, method=method, M=M, wb=wb, stable=stable, num_degree=num_degree,
            **options,
        )
    model = res.to_tf()
    model.info = res
    return model
