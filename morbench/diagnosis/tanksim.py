"""Simulation of a cascade of storages with square-root (Torricelli) outflow and overflow.

A chain of ``n`` stores (tanks), the first filled by the input, each draining into the next
through an opening (Schoukens & Noel 2017, the cascaded-tanks benchmark, eq. for x1', x2')::

    x_1' = b u(t) - k_1 sqrt(x_1)
    x_i' = k_{i-1} sqrt(x_{i-1}) - k_i sqrt(x_i)        (i = 2..n)
    y    = x_n + zero

The levels are in the units of the last store (the output's units): with the upper stores'
contents expressed as the level they would have in the last tank, the flow leaving one store
is the flow entering the next (one coefficient per opening).  Overflow (optional): store 1 holds
at most ``level1``; above it the net inflow spills, a fraction ``share`` of it into store 2
(the benchmark's upper tank spills partly into the lower one); store ``n`` holds at most
``level2`` (the lower tank spills into the reservoir: the measured level saturates).

Integrator: classical fixed-step Runge-Kutta 4, written as plain loops over float64 values
(numba-friendly; numba is not a dependency, so it runs in CPython), with ``nsub`` substeps per
sample chosen from the linearized rate ``k / (2 sqrt(x))`` of the fastest store at its lowest
level (``rate h <= 0.05``, re-run with more substeps when the levels turn out lower).  Why not
:func:`scipy.integrate.solve_ivp`: a fit on 1024 samples simulates the record a few hundred
times, and solve_ivp's per-step Python overhead under a sampled, piecewise input (a restart per
sample for ZOH) costs about 25 times this loop (``benchmarks/test_bench_tanksim.py``).  Inside a
sample the input is held (``zoh``) or linear (``foh``), as in the linear simulator.  The caps
are enforced after every substep by a projection that keeps the volume: what rose above store
1's cap spilled, its share into store 2 (tested against solve_ivp).  A level is never
negative: ``sqrt(max(x, 0))``.
"""

from __future__ import annotations

import math

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold

__all__ = ["RATE_STEP", "cascade_states", "substeps"]

RATE_STEP = 0.05  # the fastest store's linearized rate times the substep
#: at most this many substeps per sample: a store nearly empty (its rate k / (2 sqrt(x)) grows
#: without bound) is integrated less accurately rather than ever more slowly (RK4 stays
#: stable to rate * h = 2.78)
MAX_SUBSTEPS = 40


def substeps(k: np.ndarray, xmin: float, dt: float) -> int:
    """Substeps per sample so that ``k_max / (2 sqrt(xmin)) h <= RATE_STEP``."""
    rate = float(np.max(k)) / (2.0 * math.sqrt(max(xmin, 1e-6)))
    return int(min(MAX_SUBSTEPS, max(2, math.ceil(rate * dt / RATE_STEP))))


def _deriv(x: list[float], v: float, k: list[float], b: float, n: int, cap1: float,
           share: float, cap2: float, out: list[float]) -> None:
    q = [math.sqrt(xi) if xi > 0.0 else 0.0 for xi in x]
    d1 = b * v - k[0] * q[0]
    spill = 0.0
    if x[0] >= cap1 and d1 > 0.0:  # the upper store is full: the net inflow spills
        spill, d1 = d1, 0.0
    out[0] = d1
    for i in range(1, n):
        out[i] = k[i - 1] * q[i - 1] - k[i] * q[i]
    if n > 1:
        out[1] += share * spill
    if x[n - 1] >= cap2 and out[n - 1] > 0.0:
        out[n - 1] = 0.0


def _run(u: list[float], dt: float, k: list[float], b: float, x0: list[float], foh: bool,
         nsub: int, cap1: float, share: float, cap2: float) -> tuple[np.ndarray, float]:
    n = len(k)
    N = len(u)
    X = np.empty((N, n))
    x = list(x0)
    h = dt / nsub
    k1 = [0.0] * n
    k2 = [0.0] * n
    k3 = [0.0] * n
    k4 = [0.0] * n
    xt = [0.0] * n
    xmin = min(x)
    for j in range(N):
        X[j] = x
        if j == N - 1:
            break
        ua, ub = u[j], u[j + 1] if foh else u[j]
        for s in range(nsub):
            va = ua + (ub - ua) * (s / nsub)
            vm = ua + (ub - ua) * ((s + 0.5) / nsub)
            vb = ua + (ub - ua) * ((s + 1) / nsub)
            _deriv(x, va, k, b, n, cap1, share, cap2, k1)
            for i in range(n):
                xt[i] = x[i] + 0.5 * h * k1[i]
            _deriv(xt, vm, k, b, n, cap1, share, cap2, k2)
            for i in range(n):
                xt[i] = x[i] + 0.5 * h * k2[i]
            _deriv(xt, vm, k, b, n, cap1, share, cap2, k3)
            for i in range(n):
                xt[i] = x[i] + h * k3[i]
            _deriv(xt, vb, k, b, n, cap1, share, cap2, k4)
            for i in range(n):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                if x[i] < 0.0:
                    x[i] = 0.0
            if x[0] > cap1:  # the volume above the cap spilled: a share into store 2
                if n > 1:
                    x[1] += share * (x[0] - cap1)
                x[0] = cap1
            if x[n - 1] > cap2:
                x[n - 1] = cap2
            m = min(x)
            if m < xmin:
                xmin = m
    return X, xmin


def cascade_states(u: np.ndarray, dt: float, k, b: float, x0, *, hold: str = "zoh",
                   level1: float = math.inf, share: float = 0.0, level2: float = math.inf,
                   nsub: int | None = None) -> np.ndarray:
    """The stores' levels at the samples (N x n) from the levels ``x0`` at the first sample.

    Parameters
    ----------
    u : input samples; ``hold`` their inter-sample behaviour (``"zoh"`` or ``"foh"``).
    k : outflow coefficients k_1..k_n (> 0), one per store; ``b`` the input's gain (> 0).
    x0 : levels at the first sample (>= 0).
    level1, share, level2 : overflow (module docstring); ``inf`` / 0 for none.
    nsub : substeps per sample (default from :func:`substeps`, re-run when too few).
    """
    k = [float(v) for v in np.atleast_1d(k)]
    x0 = [max(0.0, float(v)) for v in np.atleast_1d(x0)]
    if len(k) != len(x0) or not k:
        raise MorbenchError("a cascade needs one outflow coefficient and one level per store")
    hold = check_hold(hold, auto=False, what="hold")
    uu = np.asarray(u, dtype=float).reshape(-1).tolist()
    floor = min(x0)
    fixed = nsub is not None
    ns = nsub or substeps(np.array(k), floor, dt)
    while True:
        X, xmin = _run(uu, dt, k, float(b), x0, hold == "foh", ns, float(level1),
                       float(share), float(level2))
        need = substeps(np.array(k), xmin, dt)
        if fixed or need <= ns or ns >= MAX_SUBSTEPS:
            return X
        ns = need
