"""Input-side effects: what happens to the input before it enters the linear part.

In signal order the static maps act first, then the linear blocks: ``v = f(u + b)`` and the
actuator's own dynamics between ``v`` and the linear part.
"""

from __future__ import annotations

import math

import numpy as np

from .effect import Effect
from .linear import LinearPart

__all__ = ["ActuatorLag", "InputBias", "Saturation"]


class InputBias(Effect):
    """A constant added to the input before anything else: ``v = u + b``.

    A trim, an amplifier offset or a force bias (gravity on a vertical axis).  Through a
    nonlinear or integrating plant it is a different physics from an output offset: ``b`` is
    filtered by the plant and bent by every effect after it.
    """

    kind = "input_bias"
    place = "input"
    names = ("b",)
    start = {"b": 0.0}
    neutral = {"b": 0.0}

    def map(self, s: np.ndarray) -> np.ndarray:
        return s + self.params["b"]

    def preimage(self, v: float) -> float:
        return v - self.params["b"]


class Saturation(Effect):
    """A symmetric hard limit on the input: ``v = min(max(u, -L), L)``.

    An amplifier or a valve that cannot deliver more than ``L``.  Piecewise linear: it bends at
    ``u = +-L`` (under FOH the input crosses them inside a sample: the simulator puts a knot
    there).  Neutral: ``L = inf``.
    """

    kind = "saturation"
    place = "input"
    names = ("level",)
    start = {"level": 1.0}
    neutral = {"level": math.inf}
    limits = {"level": (0.0, math.inf)}

    def map(self, s: np.ndarray) -> np.ndarray:
        lv = self.params["level"]
        return np.clip(s, -lv, lv)

    def breakpoints(self) -> tuple[float, ...]:
        lv = self.params["level"]
        return () if math.isinf(lv) else (-lv, lv)


class ActuatorLag(Effect):
    """The actuator's own first-order dynamics in series before the plant:
    ``F' = p (v - F)`` and ``F`` drives the linear part (unit DC gain).

    Neutral: ``p = inf`` (no lag).  Linear: the simulator integrates it exactly under the hold,
    and it adds no substeps (it is not on the internal force's loop).
    """

    kind = "actuator_lag"
    place = "input"
    names = ("pole",)
    start = {"pole": 10.0}
    neutral = {"pole": math.inf}
    limits = {"pole": (0.0, math.inf)}

    def block(self) -> LinearPart | None:
        p = self.params["pole"]
        return None if math.isinf(p) else LinearPart.lag(p)
