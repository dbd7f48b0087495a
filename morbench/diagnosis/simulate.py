"""Exact sampled simulation of a model with effects, and the free-response basis.

The measured input is taken as held constant between samples (zero-order hold), as a digital
actuator command is.  The linear part is then discretized exactly (matrix exponential), an input
delay of any (fractional) length included (Astrom & Wittenmark's modified ZOH), and simulated mode
by mode with ``scipy.signal.lfilter``.  Static input nonlinearities act on the held samples, so
they are exact too.  The Duffing (cubic stiffness) model is integrated with the nonlinear force
held over each sample (error O(dt)).

Initial state: the free response of an n-state model lies in the span of the n sequences
Re/Im(lambda_i^k) of the discrete modes (``mode_basis``); the compare step estimates x0 by least
squares on that free response (not by Shen appendix C's reversed-time observer, which gives the
same estimate without noise and needs a differentiator-free implementation we do not have).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.signal import lfilter

__all__ = ["Realization", "companion", "discretize", "forced_states", "mode_basis", "realize"]


def companion(den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Controllable canonical form of 1/den(s) (monic, descending): states z, ..., z^(n-1)."""
    a = np.asarray(den, dtype=float)[::-1][:-1]  # a_0 .. a_{n-1}
    n = a.size
    if n == 0:  # a static gain: no states
        return np.zeros((0, 0)), np.zeros((0, 1))
    A = np.zeros((n, n))
    if n > 1:
        A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -a
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    return A, B


def discretize(A: np.ndarray, B: np.ndarray, dt: float, tau: float = 0.0):
    """ZOH discretization with delay tau = d dt + eps: x+ = Phi x + Ga u[k-d] + Gb u[k-d-1]."""
    n, m = B.shape
    d = int(np.floor(tau / dt + 1e-12))
    eps = tau - d * dt
    if eps < 1e-12 * dt:
        eps = 0.0
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E1 = sla.expm(M * (dt - eps))
    Phi1, Psi1 = E1[:n, :n], E1[:n, n:]
    if eps == 0.0:
        return Phi1, Psi1, np.zeros_like(Psi1), d
    E2 = sla.expm(M * eps)
    Phi2, Psi2 = E2[:n, :n], E2[:n, n:]
    return Phi1 @ Phi2, Psi1, Phi1 @ Psi2, d


def _shift(u: np.ndarray, d: int) -> np.ndarray:
    if d == 0:
        return u
    out = np.zeros_like(u)
    if d < u.size:
        out[d:] = u[: u.size - d]
    return out


def forced_states(Phi, Ga, Gb, d: int, u: np.ndarray) -> np.ndarray:
    """Zero-initial-state trajectories x[k] (N x n) for a single input u (length N)."""
    n = Phi.shape[0]
    N = u.size
    if n == 0:
        return np.zeros((N, 0))
    ga, gb = Ga[:, 0], Gb[:, 0]
    lam, V = np.linalg.eig(Phi)
    cond = np.linalg.cond(V)
    ud = _shift(u, d)
    if np.isfinite(cond) and cond < 1e7:
        Vi = np.linalg.inv(V)
        qa, qb = Vi @ ga, Vi @ gb
        Z = np.empty((N, n), dtype=complex)
        done = np.zeros(n, dtype=bool)
        for i in range(n):
            if done[i]:
                continue
            z = lfilter([0.0, qa[i], qb[i]], [1.0, -lam[i]], ud)
            Z[:, i] = z
            done[i] = True
            if abs(lam[i].imag) > 0:
                j = next((j for j in range(i + 1, n) if not done[j]
                          and abs(lam[j] - np.conj(lam[i])) < 1e-9 * (1 + abs(lam[i]))), None)
                if j is not None:
                    Z[:, j] = np.conj(z)
                    done[j] = True
        return np.einsum("kj,ij->ki", Z, V).real
    # nearly defective: plain recursion (slow but safe)
    X = np.zeros((N, n))
    x = np.zeros(n)
    ud1 = _shift(u, d + 1)
    for k in range(N - 1):
        x = Phi @ x + ga * ud[k] + gb * ud1[k]
        X[k + 1] = x
    return X


def mode_basis(Phi: np.ndarray, N: int) -> np.ndarray:
    """N x n real basis of every free response sequence C Phi^k x0 (Re/Im of lambda^k)."""
    n = Phi.shape[0]
    if n == 0:
        return np.zeros((N, 0))
    lam = np.linalg.eigvals(Phi)
    k = np.arange(N)
    cols = []
    used = np.zeros(n, dtype=bool)
    for i in np.argsort(-np.abs(lam)):
        if used[i]:
            continue
        used[i] = True
        li = lam[i]
        p = np.exp(k * np.log(li + 0j))
        if abs(li.imag) > 1e-12:
            j = next((j for j in range(n) if not used[j]
                      and abs(lam[j] - np.conj(li)) < 1e-9 * (1 + abs(li))), None)
            if j is not None:
                used[j] = True
            cols += [p.real, p.imag]
        else:
            # repeated real eigenvalues: k * lambda^k etc.
            mult = int(np.sum(np.abs(lam - li) < 1e-6 * (1 + abs(li)))) - 1
            cols.append(p.real)
            for r in range(min(mult, n - len(cols))):
                cols.append((k ** (r + 1)) * p.real)
                used[np.argsort(np.abs(lam - li))[r + 1]] = True
    B = np.column_stack(cols[:n])
    B[np.abs(B) < 1e-150] = 0.0  # no subnormal numbers (they make BLAS crawl)
    return B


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


def duffing(a1: float, a0: float, b0: float, k3: float, u: np.ndarray, dt: float,
            x0: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """y'' + a1 y' + a0 y + k3 y^3 = b0 u with u held over each sample; returns y[k]."""
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    Phi, Ga, _, _ = discretize(A, np.array([[0.0], [1.0]]), dt)
    p11, p12, p21, p22 = (float(v) for v in Phi.ravel())
    g1, g2 = float(Ga[0, 0]), float(Ga[1, 0])
    x1, x2 = float(x0[0]), float(x0[1])
    out = np.empty(u.size)
    bu = (b0 * np.asarray(u, dtype=float)).tolist()
    for k, uk in enumerate(bu):
        out[k] = x1
        f = uk - k3 * x1 * x1 * x1
        if not -1e150 < f < 1e150:
            out[k:] = np.nan
            break
        x1, x2 = p11 * x1 + p12 * x2 + g1 * f, p21 * x1 + p22 * x2 + g2 * f
    return out
