"""Input-side effects: what happens to the input before it enters the linear part.

In signal order the static maps and the effects in time (a delay, a play) act first, in list
order, then the linear blocks: ``v = f(u + b)`` and the actuator's own dynamics (a lag, a
structural mode) between ``v`` and the linear part.  A delay commutes with every other input
effect (they are time-invariant); a play does not (it acts where it sits in the list).
"""

from __future__ import annotations

import math

import numpy as np

from morbench.core.errors import MorbenchError

from . import knots as kn
from .effect import Effect
from .linear import LinearPart

__all__ = ["ActuatorLag", "Backlash", "Deadzone", "Delay", "Hammerstein", "InputBias",
           "Saturation", "SeriesMode", "pwl_values"]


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


class Deadzone(Effect):
    """A dead band of half-width ``d`` on the input: ``v = u - clip(u, -d, d)``, i.e. ``0`` for
    ``|u| <= d`` and ``u -+ d`` beyond.

    A valve's overlap, an amplifier's crossover band, static friction seen from the drive.
    Piecewise linear: it bends at ``u = +-d`` (knots there under FOH).  Neutral: ``d = 0``.
    """

    kind = "deadzone"
    place = "input"
    names = ("width",)
    start = {"width": 0.1}
    neutral = {"width": 0.0}
    limits = {"width": (0.0, math.inf)}

    def map(self, s: np.ndarray) -> np.ndarray:
        d = self.params["width"]
        return s - np.clip(s, -d, d)

    def breakpoints(self) -> tuple[float, ...]:
        d = self.params["width"]
        return () if d == 0.0 or math.isinf(d) else (-d, d)

    def preimage(self, v: float) -> float:
        return v + math.copysign(self.params["width"], v) if v != 0.0 else 0.0


