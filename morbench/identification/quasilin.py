"""Denery's equation-error, output-error and combined identification (NASA TN D-6468, ch. IV).

The unknown system is written in the canonical form of :mod:`morbench.core.canonical` and modelled
*with error feedback* (eqs. 4.3-4.5)::

    x' = F_N x + G u + K y,     y_hat = H_N x + L y,     x(0) = x0

with F_N and H_N chosen (the structure fixes where K and L can reach, eq. 4.11).  The response is
linear in gamma = (K, L, dG, dx0) (4.6) and its gradient A(t) solves the sensitivity equations
(4.9), so one weighted least-squares solve (4.8) gives the estimates (4.10)::

    H = (I - L)^-1 H_N,   F = F_N + K H,   G = G_N + dG,   x0 = x0_N + dx0.

* **equation error** (section 4.2): the sensitivity equations are driven by the *measured* y;
  repeated with F_N, H_N <- F, H until the estimates stop moving (figure 5).  Biased by noise
  (eq. 4.13): the bias does not vanish at the fixed point.
* **output error** (section 4.3, quasi-linearization = Gauss-Newton, appendix A): the same
  equations driven by the *model* response y_N (4.16); each pass is one Gauss-Newton step on
  J = sum (y - y_hat)^T W (y - y_hat) (4.1).  Unbiased (eq. 2.29) but needs a start.
* **combined** (section 4.4, figure 4): ``switch`` equation-error passes, then output error in
  the same computational structure (Denery's flight example switches after two).

Options beyond the book's linear case: an input bias b (u -> u + b, section 6.1.4) and the
initial state (5.3) as unknowns.  The sensitivity solutions use the (p + m + 1) cyclic
construction of chapter V (:func:`morbench.identification.sensitivity.unit_responses`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from morbench.core.canonical import CanonicalStructure, ss_theta
from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold
from morbench.core.record import sample_interval
from morbench.identification.sensitivity import (
    READINGS,
    exact_f_sensitivities,
    simulate,
    unit_responses,
)

#: Denery's readings of the input besides the holds (how the input is read between samples)
EXTRA_READINGS = tuple(r for r in READINGS if r not in ("zoh", "foh"))

__all__ = [
    "DIVERGENCE_MARGIN", "SCHEDULES", "STALL_STEP", "QuasilinResult", "StateModel",
    "default_structure",
    "divergence", "fit", "identify",
    "nominal_model", "uniform_dt",
]

SCHEDULES = ("equation-error", "output-error", "combined")


def option_spec(schedule: str) -> dict:
    """The declared options of the plugin running ``schedule`` (one place for all three)."""
    from morbench.core.plugins import Option

    spec = {
        "max_iter": Option("int", lo=1, hi=1000, help="iteration limit (30)"),
        "tol": Option("float", lo=0, lo_strict=True, help="relative step that stops (1e-10)"),
        "estimate_x0": Option("bool", help="treat the initial state as unknown (false)"),
        "estimate_bias": Option("bool", help="treat a constant input bias as unknown (false)"),
        "structure": Option("any", help="Denery's p_i per output (default: figure 2)"),
        "weights": Option("any", help="diagonal of W per output (default 1/var(y))"),
        "nominal_pole": Option("float", lo=0, lo_strict=True,
                               help="poles -x of the default start F_N (1.0)"),
        "start": Option("any", help="a StateModel to start from (default: nominal)"),
        "step_control": Option("bool", help="halve output-error steps that raise the cost "
                               "(false: Denery's full quasi-linearization step)"),
        "exact_sensitivity": Option(
            "bool", help="output-error passes: exact sampled-model sensitivities (true) or "
            "Denery's (4.16) driven by the sampled y_N (false)"),
    }
    if schedule == "combined":
        spec["switch"] = Option("int", lo=0, hi=1000,
                                help="equation-error passes before output error (2)")
    return spec


@dataclass
class StateModel:
    """A model in canonical coordinates: x' = F x + G (u + bias), y = H x, x(0) = x0."""

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    x0: np.ndarray
    bias: np.ndarray

    def copy(self) -> StateModel:
        return StateModel(*(np.array(v, dtype=float) for v in
                            (self.F, self.G, self.H, self.x0, self.bias)))

    def response(self, u: np.ndarray, dt: float, reading: str) -> np.ndarray:
        X = simulate(self.F, self.G, u + self.bias, dt, self.x0, reading)
        return X @ self.H.T


