"""The records of an identification case: the true model simulated, initial states and noise
drawn, and the Cramer-Rao bound of the experiment.

Everything here follows the case (:mod:`morbench.identification.cases`): the input law on
``t_k = k dt``, ``k = 0..N-1``; the noise-free output simulated ``exact`` (the input law
integrated in continuous time by ``scipy.integrate.solve_ivp``, DOP853, rtol 1e-11) or from the
samples by ``scipy.signal.lsim`` (``zoh``/``foh``); the noise scaled by eq. 2.124.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import linalg, signal
from scipy.integrate import solve_ivp

from morbench.core.errors import MorbenchError

from .cases import IdentCase, InputLaw

__all__ = ["Experiment", "control_variate_mse", "crlb", "first_order_errors",
           "linearized_covariance", "realization"]


def _law_value(law: InputLaw, t: np.ndarray | float, dt: float) -> np.ndarray:
    p = law.params
    t = np.asarray(t, dtype=float)
    if law.law == "quadratic_chirp":
        return p["amplitude"] * np.sin(p["rate"] * t * t + p["phase"])
    if law.law == "multisine":
        out = np.zeros_like(t)
        for f, a, ph in zip(p["freqs"], p["amps"], p["phases"], strict=True):
            out = out + a * np.sin(2 * np.pi * f * t + ph)
        return out
    if law.law == "step":
        return np.where(t >= p["t0"], float(p["amplitude"]), 0.0)
    raise MorbenchError(f"input law {law.law} has no continuous-time value")  # pragma: no cover


def _input_samples(law: InputLaw, t: np.ndarray, dt: float) -> np.ndarray:
    if law.samples is not None:
        return np.asarray(law.samples, dtype=float)
    if law.law == "prbs":
        hold = law.params["hold"] or 10 * dt
        k = max(1, int(round(hold / dt)))
        rng = np.random.default_rng(int(law.params["seed"]))
        levels = rng.choice([-1.0, 1.0], size=t.size // k + 1)
        return float(law.params["amplitude"]) * np.repeat(levels, k)[: t.size]
    return _law_value(law, t, dt)


def realization(case: IdentCase, theta: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of the case's model (or of ``theta`` in the case's structure).

    ``"controllable"``: MATLAB's ``tf2ss`` form per input channel, ``A = [-a_{n-1} ... -a_0;
    I 0]``, ``B = e_1`` (so ``n m`` states for ``m`` inputs); ``"given"``: the case's
    ``A, B, C, D`` (only for the true parameters).
    """
    if case.initial_state.realization == "given" and theta is None:
        return case.ss  # type: ignore[return-value]
    th = case.theta if theta is None else np.asarray(theta, dtype=float)
    n, nb, p, m = case.order, case.num_degree, case.n_outputs, case.n_inputs
    a = th[:n]  # a0..a_{n-1}
    Ac = np.zeros((n, n))
    Ac[0, :] = -a[::-1]
    Ac[1:, :-1] = np.eye(n - 1)
    A = np.kron(np.eye(m), Ac)
    B = np.kron(np.eye(m), np.eye(n)[:, :1])
    C = np.zeros((p, n * m))
    D = np.zeros((p, m))
    k = n
    for i in range(p):
        for j in range(m):
            b = np.zeros(n + 1)
            b[: nb + 1] = th[k: k + nb + 1]
            k += nb + 1
            d = b[n]  # direct feedthrough when num_degree == n
            c_asc = b[:n] - d * a  # strictly proper remainder, ascending
            C[i, j * n:(j + 1) * n] = c_asc[::-1]
            D[i, j] = d
    return A, B, C, D


