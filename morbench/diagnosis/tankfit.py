"""Output-error fit of a square-root cascade (``sqrt_outflow``, optionally ``overflow``).

Every parameter is iterated by ``scipy.optimize.least_squares`` (trust region, finite-difference
Jacobian): the outflow coefficients and the input gain as logarithms (positive), the output's
zero, the initial levels of every store as logarithms (free initial state), and the overflow's
caps (logarithms) and share (bounded to [0, 1]).  The output is not linear in any of them, so
variable projection (:mod:`morbench.diagnosis.oefit`) does not apply.  Starts: the fitted
linear model's linearization (:func:`~morbench.diagnosis.effects.sqrt_outflow.from_linear`,
every assignment of its poles to the stores) or the parameters of a model that has the effect;
initial levels from the first output sample and its rate, or the steady state of the first
input; the cheapest start is iterated.
"""

from __future__ import annotations

import itertools
import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import least_squares

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.outputerror import bic as _bic

from .fit_result import FitResult
from .tanksim import (
    cascade_states,
    fitted_levels,
    from_linear,
    from_poles,
    levels_from_output,
    linearize,
    simulate_output,
)

if TYPE_CHECKING:
    from .model import Model

__all__ = ["fit_cascade", "fitted_levels", "levels_from_output", "simulate_output"]

LEVEL_SPAN = 1e3  # the highest initial level, in multiples of the output's scale


class _Cascade:
    def __init__(self, u, y, dt, n: int, with_overflow: bool, hold: str, classes):
        self.u, self.y, self.dt, self.n, self.hold = u, y, dt, n, hold
        self.model_class, self.cascade, self.overflow = classes
        self.ov = with_overflow
        self.names = ([f"sqrt_outflow.k{i + 1}" for i in range(n)]
                      + ["sqrt_outflow.b", "sqrt_outflow.zero"]
                      + [f"x0.level{i + 1}" for i in range(n)]
                      + (["overflow.level1", "overflow.share", "overflow.level2"]
                         if with_overflow else []))

    def pack(self, p: dict[str, float], levels, caps: dict[str, float] | None) -> np.ndarray:
        th = [math.log(p[f"k{i + 1}"]) for i in range(self.n)] + [math.log(p["b"]), p["zero"]]
        th += [math.log(max(v, 1e-9)) for v in levels]
        if self.ov:
            th += [math.log(caps["level1"]), min(max(caps["share"], 0.0), 1.0),
                   math.log(caps["level2"])]
        return np.array(th)

    def unpack(self, th: np.ndarray):
        n = self.n
        k = np.exp(th[:n])
        b, zero = math.exp(th[n]), float(th[n + 1])
        levels = np.exp(th[n + 2:2 * n + 2])
        caps = {}
        if self.ov:
            caps = dict(level1=math.exp(th[2 * n + 2]), share=float(th[2 * n + 3]),
                        level2=math.exp(th[2 * n + 4]))
        return k, b, zero, levels, caps

    def bounds(self):
        """The initial levels within 1e-3 to LEVEL_SPAN times the output's scale: on a record
        a linear cascade explains, the square-root model tends to ever higher levels (where it
        is linear), and the bound stops that walk (the fit then ends at the bound)."""
        lo = np.full(len(self.names), -np.inf)
        hi = np.full(len(self.names), np.inf)
        scale = max(float(np.ptp(self.y)), float(np.max(np.abs(self.y))), 1e-12)
        i = slice(self.n + 2, 2 * self.n + 2)
        lo[i], hi[i] = math.log(1e-3 * scale), math.log(LEVEL_SPAN * scale)
        if self.ov:
            lo[2 * self.n + 3], hi[2 * self.n + 3] = 0.0, 1.0
        return lo, hi

    def states(self, th: np.ndarray) -> np.ndarray:
        k, b, zero, levels, caps = self.unpack(th)
        return cascade_states(self.u, self.dt, k, b, levels, hold=self.hold, **caps)

    def residual(self, th: np.ndarray) -> np.ndarray:
        try:
            X = self.states(th)
        except (OverflowError, ValueError, MorbenchError):
            return np.full(self.y.size, 1e6)
        r = self.y - X[:, -1] - th[self.n + 1]
        return r if np.all(np.isfinite(r)) else np.full(self.y.size, 1e6)

    def model(self, th: np.ndarray, label: str) -> Model:
        k, b, zero, _, caps = self.unpack(th)
        p = {f"k{i + 1}": float(k[i]) if i < self.n else 0.0 for i in range(3)}
        e = self.cascade(**p, b=b, zero=zero)
        num, den = linearize(e, self.n, float(np.mean(self.u)))
        effects = [e] + ([self.overflow(**caps)] if self.ov else [])
        m = self.model_class(num=num, den=den, effects=effects, label=label)
        m._check()
        return m


def _param_starts(base: Model, st: dict, u, y, dt: float, cascade) -> list[dict[str, float]]:
    e = base.effect("sqrt_outflow")
    if e is not None:
        return [dict(e.params)]
    given = {k: v for k, v in st.get("sqrt_outflow", {}).items()}
    if {"k1", "b"} <= set(given):
        return [{**cascade.defaults, **given}]
    n = base.order
    out = []
    us, ys = float(np.mean(u)), float(np.mean(y))
    for perm in itertools.permutations(range(n)):
        try:
            out.append(from_linear(base.num, base.den, us, ys, perm))
        except MorbenchError:
            continue
    # a grid from the data alone: equal stores, time constants from 5 samples to a tenth of
    # the record, the empty level a little or well below the lowest output
    T = y.size * dt
    for tc in np.geomspace(5 * dt, T / 10, 6):
        for zero in (float(np.min(y) - 0.05 * np.ptp(y)), float(np.min(y) - 0.5 * np.ptp(y))):
            out.append(from_poles(np.full(n, 1.0 / tc), ys - zero, us, ys))
    return out


