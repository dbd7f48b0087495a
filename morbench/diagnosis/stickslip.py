"""Event-aware Runge-Kutta 4 for a mechanical model with Coulomb friction (stick-slip).

``y'' = v(t) - a0 y - a1 y' - rho(y) - fc sign(y')`` with ``rho(y) = r2 y^2 + r3 y^3`` and the
input force ``v`` linear (FOH) or constant (ZOH) inside each knot interval.  The right-hand side
jumps where the velocity changes sign, so a fixed-step integration across the switch would lose
its order.  This one is *event-aware*, no smoothing: each substep is taken with the friction's
sign frozen; when the velocity changes sign inside it (checked at the end and, when the
velocity is small against the acceleration, at :data:`SCAN` points inside), the crossing time
is found by bisection on the Runge-Kutta step length (to 1e-13 of the substep), the state is
set there with zero velocity, and the motion continues from it:

- sliding again, with the new sign, when the net static force ``F = v - a0 y - rho(y)`` exceeds
  the friction level ``|F| > fc`` (Karnopp's rule);
- stuck (``y' = 0``, ``y`` held) otherwise, until ``|F(t)|`` reaches ``fc``, a time solved
  exactly because ``F`` is linear in t inside the interval while the position is held.

The sampled output matches ``solve_ivp`` (DOP853, rtol 1e-10, with the same events) within
1e-6 of its peak under ZOH and FOH (tests/diagnosis/test_diag_friction.py).  The loop is
compiled by numba when it is installed (:mod:`~morbench.diagnosis.jit`).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import njit

__all__ = ["rk4_friction", "rk4_friction_chain"]

#: points at which a substep is checked for a velocity dipping through zero and back
SCAN = 16


def rk4_friction(A, b, rho, fc: float, knots, va, vb, dt: float, m: int, x0, N: int
                 ) -> np.ndarray:
    """States (position, velocity) at the samples; ``A`` is ``[[0, 1], [-a0, -a1]]``,
    ``b = (0, 1)`` (the mechanical realization); other arguments as in ``simulate._rk4``."""
    a0, a1 = -float(A[1][0]), -float(A[1][1])
    r2, r3 = (float(v) for v in rho)
    b2 = float(b[1])
    fc = abs(float(fc))
    x1, x2 = (float(v) for v in x0)
    X = np.full((N, 2), np.nan)
    X[0] = (x1, x2)
    kn = np.ascontiguousarray(knots, dtype=float)
    lengths = np.diff(kn)
    steps = np.maximum(1, np.ceil(lengths * m - 1e-9)).astype(np.int64)
    return _friction_kernel(a0, a1, r2, r3, b2, fc, kn, np.ascontiguousarray(va, dtype=float),
                            np.ascontiguousarray(vb, dtype=float), lengths, steps, float(dt),
                            x1, x2, X)


@njit
def _friction_kernel(a0, a1, r2, r3, b2, fc, kn, val, vbl, ln, steps, dt, x1, x2, X
                     ):  # pragma: no cover - compiled; the body of rk4_friction
    """:func:`rk4_friction`'s loop (numba-compiled, :mod:`~morbench.diagnosis.jit`): the
    states at the samples written into ``X``, returned.
    Kept whole (over 80 lines): a compiled kernel's one loop; split, it would rest on numba inlining
    the pieces (not measured yet).
    """
    def static(y, v):  # the net force on the mass at rest
        return b2 * v - a0 * y - (r2 + r3 * y) * y * y

    def step(y1, y2, v0, dv, h, s):  # one RK4 step, friction sign frozen at s; input v0 + dv*t/h
        def f(z1, z2, v):
            return z2, b2 * v - a0 * z1 - a1 * z2 - (r2 + r3 * z1) * z1 * z1 - fc * s
        k11, k12 = f(y1, y2, v0)
        k21, k22 = f(y1 + 0.5 * h * k11, y2 + 0.5 * h * k12, v0 + 0.5 * dv)
        k31, k32 = f(y1 + 0.5 * h * k21, y2 + 0.5 * h * k22, v0 + 0.5 * dv)
        k41, k42 = f(y1 + h * k31, y2 + h * k32, v0 + dv)
        return (y1 + h / 6.0 * (k11 + 2 * k21 + 2 * k31 + k41),
                y2 + h / 6.0 * (k12 + 2 * k22 + 2 * k32 + k42))

    def mode(y, v_now, slope):  # sign of motion from rest (0: stays stuck)
        F = static(y, v_now)
        if abs(F) > fc:
            return 1.0 if F > 0 else -1.0
        if abs(F) == fc and slope * F > 0:
            return 1.0 if F > 0 else -1.0
        return 0.0

    s = 0.0 if x2 == 0.0 else (1.0 if x2 > 0 else -1.0)
    if s == 0.0:
        s = mode(x1, val[0] if val.size else 0.0, 0.0)
    for q in range(ln.size):
        ns = steps[q]
        H = ln[q] * dt / ns
        dvs = (vbl[q] - val[q]) / ns  # input change per substep
        for j in range(ns):
            v0 = val[q] + dvs * j
            rem = H  # time left in this substep
            vs = v0
            rate = dvs / H  # input change per second
            guard = 0
            while rem > 1e-15 * H and guard < 8:
                guard += 1
                if s == 0.0:  # stuck: find where |F| reaches fc (F linear in t)
                    F0 = static(x1, vs)
                    if abs(F0) > fc:  # the input stepped past the friction level
                        s = 1.0 if F0 > 0 else -1.0
                        continue
                    dF = b2 * rate
                    t_hit = np.inf  # never, while the input's rate is zero
                    if dF > 0:
                        t_hit = (fc - F0) / dF
                    elif dF < 0:
                        t_hit = (-fc - F0) / dF
                    if t_hit >= rem:
                        vs += rate * rem
                        rem = 0.0
                        break
                    t_hit = max(t_hit, 0.0)
                    vs += rate * t_hit
                    rem -= t_hit
                    s = 1.0 if dF > 0 else -1.0
                    continue
                n1, n2 = step(x1, x2, vs, rate * rem, rem, s)
                lo, hi = 0.0, rem
                if n2 * s >= 0.0:  # the velocity may still dip through zero and back
                    acc = abs(b2 * vs - a0 * x1 - a1 * x2 - (r2 + r3 * x1) * x1 * x1) + fc
                    if min(x2 * s, n2 * s) < acc * rem:
                        for i in range(1, SCAN):
                            if step(x1, x2, vs, rate * rem * i / SCAN, rem * i / SCAN,
                                    s)[1] * s < 0.0:
                                lo, hi = rem * (i - 1) / SCAN, rem * i / SCAN
                                break
                    if hi == rem:
                        x1, x2 = n1, n2
                        vs += rate * rem
                        rem = 0.0
                        break
                # the velocity changes sign inside [lo, hi]: bisect the step length
                while hi - lo > 1e-13 * H:
                    mid = 0.5 * (lo + hi)
                    if step(x1, x2, vs, rate * mid, mid, s)[1] * s >= 0.0:
                        lo = mid
                    else:
                        hi = mid
                x1 = step(x1, x2, vs, rate * hi, hi, s)[0]
                x2 = 0.0
                vs += rate * hi
                rem -= hi
                s = mode(x1, vs, rate)
            if not (-1e150 < x1 < 1e150 and -1e150 < x2 < 1e150):
                return X
        t_end = kn[q + 1]
        r = round(t_end)
        if abs(t_end - r) < 1e-9:
            X[int(r), 0] = x1
            X[int(r), 1] = x2
    return X


# --- the mechanical chain: actuator lag -> mass with friction -> sensor lag --------
# Plain scalar functions (no closures, no lists) so that a compiler (numba) can take them as
# they are.  The lag's force is exact inside a substep (the input is linear there), the sensor
# is a passive state integrated with the mass; a parallel mode is linear and driven by the input
# only, so it is superposed outside (:func:`morbench.diagnosis.simulate.friction_response`).


@njit
def _lag_force(W: float, V: float, R: float, p: float, t: float) -> float:
    """The actuator lag's output ``w(t)`` for ``w' = p (v - w)``, ``w(0) = W`` and the input
    ``v = V + R t`` (exact); ``p = 0``: no lag, ``w = v``."""
    if p == 0.0:
        return V + R * t
    return V + R * t - R / p + (W - V + R / p) * math.exp(-p * t)


@njit
def _chain_f(y: float, v: float, ys: float, F: float, a0: float, a1: float, r2: float,
             r3: float, fc: float, s: float, ps: float) -> tuple[float, float, float]:
    """(y', v', ys') with the friction sign frozen at ``s`` (0: stuck) and the force ``F``."""
    dys = ps * (y - ys)
    if s == 0.0:
        return 0.0, 0.0, dys
    return v, F - a0 * y - a1 * v - (r2 + r3 * y) * y * y - fc * s, dys


@njit
def _chain_step(y: float, v: float, ys: float, W: float, V: float, R: float, h: float,
                s: float, b0: float, p: float, a0: float, a1: float, r2: float, r3: float,
                fc: float, ps: float) -> tuple[float, float, float, float]:
    """One RK4 step of length ``h`` (the input ``V + R t``), the lag's state exact."""
    F0 = b0 * _lag_force(W, V, R, p, 0.0)
    Fm = b0 * _lag_force(W, V, R, p, 0.5 * h)
    F1 = b0 * _lag_force(W, V, R, p, h)
    k1 = _chain_f(y, v, ys, F0, a0, a1, r2, r3, fc, s, ps)
    k2 = _chain_f(y + 0.5 * h * k1[0], v + 0.5 * h * k1[1], ys + 0.5 * h * k1[2], Fm,
                  a0, a1, r2, r3, fc, s, ps)
    k3 = _chain_f(y + 0.5 * h * k2[0], v + 0.5 * h * k2[1], ys + 0.5 * h * k2[2], Fm,
                  a0, a1, r2, r3, fc, s, ps)
    k4 = _chain_f(y + h * k3[0], v + h * k3[1], ys + h * k3[2], F1, a0, a1, r2, r3, fc, s, ps)
    h6 = h / 6.0
    return (y + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            v + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            ys + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            _lag_force(W, V, R, p, h))


@njit
def _static_force(y: float, F: float, a0: float, r2: float, r3: float) -> float:
    """The net force on the mass at rest: input force minus the spring's."""
    return F - a0 * y - (r2 + r3 * y) * y * y


@njit
def _from_rest(y: float, W: float, V: float, R: float, b0: float, p: float, a0: float,
               r2: float, r3: float, fc: float) -> float:
    """Sign of the motion from rest at the interval's start (0: stays stuck; Karnopp)."""
    F = _static_force(y, b0 * _lag_force(W, V, R, p, 0.0), a0, r2, r3)
    if abs(F) > fc:
        return 1.0 if F > 0 else -1.0
    slope = b0 * (p * (V - W) if p != 0.0 else R)  # dF/dt while the mass is held
    if abs(F) == fc and slope * F > 0:
        return 1.0 if F > 0 else -1.0
    return 0.0


@njit
def rk4_friction_chain(a0: float, a1: float, b0: float, r2: float, r3: float, fc: float,
                       lag_pole: float, sensor_pole: float, knots: np.ndarray,
                       va: np.ndarray, vb: np.ndarray, dt: float, m: int, x0: np.ndarray,
                       N: int) -> np.ndarray:
    """Stick-slip integration of ``y'' + a1 y' + a0 y + r2 y^2 + r3 y^3 + fc sign(y') = b0 w``
    with ``w`` the input behind an actuator lag (``w' = p (v - w)``, ``lag_pole = 0``: none,
    ``w = v``) and a sensor lag on the position (``ys' = ps (y - ys)``, ``sensor_pole = 0``: none).

    ``va, vb``: the (mapped, delayed) input at the start and end of each knot interval (linear
    inside it); ``m`` substeps per sample; ``x0 = (y, y', ys, w)``.  Returns the states
    ``(y, y', ys, w)`` at the samples (N x 4; NaN after a divergence).

    The event logic is :func:`rk4_friction`'s: each substep with the friction's sign frozen; a
    velocity sign change inside it (checked at its end and at :data:`SCAN` points when the
    velocity is small against the acceleration) is located by bisection of the step length to
    1e-13 of the substep, the mass stops there and slides on (``|F| > fc``) or sticks.  While it
    sticks the lag and the sensor move on; the break-away, where the net static force ``F(t) =
    b0 w(t) - a0 y - rho(y)`` reaches ``fc``, is found by bisection as well (``F`` is no longer
    linear in t behind a lag; it is scanned at :data:`SCAN` points).  The lag's state is exact
    inside every step (the input is linear there).
    Kept whole (over 80 lines): a compiled kernel's one loop; split, it would rest on numba inlining
    the pieces (not measured yet).
    """
    p, ps = float(lag_pole), float(sensor_pole)
    fc = abs(float(fc))
    y, v, ys, W = float(x0[0]), float(x0[1]), float(x0[2]), float(x0[3])
    X = np.full((N, 4), np.nan)
    X[0, 0], X[0, 1], X[0, 2], X[0, 3] = y, v, ys, W
    nk = knots.shape[0]
    if v != 0.0:
        s = 1.0 if v > 0 else -1.0
    else:
        R0 = 0.0 if nk < 2 else (vb[0] - va[0]) / ((knots[1] - knots[0]) * dt)
        s = _from_rest(y, W, va[0] if nk > 1 else 0.0, R0, b0, p, a0, r2, r3, fc)
    for q in range(nk - 1):
        L = knots[q + 1] - knots[q]
        ns = max(1, int(math.ceil(L * m - 1e-9)))
        H = L * dt / ns
        rate = (vb[q] - va[q]) / (L * dt)  # input change per second
        for j in range(ns):
            vs = va[q] + rate * H * j
            rem = H
            guard = 0
            while rem > 1e-15 * H and guard < 8:
                guard += 1
                if s == 0.0:  # stuck: does |F| reach fc inside the remaining step?
                    F0 = _static_force(y, b0 * _lag_force(W, vs, rate, p, 0.0), a0, r2, r3)
                    if abs(F0) > fc:  # the input stepped past the friction level
                        s = 1.0 if F0 > 0 else -1.0
                        continue
                    lo, hi = 0.0, rem
                    found = False
                    for i in range(1, SCAN + 1):
                        ti = rem * i / SCAN
                        Fi = _static_force(y, b0 * _lag_force(W, vs, rate, p, ti), a0, r2, r3)
                        if abs(Fi) > fc:
                            lo, hi = rem * (i - 1) / SCAN, ti
                            found = True
                            break
                    if not found:
                        n = _chain_step(y, v, ys, W, vs, rate, rem, 0.0, b0, p, a0, a1, r2,
                                        r3, fc, ps)
                        ys, W = n[2], n[3]
                        vs += rate * rem
                        rem = 0.0
                        break
                    while hi - lo > 1e-13 * H:
                        mid = 0.5 * (lo + hi)
                        Fm = _static_force(y, b0 * _lag_force(W, vs, rate, p, mid), a0, r2, r3)
                        if abs(Fm) > fc:
                            hi = mid
                        else:
                            lo = mid
                    n = _chain_step(y, v, ys, W, vs, rate, hi, 0.0, b0, p, a0, a1, r2, r3,
                                    fc, ps)
                    Fh = _static_force(y, b0 * n[3], a0, r2, r3)
                    ys, W = n[2], n[3]
                    vs += rate * hi
                    rem -= hi
                    s = 1.0 if Fh > 0 else -1.0
                    continue
                n = _chain_step(y, v, ys, W, vs, rate, rem, s, b0, p, a0, a1, r2, r3, fc, ps)
                lo, hi = 0.0, rem
                if n[1] * s >= 0.0:  # the velocity may still dip through zero and back
                    F0 = b0 * _lag_force(W, vs, rate, p, 0.0)
                    acc = abs(F0 - a0 * y - a1 * v - (r2 + r3 * y) * y * y) + fc
                    if min(v * s, n[1] * s) < acc * rem:
                        for i in range(1, SCAN):
                            ti = rem * i / SCAN
                            if _chain_step(y, v, ys, W, vs, rate, ti, s, b0, p, a0, a1, r2,
                                           r3, fc, ps)[1] * s < 0.0:
                                lo, hi = rem * (i - 1) / SCAN, ti
                                break
                    if hi == rem:
                        y, v, ys, W = n[0], n[1], n[2], n[3]
                        vs += rate * rem
                        rem = 0.0
                        break
                # the velocity changes sign inside [lo, hi]: bisect the step length
                while hi - lo > 1e-13 * H:
                    mid = 0.5 * (lo + hi)
                    if _chain_step(y, v, ys, W, vs, rate, mid, s, b0, p, a0, a1, r2, r3, fc,
                                   ps)[1] * s >= 0.0:
                        lo = mid
                    else:
                        hi = mid
                n = _chain_step(y, v, ys, W, vs, rate, hi, s, b0, p, a0, a1, r2, r3, fc, ps)
                y, v, ys, W = n[0], 0.0, n[2], n[3]
                vs += rate * hi
                rem -= hi
                s = _from_rest(y, W, vs, rate, b0, p, a0, r2, r3, fc)
            if not (-1e150 < y < 1e150 and -1e150 < v < 1e150 and -1e150 < ys < 1e150):
                return X
        t_end = knots[q + 1]
        r = round(t_end)
        if abs(t_end - r) < 1e-9:
            k = int(r)
            X[k, 0], X[k, 1], X[k, 2], X[k, 3] = y, v, ys, W
    return X
