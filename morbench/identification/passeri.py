"""Passeri's bias-compensated least squares on the minimal-realization canonical form.

Passeri, *Parameter Identification of Minimal Realizations*, Iowa State PhD thesis, 1972,
chapter 3.  For ``x(k+1) = F x(k) + G u(k)``, ``y(k) = H x(k)`` (n states, p outputs of full
rank, r inputs) with ``n* = n - p + 1`` and the stacked vectors (3.6)
``ybar(k) = [y(k); ...; y(k+n*-1)]``, ``ubar(k)`` likewise, the canonical coordinates of
definition 3.3 (``S = [I_n 0]`` selects the state from ``ybar``, 3.8 and 3.21) give the external
description (3.11)::

    S ybar(k+1) = [F | R] [S ybar(k); ubar(k)],      R = -F S S1 R_n* + S S2 R_n*

and G follows from R (3.14): ``G = R_0 + F R_1 + ... + F^{n*-1} R_{n*-1}``.  With noisy
observations ``w = u + nu``, ``z = y + mu`` (3.31) the estimate (3.38) subtracts the known noise
moments from the sums of the sliding windows of ``L = n + r n*`` columns (3.12-3.13)::

    [F_N, R_N] = {1/N sum S A(k+1) B(k)^T P^T - L S [Rbar(1) | Pbar(1)] P^T}
                 {1/N sum P B(k) B(k)^T P^T - L P [[Rbar(0), Pbar(0)], [Pbar(0)^T, Qbar(0)]] P^T}^-1

(``P = diag(S, I)`` is the thesis' script P).  It is consistent as N -> infinity (proposition
3.6).  "Iteration" N is Passeri's: the estimate after N windows, the first built from the first
``n + n*(r + 1)`` samples (the appendix program's ``L``); :class:`SequentialPasseri` adds one
sample per iteration as the thesis' on-line algorithm does, :func:`estimate` computes chosen
checkpoints at once (the same numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["PasseriSetup", "SequentialPasseri", "decade_error", "estimate", "g_from_r"]


def _cov(v, size: int, what: str) -> np.ndarray:
    if v is None:
        return np.zeros((size, size))
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        a = np.eye(size) * float(a)
    elif a.ndim == 1:
        if a.size != size:
            raise MorbenchError(f"{what} has {a.size} entries; give {size} (one per channel)")
        a = np.diag(a)
    if a.shape != (size, size):
        raise MorbenchError(f"{what} must be {size} x {size}, got {a.shape}")
    return a


@dataclass(frozen=True)
class PasseriSetup:
    """Dimensions, selectors and the noise-moment corrections of (3.38)."""

    n: int
    p: int
    r: int
    R: np.ndarray  # output noise covariance (p x p)
    Q: np.ndarray  # input noise covariance (r x r)
    P: np.ndarray  # cross covariance E{mu nu^T} (p x r)

    @classmethod
    def make(cls, n: int, p: int, r: int, R=None, Q=None, P=None) -> PasseriSetup:
        if not (isinstance(n, int | np.integer) and n >= 1):
            raise MorbenchError(f"the order must be a whole number >= 1, got {n!r}")
        if p > n:
            raise MorbenchError(f"{p} outputs exceed the order {n}: H cannot have full rank p")
        Pm = np.zeros((p, r)) if P is None else np.asarray(P, dtype=float).reshape(p, r)
        return cls(int(n), int(p), int(r), _cov(R, p, "output_noise_var"),
                   _cov(Q, r, "input_noise_var"), Pm)

    @property
    def n_star(self) -> int:
        return self.n - self.p + 1

    @property
    def L(self) -> int:
        """Columns per window, n + r n* (3.12)."""
        return self.n + self.r * self.n_star

    @property
    def first_samples(self) -> int:
        """Samples before iteration 1: n + n*(r + 1)."""
        return self.n + self.n_star * (self.r + 1)

    def corrections(self) -> tuple[np.ndarray, np.ndarray]:
        """``S [Rbar(1) | Pbar(1)] P^T`` (n x d) and ``P [[Rbar0, Pbar0], [., Qbar0]] P^T`` (d x d)
        per column (d = n + r n*), from the white-noise moments (3.34)."""
        ns, p, r, n = self.n_star, self.p, self.r, self.n
        eye = np.eye(ns)
        sup = np.eye(ns, k=1)  # block (i, i+1): E{mu(k+1+i) mu(k+i+1)^T}
        R0, R1 = np.kron(eye, self.R), np.kron(sup, self.R)
        P0, P1 = np.kron(eye, self.P), np.kron(sup, self.P)
        Q0 = np.kron(eye, self.Q)
        S = np.eye(n, p * ns)
        d = n + r * ns
        Pscript = np.zeros((d, (p + r) * ns))
        Pscript[:n, : p * ns] = S
        Pscript[n:, p * ns:] = np.eye(r * ns)
        num = S @ np.hstack([R1, P1]) @ Pscript.T
        den = Pscript @ np.block([[R0, P0], [P0.T, Q0]]) @ Pscript.T
        return num, den


def _columns(setup: PasseriSetup, z: np.ndarray, w: np.ndarray):
    """Per column j: target S zbar(j+1) (n) and regressor [S zbar(j); wbar(j)] (d)."""
    ns, n = setup.n_star, setup.n
    N = z.shape[0]
    J = N - ns  # columns with zbar(j+1) available
    if J < 1:
        return np.zeros((0, n)), np.zeros((0, setup.L))
    zb = np.hstack([z[i: i + J + 1] for i in range(ns)])  # zbar(0..J), p n* wide
    wb = np.hstack([w[i: i + J] for i in range(ns)])
    target = zb[1:, :n]
    reg = np.hstack([zb[:-1, :n], wb])
    return target, reg


def g_from_r(F: np.ndarray, Rm: np.ndarray, r: int) -> np.ndarray:
    """(3.14): G = R_0 + F R_1 + ... + F^{n*-1} R_{n*-1}, R partitioned in n x r blocks."""
    n = F.shape[0]
    ns = Rm.shape[1] // r
    G = np.zeros((n, r))
    Fi = np.eye(n)
    for i in range(ns):
        G += Fi @ Rm[:, i * r:(i + 1) * r]
        Fi = F @ Fi
    return G


def _solve(setup: PasseriSetup, num_sum, den_sum, count):
    cn, cd = setup.corrections()
    L = setup.L
    num = num_sum / count - L * cn
    den = den_sum / count - L * cd
    try:
        FR = np.linalg.solve(den.T, num.T).T
    except np.linalg.LinAlgError:
        return None, None
    F = FR[:, : setup.n]
    return F, g_from_r(F, FR[:, setup.n:], setup.r)


def _as2d(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    a = a[:, None] if a.ndim == 1 else a
    if a.ndim != 2:
        raise MorbenchError(f"{name} must be a vector or an (N, channels) array")
    if not np.all(np.isfinite(a)):
        raise MorbenchError(f"{name} contains NaN or inf; remove or fill those samples")
    return a


def estimate(setup: PasseriSetup, z, w, checkpoints) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """(F_N, G_N) after each iteration N in ``checkpoints`` (batch form of the sequential
    update: window sums by prefix sums)."""
    z, w = _as2d(z, "the output record"), _as2d(w, "the input record")
    if z.shape[1] != setup.p or w.shape[1] != setup.r:
        raise MorbenchError(
            f"the data have {z.shape[1]} outputs and {w.shape[1]} inputs but the canonical form "
            f"was set up for {setup.p} and {setup.r}")
    target, reg = _columns(setup, z, w)
    L = setup.L
    iters = target.shape[0] - L + 1
    cps = sorted({int(c) for c in checkpoints})
    if not cps or cps[0] < 1:
        raise MorbenchError("checkpoints are iteration numbers >= 1")
    if iters < cps[-1]:
        raise MorbenchError(
            f"iteration {cps[-1]} needs {setup.first_samples + cps[-1] - 1} samples; the record "
            f"has {z.shape[0]}")
    num_c = np.concatenate([np.zeros((1, setup.n, L)),
                            np.cumsum(target[:, :, None] * reg[:, None, :], axis=0)])
    den_c = np.concatenate([np.zeros((1, L, L)),
                            np.cumsum(reg[:, :, None] * reg[:, None, :], axis=0)])
    win_num = num_c[L:] - num_c[:-L]  # window k = 1.. : columns k-1 .. k+L-2
    win_den = den_c[L:] - den_c[:-L]
    cum_num = np.cumsum(win_num, axis=0)
    cum_den = np.cumsum(win_den, axis=0)
    out = {}
    for c in cps:
        out[c] = _solve(setup, cum_num[c - 1], cum_den[c - 1], c)
    return out


class SequentialPasseri:
    """The on-line form: feed one (z, w) sample at a time; after the first
    ``n + n*(r + 1)`` samples every sample completes one more window (one iteration)."""

    def __init__(self, setup: PasseriSetup):
        self.setup = setup
        self._z: list[np.ndarray] = []
        self._w: list[np.ndarray] = []
        self._cols: list[tuple[np.ndarray, np.ndarray]] = []
        self._num = np.zeros((setup.n, setup.L))
        self._den = np.zeros((setup.L, setup.L))
        self.iteration = 0

    def update(self, z_k, w_k):
        """Add one sample; returns (F_N, G_N) once an iteration completes, else None."""
        s = self.setup
        self._z.append(np.asarray(z_k, dtype=float).reshape(s.p))
        self._w.append(np.asarray(w_k, dtype=float).reshape(s.r))
        ns, n = s.n_star, s.n
        j = len(self._z) - ns - 1  # newest column index with zbar(j+1) complete
        if j < 0:
            return None
        zb = np.concatenate(self._z[j: j + ns + 1])
        wb = np.concatenate(self._w[j: j + ns])
        target = zb[s.p: s.p + n]
        reg = np.concatenate([zb[:n], wb])
        self._cols.append((target, reg))
        if len(self._cols) < s.L:
            return None
        for t, g in self._cols[-s.L:]:  # the window of the last L columns
            self._num += np.outer(t, g)
            self._den += np.outer(g, g)
        self.iteration += 1
        return _solve(s, self._num, self._den, self.iteration)


def decade_error(true: np.ndarray, est: np.ndarray) -> np.ndarray:
    """Passeri's table metric: ``| |f| - |f_hat| | / 10^(d+1)``, d the decade of |f|
    (``floor(log10 |f|)``), so 17.38 -> 100 and 0.0256 -> 0.1 (checked on Table 4.3)."""
    true = np.asarray(true, dtype=float)
    est = np.asarray(est, dtype=float)
    mag = np.abs(true)
    with np.errstate(divide="ignore"):
        scale = np.where(mag > 0, 10.0 ** (np.floor(np.log10(np.where(mag > 0, mag, 1.0))) + 1),
                         1.0)
    return np.abs(mag - np.abs(est)) / scale
