"""Overflow of a chain of storages: a store holds at most its height (the cascaded tanks).

On large inputs the upper tank of the cascaded-tanks benchmark fills up and overflows; part of
the spilled water falls into the lower tank, the rest into the reservoir, and the lower tank
overflows in turn (its measured level saturates) (Schoukens & Noel 2017; the benchmark's
description).  In the square-root cascade (:mod:`~morbench.diagnosis.effects.sqrt_outflow`):
store 1 holds at most ``level1``; above it the net inflow ``b u - k1 sqrt(level1)`` spills, a
fraction ``share`` of it into store 2; the last store holds at most ``level2`` (its outflow
to the reservoir is what the sensor no longer sees).  Simulated by
:mod:`morbench.diagnosis.tanksim` (the caps enforced after every Runge-Kutta substep).

Evidence: the square-root model's residual concentrated where the levels are high (the
error's share in the samples where the simulated upper level is in its top fifth, or the
output near its maximum).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from ..tanksim import fitted_levels
from .base import Effect

__all__ = ["Overflow"]


class Overflow(Effect):
    """A level cap on the first and the last store of a square-root cascade (module
    docstring).  Applies only beside ``sqrt_outflow``."""

    kind = "overflow"
    summary = "overflow: store 1 capped at level1 (a share spills into store 2), store n at level2"
    place = "restoring"
    rank = 6
    names = ("level1", "share", "level2")
    nl = ("level1", "share", "level2")
    log_params = ("level1", "level2")
    defaults = {"share": 0.5}
    units = {"level1": "output units", "share": "fraction", "level2": "output units"}

    def check(self) -> None:
        if self.params["level1"] <= 0 or self.params["level2"] <= 0:
            raise MorbenchError("effect 'overflow' levels must be > 0")
        if not 0.0 <= self.params["share"] <= 1.0:
            raise MorbenchError("effect 'overflow' parameter 'share' must be in [0, 1]")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.0, 1.0) if name == "share" else (-math.inf, math.inf)

    @classmethod
    def applies(cls, model):
        if "sqrt_outflow" not in model.kinds:
            return "caps the levels of a square-root cascade: add sqrt_outflow first"
        return None

    @staticmethod
    def _levels(ev: Any) -> np.ndarray | None:
        return fitted_levels(ev.refit)

    @classmethod
    def signature(cls, ev: Any):
        X = cls._levels(ev)
        if X is None:
            return None
        hi1 = X[:, 0] >= np.quantile(X[:, 0], 0.8)
        hi2 = ev.y >= np.max(ev.y) - 0.02 * np.ptp(ev.y)
        return np.column_stack([hi1.astype(float), hi2.astype(float)])

    @classmethod
    def screen(cls, ev: Any, model):
        return None  # one candidate beside the square-root cascade: always fitted

    @classmethod
    def evidence(cls, ev: Any):
        X = cls._levels(ev)
        e2 = ev.e**2
        top = ev.y >= np.max(ev.y) - 0.02 * np.ptp(ev.y)
        share_top = float(e2[top].sum() / max(e2.sum(), 1e-300))
        text = (f"{100 * share_top:.0f} % of the residual's energy lies in the "
                f"{100 * top.mean():.0f} % of samples where the output is at its maximum")
        if X is None:
            return text, [{cls.kind: {"level1": 1.0, "share": 0.5, "level2": 1.0}}]
        off = ev.refit.model.effect("sqrt_outflow").params["zero"]
        # the lower cap a little under the highest output: a cap has a gradient only where
        # it is reached
        l2 = max(float(np.max(ev.y)) - off - 0.01 * float(np.ptp(ev.y)), 1e-6)
        starts = [{cls.kind: {"level1": float(np.quantile(X[:, 0], q)), "share": s,
                              "level2": l2}} for q in (0.95, 0.85, 0.7) for s in (0.5, 0.2)]
        hi = X[:, 0] >= np.quantile(X[:, 0], 0.85)
        text += (f"; {100 * float(e2[hi].sum() / max(e2.sum(), 1e-300)):.0f} % where the upper "
                 "store is in its top 15 %")
        return text, starts
