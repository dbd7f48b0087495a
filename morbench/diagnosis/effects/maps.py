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

__all__ = ["Hammerstein", "Wiener", "pwl_eval", "pwl_inverse", "pwl_shape"]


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


def pwl_eval(lo: float, hi: float, slopes: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The map at ``z``: through the knots, the end slopes continued outside the range."""
    x, v = pwl_values(lo, hi, slopes)
    z = np.asarray(z, dtype=float)
    out = np.interp(z, x, v)
    out = np.where(z < x[0], v[0] + slopes[0] * (z - x[0]), out)
    return np.where(z > x[-1], v[-1] + slopes[-1] * (z - x[-1]), out)


def pwl_inverse(lo: float, hi: float, slopes: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The inverse map at ``w`` (the map is strictly increasing)."""
    x, v = pwl_values(lo, hi, slopes)
    w = np.asarray(w, dtype=float)
    out = np.interp(w, v, x)
    out = np.where(w < v[0], x[0] + (w - v[0]) / slopes[0], out)
    return np.where(w > v[-1], x[-1] + (w - v[-1]) / slopes[-1], out)


def pwl_slope(lo: float, hi: float, slopes: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The map's slope at ``z`` (the right-hand one at a knot)."""
    x = _knots(lo, hi)
    i = np.clip(np.searchsorted(x, np.asarray(z, dtype=float), side="right") - 1, 0, 3)
    return np.asarray(slopes)[i]


def _shape_starts() -> list[tuple[float, float, float]]:
    """Starting log-slopes (t1, t2, t3): linear, saturating, deadzone-like, concave, convex,
    and two asymmetric ones."""
    return [(0, 0, 0), (-0.6, 0.6, 0.6), (0.6, -0.6, -0.6), (0.9, 0.3, -0.3),
            (-0.9, -0.3, 0.3), (-0.3, 0.3, 0.6), (0.3, -0.3, -0.6)]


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


class _SlopeMap:
    """What the two piecewise-linear maps share: slopes from (t1, t2, t3), their report, the
    named shape (``note``: how the evidence calls it)."""

    note = "fitted shape"
    #: what a linear shape is (the named special case, :meth:`special_case_note`)
    linear_is = "a gain (nothing beyond the linear part)"
    params: dict[str, float]

    def special_case_note(self, uncertainty: dict[str, float]) -> str | None:
        """"shape linear within errors" when every fitted log-slope t1..t3 is within two of
        its standard errors of 0 (a straight line: slopes all 1), or None."""
        for k in ("t1", "t2", "t3"):
            sd = uncertainty.get(k)
            if sd is None or not math.isfinite(sd) or abs(self.params[k]) > 2 * sd:
                return None
        return f"shape linear within errors: {self.linear_is}"

    @property
    def slopes(self) -> np.ndarray:
        t = [self.params["t1"], self.params["t2"], self.params["t3"]]
        return np.exp(np.r_[t, -sum(t)])

    def reported(self, model):
        s = self.slopes
        return {**self.params, "slope1": float(s[0]), "slope2": float(s[1]),
                "slope3": float(s[2]), "slope4": float(s[3])}

    def shape(self) -> str:
        return pwl_shape(self.slopes)

    def fitted_note(self) -> str:
        sl = ", ".join(f"{v:.3g}" for v in self.slopes)
        return f"{self.note}: {self.shape()} (segment slopes {sl}, left to right)"


class Hammerstein(_SlopeMap, Effect):
    """A static input nonlinearity of unknown shape (see the module docstring): an actuator's
    characteristic, a valve's flow curve, a pump's voltage-to-flow map.

    Evidence: the residual correlates with the linear model's response to the input's
    departure from a straight line (its part in u^2 and u^3); the fitted shape is named.
    Combines with a restoring force (the map acts on the force command; screened there).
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
        from morbench.core.errors import MorbenchError

        if not self.params["u_hi"] > self.params["u_lo"]:
            raise MorbenchError("effect 'hammerstein' needs u_hi > u_lo (the input range)")

    @classmethod
    def bounds(cls, name, ctx):
        return (-3.0, 3.0)  # each slope within a factor 20 of the geometric mean

    def input_map(self, u: np.ndarray) -> np.ndarray:
        return pwl_eval(self.params["u_lo"], self.params["u_hi"], self.slopes, u)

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
    def signature(cls, ev: Any):
        c = 0.5 * (float(np.min(ev.u)) + float(np.max(ev.u)))
        return np.column_stack([ev.filt((ev.u - c) ** 2), ev.filt((ev.u - c) ** 3)])

    @classmethod
    def screen(cls, ev: Any, model):
        """On a restoring-force model (a spring already in the dynamics): fitted only where the
        residual points to an input map (:meth:`~morbench.diagnosis.rank.Evidence.
        points_to`); on a linear model always fitted."""
        return ev.points_to(cls) if model.nonlinear_state else None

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
        return text, [{"hammerstein": {"u_lo": lo, "u_hi": hi, "t1": a, "t2": b, "t3": d}}
                      for a, b, d in _shape_starts()]



class Wiener(_SlopeMap, Effect):
    """A static output nonlinearity of unknown shape (Wiener): ``y = g(y_lin) + shift``, a
    sensor's characteristic, a level read through a nonlinear gauge, an output that saturates.

    ``g`` is the monotone piecewise-linear map of :class:`Hammerstein` (five knots over the
    measured output range ``[y_lo, y_hi]``, fixed from the data; four positive slopes with
    geometric mean 1; through the centre knot), acting on the linear model's output (its free
    initial state included) or on a restoring-force model's output (a spring or friction inside
    the dynamics: every parameter, the shift included, iterated there); ``shift`` is the
    output's constant (linear, solved inside every fit; so ``offset`` is not combined with
    it).  The fit's inner problem (the linear part's numerator, initial state and shift, for
    given poles and shape) is solved by least squares on the inverse-mapped output and three
    Gauss-Newton steps on the output error.  Exact
    simulation: the map is static, applied to the exact sampled linear output.

    Evidence: the residual correlates with the linear refit's output curvature,
    (yhat - c)^2 and (yhat - c)^3 (their parts not linear in yhat); the fitted shape is named.
    """

    kind = "wiener"
    note = "fitted output shape"
    linear_is = "an offset (its shift)"
    nests = ("offset",)  # a linear shape plus the shift is an output offset
    summary = "monotone piecewise-linear output map, 5 knots over the output range"
    place = "output"
    rank = 1
    names = ("y_lo", "y_hi", "t1", "t2", "t3", "shift")
    nl = ("t1", "t2", "t3")
    fixed = ("y_lo", "y_hi")
    defaults = {"t1": 0.0, "t2": 0.0, "t3": 0.0, "shift": 0.0}
    units = {"y_lo": "output units", "y_hi": "output units", "t1": "", "t2": "", "t3": "",
             "shift": "output units"}

    def check(self) -> None:
        from morbench.core.errors import MorbenchError

        if not self.params["y_hi"] > self.params["y_lo"]:
            raise MorbenchError("effect 'wiener' needs y_hi > y_lo (the output range)")

    @classmethod
    def bounds(cls, name, ctx):
        return (-3.0, 3.0)  # each slope within a factor 20 of the geometric mean

    @classmethod
    def applies(cls, model):
        if "offset" in model.kinds:
            return "holds the output's constant itself (its shift): drop offset"
        return None

    def output_map(self, z: np.ndarray) -> np.ndarray:
        return self.shape_map(z) + self.params["shift"]

    def shape_map(self, z: np.ndarray) -> np.ndarray:
        """``g`` without the shift."""
        return pwl_eval(self.params["y_lo"], self.params["y_hi"], self.slopes, z)

    def output_inverse(self, y: np.ndarray) -> np.ndarray:
        return pwl_inverse(self.params["y_lo"], self.params["y_hi"], self.slopes,
                           np.asarray(y, dtype=float) - self.params["shift"])

    def output_slope(self, z: np.ndarray) -> np.ndarray:
        return pwl_slope(self.params["y_lo"], self.params["y_hi"], self.slopes, z)

    @classmethod
    def signature(cls, ev: Any):
        yh = ev.y - ev.e  # the linear refit's output: its curvature, *not* filtered
        c = 0.5 * (float(np.min(yh)) + float(np.max(yh)))
        return np.column_stack([(yh - c) ** 2, (yh - c) ** 3])

    @classmethod
    def screen(cls, ev: Any, model):
        """Fitted by the default ranking only where the residual is a static function of the
        model's output more than a filtered one (the signatures of the input maps and of the
        restoring forces: :meth:`~morbench.diagnosis.rank.Evidence.points_to`)."""
        return ev.points_to(cls)

    @classmethod
    def evidence(cls, ev: Any):
        yh = ev.y - ev.e  # the linear refit's output
        lo, hi = float(np.min(yh)), float(np.max(yh))
        c = 0.5 * (lo + hi)
        basis = np.column_stack([np.ones_like(yh), yh])
        rs = []
        for p in (2, 3):
            z = (yh - c) ** p
            z = z - basis @ np.linalg.lstsq(basis, z, rcond=None)[0]
            rs.append(ev.corr(z)[0])
        text = (f"residual correlates with the linear model's output curvature, "
                f"(yhat - {c:.3g})^2 (r = {rs[0]:.2f}) and (yhat - {c:.3g})^3 (r = {rs[1]:.2f})")
        # the knots span the linear refit's output range or the measured one (the map's
        # input is the linear part's output; the lower-cost start is iterated)
        ranges = [(lo, hi), (float(np.min(ev.y)), float(np.max(ev.y)))]
        return text, [{"wiener": {"y_lo": a0, "y_hi": a1, "t1": a, "t2": b, "t3": d}}
                      for a0, a1 in ranges for a, b, d in _shape_starts()]

