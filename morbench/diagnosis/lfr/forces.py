"""Internal forces: what acts on the model's mass besides its linear spring and damper.

Every force is per unit mass, in the units of ``b0 v`` (an acceleration for a mechanical part),
and enters the mass equation with a minus sign (:mod:`~morbench.diagnosis.lfr.linear`)::

    y'' + a1 y' + a0 y = b0 v - w,      w = sum of the forces below                    (1)
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from .effect import Effect

__all__ = ["BoucWen", "CoulombFriction", "CubicSpring", "LevelCap", "QuadraticSpring",
           "SqrtOutflow"]


@njit
def _no_rate(pos, vel, xi, i, s, p, j, dxi):
    """No memory states: nothing to write."""


@njit
def _quadratic(pos, vel, xi, i, s, p, j):
    return p[j] * pos * pos


@njit
def _coulomb(pos, vel, xi, i, s, p, j):
    return p[j] * s


@njit
def _cubic(pos, vel, xi, i, s, p, j):
    return p[j] * pos * pos * pos


class QuadraticSpring(Effect):
    """An asymmetric spring ``w = k2 y^2`` (stiffer on one side of the rest position)."""

    kind = "quadratic_spring"
    place = "internal"
    names = ("k2",)
    start = {"k2": 0.0}
    neutral = {"k2": 0.0}
    needs_position = True
    jit_force = staticmethod(_quadratic)
    jit_rate = staticmethod(_no_rate)

    def force(self, pos, vel, xi, s):
        return self.params["k2"] * pos * pos


class CubicSpring(Effect):
    """A symmetric cubic spring ``w = k3 y^3`` (Duffing): hardening for k3 > 0."""

    kind = "cubic_spring"
    place = "internal"
    names = ("k3",)
    start = {"k3": 0.0}
    neutral = {"k3": 0.0}
    needs_position = True
    jit_force = staticmethod(_cubic)
    jit_rate = staticmethod(_no_rate)

    def force(self, pos, vel, xi, s):
        return self.params["k3"] * pos * pos * pos


class CoulombFriction(Effect):
    """Dry friction ``w = fc sign(y')`` while sliding; at rest any force in ``[-fc, fc]``.

    Karnopp's stick-slip: the mass stops where its velocity reaches zero and stays stuck while
    the net force of everything else on it, ``|F|``, is at most ``fc``; it breaks away, in the
    direction of ``F``, where ``|F|`` exceeds ``fc``.  The simulator locates both events inside
    the substep.  The velocity equation must take the force (a mass, or a first-order part
    whose state is a velocity: ``y' + a0 y = b0 v - fc sign(y)``).
    """

    kind = "coulomb_friction"
    place = "internal"
    names = ("fc",)
    start = {"fc": 0.0}
    neutral = {"fc": 0.0}
    limits = {"fc": (0.0, math.inf)}
    switches = True
    sticks = True
    jit_force = staticmethod(_coulomb)
    jit_rate = staticmethod(_no_rate)

    def force(self, pos, vel, xi, s):
        return self.params["fc"] * s

    def hold_limit(self) -> float:
        return self.params["fc"]


class BoucWen(Effect):
    """Bouc-Wen hysteresis: a restoring force with memory, ``w = xi`` with

    ``xi' = alpha y' - beta (gamma |y'| |xi|^(nu-1) xi + delta y' |xi|^nu)``        (2)

    per unit mass.  The Bouc-Wen benchmark (Noel & Schoukens 2016) writes the physical form
    ``m y'' + c y' + k y + z = u`` with ``z' = A y' - B (G |y'| |z|^(nu-1) z + D y' |z|^nu)``
    (m = 2, c = 10, k = 5e4, A = 5e4, B = 1e3, G = 0.8, D = -1.1, nu = 1, 750 Hz); divided by
    ``m`` it is (1) with ``b0 = 1/m``, ``a1 = c/m``, ``a0 = k/m`` and (2) with ``xi = z/m``,
    ``alpha = A/m``, ``beta = B m^(nu-1)``, ``gamma = G``, ``delta = D`` (:meth:`from_physical`).
    Neutral: ``alpha = beta = 0`` (from ``xi = 0`` the state stays at zero; with ``beta = 0`` its
    linearization is not stiff either).
    """

    kind = "bouc_wen"
    place = "internal"
    names = ("alpha", "beta", "gamma", "delta", "nu")
    start = {"alpha": 2.5e4, "beta": 1e3, "gamma": 0.8, "delta": -1.1, "nu": 1.0}
    neutral = {"alpha": 0.0, "beta": 0.0, "gamma": 0.8, "delta": -1.1, "nu": 1.0}
    limits = {"nu": (0.5, 10.0)}
    memory = 1
    needs_position = True  # a restoring force: xi ~ alpha y at small amplitude
    switches = True  # |y'| bends where the velocity changes sign
    has_kinks = True  # |xi|^nu bends at xi = 0

    @classmethod
    def from_physical(cls, m: float, A: float, B: float, G: float, D: float,
                      nu: float = 1.0) -> BoucWen:
        """The per-unit-mass effect of the benchmark's physical parameters (docstring)."""
        return cls(alpha=A / m, beta=B * m ** (nu - 1.0), gamma=G, delta=D, nu=nu)

    def force(self, pos, vel, xi, s):
        return float(xi[0])

    def kinks(self, pos, vel, xi):
        return (float(xi[0]),)

    def rate(self, pos, vel, xi, s):
        p = self.params
        z = float(xi[0])
        zn = abs(z) ** p["nu"]
        sz = 0.0 if z == 0.0 else math.copysign(1.0, z)
        # |y'| = s y' with the direction s frozen between the velocity's zeros (an event)
        return np.array([p["alpha"] * vel - p["beta"] * zn * (p["gamma"] * s * vel * sz
                                                              + p["delta"] * vel)])


class SqrtOutflow(Effect):
    """Square-root (Torricelli) outflow of a store: ``w = k sqrt(max(h, 0))``.

    A tank draining through an opening loses water as ``a sqrt(2 g h)``.  On a chosen state
    (``state=i``, a level ``h``) the force enters the level's equation as ``- w``; with
    ``into=j`` the same flow enters level ``j``'s equation as ``+ w`` (it falls into the next
    tank).  The cascaded tanks (Schoukens & Noel 2017), with the levels in the units of the
    last tank (one coefficient per opening, as ``morbench.diagnosis.tanksim``)::

        h1' = b v - k1 sqrt(h1),   h2' = k1 sqrt(h1) - k2 sqrt(h2),   y = h2

    is ``LinearPart.stores(b, [0, 0])`` with ``SqrtOutflow(k=k1, state=0, into=1)`` and
    ``SqrtOutflow(k=k2, state=1)``.  Without ``state`` it acts on a first-order part's state
    (one tank, ``h' + a0 h = b0 v - k sqrt(h)``).  Smooth where the level is positive (its rate
    ``k / (2 sqrt(h))`` sets the substeps); a level at zero is held there by ``max(h, 0)``.
    Neutral: ``k = 0``.
    """

    kind = "sqrt_outflow"
    place = "internal"
    names = ("k",)
    start = {"k": 0.1}
    neutral = {"k": 0.0}
    limits = {"k": (0.0, math.inf)}

    def force(self, pos, vel, xi, s):
        return self.params["k"] * math.sqrt(vel) if vel > 0.0 else 0.0


class LevelCap(Effect):
    """A store that overflows: its level (``state=i``) is held at most at ``level``; above it
    the net inflow spills, a fraction ``share`` of it into the store ``into=j`` (the rest into
    the reservoir).

    The cascaded tanks (Schoukens & Noel 2017): on large inputs the upper tank fills up and
    overflows, part of the water falling into the lower tank; the lower tank overflows in turn
    (the measured level saturates).  With the square-root outflows (:class:`SqrtOutflow`)::

        h1' = b v - k1 sqrt(h1)                 (h1 < level1, or the net rate < 0)
        h1' = 0, spill s = b v - k1 sqrt(h1)    (h1 = level1 and s > 0)
        h2' = k1 sqrt(h1) - k2 sqrt(h2) + share s

    ``LevelCap(level=level1, share=share, state=0, into=1)`` and ``LevelCap(level=level2,
    state=1)``.  Not smooth: the simulator locates where the level is reached and where the
    net rate turns negative (events, :mod:`~morbench.diagnosis.lfr.clamps`).  List a cap that
    spills into a capped store before that store's cap.  Neutral: ``level = inf``.
    """

    kind = "level_cap"
    place = "internal"
    names = ("level", "share")
    start = {"level": 1.0, "share": 0.0}
    neutral = {"level": math.inf, "share": 0.0}
    limits = {"level": (-math.inf, math.inf), "share": (0.0, 1.0)}
    clamps = True

    def clamp_level(self) -> float:
        return self.params["level"]

    def clamp_share(self) -> float:
        return self.params["share"]
