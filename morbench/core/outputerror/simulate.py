"""One simulator of transfer functions for the output-error engine: exact sampled responses.

A linear path ``x' = A x + B f(u(t - tau))`` (``f`` an optional static input map, ``tau`` a
delay of any length) driven by a sampled input ``u[k]`` reconstructed between samples by the
data's hold: ``"zoh"`` (held constant, a digital command) or ``"foh"`` (linear between samples,
``scipy.signal.lsim``'s interpolation).

* **Discretization** (:func:`hold_taps`).  Over one interval the delayed input is piecewise
  constant (ZOH) or piecewise linear (FOH) with a breakpoint at the fractional delay
  ``eps = tau - D dt``, so the update is exact::

      x[k+1] = Phi x[k] + sum_j G_j u[k+1-j],     Phi = e^{A dt}                        (1)

  (Astrom & Wittenmark's modified z-transform for ZOH, its first-order analogue for FOH); each
  piece ``[Phi(s), P0(s), P1(s)]`` is one block matrix exponential of the ramp-augmented
  matrix ``[[A s, B s, 0], [0, 0, 1], [0, 0, 0]]``, as in ``scipy.signal.cont2discrete``.
* **Recursion** (:func:`linear_response`).  (1) runs mode by mode (``A = V diag(lambda) V^-1``)
  with ``scipy.signal.lfilter``; a nearly defective ``A`` (``cond(V) >= 1e7``) falls back to
  the plain recursion.
* **Kinks** (FOH with an input map): ``f(u(t))`` bends inside a sample where ``u(t)`` crosses a
  breakpoint; the difference from the interpolated mapped samples, a sum of hat functions, is
  integrated exactly per mode (``phi1, phi2``) and injected into (1) (:func:`kink_injections`).
* **Free response** (:func:`mode_basis`): every ``C Phi^k x0`` lies in the span of the ``n``
  sequences ``Re/Im(lambda_i^k)`` of the discrete modes, the free initial state's regressors.
* **Basis responses** (:func:`basis_responses`): impulse and step responses of ``s^j / D(s)``
  on a uniform grid, the regressors of the time-domain reduction fit.

Before the first sample the input is taken as zero (``u[-1] = u[-2] = ... = 0``).  Hand-written
because neither SciPy nor python-control simulates a fractional input delay under FOH exactly,
nor returns the per-state responses of a companion realization in one vectorized pass
(``scipy.signal.lsim`` re-discretizes on every call; accuracy against it and against
``solve_ivp``: ``tests/test_outputerror_engine.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.signal import lfilter

from morbench.core.errors import MorbenchError
from morbench.core.hold import HOLDS
from morbench.core.hold import check_hold as _one_check

__all__ = ["HOLDS", "Kinks", "basis_responses", "check_hold", "companion", "discretize",
           "find_kinks", "forced_states", "hold_taps", "kink_injections", "linear_response",
           "mode_basis"]

def check_hold(hold: str) -> str:
    """``"zoh"`` or ``"foh"`` (any case); anything else is refused
    (:func:`morbench.core.hold.check_hold`, without ``auto``: a simulation needs a hold)."""
    return _one_check(hold, auto=False)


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


def _ramp_blocks(A: np.ndarray, b: np.ndarray, s: float):
    """exp of the ramp-augmented matrix over ``s``: (Phi(s), P0(s), P1(s)).

    For an input linear from ``a`` to ``c`` over [0, s]: ``x(s) = Phi x(0) + P0 a + P1 (c - a)``.
    """
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = A * s
    M[:n, n] = b * s
    M[n, n + 1] = 1.0
    E = sla.expm(M)
    return E[:n, :n], E[:n, n], E[:n, n + 1]


def _pieces(dt: float, tau: float, hold: str):
    """The delayed input over [t_k, t_k+1] as pieces (length, start, end); start/end are dicts
    {j: weight} of the samples u[k+1-j].  Also the weights of w(t_k) on u[k-j]."""
    D = int(math.floor(tau / dt + 1e-9))
    eps = tau - D * dt
    if eps < 1e-9 * dt:
        eps = 0.0
    e = eps / dt
    if hold == "zoh":
        if eps == 0.0:
            return [(dt, {D + 1: 1.0}, {D + 1: 1.0})], {D: 1.0}
        return ([(eps, {D + 2: 1.0}, {D + 2: 1.0}), (dt - eps, {D + 1: 1.0}, {D + 1: 1.0})],
                {D + 1: 1.0})
    if eps == 0.0:
        return [(dt, {D + 1: 1.0}, {D: 1.0})], {D: 1.0}
    return ([(eps, {D + 2: e, D + 1: 1.0 - e}, {D + 1: 1.0}),
             (dt - eps, {D + 1: 1.0}, {D + 1: e, D: 1.0 - e})], {D + 1: e, D: 1.0 - e})


def hold_taps(A: np.ndarray, B: np.ndarray, dt: float, tau: float = 0.0, hold: str = "zoh"):
    """Exact discretization under a hold with an input delay of any length.

    Returns ``Phi, taps, ftaps`` with ``x[k+1] = Phi x[k] + sum_j taps[j] u[k+1-j]`` and the
    delayed continuous input at the sample times ``w(t_k) = sum_j ftaps[j] u[k-j]``.
    """
    hold = check_hold(hold)
    n = A.shape[0]
    b = np.asarray(B, dtype=float).reshape(n, -1)[:, 0] if n else np.zeros(0)
    pieces, ftaps = _pieces(dt, tau, hold)
    Phi = np.eye(n)
    taps: dict[int, np.ndarray] = {}
    for s, start, end in pieces:
        E, P0, P1 = _ramp_blocks(A, b, s)
        Phi = E @ Phi
        taps = {j: E @ g for j, g in taps.items()}
        for j, wgt in start.items():
            taps[j] = taps.get(j, np.zeros(n)) + wgt * (P0 - P1)
        for j, wgt in end.items():
            taps[j] = taps.get(j, np.zeros(n)) + wgt * P1
    return Phi, taps, ftaps


def discretize(A: np.ndarray, B: np.ndarray, dt: float, tau: float = 0.0):
    """ZOH discretization with delay tau = d dt + eps: x+ = Phi x + Ga u[k-d] + Gb u[k-d-1]."""
    Phi, taps, _ = hold_taps(A, B, dt, tau, "zoh")
    d = int(math.floor(tau / dt + 1e-9))
    n = A.shape[0]
    ga = taps.get(d + 1, np.zeros(n))[:, None]
    gb = taps.get(d + 2, np.zeros(n))[:, None]
    return Phi, ga, gb, d


def _shift(u: np.ndarray, d: int) -> np.ndarray:
    if d == 0:
        return u
    out = np.zeros_like(u)
    if d < u.size:
        out[d:] = u[: u.size - d]
    return out


def _tap_filter(taps: dict[int, np.ndarray], u: np.ndarray) -> tuple[int, np.ndarray]:
    """(s0, T): the taps as an FIR on u shifted by s0 (T: n x L coefficient matrix)."""
    s0 = min(taps)
    L = max(taps) - s0 + 1
    n = next(iter(taps.values())).size
    T = np.zeros((n, L))
    for j, g in taps.items():
        T[:, j - s0] = g
    return s0, T


@dataclass
class _Modes:
    lam: np.ndarray  # continuous eigenvalues
    V: np.ndarray
    Vi: np.ndarray


def _modes(A: np.ndarray) -> _Modes | None:
    lam, V = np.linalg.eig(A)
    cond = np.linalg.cond(V)
    if not (np.isfinite(cond) and cond < 1e7):
        return None
    return _Modes(lam, V, np.linalg.inv(V))


def _pairs(lam: np.ndarray) -> list[tuple[int, int | None]]:
    """Indices of the modes to filter, each with its conjugate partner (or None)."""
    n = lam.size
    done = np.zeros(n, dtype=bool)
    out = []
    for i in range(n):
        if done[i]:
            continue
        done[i] = True
        j = None
        if abs(lam[i].imag) > 0:
            j = next((j for j in range(i + 1, n) if not done[j]
                      and abs(lam[j] - np.conj(lam[i])) < 1e-9 * (1 + abs(lam[i]))), None)
            if j is not None:
                done[j] = True
        out.append((i, j))
    return out


def _phi12(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi1(z) = (e^z - 1)/z and phi2(z) = (e^z - 1 - z)/z^2, accurate near z = 0."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    em1 = np.expm1(zs)
    p1 = np.where(small, 1 + z / 2 + z * z / 6 + z**3 / 24, em1 / zs)
    p2 = np.where(small, 0.5 + z / 6 + z * z / 24 + z**3 / 120, (em1 - zs) / (zs * zs))
    return p1, p2


@dataclass
class Kinks:
    """Where a static input map bends inside sample intervals of a linearly interpolated input.

    ``rows`` are the interval indices m (input from u[m] to u[m+1]); ``nodes`` (K x P) the sorted
    fractions in [0, 1] and ``delta`` (K x P) the map's departure from the straight line between
    the mapped samples at those nodes (zero at both ends).
    """

    rows: np.ndarray
    nodes: np.ndarray
    delta: np.ndarray

    @property
    def empty(self) -> bool:
        return self.rows.size == 0


def find_kinks(u: np.ndarray, f: Callable[[np.ndarray], np.ndarray],
               breakpoints: Sequence[float]) -> Kinks:
    """The kinks of ``f(u(t))`` for ``u`` linear between samples (vectorized)."""
    u = np.asarray(u, dtype=float)
    bp = np.asarray(sorted(set(float(b) for b in breakpoints)), dtype=float)
    if bp.size == 0 or u.size < 2:
        return Kinks(np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 2)))
    ua, ub = u[:-1, None], u[1:, None]
    cross = (ua - bp[None, :]) * (ub - bp[None, :]) < 0
    rows = np.flatnonzero(cross.any(axis=1))
    if rows.size == 0:
        return Kinks(rows, np.zeros((0, 2)), np.zeros((0, 2)))
    a, b = u[rows, None], u[rows + 1, None]
    th = np.where(cross[rows], (bp[None, :] - a) / (b - a), 1.0)
    nodes = np.sort(np.column_stack([np.zeros(rows.size), th, np.ones(rows.size)]), axis=1)
    val = a + nodes * (b - a)
    fa, fb = f(a[:, 0])[:, None], f(b[:, 0])[:, None]
    delta = f(val.ravel()).reshape(val.shape) - (fa + nodes * (fb - fa))
    delta[:, 0] = 0.0
    delta[:, -1] = 0.0
    delta[nodes >= 1.0] = 0.0
    return Kinks(rows, nodes, delta)


def _shifted_pieces(k: Kinks, shift: float):
    """The kink pieces delayed by ``shift`` samples, split at sample boundaries.

    Returns (target interval index, a, b, da, db) with a, b in [0, 1] within the target.
    """
    D = int(math.floor(shift + 1e-9))
    e = shift - D
    if e < 1e-9:
        e = 0.0
    a, b = k.nodes[:, :-1], k.nodes[:, 1:]
    da, db = k.delta[:, :-1], k.delta[:, 1:]
    m = np.broadcast_to(k.rows[:, None], a.shape)
    keep = b > a
    a, b, da, db, m = a[keep], b[keep], da[keep], db[keep], m[keep]
    a, b = a + e, b + e
    tgt, A_, B_, DA, DB = [], [], [], [], []
    # part inside the first interval (m + D): [a, min(b, 1)]
    first = a < 1.0
    bb = np.minimum(b, 1.0)
    dmid = da + (db - da) * np.where(b > a, (bb - a) / (b - a), 0.0)
    tgt.append(m[first] + D)
    A_.append(a[first])
    B_.append(bb[first])
    DA.append(da[first])
    DB.append(dmid[first])
    # part in the next interval (m + D + 1): [max(a, 1), b] - 1
    second = b > 1.0
    aa = np.maximum(a, 1.0)
    dstart = da + (db - da) * np.where(b > a, (aa - a) / (b - a), 0.0)
    tgt.append(m[second] + D + 1)
    A_.append(aa[second] - 1.0)
    B_.append(b[second] - 1.0)
    DA.append(dstart[second])
    DB.append(db[second])
    return (np.concatenate(tgt), np.concatenate(A_), np.concatenate(B_), np.concatenate(DA),
            np.concatenate(DB))


def kink_injections(A: np.ndarray, B: np.ndarray, dt: float, tau: float, kinks: Kinks,
                    N: int, modes: _Modes | None) -> np.ndarray:
    """State increments (N x n, state coordinates) that the kink corrections add at x[k].

    The increment for interval k lands on x[k+1]:
    ``int_{t_k}^{t_k+1} e^{A (t_k+1 - s)} B Delta(s - tau) ds`` with Delta piecewise linear.
    """
    n = A.shape[0]
    inj = np.zeros((N, n), dtype=complex if modes is not None else float)
    if kinks.empty or n == 0:
        return inj.real if modes is not None else inj
    tgt, a, b, da, db = _shifted_pieces(kinks, tau / dt)
    ok = (tgt + 1 < N) & (b > a)
    tgt, a, b, da, db = tgt[ok], a[ok], b[ok], da[ok], db[ok]
    bvec = np.asarray(B, dtype=float).reshape(n, -1)[:, 0]
    if modes is not None:
        beta = modes.Vi @ bvec
        L = (b - a)[:, None] * dt
        r = (1.0 - b)[:, None] * dt
        lam = modes.lam[None, :]
        p1, p2 = _phi12(lam * L)
        q = np.exp(lam * r) * (L * p1 * da[:, None] + L * p2 * (db - da)[:, None]) * beta[None, :]
        np.add.at(inj, tgt + 1, q)
        return np.real(inj @ modes.V.T)
    for t, aa, bb, d0, d1 in zip(tgt, a, b, da, db, strict=True):  # defective A: slow and exact
        E, P0, P1 = _ramp_blocks(A, bvec, (bb - aa) * dt)
        inj[t + 1] += sla.expm(A * (1.0 - bb) * dt) @ (P0 * d0 + P1 * (d1 - d0))
    return inj


def _kink_at_samples(kinks: Kinks, tau: float, dt: float, N: int) -> np.ndarray:
    """Delta(t_k - tau) at the sample times (nonzero only for a fractional delay)."""
    out = np.zeros(N)
    D = int(math.floor(tau / dt + 1e-9))
    e = tau / dt - D
    if kinks.empty or e < 1e-9:
        return out
    th = 1.0 - e
    a, b = kinks.nodes[:, :-1], kinks.nodes[:, 1:]
    da, db = kinks.delta[:, :-1], kinks.delta[:, 1:]
    inside = (a <= th) & (th < b)
    val = np.where(inside, da + (db - da) * (th - a) / np.where(b > a, b - a, 1.0), 0.0)
    k = kinks.rows + D + 1
    ok = k < N
    out[k[ok]] = val.sum(axis=1)[ok]
    return out


def linear_response(A: np.ndarray, B: np.ndarray, u: np.ndarray, dt: float, *,
                    tau: float = 0.0, hold: str = "zoh",
                    input_map: Callable[[np.ndarray], np.ndarray] | None = None,
                    breakpoints: Sequence[float] = (),
                    input_kinks: Callable[[np.ndarray], Kinks] | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-state response of ``x' = A x + B f(u(t - tau))`` under a hold, exact.

    Returns ``X`` (N x n, states at the sample times), ``w`` (N, the signal entering the linear
    part at the sample times, ``f(u(t_k - tau))``) and ``Phi = expm(A dt)``.  ``input_kinks``
    (FOH): for an input map with memory (backlash), the :class:`Kinks` of ``f(u(t))`` given by
    the map itself instead of :func:`find_kinks` on static breakpoints.
    """
    hold = check_hold(hold)
    u = np.asarray(u, dtype=float)
    N = u.size
    v = u if input_map is None else input_map(u)
    n = A.shape[0]
    Phi, taps, ftaps = hold_taps(A, B, dt, tau, hold)
    w = sum(c * _shift(v, j) for j, c in ftaps.items())
    kinks = None
    if hold == "foh" and input_kinks is not None:  # a map with memory says where it bends
        kinks = input_kinks(u)
    elif hold == "foh" and input_map is not None and len(breakpoints):
        kinks = find_kinks(u, input_map, breakpoints)
    if kinks is not None and not kinks.empty:
        w = w + _kink_at_samples(kinks, tau, dt, N)
    if n == 0:
        return np.zeros((N, 0)), w, Phi
    s0, T = _tap_filter(taps, v)
    vs = _shift(v, s0)
    modes = _modes(A)
    inj = None
    if kinks is not None and not kinks.empty:
        inj = kink_injections(A, B, dt, tau, kinks, N, modes)
    if modes is not None:
        lam_d = np.exp(modes.lam * dt)
        Tm = modes.Vi @ T  # modal FIR taps
        injm = None if inj is None else inj @ modes.Vi.T
        Z = np.empty((N, n), dtype=complex)
        for i, j in _pairs(lam_d):
            li = lam_d[i]
            if abs(li.imag) == 0 and np.all(np.abs(Tm[i].imag) < 1e-300):
                bcoef, acoef, x_in = Tm[i].real, [1.0, -li.real], vs
            else:
                bcoef, acoef, x_in = Tm[i], [1.0, -li], vs
            # x[k] = lam x[k-1] + sum_l T[l] vs[k-l] for k >= 1; x[0] = 0 (zero state)
            z = lfilter(bcoef, acoef, x_in)
            if bcoef[0] != 0 and x_in[0] != 0:
                imp = np.zeros(N, dtype=z.dtype)
                imp[0] = bcoef[0] * x_in[0]
                z = z - lfilter([1.0], acoef, imp)
            if injm is not None:
                z = z + lfilter([1.0], acoef, injm[:, i])
            Z[:, i] = z
            if j is not None:
                Z[:, j] = np.conj(z)
        return np.real(Z @ modes.V.T), w, Phi
    # nearly defective A: plain recursion (slow but safe)
    X = np.zeros((N, n))
    x = np.zeros(n)
    L = T.shape[1]
    vpad = np.r_[np.zeros(L), vs]
    for k in range(1, N):
        x = Phi @ x + T @ vpad[L + k - np.arange(L)]
        if inj is not None:
            x = x + inj[k]
        X[k] = x
    return X, w, Phi


