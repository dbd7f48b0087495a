"""The input as a piecewise-linear signal in time, over knot intervals.

An input-side effect that acts in time (a dead time, a play with memory:
:attr:`~morbench.diagnosis.lfr.effect.Effect.acts_in_time`) cannot be written as a static map
of the samples.  The model then carries the whole input path as knot intervals: knot times
``t`` (``K + 1`` increasing values, in samples) and, per interval, the values ``va`` at its
start and ``vb`` at its end; inside an interval the signal is linear, at a knot it may jump
(ZOH).  The held input is such a signal (ZOH: ``va = vb = u[k]``; FOH: ``va = u[k]``,
``vb = u[k + 1]``); a piecewise-linear static map keeps it one after its breakpoints are made
knots (:func:`through_map`); a delay shifts the knots (:func:`shift`); a play adds a knot where
contact is taken up.  The simulator integrates the linear part exactly over each interval.

Before the record the input is zero (the core's convention for a delayed input,
:func:`~morbench.core.outputerror.simulate.hold_taps`: ``u[k] = 0`` for ``k < 0``); the knots
start one sample before the record, ``t = -1``, where the held zero ends (FOH: the ramp from
zero to ``u[0]``), and end one sample after it (the last sample held), so that the value at
every sample is defined (:func:`held`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SNAP", "crop", "held", "refine", "shift", "through_map", "value_at"]

SNAP = 1e-9  #: knots closer than this (in samples) are one knot


def held(u: np.ndarray, hold: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The held input from ``t = -1`` (a zero sample before the record) to ``t = N`` (the last
    sample held one more interval) as knot intervals."""
    u = np.asarray(u, dtype=float)
    uu = np.r_[0.0, u, u[-1]]
    t = np.arange(-1.0, u.size + 1.0)
    if hold == "zoh":
        return t, uu[:-1].copy(), uu[:-1].copy()
    return t, uu[:-1].copy(), uu[1:].copy()


def value_at(t: np.ndarray, va: np.ndarray, vb: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The signal at the times ``s`` (right-continuous: at a knot, the value starting there;
    at or past the last knot, the last end value)."""
    s = np.asarray(s, dtype=float)
    i = np.clip(np.searchsorted(t, s + SNAP, side="right") - 1, 0, va.size - 1)
    frac = np.clip((s - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    out = va[i] + frac * (vb[i] - va[i])
    return np.where(s >= t[-1] - SNAP, vb[-1], out)


def refine(t: np.ndarray, va: np.ndarray, vb: np.ndarray,
           cuts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same signal with knots added at ``cuts`` (those inside the range and not within
    :data:`SNAP` of a knot)."""
    c = np.asarray(cuts, dtype=float).reshape(-1)
    c = c[(c > t[0] + SNAP) & (c < t[-1] - SNAP)]
    if c.size:
        j = np.clip(np.searchsorted(t, c), 1, t.size - 1)
        near = np.minimum(np.abs(c - t[j - 1]), np.abs(t[j] - c)) < SNAP
        c = np.unique(c[~near])
        if c.size > 1:  # cuts closer than SNAP to each other are one cut
            c = c[np.r_[True, np.diff(c) >= SNAP]]
    if c.size == 0:
        return t, va, vb
    tn = np.unique(np.r_[t, c])
    i = np.clip(np.searchsorted(t, tn[:-1], side="right") - 1, 0, va.size - 1)
    span = t[i + 1] - t[i]
    fa = (tn[:-1] - t[i]) / span
    fb = (tn[1:] - t[i]) / span
    d = vb[i] - va[i]
    return tn, va[i] + fa * d, va[i] + fb * d


def through_map(effect, t: np.ndarray, va: np.ndarray,
                vb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A static (piecewise-linear) map of the signal: knots where a piece crosses one of the
    map's breakpoints, then the map at both ends of every interval (exact for a map linear
    between its breakpoints)."""
    bps = np.asarray(effect.breakpoints(), dtype=float)
    if bps.size:
        a, b = va[:, None], vb[:, None]
        cross = (a - bps[None, :]) * (b - bps[None, :]) < 0.0
        q, j = np.nonzero(cross)
        if q.size:
            th = (bps[j] - va[q]) / (vb[q] - va[q])
            t, va, vb = refine(t, va, vb, t[q] + th * (t[q + 1] - t[q]))
    return t, np.asarray(effect.map(va), dtype=float), np.asarray(effect.map(vb), dtype=float)


def shift(t: np.ndarray, va: np.ndarray, vb: np.ndarray,
          d: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The signal delayed by ``d`` samples over the same range; before its start it keeps its
    first value (the held zero before the record, through the maps before the delay)."""
    if abs(d - round(d)) < SNAP:
        d = float(round(d))
    if d <= 0.0:
        return t, va, vb
    end = t[-1]
    ts = np.r_[t[0], t + d]
    a = np.r_[va[0], va]
    b = np.r_[va[0], vb]
    ts, a, b = refine(ts, a, b, np.r_[end, np.arange(np.ceil(t[0]), np.floor(end) + 1.0)])
    return crop(ts, a, b, t[0], end)


def crop(t: np.ndarray, va: np.ndarray, vb: np.ndarray, lo: float,
         hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The signal between the times ``lo`` and ``hi`` (made knots)."""
    t, va, vb = refine(t, va, vb, [lo, hi])
    keep = (t[:-1] >= lo - SNAP) & (t[1:] <= hi + SNAP)
    first = int(np.flatnonzero(keep)[0])
    last = int(np.flatnonzero(keep)[-1])
    return t[first:last + 2], va[first:last + 1], vb[first:last + 1]
