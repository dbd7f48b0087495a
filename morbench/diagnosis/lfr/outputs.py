"""Output-side effects: between the linear part's output and the measurement.

In signal order the linear blocks act first, then the static maps: ``y = h(ys)`` with ``ys`` the
sensor's response to the linear part's output.
"""

from __future__ import annotations

import math

import numpy as np

from .effect import Effect
from .linear import LinearPart

__all__ = ["OutputOffset", "SensorLag"]


class SensorLag(Effect):
    """A first-order sensor: ``ys' = p (y - ys)``, the measurement is ``ys`` (unit DC gain).

    Neutral: ``p = inf``.  Linear and off the internal force's loop: exact under the hold.
    """

    kind = "sensor_lag"
    place = "output"
    names = ("pole",)
    start = {"pole": 10.0}
    neutral = {"pole": math.inf}
    limits = {"pole": (0.0, math.inf)}

    def block(self) -> LinearPart | None:
        p = self.params["pole"]
        return None if math.isinf(p) else LinearPart.lag(p)


class OutputOffset(Effect):
    """A constant added to the measurement: ``y = ys + c`` (a sensor zero error)."""

    kind = "output_offset"
    place = "output"
    names = ("c",)
    start = {"c": 0.0}
    neutral = {"c": 0.0}

    def map(self, s: np.ndarray) -> np.ndarray:
        return s + self.params["c"]
