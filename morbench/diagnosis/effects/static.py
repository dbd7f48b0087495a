"""Static input effects: bias (trim), saturation, deadzone; and the output offset.

The static input maps act on the input samples (ZOH) or on the linearly interpolated input with
its kinks integrated exactly (FOH, :func:`~morbench.diagnosis.simulate.kink_injections`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from .base import Effect, positive

__all__ = ["Deadzone", "Offset", "Saturation"]


def _fmt(v: float) -> str:
    return f"{v:.3g}"


class Offset(Effect):
    """A constant bias: Denery's trim bias on the input (through the model) and an output
    offset (a sensor's zero error).  The output offset is linear in the output and solved by
    least squares inside every fit.

    Evidence: the mean of the given model's residual against its standard error with the
    residual's effective number of independent samples.
    """

    kind = "offset"
    summary = "constant bias (trim): output bias, or input bias through the model"
    place = "input"
    rank = 0
    names = ("output", "input")
    nl = ()
    defaults = {"output": 0.0, "input": 0.0}
    units = {"output": "output units", "input": "input units"}

    def input_map(self, u: np.ndarray) -> np.ndarray:
        return u + self.params["input"] if self.params["input"] else u

    def preimage(self, v: float) -> float:
        return v - self.params["input"]

    @classmethod
    def evidence(cls, ev: Any):
        e = ev.e_given
        m = float(e.mean())
        N = e.size
        r = np.correlate(e - m, e - m, "full")[N - 1:N + 50] / float((e - m) @ (e - m))
        neff = N / max(1.0, 1 + 2 * float(np.sum(r[1:])))
        t = m / (float(np.std(e)) / math.sqrt(max(neff, 1.0)))
        text = (f"constant output offset of {_fmt(m)} (t = {t:.1f} with {neff:.0f} effective "
                "samples)" if abs(t) > 3 else f"no constant offset in the residual (t = {t:.1f})")
        return text, [{}]

    def reported(self, model):
        out: dict[str, float | None] = {"output": self.params["output"]}
        g0 = complex(model.with_effects([]).linear_system()(0j))
        if abs(g0) > 1e-12 and math.isfinite(abs(g0)):
            out["input_equivalent"] = (float(self.params["output"] / g0.real)
                                       if abs(g0.imag) < 1e-9 else None)
        return out


class Saturation(Effect):
    """A symmetric input saturation ``clip(u, -level, level)`` (an actuator's travel or rate
    limit reached).

    Evidence: the residual correlates with the model's response to the clipped-off part of u.
    """

    kind = "saturation"
    summary = "static input saturation, clip(u, -level, level)"
    place = "input"
    rank = 2
    names = ("level",)
    nl = ("level",)
    units = {"level": "input units"}

    def check(self) -> None:
        positive(self, "level")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.01 * ctx["umax"], 1.5 * ctx["umax"])

    def input_map(self, u: np.ndarray) -> np.ndarray:
        lv = self.params["level"]
        return np.clip(u, -lv, lv)

    def breakpoints(self) -> tuple[float, ...]:
        return (-self.params["level"], self.params["level"])

    @classmethod
    def signature(cls, ev: Any):
        _, g = cls._scan(ev)
        return ev.filt(np.clip(ev.u, -g, g) - ev.u)

    @classmethod
    def _scan(cls, ev: Any):
        grid = [q * ev.umax for q in (0.4, 0.55, 0.7, 0.85, 0.95)]
        return ev.static_scan(lambda lv: np.clip(ev.u, -lv, lv), grid,
                              "part of u beyond the saturation level")

    @classmethod
    def evidence(cls, ev: Any):
        grid = [q * ev.umax for q in (0.4, 0.55, 0.7, 0.85, 0.95)]
        text, g = cls._scan(ev)
        return text, [{"saturation": {"level": v}} for v in [g] + grid]


class Deadzone(Effect):
    """A symmetric input deadzone ``sign(u) max(|u| - width, 0)`` (a valve's overlap, static
    friction in an actuator).

    Evidence: the residual correlates with the model's response to the part of u inside it.
    """

    kind = "deadzone"
    summary = "static input deadzone, sign(u) max(|u| - width, 0)"
    place = "input"
    rank = 1
    names = ("width",)
    nl = ("width",)
    units = {"width": "input units"}

    def check(self) -> None:
        if self.params["width"] < 0:
            raise MorbenchError("effect 'deadzone' parameter 'width' must be >= 0")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.0, 0.95 * ctx["umax"])

    def input_map(self, u: np.ndarray) -> np.ndarray:
        w = self.params["width"]
        return np.sign(u) * np.maximum(np.abs(u) - w, 0.0)

    def breakpoints(self) -> tuple[float, ...]:
        w = self.params["width"]
        return (-w, w) if w > 0 else ()

    def preimage(self, v: float) -> float:
        w = self.params["width"]
        return v + w if v > 0 else v - w if v < 0 else 0.0

    @classmethod
    def signature(cls, ev: Any):
        _, g = cls._scan(ev)
        return ev.filt(np.sign(ev.u) * np.maximum(np.abs(ev.u) - g, 0) - ev.u)

    @classmethod
    def _scan(cls, ev: Any):
        grid = [q * ev.umax for q in (0.02, 0.05, 0.1, 0.2, 0.35)]
        return ev.static_scan(lambda w: np.sign(ev.u) * np.maximum(np.abs(ev.u) - w, 0), grid,
                              "part of u inside the deadzone")

    @classmethod
    def evidence(cls, ev: Any):
        grid = [q * ev.umax for q in (0.02, 0.05, 0.1, 0.2, 0.35)]
        text, g = cls._scan(ev)
        return text, [{"deadzone": {"width": v}} for v in [g] + grid]
