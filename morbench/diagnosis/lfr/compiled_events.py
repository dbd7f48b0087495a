"""The compiled sweep with events: stick-slip and velocity zeros, without kinks.

The same steps as the engine's ``event_step``, ``motion_event`` and ``bisect``
(:mod:`~morbench.diagnosis.lfr.simulate`'s docstring: each substep with the direction ``s``
frozen, ETDRK4 for a whole substep, classical RK4 partial steps from its start for the events,
bisection to 1e-13 of the substep, Karnopp's rule at rest), over flat arrays, with the effects'
compiled pieces chained by :func:`~morbench.diagnosis.lfr.compiled.right_hand_side`.  Effects
with kinks away from the velocity zeros (Bouc-Wen's ``xi = 0``) are not taken here.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from .compiled import etd_step, inline

__all__ = ["sweep_events"]

SCAN = 16
MAX_EVENTS = 8


@inline
def _f(rhs, Ls, bs, mode, Z, v, s, P, idx, lay, out):
    """``L Z + b v + N(Z, s)`` into ``out`` (``mode``: 0 stuck, 1 sliding)."""
    k = Z.size
    row, ip, iv = lay[1], lay[2], lay[3]
    for i in range(k):
        acc = bs[mode, i] * v
        for j in range(k):
            acc += Ls[mode, i, j] * Z[j]
        out[i] = acc
    pos = Z[ip] if ip >= 0 else 0.0
    w = rhs(pos, Z[iv], Z, s, P, idx, out, False)  # the rates into out[n:] (L, b zero there)
    if not (s == 0.0 and lay[4] != 0):
        out[row] -= w


@njit
def _rk4(rhs, Ls, bs, X, v0, rate, t, s, P, idx, lay):
    """A classical RK4 step of length ``t`` from ``X`` (the engine's ``rk4``)."""
    k = X.size
    mode = 0 if s == 0.0 else 1
    k1, k2, k3, k4, Z = np.empty(k), np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    _f(rhs, Ls, bs, mode, X, v0, s, P, idx, lay, k1)
    for i in range(k):
        Z[i] = X[i] + 0.5 * t * k1[i]
    _f(rhs, Ls, bs, mode, Z, v0 + rate * (0.5 * t), s, P, idx, lay, k2)
    for i in range(k):
        Z[i] = X[i] + 0.5 * t * k2[i]
    _f(rhs, Ls, bs, mode, Z, v0 + rate * (0.5 * t), s, P, idx, lay, k3)
    for i in range(k):
        Z[i] = X[i] + t * k3[i]
    _f(rhs, Ls, bs, mode, Z, v0 + rate * t, s, P, idx, lay, k4)
    for i in range(k):
        Z[i] = X[i] + t / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return Z


@njit
def _net_force(rhs, Ls, bs, X, v, P, idx, lay):
    """The net force on the mass at rest from everything but the sticking forces."""
    row, ip = lay[1], lay[2]
    acc = 0.0
    for j in range(X.size):
        acc += Ls[1, row, j] * X[j]
    nz = np.zeros(X.size)
    pos = X[ip] if ip >= 0 else 0.0
    return acc + bs[1, row] * v - rhs(pos, 0.0, X, 0.0, P, idx, nz, True)


@njit
def _from_rest(rhs, Ls, bs, X, v, P, idx, lay, limit):
    """Karnopp: the direction the mass slides from rest, or 0 (it sticks)."""
    F = _net_force(rhs, Ls, bs, X, v, P, idx, lay)
    if lay[4] == 0:
        return -1.0 if F < 0 else 1.0
    return math.copysign(1.0, F) if abs(F) > limit else 0.0


@njit
def _hit(rhs, Ls, bs, Z, v, s, P, idx, lay, limit):
    """The event's condition at ``Z``: broke away (stuck) or the velocity crossed zero."""
    if s == 0.0:
        return abs(_net_force(rhs, Ls, bs, Z, v, P, idx, lay)) > limit
    return Z[lay[3]] * s < 0.0


@njit
def _bisect(rhs, Ls, bs, X, vs, rate, s, lo, hi, P, idx, lay, limit):
    """The first time in ``(lo, hi]`` at which :func:`_hit` holds, to 1e-13 of the step."""
    span = hi
    while hi - lo > 1e-13 * span:
        mid = 0.5 * (lo + hi)
        Z = _rk4(rhs, Ls, bs, X, vs, rate, mid, s, P, idx, lay)
        if _hit(rhs, Ls, bs, Z, vs + rate * mid, s, P, idx, lay, limit):
            hi = mid
        else:
            lo = mid
    return hi


@njit
def _motion_event(rhs, Ls, bs, X, Xn, vs, rate, rem, s, P, idx, lay, limit, d):
    """The engine's ``motion_event``; -1.0 for no event (``d``: scratch of the state's
    size)."""
    if s == 0.0:
        if _hit(rhs, Ls, bs, Xn, vs + rate * rem, s, P, idx, lay, limit):
            return _bisect(rhs, Ls, bs, X, vs, rate, s, 0.0, rem, P, idx, lay, limit)
        return -1.0
    iv = lay[3]
    if Xn[iv] * s < 0.0:
        return _bisect(rhs, Ls, bs, X, vs, rate, s, 0.0, rem, P, idx, lay, limit)
    _f(rhs, Ls, bs, 1, X, vs, s, P, idx, lay, d)
    acc = abs(d[iv])
    if min(X[iv] * s, Xn[iv] * s) >= acc * rem:
        return -1.0
    for i in range(1, SCAN):
        Z = _rk4(rhs, Ls, bs, X, vs, rate, rem * i / SCAN, s, P, idx, lay)
        if Z[iv] * s < 0.0:
            hi = rem * i / SCAN
            return _bisect(rhs, Ls, bs, X, vs, rate, s, hi - rem / SCAN, hi, P, idx, lay,
                           limit)
    return -1.0


@njit
def _event_step(rhs, Ls, bs, W, C, V, w, v0, rate, h, s, P, idx, lay, limit):
    """One substep with events from ``W[0]`` into ``W[0]``; returns the new ``s``."""
    k = W.shape[1]
    iv = lay[3]
    rem, vs, full = h, v0, True
    X = W[0].copy()
    for _ in range(MAX_EVENTS):
        if rem <= 1e-15 * h:
            break
        if s == 0.0:
            s = _from_rest(rhs, Ls, bs, X, vs, P, idx, lay, limit)
            if s != 0.0:
                continue
        if full:
            for i in range(k):
                W[0, i] = X[i]
            etd_step(rhs, W, vs, rate * rem, C, V, 2 * w + (0 if s == 0.0 else 1), s, P, idx,
                     lay)
            step = W[10]
        else:
            step = _rk4(rhs, Ls, bs, X, vs, rate, rem, s, P, idx, lay)
        full = False
        hit = _motion_event(rhs, Ls, bs, X, step, vs, rate, rem, s, P, idx, lay, limit, W[9])
        if hit < 0.0:
            for i in range(k):
                W[0, i] = step[i]
            return s
        X = _rk4(rhs, Ls, bs, X, vs, rate, hit, s, P, idx, lay)
        vs += rate * hit
        rem -= hit
        if s != 0.0:
            X[iv] = 0.0
            s = _from_rest(rhs, Ls, bs, X, vs, P, idx, lay, limit)
        else:
            s = math.copysign(1.0, _net_force(rhs, Ls, bs, X, vs, P, idx, lay))
    for i in range(k):
        W[0, i] = X[i]
    return s


@njit
def sweep_events(rhs, P, idx, lay, Ls, bs, limit, C, V, which, ns, hs, va, vb, sample, X0,
                 N, s):
    """Every knot interval in ``ns[q]`` substeps of length ``hs[q]`` with events (``C[2 w +
    mode]``: the ETDRK4 matrices of interval length class ``w`` stuck / sliding); the states
    at the samples (the engine's ``sweep_python`` for models without kinks)."""
    k = X0.size
    out = np.full((N, k), np.nan)
    W = np.zeros((11, k))
    for i in range(k):
        W[0, i] = X0[i]
        out[0, i] = X0[i]
    for q in range(ns.size):
        h = hs[q]
        dv = (vb[q] - va[q]) / ns[q]
        for j in range(ns[q]):
            v0 = va[q] + dv * j
            s = _event_step(rhs, Ls, bs, W, C, V, which[q], v0, dv / h, h, s, P, idx, lay,
                            limit)
        for i in range(k):
            if not abs(W[0, i]) < 1e150:
                return out
        if sample[q] >= 0:
            for i in range(k):
                out[sample[q], i] = W[0, i]
    return out