def pwl_values(lo: float, hi: float, t: tuple[float, float, float]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The five knots equally spaced over ``[lo, hi]``, the map's values there (the centre
    knot fixed) and the four slopes ``exp(t1), exp(t2), exp(t3), exp(-(t1 + t2 + t3))``."""
    x = np.linspace(lo, hi, 5)
    slopes = np.exp(np.r_[t, -sum(t)])
    steps = slopes * np.diff(x)
    v = x[2] + np.r_[-steps[0] - steps[1], -steps[1], 0.0, steps[2], steps[2] + steps[3]]
    return x, v, slopes


class Hammerstein(Effect):
    """A monotone piecewise-linear input characteristic of unknown shape (Hammerstein):
    ``v = f(u)`` through five knots equally spaced over ``[u_lo, u_hi]``, with the segment
    slopes ``exp(t1), exp(t2), exp(t3), exp(-(t1 + t2 + t3))`` (positive: monotone; geometric
    mean 1: the gain stays with the linear part) and ``f`` through the centre knot unchanged (a
    constant stays with the bias or the initial state); outside the range the end slopes
    continue.  The old diagnosis's ``hammerstein`` (``morbench.diagnosis.effects.maps``):
    ``u_lo``, ``u_hi`` are set from the measured input range and not iterated there.

    An actuator's characteristic, a valve's flow curve, a pump's voltage-to-flow map:
    saturating (outer slopes flatter), deadzone-like (inner flatter), concave, convex or
    asymmetric.  Piecewise linear, so exact under FOH too (knots where the held input crosses
    one of the three inner knots; a polynomial of a ramp is not linear in time).  Neutral:
    ``t1 = t2 = t3 = 0`` (the identity).
    """

    kind = "hammerstein"
    place = "input"
    names = ("u_lo", "u_hi", "t1", "t2", "t3")
    start = {"u_lo": -1.0, "u_hi": 1.0, "t1": 0.0, "t2": 0.0, "t3": 0.0}
    neutral = {"u_lo": -1.0, "u_hi": 1.0, "t1": 0.0, "t2": 0.0, "t3": 0.0}
    limits = {"t1": (-3.0, 3.0), "t2": (-3.0, 3.0), "t3": (-3.0, 3.0)}

    def __init__(self, **params) -> None:
        super().__init__(**params)
        if not self.params["u_hi"] > self.params["u_lo"]:
            raise MorbenchError("effect 'hammerstein' needs u_hi > u_lo (the input range)")

    def _pwl(self):
        p = self.params
        return pwl_values(p["u_lo"], p["u_hi"], (p["t1"], p["t2"], p["t3"]))

    def map(self, s: np.ndarray) -> np.ndarray:
        x, v, sl = self._pwl()
        s = np.asarray(s, dtype=float)
        out = np.interp(s, x, v)
        out = np.where(s < x[0], v[0] + sl[0] * (s - x[0]), out)
        return np.where(s > x[-1], v[-1] + sl[-1] * (s - x[-1]), out)

    def breakpoints(self) -> tuple[float, ...]:
        x, _, sl = self._pwl()
        return tuple(float(x[i]) for i in (1, 2, 3) if sl[i - 1] != sl[i])

    def preimage(self, v: float) -> float:
        x, fv, sl = self._pwl()
        if v < fv[0]:
            return float(x[0] + (v - fv[0]) / sl[0])
        if v > fv[-1]:
            return float(x[-1] + (v - fv[-1]) / sl[-1])
        return float(np.interp(v, fv, x))


class Delay(Effect):
    """A dead time on the input: ``v(t) = u(t - tau)`` (transport, a pipe, a computation
    delay).

    Exact under the hold: the held input (ZOH steps, FOH ramps) is shifted by ``tau / dt``
    samples, a fraction of a sample included, and the linear part integrated exactly between
    the shifted knots (:func:`~morbench.diagnosis.lfr.knots.shift`).  Before the record the
    input is zero (the record starts from rest, as in the core's delayed discretization).
    Neutral: ``tau = 0``.
    """

    kind = "delay"
    place = "input"
    names = ("tau",)
    start = {"tau": 0.0}
    neutral = {"tau": 0.0}
    limits = {"tau": (0.0, 1e9)}
    acts_in_time = True

    def signal(self, t, va, vb, dt):
        return kn.shift(t, va, vb, self.params["tau"] / dt)


class Backlash(Effect):
    """Play (backlash) of half-width ``b`` between the drive ``u`` and the driven side ``v``: a
    gear train's or linkage's dead travel.

    ``v`` stays where it is while ``|u - v| < b`` and is pushed along at either end
    (``v = u - b`` driving up, ``v = u + b`` driving down): the play operator, a map with
    memory.  At rest before the record (``v = 0``, then clipped to the first input).  Under ZOH
    ``v`` jumps at the samples, ``v[k] = clip(v[k-1], u[k] - b, u[k] + b)``; under FOH the drive
    is linear inside a knot interval and ``v`` is piecewise linear with one knot where contact is
    taken up (an event located in closed form), so the linear part sees an exact
    piecewise-linear input.  Neutral: ``b = 0``.
    """

    kind = "backlash"
    place = "input"
    names = ("width",)
    start = {"width": 0.1}
    neutral = {"width": 0.0}
    limits = {"width": (0.0, 1e300)}
    acts_in_time = True

    def signal(self, t, va, vb, dt):
        b = self.params["width"]
        if b == 0.0:
            return t, va, vb
        v = min(max(0.0, va[0] - b), va[0] + b)
        T, A, B = [float(t[0])], [], []
        for q in range(va.size):
            a, e, t0, t1 = float(va[q]), float(vb[q]), float(t[q]), float(t[q + 1])
            v = min(max(v, a - b), a + b)
            end = e - b if e - b > v else (e + b if e + b < v else None)
            if end is None:  # no contact inside: the driven side rests
                T.append(t1)
                A.append(v)
                B.append(v)
                continue
            th = ((v + b - a) if e > a else (a + b - v)) / abs(e - a)
            tc = t0 + th * (t1 - t0)
            if tc - t0 > kn.SNAP:  # resting until contact is taken up
                T.append(tc)
                A.append(v)
                B.append(v)
            T.append(t1)
            A.append(v)
            B.append(end)
            v = end
        return np.asarray(T), np.asarray(A), np.asarray(B)


class SeriesMode(Effect):
    """A structural (flexible) mode in series before the plant, unit DC gain::

        G_m(s) = (omega^2 / omega_z^2) (s^2 + 2 zeta_z omega_z s + omega_z^2)
                 / (s^2 + 2 zeta omega s + omega^2)

    with ``omega_z = inf``: ``omega^2 / (s^2 + 2 zeta omega s + omega^2)`` (no zeros).  A
    compliant transmission or mounting between the actuator and the mass: the force reaching
    the mass rings at ``omega`` (with an antiresonance at ``omega_z``).  Unlike a mode beside
    the mass (in parallel, a second path to the output), it filters everything the mass feels.
    Linear and upstream of the internal forces: exact under the hold and no substeps (ETDRK4).
    Neutral: ``omega = inf`` (no mode).
    """

    kind = "series_mode"
    place = "input"
    names = ("omega", "zeta", "omega_z", "zeta_z")
    start = {"omega": 10.0, "zeta": 0.05, "omega_z": math.inf, "zeta_z": 0.05}
    neutral = {"omega": math.inf, "zeta": 0.05, "omega_z": math.inf, "zeta_z": 0.05}
    limits = {"omega": (0.0, math.inf), "zeta": (0.0, math.inf), "omega_z": (0.0, math.inf),
              "zeta_z": (0.0, math.inf)}

    def block(self) -> LinearPart | None:
        p = self.params
        w, wz = p["omega"], p["omega_z"]
        if math.isinf(w):
            return None
        den = [1.0, 2.0 * p["zeta"] * w, w * w]
        num = [w * w] if math.isinf(wz) else \
            [w * w / wz ** 2, 2.0 * p["zeta_z"] * w * w / wz, w * w]
        return LinearPart.from_tf(num, den, mass=False)
