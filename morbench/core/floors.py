"""The rounding floor: below it a number is rounding noise, and is printed as a bound.

Double precision carries about 16 digits, and every score here is the end of a chain of
factorizations (balancing, least squares, a frequency or time response), each of which loses a
few of them to the conditioning of the plant.  What is left below about ``1e-10`` of the scale is
noise: it changes with the BLAS build, the number of threads and the processor, with the same
seeds.  A table that printed it would not regenerate to the same digits on another machine.

* :data:`REL_ERROR_FLOOR` — relative errors (the DC-gain error of the reduction tables) below it
  print as ``"< 1e-10"``.  Measured: the matched-DC reducers (``bt-matchdc``, ``flbt-matchdc``,
  ``timefit``, ``ffpade``) reach 0 to 6e-12 on H1-H6 when the plant's realization is changed by
  a random similarity transform (H4, the worst conditioned, 1.4e-12 to 6.1e-12), while the
  smallest error that is not rounding is 6.8e-7 (H1's published B-R model, its printed digits);
* :data:`SER_FLOOR_DB` — signal-to-error ratios above it (an error below 10^-12.5 of the
  signal) are all the same model; tests compare SERs clamped there
  (:func:`clamp_ser`), never the digits above it.
"""

from __future__ import annotations

import math

__all__ = ["REL_ERROR_FLOOR", "SER_FLOOR_DB", "FLOORED_COLUMNS", "clamp_ser", "floored_text"]

REL_ERROR_FLOOR = 1e-10
SER_FLOOR_DB = 250.0

#: Table columns whose values at the floor print as ``"< floor"`` (Markdown and HTML alike).
FLOORED_COLUMNS: dict[str, float] = {"dc_gain_error": REL_ERROR_FLOOR}


def clamp_ser(ser_db: float) -> float:
    """``min(ser_db, SER_FLOOR_DB)``: an SER above the floor is the floor (NaN stays NaN)."""
    return ser_db if math.isnan(ser_db) else min(ser_db, SER_FLOOR_DB)


def floored_text(column: str, value: object) -> str | None:
    """``"< 1e-10"`` when ``column`` is floored and ``value`` is a number in [0, floor), else
    ``None`` (the caller formats the value as usual)."""
    floor = FLOORED_COLUMNS.get(column)
    if floor is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return f"< {floor:g}" if 0 <= value < floor else None