@dataclass
class QuasilinResult:
    """What the algorithm knows: the estimate, its history, and its white-noise covariance."""

    model: StateModel
    structure: CanonicalStructure
    converged: bool
    iterations: int
    modes: list[str]
    history: list[dict[str, Any]]
    gamma_names: list[str]
    gamma_cov: np.ndarray | None
    theta: np.ndarray
    theta_names: list[str]
    theta_cov: np.ndarray | None
    residual_mse: np.ndarray
    y_model: np.ndarray
    warnings: list[str] = field(default_factory=list)
    #: Why the estimate is not one ("" when it is): the iteration diverged, its output-error
    #: cost ended above its start's (:func:`divergence`).
    failure: str = ""


def nominal_model(structure: CanonicalStructure, n_inputs: int, pole: float = 1.0) -> StateModel:
    """A start 'considerably different' from anything (Denery section 6.1.1): every observability
    block a companion with all poles at -pole, G = 0, x0 = 0, free H entries 0."""
    n = structure.n
    F = structure.F_fixed.copy()
    for i, si in enumerate(structure.s):
        p = structure.p[i]
        coeff = np.poly(-pole * np.ones(p))  # s^p + c1 s^{p-1} + ...
        for k in range(p):
            F[si + k, si] = -coeff[k + 1]
    return StateModel(F, np.zeros((n, n_inputs)), structure.H_fixed.copy(), np.zeros(n),
                      np.zeros(n_inputs))


def _gamma_layout(structure: CanonicalStructure, g_free: np.ndarray, x0: bool, bias: bool,
                  r: int) -> list[tuple[str, tuple[int, int]]]:
    lay: list[tuple[str, tuple[int, int]]] = []
    Kf, Lf = structure.K_free(), structure.L_free()
    lay += [("K", (a, b)) for b in range(Kf.shape[1]) for a in range(Kf.shape[0]) if Kf[a, b]]
    lay += [("L", (a, b)) for b in range(Lf.shape[1]) for a in range(Lf.shape[0]) if Lf[a, b]]
    lay += [("G", (a, b)) for b in range(r) for a in range(g_free.shape[0]) if g_free[a, b]]
    if x0:
        lay += [("x0", (a, 0)) for a in range(structure.n)]
    if bias:
        lay += [("bias", (b, 0)) for b in range(r)]
    return lay


def _apply(model: StateModel, lay, gamma: np.ndarray) -> StateModel:
    """Estimates (4.10) from gamma at the nominal model."""
    n, m = model.F.shape[0], model.H.shape[0]
    K = np.zeros((n, m))
    L = np.zeros((m, m))
    new = model.copy()
    for (kind, (a, b)), v in zip(lay, gamma, strict=True):
        if kind == "K":
            K[a, b] = v
        elif kind == "L":
            L[a, b] = v
        elif kind == "G":
            new.G[a, b] += v
        elif kind == "x0":
            new.x0[a] += v
        else:
            new.bias[a] += v
    new.H = np.linalg.solve(np.eye(m) - L, model.H)
    new.F = model.F + K @ new.H
    return new