@dataclass(frozen=True)
class Experiment:
    """The sampled experiment of a case: time, input, the X0 = 0 noise-free output."""

    case: IdentCase

    @cached_property
    def t(self) -> np.ndarray:
        return np.arange(self.case.n_samples) * self.case.dt

    @cached_property
    def u(self) -> np.ndarray:
        """(N, m) input samples."""
        return np.column_stack([_input_samples(law, self.t, self.case.dt)
                                for law in self.case.inputs])

    def simulate(self, theta: np.ndarray | None = None, x0: np.ndarray | None = None
                 ) -> np.ndarray:
        """(N, p) noise-free output of the model (true, or ``theta``) from ``x0`` (default 0)."""
        A, B, C, D = realization(self.case, theta)
        nx = A.shape[0]
        x0 = np.zeros(nx) if x0 is None else np.asarray(x0, dtype=float)
        if self.case.simulation == "exact":
            laws, dt = self.case.inputs, self.case.dt

            def rhs(tt: float, x: np.ndarray) -> np.ndarray:
                uu = np.array([_law_value(law, tt, dt) for law in laws])
                return A @ x + B @ uu

            sol = solve_ivp(rhs, (0.0, float(self.t[-1])), x0, t_eval=self.t, method="DOP853",
                            rtol=1e-11, atol=1e-13)
            if not sol.success:  # pragma: no cover
                raise MorbenchError(f"simulation of case {self.case.name} failed: "
                                    f"{sol.message}")
            return (C @ sol.y + D @ self.u.T).T
        _, yout, _ = signal.lsim((A, B, C, D), self.u, self.t, X0=x0,
                                 interp=self.case.simulation == "foh")
        return np.asarray(yout, dtype=float).reshape(self.t.size, -1)

    @cached_property
    def y0(self) -> np.ndarray:
        """(N, p) noise-free output from rest: the reference of NSR (eq. 2.124) and of SER."""
        return self.simulate()

    @cached_property
    def n_states(self) -> int:
        return realization(self.case)[0].shape[0]

    @cached_property
    def noise_gain(self) -> float:
        """Std of the colouring filter's output for unit white input (1 for white noise)."""
        nz = self.case.noise
        if nz.kind == "white":
            return 1.0
        imp = signal.lfilter(nz.filter_num, nz.filter_den, np.r_[1.0, np.zeros(4095)])
        return float(np.sqrt(imp @ imp))

    def sigma(self, level: int, y: np.ndarray | None = None) -> np.ndarray:
        """Per-output noise std of level ``level`` (index); ``y`` the run's noise-free output
        for ``scale = "per-run"``."""
        nz = self.case.noise
        lv = nz.levels[level]
        if nz.measure == "sigma":
            return lv.astype(float)
        ref = self.y0 if (nz.scale == "fixed" or y is None) else y
        return lv / 100.0 * np.linalg.norm(ref, axis=0) / np.sqrt(self.t.size)

    def draw_x0(self, rng: np.random.Generator) -> np.ndarray | None:
        """An initial state by the case's law (None for zero)."""
        law = self.case.initial_state
        nx = self.n_states
        if law.law == "zero":
            return None
        if law.law == "normal":
            mean = np.broadcast_to(np.asarray(law.params.get("mean", 0.0), float), (nx,))
            std = np.broadcast_to(np.asarray(law.params.get("std", 1.0), float), (nx,))
            return mean + std * rng.standard_normal(nx)
        lo = np.broadcast_to(np.asarray(law.params.get("low", -1.0), float), (nx,))
        hi = np.broadcast_to(np.asarray(law.params.get("high", 1.0), float), (nx,))
        return lo + (hi - lo) * rng.random(nx)

    def record(self, level: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """One Monte Carlo record ``(y_clean, y_noisy)``, each (N, p): X0 drawn first, then
        the noise (one standard normal stream, outputs in order)."""
        x0 = self.draw_x0(rng)
        # superposition: the forced response from rest plus the exact free response
        yc = self.y0 if x0 is None else self.y0 + (self._free @ x0).reshape(
            self.case.n_outputs, -1).T
        e = rng.standard_normal(yc.shape)
        nz = self.case.noise
        if nz.kind != "white":
            e = signal.lfilter(nz.filter_num, nz.filter_den, e, axis=0) / self.noise_gain
        return yc, yc + e * self.sigma(level, yc)

    def sensitivities(self, rel_step: float = 1e-5) -> np.ndarray:
        """(N p, n_theta) ``d y / d theta`` at the truth, X0 = 0, by central differences of
        :meth:`simulate` (step ``rel_step * max(|theta_i|, 1)``; truncation error ~1e-10)."""
        d = _central_differences(self.simulate, self.case.theta, rel_step)
        return np.column_stack([di.reshape(-1, order="F") for di in d])

    @cached_property
    def _free(self) -> np.ndarray:
        return self.free_responses()

    def free_responses(self, theta: np.ndarray | None = None) -> np.ndarray:
        """(N p, n_x) free responses ``d y / d x0`` (the initial state's nuisance columns), in
        the case's coordinates (or, for ``theta``, in the controllable form of
        :func:`realization`)."""
        A, B, C, D = realization(self.case, theta)
        nx = A.shape[0]
        Ad = linalg.expm(A * self.case.dt)
        X = np.empty((self.t.size, nx, nx))
        P = np.eye(nx)
        for k in range(self.t.size):
            X[k] = P
            P = Ad @ P
        Y = np.einsum("pi,kij->kpj", C, X)  # (N, p, nx)
        return Y.transpose(1, 0, 2).reshape(-1, nx)

    def free_sensitivities(self, rel_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """``(Fc, dF)``: the free responses in the controllable form at the truth, (N p, n_c),
        and their derivatives with respect to theta, (n_theta, N p, n_c), by central
        differences.  The response of a run from ``x0`` (controllable coordinates) has
        ``d y / d theta = S + dF @ x0``: first order in x0, so a random X0 changes the
        information about theta (:func:`crlb`)."""
        th = self.case.theta
        d = _central_differences(self.free_responses, th, rel_step)
        return self.free_responses(th), np.array(d)


def _central_differences(fn, th: np.ndarray, rel_step: float) -> list[np.ndarray]:
    """``d fn / d theta_i`` at ``th`` by central differences, step ``rel_step max(|th_i|, 1)``."""
    out = []
    for i in range(th.size):
        h = rel_step * max(abs(th[i]), 1.0)
        tp, tm = th.copy(), th.copy()
        tp[i] += h
        tm[i] -= h
        out.append((fn(tp) - fn(tm)) / (2 * h))
    return out


def _whiten(exp: Experiment, W: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """``Sigma^-1/2 W`` for columns (or noise vectors) ``W`` (N p rows, outputs stacked)
    under the case's noise law: white, or coloured and whitened exactly by the inverse
    filter."""
    case = exp.case
    N = exp.t.size
    blocks = []
    for i in range(case.n_outputs):
        Wi = W[i * N:(i + 1) * N]
        if case.noise.kind != "white":
            Wi = signal.lfilter(case.noise.filter_den, case.noise.filter_num, Wi, axis=0) \
                * exp.noise_gain
        blocks.append(Wi / sig[i])
    return np.vstack(blocks)


def _information(exp: Experiment, W: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """``W^T Sigma^-1 W`` for columns ``W`` (N p rows, outputs stacked) under the case's
    noise law (:func:`_whiten`)."""
    V = _whiten(exp, W, sig)
    return V.T @ V


def _schur_inverse(F: np.ndarray, k: int) -> np.ndarray:
    """Inverse of the Schur complement of the nuisance block ``F[k:, k:]``."""
    if F.shape[0] > k:
        Faa, Fab, Fbb = F[:k, :k], F[:k, k:], F[k:, k:]
        F = Faa - Fab @ np.linalg.solve(Fbb, Fab.T)
    return np.linalg.inv(F)


def crlb(exp: Experiment, level: int, x0s: np.ndarray | None = None) -> np.ndarray:
    """Cramer-Rao bound ``cov(theta) >= F^-1`` of output-error ML for level ``level``.

    ``F = S^T Sigma^-1 S`` with ``S = dy/dtheta`` at the truth and ``Sigma`` the noise
    covariance (white: ``diag(sigma_i^2)``; coloured: whitened exactly by the inverse filter).
    With a random initial state X0 is a nuisance parameter, unknown and estimated in every run
    (as ``oe`` and ``srivc`` do): the bound of a run is the inverse of the Schur complement of
    the free responses ``dy/dx0``, and it depends on that run's X0, because
    ``dy/dtheta = S0 + dF x0`` (:meth:`Experiment.free_sensitivities`; the free response's
    own dependence on the poles carries information).  With ``x0s`` (the runs' initial states,
    (R, n_x) in the case's coordinates) the bound returned is the mean of the runs' bounds —
    the least MSE an estimator unbiased in every run can average over those runs.  Without it
    the bound is evaluated at X0 = 0 (on Shen §2.4 that is 3-8 % too high: measured over 1000
    draws of the case's law, the mean bound is 0.967 / 0.923 / 0.943 of it for a0 / a1 / b0).
    The bound is the same in any state coordinates (a change of coordinates of x0 moves
    ``dy/dtheta`` within the span of the nuisance columns), so it is computed in the
    controllable form and the runs' X0 are mapped there.
    """
    case = exp.case
    k = case.theta.size
    sig = exp.sigma(level)
    if np.any(sig <= 0):
        return np.zeros((k, k))
    if case.initial_state.random and (x0s is None or len(x0s) == 0):
        S = exp.sensitivities()
        Fc, _ = exp.free_sensitivities()
        return _schur_inverse(_information(exp, np.column_stack([S, Fc]), sig), k)
    bounds = [_schur_inverse(_information(exp, W, sig), k)
              for W in _run_designs(exp, x0s)]
    return np.mean(bounds, axis=0)


def _run_designs(exp: Experiment, x0s: np.ndarray | None):
    """The output-error design ``[dy/dtheta, dy/dx0]`` of each run at the truth (one, without
    the nuisance columns, when X0 is known zero); see :func:`crlb`."""
    case = exp.case
    S = exp.sensitivities()
    if not case.initial_state.random:
        yield S
        return
    Fc, dF = exp.free_sensitivities()
    # the runs' X0 in controllable coordinates: the same free responses
    to_c = np.linalg.lstsq(Fc, exp.free_responses(), rcond=None)[0]
    xc = np.asarray(x0s, dtype=float) @ to_c.T
    for x in xc:
        yield np.column_stack([S + (dF @ x).T, Fc])


def first_order_errors(exp: Experiment, level: int, noises: np.ndarray,
                       x0s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The first-order (linearized) ML error of each run and that run's bound.

    For run ``i`` with noise ``e_i`` (the record minus its noise-free output) the
    Gauss-Newton step from the truth, ``delta_i = (W^T Sigma^-1 W)^-1 W^T Sigma^-1 e_i``
    restricted to theta (``W`` the design of :func:`crlb`: ``dy/dtheta`` and, with a random
    initial state, the run's nuisance columns ``dy/dx0``), is the error of output-error ML
    to first order in the noise.  ``E[delta_i delta_i^T] = F_i^-1``, the run's Cramer-Rao
    bound, exactly, whatever the records' luck; so ``delta_i^2`` is a control variate for the
    squared errors of any estimator close to ML (:func:`control_variate_mse`).

    Parameters
    ----------
    exp : the case's experiment
    level : noise level index
    noises : (R, N, p) the runs' noise, ``y_noisy - y_clean`` of :meth:`Experiment.record`
    x0s : (R, n_x) the runs' initial states (random X0 only)

    Returns
    -------
    (delta, bound) : (R, n_theta) arrays, the first-order errors and the diagonals of the
        runs' bounds (all rows equal with X0 known zero).
    """
    k = exp.case.theta.size
    sig = exp.sigma(level)
    noises = np.asarray(noises, dtype=float)
    R = noises.shape[0]
    E = noises.transpose(0, 2, 1).reshape(R, -1).T  # (N p, R), outputs stacked
    Ew = _whiten(exp, E, sig)
    random = exp.case.initial_state.random
    delta = np.empty((R, k))
    bound = np.empty((R, k))
    for i, W in enumerate(_run_designs(exp, x0s if random else None)):
        Q, Rr = np.linalg.qr(_whiten(exp, W, sig))
        Rinv = np.linalg.inv(Rr)
        rows = slice(i, i + 1) if random else slice(None)
        delta[rows] = (Rinv[:k] @ (Q.T @ Ew[:, rows])).T
        bound[rows] = np.sum(Rinv[:k] ** 2, axis=1)  # diag (V^T V)^-1, the theta block
    return delta, bound
    return delta, bound


def control_variate_mse(err2: np.ndarray, delta2: np.ndarray, bound: float
                        ) -> tuple[float, float, float]:
    """Control-variate estimate of an MSE: ``mean(err2) - beta (mean(delta2) - bound)``.

    ``delta2`` (the squared first-order ML errors of the same runs,
    :func:`first_order_errors`) has known mean ``bound`` (the mean of the runs' Cramer-Rao
    bounds); ``beta = cov(err2, delta2) / var(delta2)`` (the variance-minimizing
    coefficient, estimated).  The estimate's standard error is
    ``std(err2 - beta delta2) / sqrt(R)`` (Glasserman 2004, *Monte Carlo Methods in Financial
    Engineering*, sec. 4.1, eq. 4.3-4.5; the O(1/R) bias from estimating beta is neglected).

    Returns
    -------
    (mse_cv, se_cv, beta)
    """
    ok = np.isfinite(err2) & np.isfinite(delta2)
    a, d = err2[ok], delta2[ok]
    if a.size < 3 or d.var() <= 0:
        return math.nan, math.nan, math.nan
    beta = float(np.cov(a, d)[0, 1] / d.var(ddof=1))
    est = float(a.mean() - beta * (d.mean() - bound))
    se = float((a - beta * d).std(ddof=1) / math.sqrt(a.size))
    return est, se, beta


def linearized_covariance(exp: Experiment, level: int, estimate, y_clean: np.ndarray | None = None,
                          rel_step: float = 0.02) -> np.ndarray:
    """Small-noise (delta-method) covariance ``sigma^2 J_y J_y^T`` of any estimator.

    ``estimate(y) -> theta`` is the estimator applied to a record ``y`` ((N,) for one output);
    ``J_y = d theta / d y`` at the noise-free record (default: from rest) by central
    differences of ``estimate``, one sample at a time (step ``rel_step * sigma``: 2 N fits).
    This is the covariance the estimator reaches as the noise goes to zero — for output-error
    ML it is the Cramer-Rao bound, for an equation-error estimator its own asymptotic
    efficiency — so a measured MSE above it is finite-noise excess (bias, curvature), one at
    it is the method's structure.  White noise, one output only.
    """
    if exp.case.n_outputs != 1 or exp.case.noise.kind != "white":
        raise MorbenchError("linearized_covariance: single-output cases with white noise only")
    sig = float(exp.sigma(level)[0])
    y0 = (exp.y0 if y_clean is None else np.asarray(y_clean, float)).reshape(-1)
    h = rel_step * sig
    cols = []
    for i in range(y0.size):
        yp, ym = y0.copy(), y0.copy()
        yp[i] += h
        ym[i] -= h
        cols.append((np.asarray(estimate(yp), float) - np.asarray(estimate(ym), float))
                    / (2 * h))
    J = np.column_stack(cols)
    return sig**2 * (J @ J.T)