def _reversed_stores(prob: _Cascade, th: np.ndarray, us: float, y: np.ndarray) -> np.ndarray:
    """A start with the stores' linearized poles in the reverse order (same steady output and
    zero, levels at that steady state): the output's transfer function is symmetric in the
    poles, only the square roots tell the stores apart, so the fit may settle in either."""
    k, b, zero, levels, caps = prob.unpack(th)
    xs = (b * max(us, 1e-12) / k) ** 2
    p = k / (2.0 * np.sqrt(xs))
    q = from_poles(p[::-1], float(xs[-1]), us, float(xs[-1] + zero))
    e = prob.cascade(**q)
    lv = levels_from_output(e, prob.n, (float(levels[-1] + zero), float(y[1] - y[0]) / prob.dt))
    return prob.pack(q, lv, caps or None)


def fit_cascade(u, y, dt, base: Model, kinds, *, cascade, overflow, starts=None,
                max_nfev: int = 120, label: str = "fit", hold: str = "zoh", **_ignored) -> Any:
    """Output-error fit of ``base``'s order as a square-root cascade with ``kinds``
    (``sqrt_outflow`` and optionally ``overflow``); a :class:`~morbench.diagnosis.oefit.
    FitResult` whose ``x0`` is the initial (output, output rate) and ``levels`` the fitted
    store levels at the samples.  ``cascade`` and ``overflow``: the effect classes to build
    (:meth:`~morbench.diagnosis.effects.sqrt_outflow.SqrtOutflow.fitter` gives them); the
    fitted model is of ``base``'s class."""
    bad = sorted(set(kinds) - {"sqrt_outflow", "overflow"})
    if bad:
        raise MorbenchError(f"sqrt_outflow is not combined with {' or '.join(bad)} in this "
                            "version")
    u = np.asarray(u, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    n = base.order
    prob = _Cascade(u, y, dt, n, "overflow" in kinds, hold, (type(base), cascade, overflow))
    lo, hi = prob.bounds()
    best = None
    for st in starts or [{}]:
        for p in _param_starts(base, st, u, y, dt, cascade):
            e = cascade(**p)
            lv = [levels_from_output(e, n, st.get("x0", (y[0], (y[1] - y[0]) / dt)))]
            q = p["b"] * max(float(u[0]), 1e-9)
            lv.append((q / e.stores(n)) ** 2)  # the steady state of the first input
            caps = None
            if prob.ov:
                caps = dict(st.get("overflow") or {})
                caps.setdefault("level1", 1.5 * float(max(lv[0][0], lv[1][0], 1e-6)))
                caps.setdefault("share", 0.5)
                caps.setdefault("level2", max(float(np.max(y)) - p["zero"], 1e-6))
            for levels in lv:
                th = np.clip(prob.pack(p, levels, caps), lo, hi)
                r = prob.residual(th)
                c = float(r @ r)
                if best is None or c < best[0]:
                    best = (c, th)
    def solve(th0):
        return least_squares(prob.residual, th0, bounds=(lo, hi), x_scale="jac",
                             max_nfev=max_nfev, method="trf", xtol=1e-12, ftol=1e-12)

    sol = solve(best[1])
    if n > 1 and sol.status > 0:  # the stores in reverse: the same linearization
        swapped = solve(np.clip(_reversed_stores(prob, sol.x, float(np.mean(u)), y), lo, hi))
        if swapped.cost < sol.cost:
            sol = swapped
    th = sol.x
    r = prob.residual(th)
    N, k = y.size, th.size
    rss = float(r @ r)
    s2 = rss / max(1, N - k)
    unc: dict[str, float] = {}
    try:
        cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
        for j, nm in enumerate(prob.names):
            if nm.startswith("x0."):
                continue
            sd = math.sqrt(max(cov[j, j], 0.0))
            kind, pn = nm.split(".", 1)
            logp = pn in {cascade.kind: cascade, overflow.kind: overflow}[kind].log_params
            unc[nm] = float(math.exp(th[j]) * sd if logp else sd)
    except np.linalg.LinAlgError as exc:  # pinv's SVD did not converge: no standard errors
        warnings.warn(f"the tank cascade's standard errors are not reported: the Jacobian's "
                      f"pseudo-inverse failed ({exc}); the fitted values stand",
                      MorbenchWarning, stacklevel=2)
    model = prob.model(th, label)
    X = prob.states(th)
    e = model.effect("sqrt_outflow")
    kk = e.stores(n)
    rate = (kk[-2] * math.sqrt(X[0, -2]) if n > 1 else e.params["b"] * u[0]) \
        - kk[-1] * math.sqrt(X[0, -1])
    x0 = (float(X[0, -1] + e.params["zero"]), float(rate))
    out = FitResult(model, y - r, r, rss, k, _bic(rss, N, k), unc, int(sol.nfev),
                    note="initial levels [" + ", ".join(f"{v:.4g}" for v in X[0]) + "]",
                    hold=hold)
    out.converged = bool(sol.status > 0)
    out.x0 = x0
    out.levels = X
    return out