def _jacobian(model: StateModel, lay, u, y, dt, mode, reading, method, exact=True):
    """y_N and the matrix of sensitivity functions A (N, m, q) of (4.6)/(4.16).

    Output-error passes with ``exact`` use the exact sensitivities of the sampled model to the
    F parameters (:func:`morbench.identification.sensitivity.exact_f_sensitivities`) instead of
    (4.16) driven
    by the sampled y_N; equation-error passes are always (4.9) driven by the measured y.
    """
    m = model.H.shape[0]
    N = u.shape[0]
    ub = u + model.bias
    XN = simulate(model.F, model.G, ub, dt, model.x0, reading)
    yN = XN @ model.H.T
    drive = y if mode == "ee" else yN
    HT = model.H.T
    need = {kind for kind, _ in lay}
    exact_k = exact and mode == "oe" and "K" in need
    if exact_k:
        kl = [(a, b) for kind, (a, b) in lay if kind == "K"]
        dirs = [np.outer(np.eye(model.F.shape[0])[a], model.H[b]) for a, b in kl]
        SK = dict(zip(kl, exact_f_sensitivities(model.F, model.G, XN, ub, dt, reading, dirs),
                      strict=True))
    # y and y_N are continuous whatever the input's hold: read them linearly between samples
    RK = (unit_responses(model.F, drive, dt, "foh", method=method)
          if "K" in need and not exact_k else None)
    RG = unit_responses(model.F, ub, dt, reading, method=method) if "G" in need else None
    RX = (unit_responses(model.F, drive, dt, reading, homogeneous=True, method=method)
          if "x0" in need else None)
    cols = []
    for kind, (a, b) in lay:
        if kind == "K":
            cols.append(SK[(a, b)] @ HT if exact_k else RK[b][:, :, a] @ HT)
        elif kind == "L":
            c = np.zeros((N, m))
            c[:, a] = drive[:, b]
            cols.append(c)
        elif kind == "G":
            cols.append(RG[b][:, :, a] @ HT)
        elif kind == "x0":
            cols.append(RX[0][:, :, a] @ HT)
        else:
            X = simulate(model.F, model.G[:, [a]], np.ones(N), dt, None, reading)
            cols.append(X @ HT)
    return yN, np.stack(cols, axis=2) if cols else np.zeros((N, m, 0))


def _free_vector(model: StateModel, structure: CanonicalStructure, g_free) -> np.ndarray:
    return np.concatenate([model.F[structure.F_free], model.H[structure.H_free],
                           model.G[g_free], model.x0, model.bias])


