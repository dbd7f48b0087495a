"""Time-domain optimal reduction in the manner of Sakr and Bahgat (Shen Example 6, eq. 3.27).

The reduced model's parameters minimise the integral squared error (ISE) between the impulse
(or step) responses of plant and model over [0, Ts]::

    J = sum_k (h0(t_k) - hr(t_k))^2,   t_k = linspace(0, Ts, n_points)

on exactly the grid that ``morbench.score.ser_t`` scores (2001 points), so minimising ``J``
maximises SER_t (eq. 3.1).  Choices, all stated:

* **Stable parametrization**: the monic denominator is a product of quadratics
  ``s^2 + a1 s + a0`` (plus one ``s + c`` when the order is odd) with ``a1 = ws e^p``,
  ``a0 = ws^2 e^q``, ``c = ws e^u``; every such polynomial is Hurwitz and every Hurwitz
  polynomial has this form, so the search is over stable models only.
* **Variable projection**: for given poles the response is linear in the numerator coefficients
  (and the feedthrough ``d``), so those are solved exactly by (equality-constrained) linear
  least squares inside the residual; ``scipy.optimize.least_squares`` (trust-region reflective)
  then works on the r pole parameters alone.
* **Exact-simulation residuals**: the responses of ``s^j / D(s)`` are the states of the
  controllable companion realization, propagated with the matrix exponential on the uniform
  grid (exact for impulse and step inputs); the plant's response is
  ``morbench.score.time_response`` (also exact).
* **Steady-state constraint** (``steady_state=True``, default, the variant Sakr and Bahgat found
  better): the model's DC gain equals the plant's (the step response settles where the plant's
  does), a linear equality on the numerator.
* **Numerator degree**: ``num_degree`` = r by default (non-strictly proper, feedthrough ``d``:
  the class of eq. 3.27 and of ``bt-matchdc``, so that starting from ``bt-matchdc`` the fit
  can only improve on it); ``num_degree = r - 1`` gives a strictly proper model.
  For impulse responses ``d`` (a Dirac ``d delta(t)``) is invisible to the ISE, so with the
  steady-state constraint ``d`` is whatever makes the DC gain right — exactly the form of
  eq. 3.27 (strictly proper part + constant) — and without it ``d = 0``.
* **Start**: the poles of ``init`` (default the ``bt-matchdc`` model; a reducer name or a
  system), unstable poles reflected into the left half plane.

The returned transfer function carries ``info``: solver status and message, ``converged``,
function evaluations, initial and final cost and SER_t, the start, the grid.

``fit_output_error`` fits measured data: an output-error ("response curve fitting", Denery
1971 §2.2) fit of a model driven by a sampled input, through the suite's one output-error
engine, :func:`morbench.core.outputerror.fit_linear`.  The parameterization, variable projection
and the basis responses are the engine's too (:mod:`morbench.core.outputerror`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.outputerror import (
    VarPro,
    basis_responses,
    den_from_params,
    fit_linear,
    params_from_poles,
    solve_varpro,
)
from morbench.core.plants import as_dense
from morbench.core.plugins import Option, ReducerBase, reduce_with
from morbench.core.score import ser_db, time_grid, time_response
from morbench.core.systems import check_order, check_plant, poles

__all__ = [
    "TimeFit",
    "den_from_params",
    "fit_output_error",
    "h2_error",
    "impulse_ise",
    "params_from_poles",
]


# ---------------------------------------------------------------- H2 / ISE


def impulse_ise(plant: ct.LTI, model: ct.LTI, horizon: float, n_points: int = 20001) -> float:
    """ISE of the impulse-response difference over [0, horizon] (trapezoid rule, exact samples).

    Feedthrough (Dirac) parts are left out, as in ``morbench.score.time_response``.
    """
    t = time_grid(horizon, n_points)
    e = time_response(plant, "impulse", t) - time_response(model, "impulse", t)
    return float(np.trapezoid(e**2, t))


def h2_error(plant: ct.LTI, model: ct.LTI) -> float:
    """H2 norm of the strictly proper part of ``plant - model`` via the Lyapunov equation.

    ``||E||_2^2 = C P C^T`` with ``A P + P A^T + B B^T = 0``; equals ``impulse_ise`` over
    [0, inf).  ``inf`` when the error system is unstable.
    """
    from scipy.linalg import solve_continuous_lyapunov

    err = ct.ss(plant) - ct.ss(model)
    if err.nstates == 0:
        return 0.0
    if np.any(np.linalg.eigvals(err.A).real >= 0):
        return math.inf
    p = solve_continuous_lyapunov(err.A, -err.B @ err.B.T)
    return float(math.sqrt(max(float((err.C @ p @ err.C.T)[0, 0]), 0.0)))


# ---------------------------------------------------------------- the fit


def _initial_model(init: Any, plant: ct.LTI, order: int, band: Band | None,
                   start_settings: dict[str, Any]) -> tuple[ct.LTI, str]:
    if init is None:
        init = "bt-matchdc"
    if isinstance(init, str):
        return reduce_with(init, plant, order, band, start_settings.get(init)), init
    if isinstance(init, ct.LTI):
        return init, "given model"
    raise MorbenchError(
        f"init must be a reducer name or a python-control system, got {type(init).__name__}"
    )


class TimeFit(ReducerBase):
    """Sakr-Bahgat-style time-domain optimum: min ISE of impulse/step responses over [0, Ts].

    Options: ``response`` ("impulse"/"step"; default the case's, else "step"), ``horizon``
    (Ts; default the case's), ``steady_state`` (DC-gain constraint, default True),
    ``num_degree`` (default r: non-strictly proper, as eq. 3.27; r-1: strictly proper),
    ``init`` (start model: reducer name or system, default "bt-matchdc"),
    ``n_points`` (grid, default 2001 as SER_t), ``max_nfev`` (default 400).
    Diagnostics in ``model.info``.
    """

    name = "timefit"
    option_spec = {
        "response": Option("str", choices=("step", "impulse"), nullable=True),
        "horizon": Option("float", lo=0, lo_strict=True, nullable=True, help="Ts, s"),
        "steady_state": Option("bool", help="match the DC gain (Sakr-Bahgat constraint)"),
        "num_degree": Option("int", lo=0, nullable=True, help="numerator degree (default r)"),
        "init": Option("any", help="start model: reducer name or system (default bt-matchdc)"),
        "n_points": Option("int", lo=10, hi=1_000_000, help="time samples over [0, Ts]"),
        "max_nfev": Option("int", lo=1, hi=100_000),
    }
    description = "time-domain ISE optimum of impulse/step response (Sakr-Bahgat manner)"
    needs = "plant"
    uses_band = False

    #: the case's response and horizon are the defaults; starts get their own case values
    case_settings = ("response", "horizon", "start_settings")

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.TransferFunction:
        plant = as_dense(plant, self.name)  # a sparse plant is densified within the limit
        s = settings or {}
        response = s.get("response")
        horizon = s.get("horizon")
        steady_state = bool(s.get("steady_state", True))
        num_degree = s.get("num_degree")
        init = s.get("init")
        n_points = s.get("n_points", 2001)
        max_nfev = s.get("max_nfev", 400)
        check_plant(plant, need_stable=True)
        order = check_order(plant, order)
        if response is None:
            response = "step"
        if response not in ("step", "impulse"):
            raise MorbenchError(f"response must be 'step' or 'impulse', got '{response}'")
        if horizon is None:
            raise MorbenchError("timefit needs a horizon Ts: pass horizon=<seconds> or a case")
        num_degree = order if num_degree is None else num_degree
        if isinstance(num_degree, bool) or not isinstance(num_degree, (int, np.integer)):
            raise MorbenchError(f"num_degree must be an integer, got {num_degree!r}")
        num_degree = int(num_degree)
        if not 0 <= num_degree <= order:
            raise MorbenchError(f"num_degree must be between 0 and the order {order}")
        t = time_grid(float(horizon), int(n_points))
        h0 = time_response(plant, response, t)
        t0 = time.perf_counter()
        start, start_name = _initial_model(init, plant, order, band,
                                           dict(s.get("start_settings") or {}))
        p0 = poles(start)
        ws = float(np.exp(np.mean(np.log(np.maximum(np.abs(p0), 1e-12)))))
        theta0 = params_from_poles(p0, order, ws)
        dc = complex(plant(0j)).real if steady_state else None
        d_col = np.zeros_like(t) if response == "impulse" else np.ones_like(t)
        vp = VarPro(
            h0, lambda den: basis_responses(den, t, response), order, num_degree, ws, d_col, dc
        )
        res0 = vp.residual(theta0)
        sol = solve_varpro(vp, theta0, int(max_nfev))
        model = vp.model(sol.x)
        ser0 = ser_db(h0, res0)
        ser1 = ser_db(h0, sol.fun)
        model.info = {
            "method": "timefit",
            "response": response,
            "horizon": float(horizon),
            "n_points": int(n_points),
            "steady_state": bool(steady_state),
            "num_degree": num_degree,
            "init": start_name,
            "solver": "scipy.optimize.least_squares (trf), variable projection",
            "status": int(sol.status),
            "message": str(sol.message),
            "converged": bool(sol.status > 0),
            "nfev": int(sol.nfev),
            "cost_initial": float(0.5 * res0 @ res0),
            "cost_final": float(sol.cost),
            "ser_t_initial_db": ser0,
            "ser_t_final_db": ser1,
            "optimality": float(sol.optimality),
            "time_s": time.perf_counter() - t0,
            "stable": bool(np.all(poles(model).real < 0)),
        }
        return model


def fit_output_error(
    t: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    num_degree: int,
    den_degree: int,
    init: Any = None,
    *,
    max_nfev: int = 400,
) -> ct.TransferFunction:
    """Output-error fit ("response curve fitting", Denery 1971 §2.2) to sampled I/O data.

    Minimises ``sum_k (y_k - yhat_k)^2`` where ``yhat`` is the response of
    ``N(s)/D(s)`` (``deg N = num_degree <= den_degree = deg D``, D monic and Hurwitz by
    construction) to ``u`` held constant between samples (zero-order hold), plus the free
    response of an estimated initial state.  ``t`` must be uniform.  ``init``: a start model
    (python-control system) or ``None``, which starts from poles spread log-uniformly in
    [2/T, 0.5/dt] rad/s.  Returns the model with ``info``.

    This is a thin front end to :func:`morbench.core.outputerror.fit_linear`, the suite's one
    output-error engine (variable projection over stable pole factors), without effects; the
    diagnosis workbench adds effects, several starts and information criteria on top.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    u = np.asarray(u, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if not (t.size == u.size == y.size) or t.size < 3:
        raise MorbenchError("t, u and y must be 1-D arrays of the same length (at least 3)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise MorbenchError("t, u and y must be finite (no NaN or inf); clean or cut the record")
    dtv = np.diff(t)
    if np.any(dtv <= 0) or np.ptp(dtv) > 1e-6 * dtv.mean():
        raise MorbenchError("t must be uniformly spaced and increasing; resample the data")
    if not (isinstance(den_degree, (int, np.integer)) and den_degree >= 1):
        raise MorbenchError(f"den_degree must be a positive integer, got {den_degree!r}")
    if not 0 <= num_degree <= den_degree:
        raise MorbenchError(f"num_degree must be between 0 and den_degree, got {num_degree}")
    r = int(den_degree)
    dt = float(dtv.mean())
    if init is None:
        wlo, whi = 2.0 / (t[-1] - t[0]), 0.5 / dt
        p0 = -np.logspace(math.log10(wlo), math.log10(whi), r + 2)[1:-1].astype(complex)
    elif isinstance(init, ct.LTI):
        p0 = poles(init)
        if p0.size != r:
            raise MorbenchError(f"init has {p0.size} poles but den_degree is {r}")
        p0 = np.where(p0.real >= 0, -np.abs(p0.real) - 1e-6 + 1j * p0.imag, p0)
    else:
        raise MorbenchError("init must be a python-control system or None")
    den0 = np.real(np.poly(p0))
    res = fit_linear(u, y, dt, den0, int(num_degree) + 1, max_nfev=int(max_nfev))
    model = ct.tf(res.num, res.den)
    model.info = {
        "method": "output-error (morbench.outputerror: variable projection, ZOH input, "
                  "estimated initial state)",
        "converged": res.converged,
        "nfev": res.nfev,
        "rss": res.rss,
        "bic": res.bic,
        "fit_db": ser_db(y, res.residual),
    }
    return model
