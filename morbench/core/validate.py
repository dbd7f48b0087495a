"""Checks at the entry of ``fit`` and ``compare``, before any solver runs.

The solvers behind them (FFT modulation, banded Cholesky, SVD least squares, Levinson
recursions, matrix exponentials) work in double precision; a record whose time step or signal
variation is near the ends of that range under- or overflows inside them and came out as a
LAPACK ``LinAlgError`` ("SVD did not converge", "Singular principal minor"), an
``OverflowError``, a ``NameError`` from python-control, or a misleading "regressor column is
identically zero".  :func:`check_record` refuses such data with the range and the fix, the same
range :func:`morbench.diagnosis.compare.check_output_varies` uses for the output;
:func:`check_order` refuses orders that are not whole numbers; :func:`unknown_option` turns
an identifier's "unexpected keyword argument" into a one-line refusal naming its options.
"""

from __future__ import annotations

import numbers
import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["SCALE_RANGE", "check_order", "check_record", "check_signal_scale",
           "unknown_option"]

#: The variation (peak to peak) of a signal and the sample interval must lie in this range.
SCALE_RANGE = (1e-100, 1e100)


def check_order(order: Any, name: str = "order", lo: int = 1) -> int:
    """``order`` as an int when it is a whole number ``>= lo`` (numpy integers included;
    ``bool``, ``float`` and ``str`` refused)."""
    if isinstance(order, bool) or not isinstance(order, numbers.Integral):
        raise MorbenchError(f"{name} must be a whole number >= {lo}, got {order!r} "
                            f"({type(order).__name__}); pass e.g. {name}=2")
    if int(order) < lo:
        raise MorbenchError(f"{name} must be a whole number >= {lo}, got {int(order)}")
    return int(order)


def check_signal_scale(x: Any, name: str) -> None:
    """Refuse a signal (columns of ``x``) with non-finite values, or whose peak-to-peak
    variation is outside :data:`SCALE_RANGE`; a constant one is left to the caller."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise MorbenchError(f"{name} must be an array of numbers") from None
    a = a.reshape(a.shape[0], -1) if a.ndim else a.reshape(1, 1)
    if not np.all(np.isfinite(a)):
        raise MorbenchError(f"{name} contains NaN or inf; remove or interpolate the bad samples")
    lo, hi = SCALE_RANGE
    for j in range(a.shape[1]):
        spread = float(np.ptp(a[:, j])) if a.shape[0] else 0.0
        if spread == 0.0:
            continue
        if not lo <= spread <= hi:
            col = name if a.shape[1] == 1 else f"{name} (column {j + 1})"
            raise MorbenchError(
                f"{col} varies by {spread:.3g} over the record; rescale it (e.g. to SI units) "
                f"so that its variation is between {lo:g} and {hi:g}")


def check_record(t: Any, u: Any, y: Any) -> None:
    """Refuse a record ``fit`` cannot use: ``t`` not strictly increasing, a sample interval
    outside :data:`SCALE_RANGE`, or an input or output beyond it (:func:`check_signal_scale`).
    Lengths, uniform sampling and excitation are the estimator's checks."""
    try:
        tt = np.asarray(t, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise MorbenchError("t must be an array of numbers (sample times in s)") from None
    if tt.size >= 2:
        if not np.all(np.isfinite(tt)):
            raise MorbenchError("t contains NaN or inf; give finite sample times")
        d = np.diff(tt)
        if np.any(d <= 0):
            k = int(np.argmax(d <= 0))
            raise MorbenchError(f"t must be strictly increasing (t[{k + 1}] = {tt[k + 1]:.6g} "
                                f"after t[{k}] = {tt[k]:.6g}); sort the samples and drop "
                                "duplicates")
        dt = float((tt[-1] - tt[0]) / (tt.size - 1))
        lo, hi = SCALE_RANGE
        if not lo <= dt <= hi:
            raise MorbenchError(f"the sample interval {dt:.3g} s is outside {lo:g}..{hi:g} s; "
                                "rescale time (e.g. to ms or hours)")
    check_signal_scale(u, "the input u")
    check_signal_scale(y, "the output y")


_UNEXPECTED = re.compile(r"unexpected keyword argument '([^']+)'")


@contextmanager
def unknown_option(identifier: Any) -> Iterator[None]:
    """Turn a ``TypeError`` "unexpected keyword argument 'x'" raised by ``identifier`` into a
    :class:`MorbenchError` naming the option and the identifier's declared options."""
    try:
        yield
    except TypeError as e:
        m = _UNEXPECTED.search(str(e))
        if m is None:
            raise
        spec = getattr(identifier, "option_spec", None) or {}
        known = ", ".join(sorted(spec)) or "none declared"
        name = getattr(identifier, "name", "?")
        raise MorbenchError(f"identifier '{name}' takes no option '{m.group(1)}'; its options: "
                            f"{known} (`morbench identifiers` lists them)") from None