def _check_inputs(u, y, structure, dt, switch, reading, schedule):
    if schedule not in SCHEDULES:
        raise MorbenchError(f"unknown schedule '{schedule}'; choose one of {', '.join(SCHEDULES)}")
    reading = check_hold(reading, auto=False, what="input reading", extra=EXTRA_READINGS)
    if not (isinstance(switch, int | np.integer) and not isinstance(switch, bool)) or switch < 0:
        raise MorbenchError(
            f"the switch iteration must be a whole number >= 0 (equation-error passes before "
            f"output error), got {switch!r}")
    if y.shape[1] != structure.m:
        raise MorbenchError(
            f"the canonical structure {list(structure.p)} has {structure.m} outputs but the data "
            f"have {y.shape[1]} output channels; give one p_i per measured output")
    if u.shape[0] != y.shape[0]:
        raise MorbenchError(f"u has {u.shape[0]} samples but y has {y.shape[0]}")
    if not (np.isfinite(dt) and dt > 0):
        raise MorbenchError(f"the sample interval must be positive, got {dt}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise MorbenchError("the data contain NaN or inf; remove or fill those samples")


def fit(
    dt: float,
    u: np.ndarray,
    y: np.ndarray,
    structure: CanonicalStructure,
    *,
    schedule: str = "combined",
    switch: int = 2,
    max_iter: int = 30,
    tol: float = 1e-10,
    start: StateModel | None = None,
    estimate_x0: bool = False,
    estimate_bias: bool = False,
    g_free: np.ndarray | None = None,
    weights: np.ndarray | None = None,
    reading: str = "average",
    nominal_pole: float = 1.0,
    method: str = "cyclic",
    exact_sensitivity: bool = True,
    step_control: bool = False,
) -> QuasilinResult:
    """Run one of Denery's three schedules on sampled data.

    Parameters
    ----------
    dt : float
        Sample interval (uniform samples from t = 0).
    u : (N, r) array, y : (N, m) array
        Measured input and output.
    structure : CanonicalStructure
        From :func:`morbench.core.canonical.denery_structure`; its m must match y's channels.
    schedule : ``"equation-error"``, ``"output-error"`` or ``"combined"``
    switch : int
        Equation-error passes before output error (``combined``; Denery's flight example: 2).
        ``output-error`` without a ``start`` takes one equation-error pass to get one.
    start : StateModel, optional
        Initial F_N, G_N, H_N, x0_N (default :func:`nominal_model`).
    estimate_x0, estimate_bias : bool
        Treat the initial state / a constant input bias as unknowns (section 6.1.4).
    g_free : (n, r) bool array, optional
        Which G entries are unknown (default all; a lower numerator degree fixes leading ones).
    weights : (m,) array, optional
        Diagonal of W in (4.1) (default 1 / variance of each measured output).
    reading : str
        How sampled signals are read between samples (:mod:`morbench.identification.sensitivity`).
    exact_sensitivity : bool
        Output-error passes use the exact sensitivities of the sampled model (default); False
        follows (4.16) literally (sensitivity equations driven by the sampled y_N, an O(dt^2)
        approximation whose fixed point on noisy data is not quite the least-squares point).
    step_control : bool
        Halve an output-error step until the cost does not rise (not in Denery: his
        quasi-linearization takes the full step; off by default).

    Notes
    -----
    The steps, one function each: (1) the problem: checked data, weights, the gamma layout
    (4.6) and the start (:func:`_problem`), and the plan of passes (:func:`_plan`); (2) the
    passes (:func:`_passes`, :func:`_one_pass`): y_N and the sensitivities (4.9)/(4.16), the
    weighted least-squares gamma (4.8), the estimates (4.10), until the relative step is
    below ``tol``, the iteration diverges or the plan ends; (3) the final response, residual,
    theta and the divergence verdict (:func:`_result`, :func:`divergence`); (4) for a
    converged estimate, the covariances (2.32) (:func:`_covariances`).
    """
    prob, model = _problem(dt, u, y, structure, schedule=schedule, switch=switch, tol=tol,
                           start=start, estimate_x0=estimate_x0, estimate_bias=estimate_bias,
                           g_free=g_free, weights=weights, reading=reading,
                           nominal_pole=nominal_pole, method=method,
                           exact_sensitivity=exact_sensitivity, step_control=step_control)
    run = _passes(prob, model, _plan(schedule, switch, max_iter, start is not None))
    return _result(prob, run)


@dataclass
class _Problem:
    """What every pass of :func:`fit` reads (step 1): the data, the weights sqrt(W), the gamma
    layout and the settings."""

    dt: float
    u: np.ndarray
    y: np.ndarray
    structure: CanonicalStructure
    schedule: str
    tol: float
    g_free: np.ndarray
    sw: np.ndarray
    lay: list
    reading: str
    method: str
    exact: bool
    step_control: bool


@dataclass
class _Run:
    """The state of :func:`fit`'s passes (step 2)."""

    model: StateModel
    prev: np.ndarray
    start_model: StateModel | None
    history: list[dict[str, Any]] = field(default_factory=list)
    warn: list[str] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    converged: bool = False
    cost0: float | None = None
    step: float = math.inf


def _problem(dt, u, y, structure, *, schedule, switch, tol, start, estimate_x0, estimate_bias,
             g_free, weights, reading, nominal_pole, method, exact_sensitivity,
             step_control) -> tuple[_Problem, StateModel]:
    """Step 1: the checked data, the weights (default 1 / var(y)), the gamma layout (4.6) and
    the start model (the one given, or :func:`nominal_model`)."""
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    u = u[:, None] if u.ndim == 1 else u
    y = y[:, None] if y.ndim == 1 else y
    _check_inputs(u, y, structure, dt, switch, reading, schedule)
    r = u.shape[1]
    m, n = structure.m, structure.n
    g_free = np.ones((n, r), dtype=bool) if g_free is None else np.asarray(g_free, dtype=bool)
    if weights is None:
        v = np.var(y, axis=0)
        weights = 1.0 / np.where(v > 0, v, 1.0)
    sw = np.sqrt(np.asarray(weights, dtype=float)).reshape(1, m)
    lay = _gamma_layout(structure, g_free, estimate_x0, estimate_bias, r)
    model = start.copy() if start is not None else nominal_model(structure, r, nominal_pole)
    if start is not None:
        model.G = np.where(g_free, model.G, 0.0)
    prob = _Problem(dt, u, y, structure, schedule, tol, g_free, sw, lay, reading, method,
                    exact_sensitivity, step_control)
    return prob, model


def _plan(schedule: str, switch: int, max_iter: int, started: bool) -> list[str]:
    """The passes in order: ``"ee"`` (equation error, 4.9) and ``"oe"`` (output error, 4.16)."""
    if schedule == "equation-error":
        return ["ee"] * max_iter
    if schedule == "combined":
        return ["ee"] * switch + ["oe"] * max_iter
    return ([] if started else ["ee"]) + ["oe"] * max_iter


def _passes(prob: _Problem, model: StateModel, plan: list[str]) -> _Run:
    """Step 2: run the plan's passes until one converges, diverges or the plan ends."""
    run = _Run(model, _free_vector(model, prob.structure, prob.g_free),
               model.copy() if plan and plan[0] == "oe" else None)  # what the iteration improves
    for it, mode in enumerate(plan, start=1):
        if _one_pass(prob, run, plan, it, mode):
            break
    return run


def _one_pass(prob: _Problem, run: _Run, plan: list[str], it: int, mode: str) -> bool:
    """One pass: y_N and the sensitivities A, the weighted least-squares gamma (4.8), the
    estimates (4.10) (halved while the cost rises, with ``step_control``); True to stop."""
    u, y, dt, sw, lay = prob.u, prob.y, prob.dt, prob.sw, prob.lay
    N, m = u.shape[0], prob.structure.m
    model = run.model
    with np.errstate(all="ignore"):
        yN, A = _jacobian(model, lay, u, y, dt, mode, prob.reading, prob.method, prob.exact)
        resid = y - yN
        cost = float(np.sum((resid * sw) ** 2))
        Aw = (A * sw[:, :, None]).reshape(N * m, -1)
    if not (np.isfinite(cost) and np.all(np.isfinite(Aw))):
        run.warn.append(f"diverged at iteration {it} ({mode}): the model response overflowed")
        return True
    run.cost0 = cost if run.cost0 is None else run.cost0
    try:
        gamma, *_ = np.linalg.lstsq(Aw, (resid * sw).reshape(-1), rcond=None)
    except np.linalg.LinAlgError:
        run.warn.append(f"diverged at iteration {it} ({mode}): least squares failed")
        return True
    new = _apply(model, lay, gamma)
    if prob.step_control and mode == "oe":
        new = _controlled_step(prob, model, gamma, new, cost)
    run.modes.append(mode)
    if run.start_model is None and plan[it:it + 1] == ["oe"]:
        run.start_model = new.copy()  # the equation-error start of the output-error passes
    cur = _free_vector(new, prob.structure, prob.g_free)
    if not np.all(np.isfinite(cur)) or (np.isfinite(cost)
                                        and cost > 1e12 * max(run.cost0, 1e-300)):
        run.warn.append(f"diverged at iteration {it} ({mode})")
        run.history.append({"iteration": it, "mode": mode, "cost": cost,
                            "params": cur.tolist()})
        return True
    run.history.append({"iteration": it, "mode": mode, "cost": cost, "params": cur.tolist()})
    run.step = np.max(np.abs(cur - run.prev) / (1.0 + np.abs(cur)))
    run.model, run.prev = new, cur
    last_of_mode = it == len(plan) or plan[it] != mode
    if run.step < prob.tol and (mode == "oe" or prob.schedule == "equation-error"):
        run.converged = True
        return True
    return mode == "ee" and prob.schedule == "equation-error" and last_of_mode


def _controlled_step(prob: _Problem, model: StateModel, gamma: np.ndarray, new: StateModel,
                     cost: float) -> StateModel:
    """Halve the step until the output-error cost does not rise (at most ten times)."""
    for _ in range(10):
        with np.errstate(all="ignore"):
            trial = float(np.sum(((prob.y - new.response(prob.u, prob.dt, prob.reading))
                                  * prob.sw) ** 2))
        if np.isfinite(trial) and trial <= cost * (1 + 1e-12):
            break
        gamma = gamma / 2
        new = _apply(model, prob.lay, gamma)
    return new


def _result(prob: _Problem, run: _Run) -> QuasilinResult:
    """Steps 3-4: the final response, residual and theta, the divergence verdict
    (:func:`divergence`) and, for a converged estimate, the covariances (2.32)."""
    u, y, dt, sw, model = prob.u, prob.y, prob.dt, prob.sw, run.model
    N = u.shape[0]
    converged, warn = run.converged, run.warn
    if not converged and not warn:
        warn.append(f"not converged after {len(run.modes)} iterations (tolerance {prob.tol:g})")
    finite = all(np.all(np.isfinite(v)) for v in (model.F, model.G, model.H))
    with np.errstate(all="ignore"):
        yN = model.response(u, dt, prob.reading) if finite else np.full_like(y, np.nan)
    with np.errstate(all="ignore"):
        resid = y - yN
        mse = np.mean(resid ** 2, axis=0)
    theta, names = ss_theta(model.F, model.G, model.H) if finite else (np.full(1, np.nan), [])
    start_cost = (_oe_cost(run.start_model, u, y, dt, prob.reading, sw)
                  if run.start_model is not None else None)
    failure = divergence(start_cost, float(np.sum(mse * sw.ravel() ** 2)) * N,
                         run.step if "oe" in run.modes and not converged else 0.0)
    if failure:
        converged = False
        warn.append(failure)
    gamma_cov = theta_cov = None
    if finite and converged:
        gamma_cov, theta_cov = _covariances(prob, run, resid, theta)
    gnames = [f"{k}[{a},{b}]" if k in ("K", "L", "G") else f"{k}[{a}]"
              for k, (a, b) in prob.lay]
    return QuasilinResult(model, prob.structure, converged, len(run.modes), run.modes,
                          run.history, gnames, gamma_cov, theta, names, theta_cov, mse, yN, warn,
                          failure)


def _covariances(prob: _Problem, run: _Run, resid: np.ndarray, theta: np.ndarray
                 ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Step 4: cov(gamma) = s^2 (A^T W A)^-1 (2.32) at the estimate, and cov(theta) through
    the central-difference Jacobian of theta(gamma)."""
    model, lay, prev = run.model, prob.lay, run.prev
    N, m = prob.u.shape[0], prob.structure.m
    _, A = _jacobian(model, lay, prob.u, prob.y, prob.dt, "oe", prob.reading, prob.method,
                     prob.exact)
    Aw = (A * prob.sw[:, :, None]).reshape(N * m, -1)
    q = Aw.shape[1]
    dof = max(N * m - q, 1)
    s2 = float(np.sum((resid * prob.sw) ** 2)) / dof
    try:
        gamma_cov = s2 * np.linalg.inv(Aw.T @ Aw)  # (2.32) with W^-1 = s2 W^-1
    except np.linalg.LinAlgError:
        return None, None
    J = np.empty((theta.size, q))
    for j in range(q):
        h = 1e-6 * (1.0 + abs(prev[min(j, prev.size - 1)]))
        e = np.zeros(q)
        e[j] = h
        tp, _ = ss_theta(*_fgh(_apply(model, lay, e)))
        tm, _ = ss_theta(*_fgh(_apply(model, lay, -e)))
        J[:, j] = (tp - tm) / (2 * h)
    return gamma_cov, J @ gamma_cov @ J.T


def _oe_cost(model: StateModel, u, y, dt, reading, sw) -> float:
    with np.errstate(all="ignore"):
        return float(np.sum(((y - model.response(u, dt, reading)) * sw) ** 2))


#: Relative margin by which the final output-error cost may exceed its start's (rounding).
DIVERGENCE_MARGIN = 1e-6
#: The relative step above which an output-error iteration stopped by its limit is still
#: moving (not converged, its digits not settled).  Measured on the F-18 and F-105B cases:
#: iterations stalled at the rounding floor end with steps of 1e-10 to 6e-8, the ones that
#: wander with steps of 1e-4 to 1.
STALL_STEP = 1e-6


def divergence(start_cost: float | None, final_cost: float, last_step: float = 0.0) -> str:
    """Why an output-error fit failed ("" when it did not): its cost is not finite; or it
    ended above the cost of the model it started from (the equation-error start, or the start
    given) by more than :data:`DIVERGENCE_MARGIN` — the iteration made the model worse; or it
    stopped at its iteration limit with a last relative step ``last_step`` above
    :data:`STALL_STEP` — still moving, its estimate is wherever the limit caught it."""
    if not math.isfinite(final_cost):
        return "diverged: the model's output-error cost is not finite"
    if start_cost is not None and math.isfinite(start_cost) and \
            final_cost > start_cost * (1 + DIVERGENCE_MARGIN):
        return ("diverged: the output-error cost ended above its start's (the iteration made "
                "its start worse)")
    if last_step > STALL_STEP:
        return (f"did not converge: still moving at the iteration limit (relative step above "
                f"{STALL_STEP:g})")
    return ""


def _fgh(model: StateModel):
    return model.F, model.G, model.H


def with_start(model: StateModel, **changes: Any) -> StateModel:
    """A copy of ``model`` with some fields replaced (convenience for studies)."""
    return replace(model.copy(), **changes)


def uniform_dt(t: np.ndarray) -> float:
    """The sample interval of uniformly spaced times ``t`` (refused otherwise)."""
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 3:
        raise MorbenchError(f"a record needs at least 3 samples, got {t.size}")
    return sample_interval(t)  # the one time rule (morbench.core.record)


def default_structure(order: int, n_outputs: int) -> tuple[int, ...]:
    """Denery's special case (figure 2): the first n rows of O_b independent, p_i = q + 1 for
    i <= r and q otherwise (q, r the quotient and remainder of n / m)."""
    if order < n_outputs:
        raise MorbenchError(
            f"order {order} is below the number of outputs {n_outputs}; give a structure")
    q, rem = divmod(order, n_outputs)
    return tuple(q + 1 if i < rem else q for i in range(n_outputs))


def identify(t, u, y, order: int, *, schedule: str, num_degree: int | None = None,
             intersample: str = "zoh", structure=None, **options: Any):
    """The identifier front end shared by the ``equation-error``, ``output-error`` and
    ``combined`` plugins: arrays in, :class:`morbench.identification.registry.IdentificationResult`
    out."""
    import control as ct

    from morbench.core.canonical import denery_structure
    from morbench.identification.registry import IdentificationResult

    dt = uniform_dt(t)
    u2 = np.asarray(u, dtype=float)
    y2 = np.asarray(y, dtype=float)
    u2 = u2[:, None] if u2.ndim == 1 else u2
    y2 = y2[:, None] if y2.ndim == 1 else y2
    if not isinstance(order, int | np.integer) or order < 1:
        raise MorbenchError(f"the order must be a whole number >= 1, got {order!r}")
    m = y2.shape[1]
    p = tuple(structure) if structure is not None else default_structure(int(order), m)
    if len(p) != m:
        raise MorbenchError(
            f"the canonical structure {list(p)} has {len(p)} entries but the data have {m} "
            "output channels; give one p_i per measured output")
    if sum(p) != order:
        raise MorbenchError(f"the canonical structure {list(p)} sums to {sum(p)}, not the "
                            f"order {order}")
    st = denery_structure(p)
    intersample = check_hold(intersample, auto=False, extra=EXTRA_READINGS)
    g_free = np.ones((order, u2.shape[1]), dtype=bool)
    siso = m == 1 and u2.shape[1] == 1
    if num_degree is not None and not siso and num_degree != order - 1:
        raise MorbenchError(
            f"a multi-channel model has numerators of degree n-1 = {order - 1} in the canonical "
            f"form; num_degree {num_degree} is for single-input single-output data")
    if num_degree is not None and siso:
        if not 0 <= num_degree <= order - 1:
            raise MorbenchError(f"num_degree must be 0 .. {order - 1}, got {num_degree}")
        g_free[: order - 1 - num_degree] = False
    res = fit(dt, u2, y2, st, schedule=schedule, g_free=g_free, reading=intersample, **options)
    mod = res.model
    theta, names = res.theta, res.theta_names
    cov = res.theta_cov
    if m == 1 and u2.shape[1] == 1 and num_degree is not None:
        keep = order + num_degree + 1
        theta, names = theta[:keep], names[:keep]
        cov = None if cov is None else cov[:keep, :keep]
    finite = bool(np.all(np.isfinite(theta)))
    model = (ct.ss2tf(ct.ss(mod.F, mod.G, mod.H, np.zeros((m, u2.shape[1]))))
             if finite else ct.tf([np.nan], [1.0]))
    info = {
        "schedule": schedule, "modes": res.modes, "intersample": intersample,
        "structure": list(p), "cost": [h["cost"] for h in res.history],
        "x0": mod.x0.tolist(), "bias": mod.bias.tolist(),
        "residual_mse": res.residual_mse.tolist(),
        "F": mod.F.tolist(), "G": mod.G.tolist(), "H": mod.H.tolist(),
    }
    for w in res.warnings:
        import warnings

        from morbench.core.errors import MorbenchWarning

        warnings.warn(f"{schedule}: {w}", MorbenchWarning, stacklevel=3)
    return IdentificationResult(model=model, params=theta, param_names=names, covariance=cov,
                                converged=res.converged, iterations=res.iterations, info=info,
                                warnings=list(res.warnings), failure=res.failure)
