"""Initial-state estimates for a given model and I/O record: Pearson's reversed-time observer
(Shen 1993, Appendix C) beside ordinary least squares.

For ``x' = A x + B u``, ``y = C x`` on ``[0, T]`` (any observable realization of the model):

1. subtract the zero-state response, ``y(t) - y_u(t) = C e^{At} x0`` (the I.C. response);
2. reverse it, ``z(t) = y(T - t) - y_u(T - t) = C x_R(t)`` with ``x_R' = -A x_R`` and
   ``x_R(T) = x0`` (eq. C.1), and run the Luenberger observer
   ``xhat_R' = -(A + L C) xhat_R + L z``, ``xhat_R(0) = 0``;
3. with ``-(A + L C)`` Hurwitz and ``e^{-(A + L C) T} ~ 0``, ``xhat_R(T) ~ x0``.

Step 3's gain is chosen by pole placement: the observer poles are ``-decay / T * (1, 1.1, 1.2,
...)``, so the initial observer error has decayed by ``e^{-decay}`` at ``t = T`` (``decay = 10``:
4.5e-5).  The least-squares estimate minimizes ``||y - y_u - O x0||`` over the samples,
``O[k] = C e^{A t_k}``; it is the minimum-variance linear estimate under white output noise, the
observer is not (its memory is about ``T / decay`` of reversed time, so it uses mostly the
record's start, and a fast observer passes noise).

Both simulate with linear interpolation between samples (first-order hold,
:func:`scipy.signal.lsim`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from scipy import signal

from morbench.core.errors import MorbenchError

__all__ = ["InitialStateEstimate", "lstsq_initial_state", "observer_estimate",
           "observer_initial_state", "reversed_time_observer"]


@dataclass(frozen=True)
class InitialStateEstimate:
    """An initial state ``x0`` of ``realization`` and how it was obtained.

    Attributes
    ----------
    x0 : (n,) the estimate.
    realization : the ``control.StateSpace`` the state belongs to.
    method : ``"observer"`` (Appendix C) or ``"lstsq"``.
    observer_poles : the poles of ``-(A + L C)`` (observer only).
    residual_decay : ``||e^{-(A + L C) T}||_2``, the factor left on the observer's initial error.
    """

    x0: np.ndarray
    realization: ct.StateSpace
    method: str
    observer_poles: np.ndarray | None = None
    residual_decay: float = 0.0


def _prepare(model: Any, t: Any, u: Any, y: Any) -> tuple[ct.StateSpace, np.ndarray, np.ndarray,
                                                          np.ndarray]:
    if isinstance(model, ct.StateSpace):
        sys = model
    elif isinstance(model, ct.TransferFunction):
        sys = ct.ss(model)  # minimal (slycot td04ad), hence observable
    else:
        raise MorbenchError("model must be a control.StateSpace or control.TransferFunction.")
    if not sys.isctime():
        raise MorbenchError("model must be continuous-time.")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3 or np.any(np.diff(t) <= 0):
        raise MorbenchError("t must be a strictly increasing 1-D array of at least 3 samples.")
    U = np.asarray(u, dtype=float).reshape(t.size, -1)
    Y = np.asarray(y, dtype=float).reshape(t.size, -1)
    if U.shape[1] != sys.ninputs or Y.shape[1] != sys.noutputs:
        raise MorbenchError(f"the model has {sys.ninputs} input(s) and {sys.noutputs} output(s); "
                            f"the data have {U.shape[1]} and {Y.shape[1]}.")
    if not (np.all(np.isfinite(U)) and np.all(np.isfinite(Y))):
        raise MorbenchError("u and y must be finite; remove or interpolate the bad samples.")
    return sys, t, U, Y


def _zero_state(sys: ct.StateSpace, t: np.ndarray, U: np.ndarray) -> np.ndarray:
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    if A.shape[0] == 0:
        return U @ D.T
    tt = t - t[0]
    return np.asarray(signal.lsim((A, B, C, D), U, tt)[1]).reshape(t.size, -1)


def observer_initial_state(model: Any, t: Any, u: Any, y: Any, *, decay: float = 10.0,
                           poles: Any = None) -> InitialStateEstimate:
    """Appendix C: the reversed-time Luenberger-observer estimate of ``x(t[0])``.

    Parameters
    ----------
    model : control.StateSpace or control.TransferFunction (realized minimally by ``control.ss``).
    t, u, y : the record; ``u`` (N,) or (N, m), ``y`` (N,) or (N, p).
    decay : the observer poles are ``-decay / T * (1, 1.1, ...)`` (step 3: ``e^{-(A+LC)T} ~ 0``).
    poles : explicit poles for ``-(A + L C)`` instead (all with negative real part).

    Returns
    -------
    InitialStateEstimate
    """
    sys, t, U, Y = _prepare(model, t, u, y)
    A, C = np.asarray(sys.A, dtype=float), np.asarray(sys.C, dtype=float)
    z = Y - _zero_state(sys, t, U)  # the I.C. response y - y_u
    x0, P, rest = reversed_time_observer(A, C, t, z, decay=decay, poles=poles)
    return InitialStateEstimate(x0, sys, "observer", P, rest)


def reversed_time_observer(A: Any, C: Any, t: Any, z: Any, *, decay: float = 10.0,
                           poles: Any = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Appendix C's steps 2-3 on a given I.C. response ``z(t) = C e^{A (t - t_0)} x0 (+ noise)``.

    Parameters
    ----------
    A, C : the realization the initial state belongs to (``(n, n)``, ``(p, n)``, observable).
    t : (N,) strictly increasing sample times.
    z : (N,) or (N, p) the measured output minus the zero-state response.
    decay, poles : as :func:`observer_initial_state`.

    Returns
    -------
    x0 : (n,) ``xhat_R(T)`` (eq. C.1 reversed, the observer run from ``xhat_R(0) = 0``).
    observer_poles : the eigenvalues of ``-(A + L C)``.
    residual_decay : ``||e^{-(A + L C) T}||_2``.
    """
    from scipy.linalg import expm

    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if n == 0:
        return np.zeros(0), np.zeros(0), 0.0
    C = np.asarray(C, dtype=float).reshape(-1, n)
    t = np.asarray(t, dtype=float)
    z = np.asarray(z, dtype=float).reshape(t.size, C.shape[0])
    T = float(t[-1] - t[0])
    if poles is None:
        if not (np.isfinite(decay) and decay > 0):
            raise MorbenchError(f"decay must be > 0, got {decay!r}.")
        P = -decay / T * (1.0 + 0.1 * np.arange(n))
    else:
        P = np.asarray(poles, dtype=complex).reshape(-1)
        if P.size != n or np.any(P.real >= 0):
            raise MorbenchError(f"poles must be {n} values with negative real parts.")
    if np.linalg.matrix_rank(ct.obsv(A, C)) < n:
        raise MorbenchError("the realization is not observable; pass a minimal model.")
    K = ct.place(-A.T, C.T, P)  # eig(-A^T - C^T K) = P  =>  L = K^T
    L = np.asarray(K, dtype=float).T
    F = -(A + L @ C)
    _, _, xs = signal.lsim((F, L, np.eye(n), np.zeros((n, C.shape[0]))), z[::-1], t - t[0],
                           X0=np.zeros(n))  # z reversed: z_R(t) = z(T - t)   (C.1)
    return (np.asarray(xs).reshape(t.size, n)[-1], np.linalg.eigvals(F),
            float(np.linalg.norm(expm(F * T), 2)))


