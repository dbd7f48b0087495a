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
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold

__all__ = ["RATE_STEP", "cascade_states", "fitted_levels", "from_linear", "from_poles",
           "levels_from_output", "linearize", "overflow_caps", "simulate_output", "substeps"]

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


def linearize(e: Any, order: int, u_star: float) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of the linearization about the steady state of the input ``u_star``."""
    k = e.stores(order)
    q = e.params["b"] * max(u_star, 1e-12)
    x = (q / k) ** 2
    p = k / (2.0 * np.sqrt(x))
    den = np.poly(-p).real
    num = np.array([e.params["b"] * float(np.prod(p[:-1]))])
    return num, den


def from_poles(p: np.ndarray, xn: float, u_star: float, y_star: float) -> dict[str, float]:
    """Parameters whose steady state under ``u_star`` has the last store at ``xn`` (output
    ``y_star``) and whose linearization there has the poles ``-p`` (store by store)."""
    p = np.asarray(p, dtype=float)
    n = p.size
    u_star = max(abs(u_star), 1e-12)
    xn = max(xn, 1e-9)
    q = p[-1] * 2.0 * xn
    x = q / (2.0 * p)
    k = 2.0 * p * np.sqrt(x)
    out = {f"k{i + 1}": float(k[i]) if i < n else 0.0 for i in range(3)}
    out["b"] = q / u_star
    out["zero"] = float(y_star - xn)
    if not math.isfinite(sum(out.values())) or np.any(p <= 0):
        raise MorbenchError("internal: no square-root cascade has these poles")
    return out


def from_linear(num: np.ndarray, den: np.ndarray, u_star: float, y_star: float,
                order_of_poles: tuple[int, ...]) -> dict[str, float]:
    """Parameters whose linearization about ``u_star`` has the poles and the static gain of
    ``num/den`` (poles assigned to the stores in ``order_of_poles``; a zero of ``num/den`` is
    dropped), with the zero set so that the steady level is ``y_star``: ``x_n* = G(0) u*/2``."""
    p = np.sort(-np.roots(den).real)[list(order_of_poles)]
    g0 = float(num[-1]) / float(den[-1])
    return from_poles(p, abs(g0) * max(abs(u_star), 1e-12) / 2.0, u_star, y_star)


def levels_from_output(e, n: int, x0) -> np.ndarray:
    """Store levels from the initial (output, output rate) ``x0``: the last store's level is
    the output less the zero, the one before it gives the rate (its inflow), and a third store
    (upstream) starts in balance with the second."""
    y0, dy0 = float(x0[0]), float(x0[1]) if len(x0) > 1 else 0.0
    k = e.stores(n)
    x = np.zeros(n)
    x[-1] = max(y0 - e.params["zero"], 1e-9)
    if n >= 2:
        inflow = max(dy0 + k[-1] * math.sqrt(x[-1]), 0.0)
        x[-2] = (inflow / k[-2]) ** 2
    if n == 3:
        x[0] = (k[1] * math.sqrt(x[1]) / k[0]) ** 2
    return x


def overflow_caps(model: Any) -> dict[str, float]:
    """The overflow's parameters as :func:`cascade_states`' keywords (none without one)."""
    ov = model.effect("overflow")
    if ov is None:
        return {}
    return dict(level1=ov.params["level1"], share=ov.params["share"], level2=ov.params["level2"])


def simulate_output(model: Any, u: np.ndarray, dt: float, levels, hold: str = "zoh"):
    """The output of a square-root cascade model from the store levels ``levels``."""
    e = model.effect("sqrt_outflow")
    X = cascade_states(u, dt, e.stores(model.order), e.params["b"], levels, hold=hold,
                       **overflow_caps(model))
    return X[:, -1] + e.params["zero"]


def fitted_levels(res: Any) -> np.ndarray | None:
    """The store levels (N x n) of a fit by :func:`fit_cascade`, or None for another fit."""
    return getattr(res, "levels", None)
