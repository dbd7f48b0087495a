"""Clamps: states held at most at a level, with the events where they reach it and leave it.

An internal effect that :attr:`~morbench.diagnosis.lfr.effect.Effect.clamps` acts on a chosen
state ``x_i`` (a tank's level): ``x_i <= level``.  Below the level it does nothing.  Where
``x_i`` reaches the level (an event, located by bisection) and its net rate ``r_i`` (of
everything else) is positive, the state is *clamped*: its rate is zero and the excess ``r_i``
spills, a share of it into state ``x_j`` (``into=j``; the rest leaves the model).  It is
released (an event) where ``r_i`` turns negative.  While a set of clamps is on, the model is
``X' = L_c X + b_c v + N_c(X)`` with, for each clamp on in list order, row ``j`` plus
``share`` times row ``i``, then row ``i`` zero, in ``L``, ``b`` and ``N`` alike (a clamp that
spills into a clamped state is listed first): the simulator's ETDRK4 runs on that operator, so
the clamped flow is as exact as the free one.  The cascaded tanks' overflow (Schoukens & Noel
2017): the upper tank spills, part of it into the lower one; the lower tank's measured level
saturates.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import brentq

__all__ = ["Clamps", "MAX_CLAMP_EVENTS"]

MAX_CLAMP_EVENTS = 8  #: clamp events handled inside one substep (a guard against chattering)


class Clamps:
    """The clamps of one engine (``eng``: the simulator's engine, whose ``etd``, ``rk4``,
    ``bisect``, ``N`` and ``operator`` take a mode ``key``, a tuple of booleans: clamp on)."""

    def __init__(self, eng: Any, caps: list[tuple[int, int | None, float, float]]) -> None:
        self.eng = eng
        self.caps = caps  # (state, into or None, share, level) per clamp

    def apply(self, M: np.ndarray, key: tuple[bool, ...]) -> np.ndarray:
        """The rows of ``M`` (a matrix or a vector) under the clamps on in ``key``."""
        M = M.copy()
        for (i, j, share, _), on in zip(self.caps, key, strict=True):
            if on:
                if j is not None:
                    M[j] = M[j] + share * M[i]
                M[i] = 0.0 * M[i]
        return M

    def net_rate(self, X: np.ndarray, v: float, key: tuple[bool, ...], c: int) -> float:
        """The rate of clamp ``c``'s state with that clamp free (the other clamps as in
        ``key``)."""
        free = key[:c] + (False,) + key[c + 1:]
        L, b = self.eng.operator(free)
        i = self.caps[c][0]
        return float(L[i] @ X + b[i] * v + self.eng.N(X, 1.0, free)[i])

    def start(self, X: np.ndarray, v: float) -> tuple[np.ndarray, tuple[bool, ...]]:
        """The state at the first sample held at the levels, and the clamps on there."""
        X = X.copy()
        key = tuple(False for _ in self.caps)
        for c, (i, _, _, level) in enumerate(self.caps):
            if X[i] >= level:
                X[i] = level
                on = self.net_rate(X, v, key, c) > 0.0
                key = key[:c] + (on,) + key[c + 1:]
        return X, key

    def step(self, X: np.ndarray, v0: float, rate: float, h: float,
             key: tuple[bool, ...]) -> tuple[np.ndarray, tuple[bool, ...]]:
        """One substep of length ``h`` with the clamps' events; returns ``(X, key)``."""
        eng = self.eng
        rem, vs, full = h, v0, True
        for _ in range(MAX_CLAMP_EVENTS):
            if rem <= 1e-15 * h:
                break
            Xn = eng.etd(X, vs, rate * rem, rem, 1.0, key) if full else \
                eng.rk4(X, vs, rate, rem, 1.0, key)
            full = False
            hit = self.first_event(X, Xn, vs, rate, rem, key)
            if hit is None:
                return Xn, key
            t, c = hit
            X = eng.rk4(X, vs, rate, t, 1.0, key)
            vs += rate * t
            rem -= t
            i, _, _, level = self.caps[c]
            if key[c]:  # released: the net rate turned negative
                key = key[:c] + (False,) + key[c + 1:]
            else:  # reached the level: clamped if it keeps rising
                X[i] = level
                key = key[:c] + (self.net_rate(X, vs, key, c) > 0.0,) + key[c + 1:]
        return X, key

    def first_event(self, X, Xn, vs, rate, rem, key) -> tuple[float, int] | None:
        """The first clamp event inside the step ``X -> Xn`` (its time and clamp), or None:
        where ``x_i - level`` turns positive (a free clamp) or the net rate negative (one on),
        located by ``brentq`` on RK4 partial steps to 1e-13 of the step."""
        best = None
        for c, ((i, _, _, level), on) in enumerate(zip(self.caps, key, strict=True)):
            if on:
                def g(Z, t, c=c):
                    return -self.net_rate(Z, vs + rate * t, key, c)
            else:
                def g(Z, t, i=i, level=level):
                    return Z[i] - level
            if g(Xn, rem) <= 0.0:
                continue
            if g(X, 0.0) < 0.0:
                t = brentq(lambda t, g=g: g(self.eng.rk4(X, vs, rate, t, 1.0, key), t), 0.0,
                           rem, xtol=1e-13 * rem, rtol=4 * np.finfo(float).eps)
            else:  # at the level already (a touch): the first time past it, by bisection
                t = self.eng.bisect(X, vs, rate, 1.0, 0.0, rem,
                                    lambda Z, t, g=g: g(Z, t) > 0.0, key)
            if best is None or t < best[0]:
                best = (t, c)
        return best
