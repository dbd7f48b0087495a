"""Sampled solutions of x' = F x + B w(t) and Denery's output-error sensitivity functions.

Everything the equation-error / output-error / combined algorithms of
:mod:`morbench.identification.quasilin`
integrate is a constant-coefficient linear system driven by sampled signals (the input u, the
measured or the model output, a constant for an input bias).  They are solved here by the
*transition matrix method* of Denery section 6.1.3 (eqs. 6.8-6.10): ``x_{k+1} = Phi x_k +
Gamma w_bar_k`` with ``Phi = e^{F dt}``, ``Gamma = int_0^dt e^{F s} ds B``, where ``w_bar_k`` is
how the signal is *read* between samples (Denery figures 12-13):

``"zoh"``      ``w(t_j)`` held over the interval (a zero-order hold);
``"next"``     ``w(t_j + dt)``;
``"average"``  ``(w(t_j) + w(t_j + dt)) / 2`` (eq. 6.12, the reading Denery recommends);
``"foh"``      the exact solution for a signal linear between samples (a first-order hold).

This is the intersample question :mod:`morbench.diagnosis` answers for its simulator too; the
two should share one hold module once the diagnosis room's rebuild settles (they do not yet).

Sensitivity functions (Denery chapter V): the response to ``e_r s(t)`` for every unit vector
e_r is needed for every driving signal s.  If F is cyclic, all n of them are linear combinations
of the single solution xi for ``lambda s(t)`` (theorem 5.1, eqs. 5.22-5.24):
``x_r = sum_i alpha_i^(r) F^i xi`` with ``alpha^(r) = [lambda, F lambda, ...]^{-1} e_r``, so the
combined algorithm needs ``p + m + 1`` solutions of order n (5.32) instead of ``n (p + m + 1)``.
The same holds exactly for the discretized recursion (Phi and Gamma commute with F).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from morbench.core.errors import MorbenchError

__all__ = [
    "READINGS", "exact_f_sensitivities", "propagate", "read_signal", "simulate", "transition",
    "unit_responses",
]

READINGS = ("zoh", "average", "next", "foh")


def transition(F: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cached :func:`_transition` (one model is solved for several driving signals)."""
    F = np.atleast_2d(np.asarray(F, dtype=float))
    key = (F.shape[0], F.tobytes(), float(dt))
    hit = _CACHE.get(key)
    if hit is None:
        if len(_CACHE) > 256:
            _CACHE.clear()
        hit = _CACHE[key] = _transition(F, dt)
    return hit


_CACHE: dict = {}


def _transition(F: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Phi = e^{F dt}``, ``Gamma0 = int_0^dt e^{F s} ds`` and the first-order-hold part
    ``Gamma1 = int_0^dt e^{F (dt - tau)} tau / dt dtau`` (all n x n).

    From the engine's hold code (:func:`morbench.core.outputerror.simulate.hold_taps`, one column of
    the identity at a time), so that Denery's input readings and the diagnosis' intersample
    holds are one discretization: under ``zoh`` the held sample enters through
    ``taps[1] = Gamma0 b``; under ``foh`` ``x[k+1] = Phi x[k] + taps[1] u[k] + taps[0] u[k+1]``
    with ``taps[0] = Gamma1 b`` and ``taps[1] = (Gamma0 - Gamma1) b``.
    """
    from morbench.core.outputerror.simulate import hold_taps

    F = np.atleast_2d(np.asarray(F, dtype=float))
    n = F.shape[0]
    G0, G1 = np.zeros((n, n)), np.zeros((n, n))
    Phi = np.eye(n)
    for i in range(n):
        e = np.zeros((n, 1))
        e[i] = 1.0
        Phi, taps, _ = hold_taps(F, e, dt, 0.0, "foh")
        G1[:, i] = taps[0]
        G0[:, i] = taps[1] + taps[0]
    return Phi, G0, G1


def read_signal(w: np.ndarray, reading: str) -> np.ndarray:
    """The value held over [t_j, t_j + dt) for the readings ``zoh``, ``next``, ``average``."""
    w = np.asarray(w, dtype=float)
    nxt = np.concatenate([w[1:], w[-1:]], axis=0)
    if reading == "zoh":
        return w
    if reading == "next":
        return nxt
    if reading == "average":
        return 0.5 * (w + nxt)
    raise MorbenchError(f"unknown input reading '{reading}'; choose one of {', '.join(READINGS)}")


def _check_reading(reading: str) -> None:
    if reading not in READINGS:
        raise MorbenchError(
            f"unknown input reading '{reading}'; choose one of {', '.join(READINGS)}")


def _prep(F, w, reading: str):
    """Checked reading; F as (n, n) floats, n, and the signals as (N, q) floats."""
    _check_reading(reading)
    F = np.atleast_2d(np.asarray(F, dtype=float))
    w = np.asarray(w, dtype=float)
    return F, F.shape[0], (w[:, None] if w.ndim == 1 else w)


def simulate(F: np.ndarray, B: np.ndarray, w: np.ndarray, dt: float, x0=None,
             reading: str = "average", *, _trans=None) -> np.ndarray:
    """Sampled states (N x n) of ``x' = F x + B w(t)``, ``x(0) = x0``, w sampled (N x q)."""
    F, n, w = _prep(F, w, reading)
    B = np.asarray(B, dtype=float).reshape(n, w.shape[1])
    Phi, G0, G1 = _trans if _trans is not None else transition(F, dt)
    if reading == "foh":
        d = np.diff(w, axis=0, append=w[-1:])
        drive = w @ (G0 @ B).T + d @ ((G1 @ B).T)
    else:
        drive = read_signal(w, reading) @ (G0 @ B).T
    return propagate(Phi, drive, x0)


