"""Coulomb plus viscous friction in a second-order mechanical model.

``y'' + a1 y' + a0 y + rho(y) + fc sign(y') = b0 v(t)``: ``a1 y'`` is the viscous part (already
in the linear model), ``fc sign(y')`` the Coulomb (dry) part, a force of constant size against
the motion (per unit mass, in the units of ``b0 u``).  The mass sticks when its velocity reaches
zero while the net spring and input force is at most ``fc`` (stick-slip), and breaks away when
it exceeds it (Karnopp).  The simulator integrates it event-aware, without smoothing: every
velocity sign change and every break-away is located inside the substep
(:mod:`morbench.diagnosis.stickslip`), within 1e-6 of the output peak of solve_ivp with the
same events.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from .base import Effect, mechanical

__all__ = ["CoulombFriction"]


class CoulombFriction(Effect):
    """Coulomb (dry) friction ``fc sign(y')`` beside the linear model's viscous damping.

    Applies to a second-order mechanical model only (a restoring-force structure: the force
    acts on the velocity); combines with a spring, an actuator lag, a parallel mode, a sensor
    lag and the input path (:func:`~morbench.diagnosis.simulate.friction_response`).

    Evidence: the residual correlates with the linear model's response to sign(y'), y' the
    measured output's smoothed derivative; the coefficient gives the starting fc.
    """

    kind = "coulomb_friction"
    summary = "Coulomb plus viscous friction: y'' + a1 y' + a0 y + fc sign(y') = b0 u"
    place = "restoring"
    rank = 2
    names = ("fc",)
    nl = ("fc",)
    units = {"fc": "force per unit mass (units of b0 u)"}

    def check(self) -> None:
        if self.params["fc"] < 0:
            raise MorbenchError("effect 'coulomb_friction' parameter 'fc' must be >= 0")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.0, math.inf)

    @classmethod
    def applies(cls, model):
        return mechanical(model)

    @classmethod
    def signature(cls, ev: Any):
        k = 2  # a 5-sample moving average before the derivative (noise)
        y = np.convolve(ev.y, np.ones(2 * k + 1) / (2 * k + 1), mode="same")
        return ev.filt(np.sign(np.gradient(y, ev.dt)))

    @classmethod
    def screen(cls, ev: Any, model):
        """Fitted by the default ranking only where the residual points to a force in
        sign(y') more than to any other signature (:meth:`~morbench.diagnosis.rank.
        Evidence.points_to`)."""
        return ev.points_to(cls)

    @classmethod
    def evidence(cls, ev: Any):
        r, c = ev.corr(cls.signature(ev))
        fc = max(0.0, -c * float(ev.lin.num[-1]))
        text = (f"residual correlates with the filtered sign of the output's velocity "
                f"(r = {r:.2f}): a Coulomb friction force of about {fc:.3g}")
        return text, [{cls.kind: {"fc": v}} for v in (fc, 0.5 * fc, 2 * fc, 0.0)]

    def coulomb(self) -> float:
        return self.params["fc"]
