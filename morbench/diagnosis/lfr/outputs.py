"""Output-side effects: between the linear part's output and the measurement.

In signal order the linear blocks act first, then the static maps: ``y = h(ys)`` with ``ys`` the
sensor's response to the linear part's output.
"""

from __future__ import annotations

import math

import numpy as np

from morbench.core.errors import MorbenchError

from .effect import Effect
from .inputs import pwl_values
from .linear import LinearPart

__all__ = ["OutputOffset", "SensorLag", "Wiener", "WienerMap"]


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

    kind = "wiener_polynomial"
    place = "output"
    names = ("c2", "c3")
    start = {"c2": 0.0, "c3": 0.0}
    neutral = {"c2": 0.0, "c3": 0.0}

    def map(self, s: np.ndarray) -> np.ndarray:
        return s + self.params["c2"] * s * s + self.params["c3"] * s * s * s


class Wiener(Effect):
    """A monotone piecewise-linear output characteristic of unknown shape (Wiener):
    ``y = g(ys) + shift`` with ``g`` the map of
    :class:`~morbench.diagnosis.lfr.inputs.Hammerstein` over ``[y_lo, y_hi]`` (five knots,
    slopes ``exp(t1), exp(t2), exp(t3), exp(-(t1 + t2 + t3))``, through the centre knot).  The
    old diagnosis's ``wiener`` (``morbench.diagnosis.effects.maps``): a sensor's characteristic,
    a level read through a nonlinear gauge, an output that saturates.  ``shift`` is the output's
    constant (so an :class:`OutputOffset` beside it is redundant).  Applied at the samples:
    exact whatever the hold.  Neutral: ``t1 = t2 = t3 = 0``, ``shift = 0``.
    """

    kind = "wiener"
    place = "output"
    names = ("y_lo", "y_hi", "t1", "t2", "t3", "shift")
    start = {"y_lo": -1.0, "y_hi": 1.0, "t1": 0.0, "t2": 0.0, "t3": 0.0, "shift": 0.0}
    neutral = {"y_lo": -1.0, "y_hi": 1.0, "t1": 0.0, "t2": 0.0, "t3": 0.0, "shift": 0.0}
    limits = {"t1": (-3.0, 3.0), "t2": (-3.0, 3.0), "t3": (-3.0, 3.0)}

    def __init__(self, **params) -> None:
        super().__init__(**params)
        if not self.params["y_hi"] > self.params["y_lo"]:
            raise MorbenchError("effect 'wiener' needs y_hi > y_lo (the output range)")

    def map(self, s: np.ndarray) -> np.ndarray:
        p = self.params
        x, v, sl = pwl_values(p["y_lo"], p["y_hi"], (p["t1"], p["t2"], p["t3"]))
        s = np.asarray(s, dtype=float)
        out = np.interp(s, x, v)
        out = np.where(s < x[0], v[0] + sl[0] * (s - x[0]), out)
        out = np.where(s > x[-1], v[-1] + sl[-1] * (s - x[-1]), out)
        return out + p["shift"]