def propagate(Phi: np.ndarray, drive: np.ndarray, x0=None) -> np.ndarray:
    """States of ``x_{k+1} = Phi x_k + drive_k`` from ``x_0`` (N x n)."""
    N, n = drive.shape
    X = np.empty((N, n))
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    PhiT = Phi.T
    for k in range(N):
        X[k] = x
        x = x @ PhiT + drive[k]
    return X


def exact_f_sensitivities(F: np.ndarray, G: np.ndarray, X: np.ndarray, w: np.ndarray, dt: float,
                          reading: str, directions: list[np.ndarray]) -> list[np.ndarray]:
    """Exact sensitivities (N x n) of the *sampled* model states to ``F + eps dF``.

    The sampled model is ``x_{k+1} = Phi x_k + Gamma w_bar_k`` (its hold: ``reading``); its
    derivative along dF is ``s_{k+1} = Phi s_k + dPhi x_k + dGamma w_bar_k`` with (dPhi, dGamma)
    the Frechet derivative of the block matrix exponential (``scipy.linalg.expm_frechet``).
    This is what Denery's sensitivity equations (4.16) approximate when they are driven by the
    sampled model output; it makes Gauss-Newton converge to the least-squares point itself.
    """
    F, n, w = _prep(F, w, reading)
    r = w.shape[1]
    if reading == "foh":
        M = np.zeros((n + 2 * r, n + 2 * r))
        M[:n, :n] = F * dt
        M[:n, n:n + r] = G * dt
        M[n:n + r, n + r:] = np.eye(r)
        wb = np.hstack([w, np.diff(w, axis=0, append=w[-1:])])
    else:
        M = np.zeros((n + r, n + r))
        M[:n, :n] = F * dt
        M[:n, n:] = G * dt
        wb = read_signal(w, reading)
    Phi = sla.expm(M)[:n, :n]
    out = []
    for dF in directions:
        dM = np.zeros_like(M)
        dM[:n, :n] = dF * dt
        _, dE = sla.expm_frechet(M, dM)
        drive = X @ dE[:n, :n].T + wb @ dE[:n, n:].T
        out.append(propagate(Phi, drive))
    return out


def _krylov(F: np.ndarray, lam: np.ndarray) -> np.ndarray:
    n = F.shape[0]
    cols = [lam]
    for _ in range(n - 1):
        cols.append(F @ cols[-1])
    return np.column_stack(cols)  # [lambda, F lambda, ..., F^{n-1} lambda]


def unit_responses(F: np.ndarray, signals: np.ndarray, dt: float, reading: str = "average",
                   *, homogeneous: bool = False, method: str = "cyclic") -> np.ndarray:
    """Responses to ``e_r s_j(t)`` (or, ``homogeneous``, to ``x(0) = e_r``) for every r.

    Parameters
    ----------
    F : (n, n) array
    signals : (N, q) array
        The driving signals s_j (ignored except for its length when ``homogeneous``).
    method : ``"cyclic"`` or ``"direct"``
        ``cyclic``: one solution per signal and theorem 5.1 (Denery eq. 5.23-5.24);
        ``direct``: n solutions per signal.  ``cyclic`` falls back to ``direct`` when F is not
        (numerically) cyclic for the chosen lambda.

    Returns
    -------
    (q, N, n, n) array ``R`` with ``R[j, k, :, r]`` the state at t_k for the unit vector e_r
    (q = 1 when ``homogeneous``).
    """
    F, n, signals = _prep(F, signals, reading)
    N, q = signals.shape
    trans = transition(F, dt)
    if method == "cyclic":
        lam = np.ones(n) / np.sqrt(n)
        Kr = _krylov(F, lam)
        if np.linalg.cond(Kr) < 1e8:
            alpha = np.linalg.solve(Kr, np.eye(n))  # column r: alpha^(r), ascending powers
            powers = [np.linalg.matrix_power(F, i) for i in range(n)]
            # T[:, r] = sum_i alpha_i^(r) F^i : state of e_r from the state of lambda
            T = sum(powers[i][:, :, None] * alpha[i][None, None, :] for i in range(n))
            out = np.empty((q if not homogeneous else 1, N, n, n))
            if homogeneous:
                xi = simulate(F, np.zeros((n, 1)), np.zeros((N, 1)), dt, lam, "zoh", _trans=trans)
                out[0] = np.einsum("ijr,kj->kir", T, xi)
                return out
            for j in range(q):
                xi = simulate(F, lam[:, None], signals[:, j], dt, None, reading, _trans=trans)
                out[j] = np.einsum("ijr,kj->kir", T, xi)
            return out
        method = "direct"
    if method != "direct":
        raise MorbenchError(f"unknown sensitivity method '{method}' (cyclic or direct)")
    if homogeneous:
        out = np.empty((1, N, n, n))
        for r in range(n):
            out[0, :, :, r] = simulate(F, np.zeros((n, 1)), np.zeros((N, 1)), dt,
                                       np.eye(n)[r], "zoh", _trans=trans)
        return out
    out = np.empty((q, N, n, n))
    for j in range(q):
        for r in range(n):
            out[j, :, :, r] = simulate(F, np.eye(n)[:, [r]], signals[:, j], dt, None, reading,
                                       _trans=trans)
    return out
