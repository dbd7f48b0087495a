"""Exact sampled simulation of a model with effects, under the data's inter-sample hold.

A model with effects is one general structure (each part optional)::

    u(t) -> input path f (static: input bias, deadzone, saturation) -> delay tau
         -> linear state space  x' = A x + B (v(t - tau) - rho(c x))   -> y = c x + d v + offset

where ``rho(y) = r2 y^2 + r3 y^3`` is a restoring-force term (quadratic and cubic stiffness)
and ``u(t)`` is the measured input reconstructed between samples by the data's hold: ``"zoh"``
(held constant, a digital command) or ``"foh"`` (linear between samples, a sampled smooth
signal; ``scipy.signal.lsim``'s interpolation).

Linear part (``rho = 0``).  Over one sample interval the delayed input is piecewise linear (FOH)
or piecewise constant (ZOH) with a breakpoint at the fractional delay, so the state update is
exact: ``x[k+1] = Phi x[k] + sum_j G_j u[k+1-j]`` (:func:`hold_taps`; Astrom & Wittenmark's
modified z-transform for ZOH, its first-order analogue for FOH; each piece from one block matrix
exponential, as in ``scipy.signal.cont2discrete``).  The recursion runs mode by mode with
``scipy.signal.lfilter``.  A static input nonlinearity acting on a linearly interpolated input
is piecewise linear *inside* a sample (it has kinks where ``u(t)`` crosses a breakpoint); the
difference from the interpolated mapped samples is a sum of hat functions on those intervals,
integrated exactly per mode and injected into the recursion (:func:`kink_injections`).  Under ZOH
the mapped held samples are exact as they are.

Restoring force (``rho != 0``).  The exponential Runge-Kutta scheme ETD4RK (Cox & Matthews
2002) on knot intervals (samples, the delay's breakpoints and the kinks above), inside which the
input is exactly linear or constant: the linear part and the input are integrated exactly
(``phi_k(A h)`` from one augmented matrix exponential per substep length), only the restoring
force is approximated.  The substep is chosen from the dynamics of the loop the force closes
(``|lambda| h <= 0.05`` for the fastest linearized mode of that loop at the largest output
reached, re-run when the output turns out larger), so an actuator lag, a sensor lag or a parallel
mode, whatever their poles, set no substep; this keeps the sampled output within 1e-6 of its peak
of ``scipy.integrate.solve_ivp`` at rtol 1e-10 (tested at 50, 8 and 5 samples per period, and
with lag poles 50 times the spring's frequency).  Classical RK4 remains for knot intervals of
very many different lengths (see :func:`restoring_response`).  The loops are compiled by numba
(:mod:`~morbench.diagnosis.jit`).

Initial state: the free response of an n-state model lies in the span of the n sequences
Re/Im(lambda_i^k) of the discrete modes (``mode_basis``); the compare step estimates x0 by least
squares on that free response.

Before the first sample the input is taken as zero (``u[-1] = u[-2] = ... = 0``).

The linear part (holds, discretization, kinks, modal recursion, mode basis) is the core
engine's :mod:`morbench.core.outputerror.simulate`, imported here under its old names; this module
keeps the effects' structure (:func:`realize`) and the restoring-force integration.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from morbench.core.outputerror.simulate import (  # the linear part lives in the core engine
    HOLDS,
    Kinks,
    check_hold,
    companion,
    discretize,
    find_kinks,
    forced_states,
    hold_taps,
    kink_injections,
    linear_response,
    mode_basis,
)

from .jit import njit
from .stickslip import rk4_friction, rk4_friction_chain

__all__ = ["HOLDS", "Mechanical", "Realization", "check_hold", "companion", "discretize",
           "duffing", "forced_states", "friction_response", "hold_taps", "kink_injections",
           "linear_response",
           "mechanical_realization", "mode_basis", "realize", "restoring_response"]

RK4_STEP = 0.05  # |lambda| h of the fastest linearized mode (of the force's loop) per substep


@dataclass
class Realization:
    """State space of the linear path: states [lag?] + base companion + [resonance 2]."""

    A: np.ndarray
    B: np.ndarray
    base: slice
    lag: int | None
    res: slice | None
    a_asc: np.ndarray  # base denominator a_0..a_{n-1}


def realize(den: np.ndarray, lag_pole: float | None = None,
            res: tuple[float, float] | None = None) -> Realization:
    """Series lag -> base 1/den(s) (companion) in parallel with an optional lightly damped mode."""
    Ab, Bb = companion(den)
    n = Ab.shape[0]
    nl = 1 if lag_pole is not None else 0
    nr = 2 if res is not None else 0
    N = nl + n + nr
    A = np.zeros((N, N))
    B = np.zeros((N, 1))
    base = slice(nl, nl + n)
    A[base, base] = Ab
    if lag_pole is not None:
        A[0, 0] = -lag_pole
        B[0, 0] = lag_pole
        A[base, 0] = Bb[:, 0]
    else:
        B[base, 0] = Bb[:, 0]
    rs = None
    if res is not None:
        w, z = res
        rs = slice(nl + n, N)
        A[rs, rs] = [[0.0, 1.0], [-w * w, -2.0 * z * w]]
        if lag_pole is not None:
            A[nl + n + 1, 0] = 1.0
        else:
            B[nl + n + 1, 0] = 1.0
    return Realization(A, B, base, 0 if lag_pole is not None else None, rs,
                       np.asarray(den, dtype=float)[::-1][:-1].copy())


# --- restoring force: Runge-Kutta 4 on knot intervals -----------------------------------------
def _knots(N: int, tau: float, dt: float, kinks: Kinks | None) -> np.ndarray:
    """Times (in samples) at which the delayed, mapped input may bend: samples, the delay's
    fraction, the kinks; all in [0, N-1]."""
    D = int(math.floor(tau / dt + 1e-9))
    e = tau / dt - D
    pts = [np.arange(N, dtype=float)]
    if e > 1e-9:
        pts.append(np.arange(N - 1) + e)
    if kinks is not None and not kinks.empty:
        inner = kinks.nodes[:, 1:-1] + kinks.rows[:, None] + tau / dt
        pts.append(inner[(kinks.nodes[:, 1:-1] < 1.0)].ravel())
    t = np.unique(np.concatenate(pts))
    return t[(t >= 0) & (t <= N - 1)]


def _input_at(u: np.ndarray, f, tau_s: float, t: np.ndarray, hold: str) -> np.ndarray:
    """The delayed mapped input f(u(t - tau)) at times t (samples), u = 0 before the record."""
    s = t - tau_s
    if hold == "foh":
        ue = np.interp(s, np.arange(-1, u.size), np.r_[0.0, u], left=0.0)
    else:
        k = np.floor(s + 1e-9).astype(int)
        ue = np.where(k >= 0, u[np.clip(k, 0, u.size - 1)], 0.0)
    return ue if f is None else f(ue)


def restoring_response(A: np.ndarray, B: np.ndarray, c: np.ndarray,
                       rho: tuple[float, float], u: np.ndarray, dt: float,
                       x0: Sequence[float] | None = None, *,
                       tau: float = 0.0, hold: str = "zoh",
                       input_map: Callable[[np.ndarray], np.ndarray] | None = None,
                       breakpoints: Sequence[float] = (), ymax: float = 0.0,
                       max_substeps: int = 2000,
                       coulomb: float = 0.0,
                       bf: np.ndarray | None = None,
                       input_kinks: Callable[[np.ndarray], Kinks] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """``x' = A x + B (v(t) - rho(c x))`` on knot intervals; returns (X, w).

    ``bf``: where the restoring force acts when that is not where the input enters (an
    actuator lag or a parallel mode between them: ``x' = A x + B v(t) - bf rho(c x)``;
    :func:`mechanical_realization`).  Default ``B``.

    ``rho = (r2, r3)``: ``rho(y) = r2 y^2 + r3 y^3``.

    Integrator: the exponential Runge-Kutta scheme ETD4RK of Cox & Matthews (2002, J. Comput.
    Phys. 176, 430-455) with the linear part ``A`` and the input's contribution (linear or
    constant inside a substep) integrated exactly through ``phi_k(A h)``, ``phi_k(z) =
    sum_j z^j / (j + k)!``, so only the restoring force is approximated (with ``rho = 0`` the
    result is the exact sampled linear response, tested).
    An actuator lag (driven by the known input only), a sensor lag or a parallel mode (which
    do not feed back) are then exact whatever their poles, and the substep is set by the
    *loop* the force closes, the states both reached by ``bf`` and read by ``c``
    (:func:`_loop_states`): ``|lambda| h <= RK4_STEP`` for the fastest eigenvalue of that
    block of ``A - rho'(y) bf c`` at the largest |y| reached (re-run when the output turns out
    larger).  A fast lag pole no longer makes the substep small.  When the knot intervals have
    more than :data:`MAX_STEP_KINDS` different lengths (a static map's kinks under FOH) the
    phi-functions per length would cost more than they save: classical RK4 with the substep of
    the whole ``A`` is used instead (:func:`_rk4`).  Both are compiled by numba
    (:mod:`~morbench.diagnosis.jit`).

    ``ymax`` is a guess of the largest |y| (e.g. the measured output's), which saves the re-run.
    A diverging trajectory gives NaN from the sample where it leaves 1e150.
    ``coulomb``: a friction force ``coulomb * sign(x[1])`` on the velocity state of the
    two-state mechanical realization, integrated event-aware (:mod:`~morbench.diagnosis.
    stickslip`).
    ``input_kinks``: an input path with memory (backlash, :func:`~morbench.diagnosis.model.
    path_kinks`): its kinks are knots, and the path is run once over the knots in time order.
    """
    hold = check_hold(hold)
    u = np.asarray(u, dtype=float)
    N = u.size
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    bvec = np.asarray(B, dtype=float).reshape(n, -1)[:, 0]
    fvec = bvec if bf is None else np.asarray(bf, dtype=float).reshape(-1)
    c = np.asarray(c, dtype=float).reshape(-1)
    knots, va, vb = _knotted_input(u, dt, tau, hold, input_map, breakpoints, input_kinks)
    tau_s = tau / dt
    w = _input_at(u, input_map, tau_s, np.arange(N, dtype=float), hold)
    x_start = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).copy()
    ymax = max(abs(float(ymax)), abs(float(c @ x_start)))
    r2, r3 = (float(v) for v in rho)
    friction = bool(coulomb) and n == 2
    va, vb = (np.ascontiguousarray(v, dtype=float) for v in (va, vb))
    lengths = np.diff(knots)
    kinds = np.unique(np.round(lengths, 10))
    exponential = not friction and kinds.size <= MAX_STEP_KINDS
    loop = _loop_states(A, fvec, c) if exponential else np.ones(n, dtype=bool)

    X = _integrate(A, bvec, fvec, c, (r2, r3), coulomb, friction, exponential, loop, knots, va,
                   vb, dt, x_start, N, ymax, max_substeps)
    return X, w


def _integrate(A: np.ndarray, bvec: np.ndarray, fvec: np.ndarray, c: np.ndarray,
               rho: tuple[float, float], coulomb: float, friction: bool, exponential: bool,
               loop: np.ndarray, knots: np.ndarray, va: np.ndarray, vb: np.ndarray, dt: float,
               x_start: np.ndarray, N: int, ymax: float, max_substeps: int) -> np.ndarray:
    """:func:`restoring_response`'s states: the integrator it chose, with the substep the
    largest |y| needs, re-run (at most four times) while the output turns out larger."""
    n = A.shape[0]
    r2, r3 = rho
    lengths = np.diff(knots)

    def drho(y: float) -> float:
        return abs(2.0 * r2 * y) + abs(3.0 * r3 * y * y)

    def substeps(y: float) -> int:
        return _substeps(A[np.ix_(loop, loop)], fvec[loop], c[loop], drho, y, dt,
                         max_substeps)

    for _ in range(4):
        m = substeps(ymax)
        steps = np.maximum(1, np.ceil(lengths * m - 1e-9)).astype(np.int64)
        if friction:
            X = rk4_friction(A, bvec, (r2, r3), coulomb, knots, va, vb, dt, m, x_start, N)
        elif exponential:
            X = _etd(A, bvec, fvec, c, r2, r3, knots, lengths, steps, va, vb, dt, x_start, N)
        else:
            X = np.full((N, n), np.nan)
            X[0] = x_start
            _rk4(A, bvec, fvec, c, r2, r3, knots, lengths, steps, va, vb, dt,
                 x_start.copy(), X)
        yk = X @ c
        reached = float(np.nanmax(np.abs(yk))) if np.any(np.isfinite(yk)) else math.inf
        if not math.isfinite(reached) or substeps(reached) <= m:
            break
        ymax = reached
    return X


#: above this many different knot-interval lengths the exponential integrator's phi-functions
#: (two matrix exponentials per length) cost more than classical RK4 with a smaller substep
MAX_STEP_KINDS = 64


def _loop_states(A: np.ndarray, f: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The states on the restoring force's loop: reached from ``f`` through ``A`` and read by
    ``c`` through ``A`` (a boolean mask).  An actuator lag (it drives the loop, nothing drives
    it but the input), a sensor lag and a parallel mode (the loop drives them, they do not act
    back) are off it: the exponential integrator treats them exactly, they set no substep."""
    G = A != 0.0  # G[i, j]: state j drives state i
    reach = f != 0.0
    read = c != 0.0
    for _ in range(A.shape[0]):
        reach = reach | G[:, reach].any(axis=1)
        read = read | G[read, :].any(axis=0)
    return reach & read


def _substeps(A, b, c, drho, ymax, dt, cap) -> int:
    k = float(drho(ymax)) if math.isfinite(ymax) else 0.0
    lam = np.linalg.eigvals(A - max(k, 0.0) * np.outer(b, c)) if A.size else np.zeros(1)
    lam0 = np.linalg.eigvals(A) if A.size else np.zeros(1)
    fast = max(float(np.max(np.abs(lam))), float(np.max(np.abs(lam0))), 1e-12)
    return int(min(cap, max(1, math.ceil(fast * dt / RK4_STEP))))


def _phi_vectors(A: np.ndarray, b: np.ndarray, f: np.ndarray, h: float) -> np.ndarray:
    """``e^{Ah}`` and ``phi_k(Ah) b``, ``phi_k(Ah) f`` (k = 1, 2, 3) from one matrix exponential
    of the augmented matrix ``[[A h, b, 0, 0, f, 0, 0], [0, J], [0, J]]`` with ``J`` the 3x3
    shift (the block-triangular identity behind ``scipy.signal.cont2discrete``'s holds, one
    order further: the exponential's column ``n + k - 1`` holds ``phi_k(Ah) b``); returns the
    n x (n+6) block ``[e^{Ah} | phi_1 b, phi_2 b, phi_3 b | phi_1 f, phi_2 f, phi_3 f]``."""
    n = A.shape[0]
    M = np.zeros((n + 6, n + 6))
    M[:n, :n] = A * h
    M[:n, n] = b
    M[:n, n + 3] = f
    for j in (n, n + 3):
        M[j, j + 1] = M[j + 1, j + 2] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):  # an unstable trial model: inf -> NaN X
        return expm(M)[:n]


def _etd(A, b, f, c, r2, r3, knots, lengths, steps, va, vb, dt, x0, N) -> np.ndarray:
    """ETD4RK through every knot interval (``steps[q]`` substeps in interval ``q``); the
    coefficient vectors per distinct substep length are computed here, the loop is
    :func:`_etd_kernel`."""
    n = A.shape[0]
    hs = np.round(lengths, 10) * dt / steps  # intervals of one length (to 1e-10) share h
    uniq, hidx = np.unique(hs, return_inverse=True)
    E = np.empty((uniq.size, n, n))
    Eh = np.empty((uniq.size, n, n))
    V = np.empty((uniq.size, 8, n))
    for i, h in enumerate(uniq):
        P = _phi_vectors(A, b, f, h)
        Q = _phi_vectors(A, b, f, 0.5 * h)
        E[i], Eh[i] = P[:, :n], Q[:, :n]
        p1b, p2b = P[:, n], P[:, n + 1]
        p1f, p2f, p3f = P[:, n + 3], P[:, n + 4], P[:, n + 5]
        V[i, 0] = h * (p1f - 3.0 * p2f + 4.0 * p3f)  # Cox & Matthews (2002), ETD4RK's step
        V[i, 1] = h * (2.0 * p2f - 4.0 * p3f)
        V[i, 2] = h * (4.0 * p3f - p2f)
        V[i, 3] = 0.5 * h * Q[:, n + 3]  # (h/2) phi_1(Ah/2) f, its three stages
        V[i, 4] = h * p1b  # the input, exactly: v0 h phi_1(Ah) b + dv h phi_2(Ah) b
        V[i, 5] = h * p2b
        V[i, 6] = 0.5 * h * Q[:, n]
        V[i, 7] = 0.5 * h * Q[:, n + 1]
    X = np.full((N, n), np.nan)
    X[0] = x0
    _etd_kernel(E, Eh, V, hidx.astype(np.int64), np.ascontiguousarray(c), float(r2),
                float(r3), np.ascontiguousarray(knots, dtype=float), steps, va, vb,
                np.array(x0, dtype=float), X)
    return X


@njit
def _minus_force(c, z, r2, r3):  # pragma: no cover - compiled
    """``-rho(c z)``, the restoring force at the state ``z``."""
    y = 0.0
    for j in range(z.size):
        y += c[j] * z[j]
    return -(r2 + r3 * y) * y * y


@njit
def _matvec(M, i, z, out):  # pragma: no cover - compiled
    """``out = M[i] @ z``."""
    n = z.size
    for j in range(n):
        acc = 0.0
        for k in range(n):
            acc += M[i, j, k] * z[k]
        out[j] = acc


@njit
def _keep(x, X, t_end):  # pragma: no cover - compiled
    """False when the state has left 1e150 (diverged); else the state goes into ``X`` at
    ``t_end`` when that is a sample."""
    for j in range(x.size):
        if not (-1e150 < x[j] < 1e150):
            return False
    r = round(t_end)
    if abs(t_end - r) < 1e-9:
        for j in range(x.size):
            X[int(r), j] = x[j]
    return True


@njit
def _etd_kernel(E, Eh, V, hidx, c, r2, r3, knots, steps, va, vb, x, X):  # pragma: no cover
    """The ETD4RK loop (Cox & Matthews 2002) with the input exact: stages ``a = e^{Ah/2} x +
    (h/2) phi_1(Ah/2) N(x)``, ``b`` likewise with ``N(a)``, ``c = e^{Ah/2} a + (h/2)
    phi_1(Ah/2) (2 N(b) - N(x))``, step ``e^{Ah} x + h [(phi_1 - 3 phi_2 + 4 phi_3) N(x) +
    (2 phi_2 - 4 phi_3) (N(a) + N(b)) + (4 phi_3 - phi_2) N(c)]`` (phi at ``Ah``), each plus
    the input's exact share; writes the states at the samples into ``X`` (left NaN from a
    divergence on)."""
    n = x.size
    a = np.empty(n)
    bs = np.empty(n)
    cs = np.empty(n)
    ex = np.empty(n)
    ea = np.empty(n)
    for q in range(steps.size):
        ns = steps[q]
        i = hidx[q]
        dv = (vb[q] - va[q]) / ns
        for s in range(ns):
            v0 = va[q] + dv * s
            nx = _minus_force(c, x, r2, r3)
            _matvec(Eh, i, x, ex)
            for j in range(n):
                ex[j] += V[i, 6, j] * v0 + V[i, 7, j] * 0.5 * dv
                a[j] = ex[j] + V[i, 3, j] * nx
            na = _minus_force(c, a, r2, r3)
            for j in range(n):
                bs[j] = ex[j] + V[i, 3, j] * na
            nb = _minus_force(c, bs, r2, r3)
            _matvec(Eh, i, a, ea)
            for j in range(n):
                cs[j] = ea[j] + V[i, 6, j] * (v0 + 0.5 * dv) + V[i, 7, j] * 0.5 * dv \
                    + V[i, 3, j] * (2.0 * nb - nx)
            nc = _minus_force(c, cs, r2, r3)
            _matvec(E, i, x, ea)
            for j in range(n):
                x[j] = (ea[j] + V[i, 4, j] * v0 + V[i, 5, j] * dv + V[i, 0, j] * nx
                        + V[i, 1, j] * (na + nb) + V[i, 2, j] * nc)
        if not _keep(x, X, knots[q + 1]):
            return


@njit
def _rk4(A, b, f, c, r2, r3, knots, lengths, steps, va, vb, dt, x, X):  # pragma: no cover
    """Classical fixed-step RK4 through every knot interval (``steps[q]`` substeps in interval
    ``q``; ``f``: the restoring force's column, ``b`` the input's); writes the states at the
    samples into ``X``."""
    n = x.size
    K = np.empty((4, n))
    z = np.empty(n)
    for q in range(steps.size):
        ns = steps[q]
        h = lengths[q] * dt / ns
        dv = (vb[q] - va[q]) / ns
        for s in range(ns):
            a0 = va[q] + dv * s
            for stage in range(4):
                w = 0.0 if stage == 0 else (0.5 * h if stage < 3 else h)
                for j in range(n):
                    z[j] = x[j] + (w * K[stage - 1, j] if stage else 0.0)
                v = a0 + (0.0 if stage == 0 else (0.5 * dv if stage < 3 else dv))
                g = _minus_force(c, z, r2, r3)
                for j in range(n):
                    acc = 0.0
                    for k in range(n):
                        acc += A[j, k] * z[k]
                    K[stage, j] = acc + b[j] * v + f[j] * g
            for j in range(n):
                x[j] += h / 6.0 * (K[0, j] + 2.0 * K[1, j] + 2.0 * K[2, j] + K[3, j])
        if not _keep(x, X, knots[q + 1]):
            return


def friction_response(a1: float, a0: float, b0: float, rho: tuple[float, float], fc: float,
                      u: np.ndarray, dt: float, x0: Sequence[float] = (0.0, 0.0), *,
                      tau: float = 0.0, hold: str = "zoh",
                      input_map: Callable[[np.ndarray], np.ndarray] | None = None,
                      breakpoints: Sequence[float] = (), input_kinks=None,
                      lag_pole: float | None = None,
                      res: tuple[float, float, float, float] | None = None,
                      sensor_pole: float | None = None, ymax: float = 0.0,
                      max_substeps: int = 2000) -> np.ndarray:
    """The output of :func:`mechanical_realization`'s structure with Coulomb friction ``fc``:
    ``y'' + a1 y' + a0 y + rho(y) + fc sign(y') = b0 w``, ``w`` the input ``v = f(u(t - tau))``
    behind an optional actuator lag, plus an optional parallel mode driven by ``w``, through an
    optional sensor lag (the output before an offset or output map).

    The mass, the lag and the sensor's response to the position are integrated event-aware
    (:func:`~morbench.diagnosis.stickslip.rk4_friction_chain`).  The parallel mode (and the
    sensor's response to it) is linear and driven by the input only, so by superposition it is
    simulated exactly apart (:func:`linear_response`, its lag starting where the chain's does).
    Initial state as :func:`mechanical_realization`: the lag at the force holding the position,
    the mode at rest, the sensor at the output's initial value.
    """
    hold = check_hold(hold)
    u = np.asarray(u, dtype=float).reshape(-1)
    N = u.size
    r2, r3 = (float(v) for v in rho)
    y0, v0 = (float(v) for v in x0)
    W0 = (a0 * y0 + r2 * y0**2 + r3 * y0**3) / b0 if (lag_pole is not None and b0) else 0.0
    knots, va, vb = _knotted_input(u, dt, tau, hold, input_map, breakpoints, input_kinks)
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    e2 = np.array([0.0, 1.0])
    c = np.array([1.0, 0.0])

    def drho(z: float) -> float:
        return abs(2.0 * r2 * z) + abs(3.0 * r3 * z * z)

    ps = float(sensor_pole) if sensor_pole is not None else 0.0
    ymax = max(abs(float(ymax)), abs(y0))
    for _ in range(4):
        m = max(_substeps(A, e2, c, drho, ymax, dt, max_substeps),
                min(max_substeps, math.ceil(ps * dt / RK4_STEP)))
        X = rk4_friction_chain(a0, a1, b0, r2, r3, fc,
                               float(lag_pole) if lag_pole is not None else 0.0, ps,
                               knots, va, vb, dt, m, np.array([y0, v0, y0, W0]), N)
        reached = float(np.nanmax(np.abs(X[:, 0]))) if np.any(np.isfinite(X[:, 0])) \
            else math.inf
        if not math.isfinite(reached) or _substeps(A, e2, c, drho, reached, dt,
                                                   max_substeps) <= m:
            break
        ymax = reached
    y = X[:, 2] if sensor_pole is not None else X[:, 0]
    if res is not None:
        y = y + _mode_response(u, dt, res, lag_pole, sensor_pole, W0, tau, hold, input_map,
                               breakpoints, input_kinks)
    return y


def _knotted_input(u, dt, tau, hold, input_map, breakpoints, input_kinks):
    """The knots (samples, the delay's fraction, the input path's kinks under FOH) and the
    delayed mapped input at the start and end of each knot interval."""
    kinks = None
    if hold == "foh" and input_kinks is not None:
        kinks = input_kinks(u)
    elif hold == "foh" and input_map is not None and len(breakpoints):
        kinks = find_kinks(u, input_map, breakpoints)
    knots = _knots(u.size, tau, dt, kinks)
    va, vb = _knot_inputs(u, input_map, tau / dt, knots, hold)
    return knots, va, vb


def _knot_inputs(u, f, tau_s, knots, hold):
    """The delayed mapped input at the start and end of each knot interval (FOH), or inside it
    (ZOH).  The path is evaluated once over the knots in time order, so a map with memory
    (backlash) is exact at them: the drive is monotone between knots, and the knots hold the
    play's kinks."""
    if hold == "foh":
        v = _input_at(u, f, tau_s, knots, hold)
        return v[:-1], v[1:]
    mid = 0.5 * (knots[:-1] + knots[1:])
    v = _input_at(u, f, tau_s, mid, hold)
    return v, v


def _mode_response(u, dt, res, lag_pole, sensor_pole, W0, tau, hold, input_map, breakpoints,
                   input_kinks) -> np.ndarray:
    """The parallel mode's output ``(r1 s + r0)/(s^2 + 2 zeta omega s + omega^2)`` driven by the
    (lagged) input, through the sensor lag if there is one; exact (:func:`linear_response`)."""
    w, z, r1, r0 = (float(v) for v in res)
    nl = 1 if lag_pole is not None else 0
    nsn = 1 if sensor_pole is not None else 0
    n = nl + 2 + nsn
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    i = nl
    A[i, i + 1] = 1.0
    A[i + 1, i] = -w * w
    A[i + 1, i + 1] = -2.0 * z * w
    if nl:
        A[0, 0] = -lag_pole
        B[0, 0] = lag_pole
        A[i + 1, 0] = 1.0
    else:
        B[i + 1, 0] = 1.0
    c = np.zeros(n)
    c[i], c[i + 1] = r0, r1
    if nsn:
        A[n - 1, :] = sensor_pole * c
        A[n - 1, n - 1] = -sensor_pole
        c = np.zeros(n)
        c[n - 1] = 1.0
    X, _, Phi = linear_response(A, B, u, dt, tau=tau, hold=hold, input_map=input_map,
                                breakpoints=breakpoints, input_kinks=input_kinks)
    y = X @ c
    if nl and W0:
        xk = np.zeros(n)
        xk[0] = W0
        free = np.empty(u.size)
        for k in range(u.size):
            free[k] = c @ xk
            xk = Phi @ xk
        y = y + free
    return y


@dataclass
class Mechanical:
    """State space of a restoring-force model with an actuator lag and a parallel mode:
    ``x' = A x + B v(t) - bf rho(cpos x)``, output ``cout x`` (before a sensor lag)."""

    A: np.ndarray
    B: np.ndarray
    bf: np.ndarray
    cpos: np.ndarray
    cout: np.ndarray
    x0: np.ndarray
    res: slice | None  # the parallel mode's two states (its output row is r0, r1 there)


def mechanical_realization(a1: float, a0: float, b0: float, x0: Sequence[float],
                           rho: tuple[float, float], lag_pole: float | None = None,
                           res: tuple[float, float, float, float] | None = None,
                           sensor_pole: float | None = None) -> Mechanical:
    """``y'' + a1 y' + a0 y + rho(y) = b0 w``, ``w`` the input ``v`` behind an optional actuator
    lag (``w' = pole (v - w)``), plus an optional parallel mode ``(r1 s + r0)/(s^2 + 2 zeta
    omega s + omega^2)`` driven by ``w`` (as :func:`realize` places it) and an optional sensor
    lag on the sum.  States: [lag], position, velocity, [mode, its rate], [sensor].

    ``x0`` = (position, velocity).  The lag starts at the force that holds the position
    (``b0 w = a0 y + rho(y)``), the mode at rest, the sensor at the output's initial value.
    """
    lag = lag_pole is not None
    nres = 2 if res is not None else 0
    ns = 1 if sensor_pole is not None else 0
    n = int(lag) + 2 + nres + ns
    A = np.zeros((n, n))
    B = np.zeros(n)
    bf = np.zeros(n)
    cpos = np.zeros(n)
    cout = np.zeros(n)
    ip = int(lag)  # the position's index
    A[ip, ip + 1] = 1.0
    A[ip + 1, ip] = -a0
    A[ip + 1, ip + 1] = -a1
    bf[ip + 1] = 1.0
    cpos[ip] = 1.0
    cout[ip] = 1.0
    y0, v0 = (float(v) for v in x0)
    xs = np.zeros(n)
    xs[ip], xs[ip + 1] = y0, v0
    if lag:
        A[0, 0] = -lag_pole
        B[0] = lag_pole
        A[ip + 1, 0] = b0
        xs[0] = (a0 * y0 + rho[0] * y0**2 + rho[1] * y0**3) / b0 if b0 else 0.0
    else:
        B[ip + 1] = b0
    rs = None
    if res is not None:
        w, z, r1, r0 = res
        i = ip + 2
        rs = slice(i, i + 2)
        A[i, i + 1] = 1.0
        A[i + 1, i] = -w * w
        A[i + 1, i + 1] = -2.0 * z * w
        if lag:
            A[i + 1, 0] = 1.0
        else:
            B[i + 1] = 1.0
        cout[i], cout[i + 1] = r0, r1
    if ns:
        j = n - 1
        A[j, :] = sensor_pole * cout
        A[j, j] = -sensor_pole
        xs[j] = float(cout @ xs)
        cout = np.zeros(n)
        cout[j] = 1.0
    return Mechanical(A, B[:, None], bf, cpos, cout, xs, rs)


def duffing(a1: float, a0: float, b0: float, k3: float, u: np.ndarray, dt: float,
            x0: tuple[float, float] = (0.0, 0.0), hold: str = "zoh", tau: float = 0.0,
            input_map: Callable[[np.ndarray], np.ndarray] | None = None,
            breakpoints: Sequence[float] = (), ymax: float = 0.0) -> np.ndarray:
    """y'' + a1 y' + a0 y + k3 y^3 = b0 v(t), v = f(u(t - tau)); x0 = (y, y') at t_0; y[k].

    ``ymax``: a guess of the largest |y| (sets the substep at once, see
    :func:`restoring_response`)."""
    return _duffing_states(a1, a0, b0, k3, u, dt, x0, hold, tau, input_map, breakpoints,
                           ymax)[:, 0]


def _duffing_states(a1, a0, b0, k3, u, dt, x0, hold, tau, input_map, breakpoints, ymax=0.0):
    """States (y, y') with x' = A x + e2 (b0 v - k3 y^3) (state = position and velocity)."""
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([[0.0], [1.0]])
    c = np.array([1.0, 0.0])

    def fmap(z: np.ndarray) -> np.ndarray:
        return b0 * (z if input_map is None else input_map(z))

    X, _ = restoring_response(A, B, c, (0.0, k3), u, dt, x0, tau=tau, hold=hold, input_map=fmap,
                              breakpoints=breakpoints, ymax=ymax)
    return X
