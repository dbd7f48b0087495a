"""Output-side effects: between the linear part's output and the measurement.

In signal order the linear blocks act first, then the static maps: ``y = h(ys)`` with ``ys`` the
sensor's response to the linear part's output.
"""

from __future__ import annotations

import math

import numpy as np

from .effect import Effect
from .linear import LinearPart

__all__ = ["OutputOffset", "SensorLag", "WienerMap"]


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


class WienerMap(Effect):
    """A static polynomial on the measurement (a Wiener characteristic): ``y = ys + c2 ys^2 +
    c3 ys^3``.

    A sensor whose gain changes with the level (a curved calibration, a nonlinear transducer).
    Applied at the samples: exact whatever the hold.  Neutral: ``c2 = c3 = 0``.
    """

    kind = "wiener"
    place = "output"
    names = ("c2", "c3")
    start = {"c2": 0.0, "c3": 0.0}
    neutral = {"c2": 0.0, "c3": 0.0}

    def map(self, s: np.ndarray) -> np.ndarray:
        return s + self.params["c2"] * s * s + self.params["c3"] * s * s * s
