"""One output-error fitter of the grey-box model: variable projection over what enters linearly.

Given a record ``u[k], y[k]`` (interval ``dt``, the input's hold ZOH or FOH) and a model of known
structure (a :class:`~morbench.diagnosis.lfr.fit_parts.LinearSpec` and effects at their start
values), :func:`fit_greybox` minimizes the output error::

    min_p  sum_k (y[k] - y_hat[k; p])^2,   y_hat = the sampled output of the model,
                                           simulated under the record's hold             (1)

**Projected** (solved by linear least squares inside every residual, variable projection,
Golub and Pereyra 1973; :mod:`~morbench.diagnosis.lfr.fit_problem`, eq. 1): constants added at
the output (an output offset), the numerators of the branches the forces do not act on (a
flexible mode beside the mass; every branch of a model without internal force) and the initial
state of the states off the forces' loop (their free responses).  **Iterated** by
``scipy.optimize.least_squares`` (trust-region reflective, the bounds the effects declare,
``a_k >= 0`` for the denominators): the denominators, the marked branch's numerator (the input
gain ``b0``: with a force on the mass the output is not linear in it), the effects' parameters
and, with ``x0="free"``, the initial state of the loop (position, velocity, lag and memory
states), by forward differences of the projected residual (step ``diff_step`` of each
parameter's size).  The search runs on the parameters divided by their start's size.

**Covariance**: :mod:`~morbench.diagnosis.lfr.fit_covariance`, ``sigma^2 (J^T J)^{-1}`` with
``sigma^2 = RSS / (N - p)``, ``J`` the full residual's Jacobian at the minimum (forward
differences for the iterated parameters, the projected coefficients held; ``-M`` for the
projected), ``p`` every estimated parameter (the free-response coefficients too).

**Failure rule**: a fit whose SER is below the start's, whose output is not finite, or where
``least_squares`` returned ``status <= 0`` has failed: the result says why
(:attr:`GreyBoxFit.failure`) and carries the start model with NaN for its SER, RSS and
standard errors; a diverged fit is never a number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from morbench.core.errors import MorbenchError
from morbench.core.outputerror import check_hold, inside
from morbench.core.record import Record
from morbench.core.score import ser_db

from .effect import Effect
from .fit_covariance import covariance, forward_jacobian
from .fit_parts import LinearSpec
from .fit_problem import FitProblem
from .model import GreyBox
from .simulate import simulate

__all__ = ["GreyBoxFit", "fit_greybox", "fit_record"]


@dataclass
class GreyBoxFit:
    """A grey-box output-error fit (module docstring).

    ``names``/``values``/``stderr``: every estimated parameter (iterated, projected, then the
    free-response coefficients ``free[i]``); ``projected`` names the projected ones, ``fixed``
    holds the ones held at their start.  ``x0``/``xi0``: the fitted initial states (the linear
    path's, the memory's).  ``nfev``: ``least_squares``' residual evaluations; ``nsim``: every
    simulation of the model (its Jacobians' too).
    """

    model: GreyBox
    linear: LinearSpec
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    projected: tuple[str, ...]
    fixed: dict[str, float]
    x0: np.ndarray
    xi0: np.ndarray
    yhat: np.ndarray
    residual: np.ndarray
    rss: float
    ser_db: float
    ser_start_db: float
    hold: str
    nfev: int
    nsim: int
    status: int
    failure: str | None = None
    covariance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def success(self) -> bool:
        return self.failure is None

    @property
    def params(self) -> dict[str, float]:
        return dict(zip(self.names, self.values.tolist(), strict=True))

    @property
    def se(self) -> dict[str, float]:
        return dict(zip(self.names, self.stderr.tolist(), strict=True))


def _check(u, y, dt) -> tuple[np.ndarray, np.ndarray, float]:
    u = np.asarray(u, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if u.size != y.size or u.size < 10:
        raise MorbenchError(f"the record needs one input and one output of the same length "
                            f"(at least 10 samples), got {u.size} and {y.size}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise MorbenchError("the record has NaN or inf samples; remove or fill them")
    if isinstance(dt, bool) or not (isinstance(dt, int | float | np.floating)
                                    and math.isfinite(dt) and dt > 0):
        raise MorbenchError(f"dt = {dt!r} must be a finite sample interval > 0 (seconds)")
    return u, y, float(dt)


class _Counted:
    """The problem's residual, counted, with the last value kept for the Jacobian."""

    def __init__(self, prob: FitProblem) -> None:
        self.prob, self.n, self.last = prob, 0, (None, None)

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        self.n += 1
        r = self.prob.residual(theta)
        self.last = (theta.copy(), r)
        return r

    def at(self, theta: np.ndarray) -> np.ndarray:
        t, r = self.last
        return r if t is not None and np.array_equal(t, theta) else self(theta)


def fit_greybox(linear: LinearSpec, effects: Sequence[Effect], u, y, dt: float,
                hold: str = "zoh", *, fixed: Iterable[str] = (), x0: str = "free",
                max_nfev: int = 60, diff_step: float = 1e-5) -> GreyBoxFit:
    """Fit the grey-box model ``linear`` + ``effects`` (start values) to the record (1).

    Parameters
    ----------
    linear : the linear part's branches, its coefficients the start.
    effects : the effects (any place), their parameters the start.
    u, y : 1-D arrays of one length (the input and the measured output).
    dt : the sample interval.
    hold : ``"zoh"`` or ``"foh"``: the simulation is exact under it.
    fixed : names (:attr:`GreyBoxFit.names` style: ``lin.a0``, ``bouc_wen.nu``, ``x0[1]``) held
        at their start values.
    x0 : ``"free"``: every initial state estimated; ``"rest"``: the record starts at rest.
    max_nfev : ``least_squares``' limit of residual evaluations.
    diff_step : the forward-difference step, relative to each iterated parameter's size.

    Returns
    -------
    GreyBoxFit
        The fitted model, the estimates with their standard errors, the SER (dB) under
        ``hold``, or the failure (module docstring).
    """
    u, y, dt = _check(u, y, dt)
    hold = check_hold(hold)
    if not isinstance(linear, LinearSpec):
        raise MorbenchError("linear must be a LinearSpec; build one with LinearSpec.mass(a1, "
                            "a0, b0) or LinearSpec.tf(num, den)")
    prob = FitProblem(linear, effects, u, y, dt, hold, fixed, x0)
    res = _Counted(prob)
    sc = prob.scale
    lo = np.array([p.lo for p in prob.iter]) / sc
    hi = np.array([p.hi for p in prob.iter]) / sc
    t0 = inside(np.array([p.value for p in prob.iter]) / sc, lo, hi)
    r0 = res(t0)
    ser0 = ser_db(y, r0)
    if t0.size == 0:
        return _result(prob, res, t0, 1, ser0, None)
    steps = diff_step * np.maximum(np.abs(t0), 1.0)

    def jac(theta: np.ndarray) -> np.ndarray:
        return forward_jacobian(res, theta, res.at(theta), steps, lo, hi)

    sol = least_squares(res, t0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                        max_nfev=max_nfev, xtol=1e-10, ftol=1e-10, gtol=1e-10)
    return _result(prob, res, sol.x, int(sol.status), ser0, sol)


def _result(prob: FitProblem, res: _Counted, theta: np.ndarray, status: int, ser0: float,
            sol) -> GreyBoxFit:
    """The fit at ``theta``: the model, its simulation, the covariance, or the failure."""
    r, coef, _, M = prob.solve(theta)
    model, lin, x0, xi0 = prob.fitted(theta, coef)
    with np.errstate(all="ignore"):
        yhat = simulate(model, prob.u, prob.dt, prob.hold, x0=x0, xi0=xi0)
    e = prob.y - yhat
    ser = ser_db(prob.y, e)
    failure = None
    if status <= 0:
        failure = f"least_squares stopped with status {status} ({getattr(sol, 'message', '')})"
    elif not (np.all(np.isfinite(yhat)) and math.isfinite(ser)):
        failure = "the fitted model's output is not finite (it diverged)"
    elif ser < ser0 - 1e-6:
        failure = f"the fit's SER {ser:.2f} dB is below the start's {ser0:.2f} dB"
    fixed = {p.name: p.value for p in prob.params if p.role == "fixed"}
    names = tuple(prob.names_free)
    nfev = int(sol.nfev) if sol is not None else 1
    if failure is not None:
        start = np.array([p.value for p in prob.iter + prob.proj]
                         + [math.nan] * (len(names) - len(prob.iter) - len(prob.proj)))
        nan = np.full(len(names), math.nan)
        return GreyBoxFit(prob.model0, prob.linear, names, start, nan,
                          tuple(p.name for p in prob.proj), fixed,
                          np.zeros(prob.model0.order), np.zeros(prob.model0.n_memory),
                          np.full(prob.y.size, math.nan), np.full(prob.y.size, math.nan),
                          math.nan, math.nan, ser0, prob.hold, nfev, res.n, status, failure)
    rss = float(e @ e)
    J = _full_jacobian(prob, res, theta, coef, M)
    cov, se, _ = covariance(J, rss)
    vals = np.r_[theta * prob.scale, coef]
    return GreyBoxFit(model, lin, names, vals, se, tuple(p.name for p in prob.proj), fixed,
                      x0, xi0, yhat, e, rss, ser, ser0, prob.hold, nfev, res.n, status, None,
                      cov)


def _full_jacobian(prob: FitProblem, res: _Counted, theta: np.ndarray, coef: np.ndarray,
                   M: np.ndarray) -> np.ndarray:
    """``dr/dp`` of the full residual ``y - y_base(theta) - M(theta) coef`` in the parameters'
    own units: forward differences for the iterated ones (``coef`` held), ``-M`` for the
    projected."""
    def full(t: np.ndarray) -> np.ndarray:
        res.n += 1
        yb, Mt = prob.design(t)
        return prob.y - yb - Mt @ coef

    if theta.size:
        f0 = prob.y - prob.design(theta)[0] - M @ coef
        steps = 1e-5 * np.maximum(np.abs(theta), 1.0)
        lo = np.array([p.lo for p in prob.iter]) / prob.scale
        hi = np.array([p.hi for p in prob.iter]) / prob.scale
        Jt = forward_jacobian(full, theta, f0, steps, lo, hi) / prob.scale
    else:
        Jt = np.zeros((prob.y.size, 0))
    return np.column_stack([Jt, -M]) if M.shape[1] else Jt


def fit_record(linear: LinearSpec, effects: Sequence[Effect], record: Record,
               **options) -> GreyBoxFit:
    """:func:`fit_greybox` on a SISO :class:`~morbench.core.record.Record` under its declared
    hold (``auto`` is refused: :func:`morbench.core.hold.judge_hold` chooses one)."""
    u, y = record.siso("the grey-box fit")
    if record.hold not in ("zoh", "foh"):
        raise MorbenchError(f"the record's hold is '{record.hold}'; declare zoh or foh "
                            "(Record(..., intersample='zoh'), or let judge_hold choose)")
    return fit_greybox(linear, effects, u, y, record.dt, record.hold, **options)
