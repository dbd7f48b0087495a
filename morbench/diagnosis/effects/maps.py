"""Static maps of unknown shape: a monotone piecewise-linear input characteristic (Hammerstein).

``v = f(u)`` with ``f`` piecewise linear through five knots equally spaced over the measured
input range ``[u_lo, u_hi]`` (fixed from the data at the start of the fit, not iterated), its
four segment slopes ``exp(t1) ... exp(t4)`` positive (monotone), and two normalizations that
keep it identifiable beside the linear part: the slopes' geometric mean is 1
(``t4 = -(t1 + t2 + t3)``: the gain stays with the linear part) and ``f`` passes through the
centre knot unchanged (a constant stays with the initial state and the offset).  Outside the
range the end slopes continue.  The fitted shape is named from the slopes: saturating (outer
segments flatter), deadzone-like (inner segments flatter), concave / square-root-like (slopes
falling left to right), convex, asymmetric (left and right halves differ), or nearly linear.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import Effect

__all__ = ["Hammerstein", "pwl_shape"]


def _knots(lo: float, hi: float) -> np.ndarray:
    return np.linspace(lo, hi, 5)


def pwl_values(lo: float, hi: float, slopes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knots and the map's values there (centre knot fixed)."""
    x = _knots(lo, hi)
    h = np.diff(x)
    v = np.empty(5)
    v[2] = x[2]
    v[3] = v[2] + slopes[2] * h[2]
    v[4] = v[3] + slopes[3] * h[3]
    v[1] = v[2] - slopes[1] * h[1]
    v[0] = v[1] - slopes[0] * h[0]
    return x, v


def pwl_shape(slopes) -> str:
    """A name for the shape of a monotone map from its four segment slopes (left to right)."""
    s = np.log(np.asarray(slopes, dtype=float))
    if np.max(np.abs(s)) < math.log(1.1):
        return "nearly linear"
    names = []
    outer, inner = 0.5 * (s[0] + s[3]), 0.5 * (s[1] + s[2])
    if np.all(np.diff(s) < 0):
        names.append("concave (square-root-like)")
    elif np.all(np.diff(s) > 0):
        names.append("convex")
    elif outer < inner - math.log(1.2):
        names.append("saturating")
    elif outer > inner + math.log(1.2):
        names.append("deadzone-like")
    if abs((s[0] + s[1]) - (s[2] + s[3])) > 2 * math.log(1.2):
        names.append("asymmetric")
    return ", ".join(names) or "irregular"


class Hammerstein(Effect):
    """A static input nonlinearity of unknown shape (see the module docstring): an actuator's
    characteristic, a valve's flow curve, a pump's voltage-to-flow map.

    Evidence: the residual correlates with the linear model's response to the input's
    departure from a straight line (its part in u^2 and u^3); the fitted shape is named.
    """

    kind = "hammerstein"
    summary = "monotone piecewise-linear input map, 5 knots over the input range"
    place = "input"
    rank = 3
    names = ("u_lo", "u_hi", "t1", "t2", "t3")
    nl = ("t1", "t2", "t3")
    fixed = ("u_lo", "u_hi")
    defaults = {"t1": 0.0, "t2": 0.0, "t3": 0.0}
    units = {"u_lo": "input units", "u_hi": "input units", "t1": "", "t2": "", "t3": ""}

    def check(self) -> None:
        from ...errors import MorbenchError

        if not self.params["u_hi"] > self.params["u_lo"]:
            raise MorbenchError("effect 'hammerstein' needs u_hi > u_lo (the input range)")

    @classmethod
    def bounds(cls, name, ctx):
        return (-3.0, 3.0)

    @classmethod
    def applies(cls, model):
        if any(e.place == "restoring" for e in model.effects):
            return ("is not combined with a restoring force in this version (the joint fit "
                    "is too slow)")
        return None  # each slope within a factor 20 of the geometric mean

    @property
    def slopes(self) -> np.ndarray:
        t = [self.params["t1"], self.params["t2"], self.params["t3"]]
        return np.exp(np.r_[t, -sum(t)])

    def input_map(self, u: np.ndarray) -> np.ndarray:
        x, v = pwl_values(self.params["u_lo"], self.params["u_hi"], self.slopes)
        s = self.slopes
        u = np.asarray(u, dtype=float)
        out = np.interp(u, x, v)
        out = np.where(u < x[0], v[0] + s[0] * (u - x[0]), out)
        return np.where(u > x[-1], v[-1] + s[-1] * (u - x[-1]), out)

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(float(b) for b in _knots(self.params["u_lo"], self.params["u_hi"])[1:-1])

    def preimage(self, v: float) -> float:
        x, fv = pwl_values(self.params["u_lo"], self.params["u_hi"], self.slopes)
        s = self.slopes
        if v < fv[0]:
            return float(x[0] + (v - fv[0]) / s[0])
        if v > fv[-1]:
            return float(x[-1] + (v - fv[-1]) / s[-1])
        return float(np.interp(v, fv, x))

    @classmethod
    def evidence(cls, ev: Any):
        lo, hi = float(np.min(ev.u)), float(np.max(ev.u))
        c = 0.5 * (lo + hi)
        z2 = ev.filt((ev.u - c) ** 2)
        z3 = ev.filt((ev.u - c) ** 3)
        r2, _ = ev.corr(z2)
        r3, _ = ev.corr(z3)
        text = (f"residual correlates with the filtered input curvature, (u - {c:.3g})^2 "
                f"(r = {r2:.2f}) and (u - {c:.3g})^3 (r = {r3:.2f})")
        shapes = [(0, 0, 0), (-0.6, 0.6, 0.6), (0.6, -0.6, -0.6), (0.9, 0.3, -0.3),
                  (-0.9, -0.3, 0.3), (-0.3, 0.3, 0.6), (0.3, -0.3, -0.6)]
        return text, [{"hammerstein": {"u_lo": lo, "u_hi": hi, "t1": a, "t2": b, "t3": d}}
                      for a, b, d in shapes]

    def reported(self, model):
        s = self.slopes
        return {**self.params, "slope1": float(s[0]), "slope2": float(s[1]),
                "slope3": float(s[2]), "slope4": float(s[3])}

    def shape(self) -> str:
        return pwl_shape(self.slopes)

    def fitted_note(self) -> str:
        sl = ", ".join(f"{v:.3g}" for v in self.slopes)
        return f"fitted shape: {self.shape()} (segment slopes {sl}, left to right)"
