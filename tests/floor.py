"""SER comparisons above the rounding floor only (helpers for tests).

An SER above :data:`morbench.core.floors.SER_FLOOR_DB` (250 dB, an error below 10^-12.5 of the
signal) is rounding noise: another BLAS gives other digits there.  Two models at or above the
floor are the same model, so tests compare SERs clamped at the floor, never the noise.
"""

from morbench.core.floors import SER_FLOOR_DB, clamp_ser

__all__ = ["SER_FLOOR_DB", "ser_not_worse"]


def ser_not_worse(ser_db: float, ref_db: float, tol_db: float = 1e-6) -> bool:
    """``ser_db`` is at least ``ref_db - tol_db``, both clamped at the floor: two SERs above
    250 dB count as equal."""
    return clamp_ser(ser_db) >= clamp_ser(ref_db) - tol_db