def forced_states(Phi, Ga, Gb, d: int, u: np.ndarray) -> np.ndarray:
    """Zero-initial-state trajectories x[k] (N x n) of ``x+ = Phi x + Ga u[k-d] + Gb u[k-d-1]``
    (the ZOH form of :func:`discretize`; kept for callers of the old interface)."""
    n = Phi.shape[0]
    N = u.size
    if n == 0:
        return np.zeros((N, 0))
    X = np.zeros((N, n))
    x = np.zeros(n)
    ud, ud1 = _shift(u, d), _shift(u, d + 1)
    ga, gb = Ga[:, 0], Gb[:, 0]
    for k in range(N - 1):
        x = Phi @ x + ga * ud[k] + gb * ud1[k]
        X[k + 1] = x
    return X


def mode_basis(Phi: np.ndarray, N: int) -> np.ndarray:
    """N x n real basis of every free response sequence C Phi^k x0 (Re/Im of lambda^k).

    A mode much faster than the sampling (``|lambda| dt`` beyond ~40, e.g. a pole at 2000
    rad/s at ``dt = 0.05`` s) has ``e^{lambda dt}`` below the rounding of ``Phi``'s other
    entries, and ``eigvals`` returns it as exactly 0; its free response is then the unit
    sample at ``k = 0`` (``lambda^0 = 1``, ``lambda^k = 0`` after), not ``exp(0 * log 0)``
    = NaN, which made every design matrix of such a model non-finite (the ``LinAlgError``
    "Eigenvalues did not converge" of the diagnosis' least-squares step).
    """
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
        with np.errstate(divide="ignore", invalid="ignore"):  # log(0): a mode gone in a step
            p = np.exp(k * np.log(li + 0j))
        p[0] = 1.0  # lambda^0 = 1; exp(0 * log 0) would be NaN (see the docstring)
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