def lstsq_initial_state(model: Any, t: Any, u: Any, y: Any) -> InitialStateEstimate:
    """Least squares: ``x0 = argmin ||y - y_u - O x0||_2``, ``O[k] = C e^{A (t_k - t_0)}``."""
    sys, t, U, Y = _prepare(model, t, u, y)
    A, C = np.asarray(sys.A, dtype=float), np.asarray(sys.C, dtype=float)
    n = A.shape[0]
    if n == 0:
        return InitialStateEstimate(np.zeros(0), sys, "lstsq")
    tt = t - t[0]
    cols = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        _, yi, _ = signal.lsim((A, np.zeros((n, 1)), C, np.zeros((C.shape[0], 1))),
                               np.zeros(t.size), tt, X0=e)
        cols.append(np.asarray(yi).reshape(t.size, -1).reshape(-1, order="F"))
    obs = np.stack(cols, axis=1)
    r = (Y - _zero_state(sys, t, U)).reshape(-1, order="F")
    x0, *_ = np.linalg.lstsq(obs, r, rcond=None)
    return InitialStateEstimate(x0, sys, "lstsq")


#: how ``compare`` may estimate the initial state (``--x0``)
X0_METHODS = ("lstsq", "observer")
OBSERVER_X0_METHOD = ("reversed-time Luenberger observer (Shen 1993, Appendix C; observer poles "
                      "-10/T (1, 1.1, ...))")


def check_x0_method(value: str | None) -> str:
    """``value`` checked against :data:`X0_METHODS` (None: ``"lstsq"``)."""
    v = "lstsq" if value is None else str(value).strip().lower()
    if v not in X0_METHODS:
        raise MorbenchError(f"--x0 '{value}': choose lstsq (least squares on the free response) "
                            "or observer (Shen's Appendix C reversed-time Luenberger observer)")
    return v


def observer_x0_of_model(model: Any, ic_response: np.ndarray, dt: float,
                         decay: float = 10.0) -> np.ndarray:
    """Appendix C's estimate in the states of a diagnosis model (``morbench.diagnosis.Model``).

    ``ic_response`` is the measured output minus the model's zero-state response (N x p); the
    state is the one of ``Model.simulate``'s free-response matrix (``model.ss`` when given,
    else the SISO realization of ``Model.output_row``), so ``y_forced + Ob @ x0`` is the
    model's output from it.
    """
    if getattr(model, "ss", None) is not None:
        A, C = model.ss[0], model.ss[2]
    else:
        c, _, R = model.output_row()
        A, C = R.A, c[None, :]
    z = np.asarray(ic_response, dtype=float)
    t = dt * np.arange(z.shape[0])
    return reversed_time_observer(A, C, t, z, decay=decay)[0]


def _nonlinear_state(model: Any) -> bool:
    """Whether a diagnosis model has an effect inside its dynamics (a restoring force)."""
    flag = getattr(model, "nonlinear_state", None)
    if flag is not None:
        return bool(flag)
    return model.effect("cubic_stiffness") is not None


def observer_estimate(model: Any, u: np.ndarray, y: np.ndarray, dt: float,
                      hold: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """``compare --x0 observer``: the model's output (N x p) from Appendix C's initial state,
    and that state (the counterpart of ``compare``'s least-squares ``_estimate_x0``)."""
    if getattr(model, "ss", None) is None and _nonlinear_state(model):
        raise MorbenchError("--x0 observer needs a linear model (Appendix C's observer is "
                            "linear); use --x0 lstsq with a restoring-force effect")
    yf, Ob = model.simulate(u, dt, hold)
    if Ob.shape[1] == 0:
        return yf, np.zeros(0)
    x0 = observer_x0_of_model(model, y - yf, dt)
    return yf + (Ob @ x0).reshape(y.shape), x0