def basis_responses(den: np.ndarray, t: np.ndarray, kind: str) -> np.ndarray:
    """Columns: impulse or step responses of ``s^j / D(s)``, j = 0..r-1, on the uniform grid.

    The states of the controllable companion realization of ``1 / D(s)`` (state ``j + 1`` is
    the output of ``s^j / D(s)``), propagated by ``Phi = e^{A dt}`` from ``x0 = B`` (impulse) or
    by the ZOH update (1) of a unit step from ``x0 = 0`` (step): exact on the grid.
    """
    a, b = companion(den)
    b = b[:, 0]
    r = a.shape[0]
    dt = float(t[1] - t[0])
    n = t.size
    out = np.empty((n, r))
    if kind == "impulse":
        phi = sla.expm(a * dt)
        x = b.copy()
        for k in range(n):
            out[k] = x
            x = phi @ x
        return out
    if kind == "step":
        big = np.zeros((r + 1, r + 1))
        big[:r, :r] = a * dt
        big[:r, r] = b * dt
        e = sla.expm(big)
        phi, gam = e[:r, :r], e[:r, r]
        x = np.zeros(r)
        for k in range(n):
            out[k] = x
            x = phi @ x + gam
        return out
    raise MorbenchError(f"response must be 'step' or 'impulse', got '{kind}'")
