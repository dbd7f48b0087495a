"""Fourier-type modulating functions and modulated quantities (Shen 1993, §2.1).

The *n*-th order complex Fourier modulating functions on ``[0, T]`` are
(thesis eq. 2.4-2.7)

.. math::

    \\phi_{m,n}(t) = \\frac{1}{T} e^{-jm\\omega_0 t}(e^{-j\\omega_0 t}-1)^n
                  = \\frac{1}{T}\\sum_{k=0}^{n} c_k e^{-j(k+m)\\omega_0 t},
    \\qquad c_k = (-1)^{n-k}\\binom{n}{k},

with :math:`\\omega_0 = 2\\pi/T` and ``m = 0..M``.  They vanish at both ends of
``[0, T]`` together with their first ``n-1`` derivatives (eq. 2.2), so
integration by parts moves every derivative of the data onto the known
function (eq. 2.3, 2.41):

.. math::

    \\int_0^T f^{(i)}\\phi_{m,n}\\,dt = (-1)^i\\int_0^T f\\,\\phi^{(i)}_{m,n}\\,dt
      = \\frac{1}{T}\\sum_{k=m}^{m+n}(jk\\omega_0)^i c_{k-m} F(k),
    \\qquad F(k) = \\int_0^T f(t)e^{-jk\\omega_0 t}dt .

Hence all modulated quantities of one signal, for every derivative order
``i = 0..n`` and every ``m = 0..M``, are fixed linear combinations of the
Fourier integrals ``F(0..M+n)``, which are obtained from ONE FFT of the
samples (``O(N log N)``) plus an ``O(q M)`` end correction.

Quadrature
----------
``quadrature="gregory"`` (default): the samples ``t_0..t_L`` span the
modulating interval exactly (``T = L h``).  ``F(k)`` is the composite
trapezoid rule on this grid with Gregory end corrections of order ``q``
(weights on the first and last ``q`` samples chosen so that the end-point
Euler-Maclaurin terms of polynomial degree ``< q`` are cancelled).  The
length-``L`` FFT of ``f_0..f_{L-1}`` gives the rectangle sum; adding
``(f_L - f_0)/2`` gives the trapezoid rule (``e^{-jk\\omega_0 t_L}=1``), so the
data need NOT be periodic.  Error: ``O(h^{q+1})`` (``q`` even; ``O(h^q)``
for ``q`` odd) for every integrand; for ``i < n`` the integrand
``f\\phi^{(i)}`` already vanishes with ``n-1-i`` derivatives at the ends so
even the plain trapezoid rule (``q=0``) is ``O(h^{n-i+1})`` there; only the
regressand ``i = n`` needs the end correction.
``quadrature="trapezoid"``: ``q = 0`` (error ``O(h^2)`` for ``i = n``).
``quadrature="periodic"``: the thesis' convention ``T = N h``,
``\\omega_0 = 2\\pi F_s/N`` (§3.2): rectangle rule over all ``N`` samples,
i.e. the data are extended periodically (``f(T) := f(0)``).  Spectrally
accurate for periodic data, but ``O(h)`` for the ``i = n`` term when
``f(T) \\ne f(0)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from math import comb

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = [
    "binomial_coefficients",
    "modulating_function",
    "gregory_end_weights",
    "fourier_integrals",
    "modulated_derivatives",
    "ModulationGrid",
    "modulation_grid",
]

_QUADRATURES = ("gregory", "trapezoid", "periodic")


def binomial_coefficients(n: int) -> np.ndarray:
    """Coefficients ``c_k = (-1)^(n-k) C(n, k)``, ``k = 0..n`` (eq. 2.7)."""
    if n < 0:
        raise MorbenchError(f"modulating order must be >= 0, got {n}; pass a non-negative order.")
    return np.array([(-1) ** (n - k) * comb(n, k) for k in range(n + 1)], dtype=float)


def modulating_function(t: np.ndarray, m: int, n: int, T: float, deriv: int = 0) -> np.ndarray:
    """Evaluate ``d^deriv/dt^deriv phi_{m,n}(t)`` (eq. 2.4-2.6) directly.

    Parameters
    ----------
    t : array of times in ``[0, T]``.
    m, n : frequency index and order.
    T : interval length; ``omega_0 = 2 pi / T``.
    deriv : derivative order.

    Returns
    -------
    Complex array of the same shape as ``t``.
    """
    t = np.asarray(t, dtype=float)
    w0 = 2.0 * np.pi / T
    c = binomial_coefficients(n)
    out = np.zeros(t.shape, dtype=complex)
    for k in range(n + 1):
        lam = -1j * (k + m) * w0
        out += c[k] * lam**deriv * np.exp(lam * t)
    return out / T


@lru_cache(maxsize=32)
def _gregory_fractions(q: int) -> tuple[Fraction, ...]:
    # Left-end corrections delta_j (j = 0..q-1) added to the trapezoid weights:
    # sum_j delta_j j^p = B_{p+1}/(p+1) for odd p, 0 for even p, p = 0..q-1
    # (cancels the left Euler-Maclaurin terms for polynomials of degree < q).
    if q == 0:
        return ()
    bern = _bernoulli(q + 1)
    A = [[Fraction(j) ** p for j in range(q)] for p in range(q)]
    rhs = [bern[p + 1] / (p + 1) if p % 2 == 1 else Fraction(0) for p in range(q)]
    return tuple(_solve_fraction(A, rhs))


def _bernoulli(nmax: int) -> list[Fraction]:
    B = [Fraction(0)] * (nmax + 1)
    B[0] = Fraction(1)
    for mm in range(1, nmax + 1):
        B[mm] = -sum(Fraction(comb(mm + 1, k)) * B[k] for k in range(mm)) / (mm + 1)
    return B


def _solve_fraction(A: list[list[Fraction]], b: list[Fraction]) -> list[Fraction]:
    n = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for col in range(n):
        piv = next(r for r in range(col, n) if M[r][col] != 0)
        M[col], M[piv] = M[piv], M[col]
        for r in range(n):
            if r != col and M[r][col] != 0:
                f = M[r][col] / M[col][col]
                M[r] = [x - f * y for x, y in zip(M[r], M[col], strict=True)]
    return [M[i][n] / M[i][i] for i in range(n)]


def gregory_end_weights(q: int) -> np.ndarray:
    """Gregory end corrections ``delta_0..delta_{q-1}`` for the trapezoid rule.

    The corrected rule is ``h * sum_j (w_j + delta_j + delta'_j) g_j`` with the
    trapezoid weights ``w`` (1/2 at the ends) and ``delta'`` the mirror image
    of ``delta`` at the right end.  ``q = 2`` gives the classical weights
    ``5/12, 13/12``.
    """
    if q < 0 or q > 12:
        raise MorbenchError(
            f"Gregory order must be in 0..12, got {q}; pick a smaller quadrature order."
        )
    return np.array([float(x) for x in _gregory_fractions(q)])


@dataclass(frozen=True)
class ModulationGrid:
    """The time grid used for modulation.

    Attributes
    ----------
    h : sample interval.
    T : modulating interval length.
    L : number of sample intervals inside ``[0, T]`` (``T = L h``).
    w0 : resolving frequency ``2 pi / T``.
    quadrature : one of ``"gregory"``, ``"trapezoid"``, ``"periodic"``.
    q : Gregory order actually used.
    """

    h: float
    T: float
    L: int
    w0: float
    quadrature: str
    q: int


def modulation_grid(
    n_samples: int, h: float, *, w0: float | None = None, quadrature: str = "gregory", q: int = 6
) -> ModulationGrid:
    """Choose the modulating interval for ``n_samples`` uniform samples.

    With ``w0=None`` the interval is the whole record: ``T = (N-1) h`` for
    ``"gregory"``/``"trapezoid"`` and ``T = N h`` for ``"periodic"`` (thesis
    §3.2, ``w0 = 2 pi Fs / N``).  A user ``w0`` must give ``T = 2 pi / w0``
    equal to an integer number of sample intervals not exceeding the record
    (relative tolerance 1e-6); only the first ``T`` seconds are then used.
    """
    if quadrature not in _QUADRATURES:
        raise MorbenchError(
            f"unknown quadrature {quadrature!r}; use one of {', '.join(_QUADRATURES)}."
        )
    Lmax = n_samples if quadrature == "periodic" else n_samples - 1
    if w0 is None:
        L = Lmax
    else:
        if not (np.isfinite(w0) and w0 > 0):
            raise MorbenchError(
                f"w0 must be a positive finite frequency in rad/s, got {w0}; pass e.g. 2*pi/T."
            )
        Lf = 2.0 * np.pi / (w0 * h)
        L = int(round(Lf))
        if abs(L - Lf) > 1e-6 * Lf:
            raise MorbenchError(
                f"2*pi/w0 = {2 * np.pi / w0:g} s is not a whole number of sample intervals "
                f"({Lf:.6g}); "
                f"choose w0 = 2*pi/(L*h) for an integer L."
            )
        if L > Lmax:
            raise MorbenchError(
                f"2*pi/w0 = {2 * np.pi / w0:g} s is longer than the data record ({Lmax * h:g} s); "
                "use a larger w0 or more data."
            )
    qq = q if quadrature == "gregory" else 0
    if quadrature != "periodic" and L < max(2 * qq, 2):
        raise MorbenchError(
            f"only {L} sample intervals in the modulating window; "
            f"at least {max(2 * qq, 2)} are needed, "
            "supply more samples or a lower quadrature order."
        )
    T = L * h
    return ModulationGrid(h=h, T=T, L=L, w0=2.0 * np.pi / T, quadrature=quadrature, q=qq)


def fourier_integrals(f: np.ndarray, grid: ModulationGrid, kmax: int) -> np.ndarray:
    """Quadrature of ``F(k) = int_0^T f(t) exp(-j k w0 t) dt``, ``k = 0..kmax``.

    One FFT of the samples plus an end correction (see module docstring).
    ``f`` may be 1-D (one signal) or 2-D (signals along the last axis).
    """
    f = np.asarray(f, dtype=float)
    L, h = grid.L, grid.h
    if kmax >= L:
        raise MorbenchError(
            f"frequency index {kmax} needs more than {L} samples; use fewer modulating frequencies."
        )
    if grid.quadrature == "periodic":
        F = np.fft.fft(f[..., :L], axis=-1)[..., : kmax + 1]
        return h * F
    F = np.fft.fft(f[..., :L], axis=-1)[..., : kmax + 1]
    F = F + 0.5 * (f[..., L : L + 1] - f[..., 0:1])
    if grid.q:
        d = gregory_end_weights(grid.q)
        k = np.arange(kmax + 1)
        j = np.arange(grid.q)
        # left end: samples j, phase exp(-2 pi i k j / L);
        # right end: samples L-j, phase exp(+2 pi i k j / L)
        ph = np.exp(-2j * np.pi * np.outer(j, k) / L)  # (q, K)
        left = np.tensordot(f[..., j] * d, ph, axes=([-1], [0]))
        right = np.tensordot(f[..., L - j] * d, np.conj(ph), axes=([-1], [0]))
        F = F + left + right
    return h * F


def modulated_derivatives(
    f: np.ndarray,
    grid: ModulationGrid,
    n: int,
    M: int,
    max_deriv: int | None = None,
    *,
    freq_scale: float = 1.0,
) -> np.ndarray:
    """Modulated derivatives ``Q[i, m] = int_0^T f^{(i)} phi_{m,n} dt`` (eq. 2.41).

    Parameters
    ----------
    f : samples of the signal on the uniform grid (at least ``grid.L + 1`` of
        them, ``grid.L`` for the periodic rule).
    grid : from :func:`modulation_grid`.
    n : modulating order (``phi^{(i)}`` vanish at the ends for ``i < n``, so
        derivatives up to ``n`` are allowed).
    M : highest frequency index ``m``.
    max_deriv : highest derivative order (default ``n``; must be ``<= n``).
    freq_scale : return ``Q[i] / freq_scale**i`` (column scaling, §2.3).

    Returns
    -------
    Complex array ``(max_deriv + 1, M + 1)`` (with ``f``'s leading axes in
    front for a 2-D ``f``).  In the thesis' notation
    ``gamma_i^f(m) = Q[n - i, m]`` (eq. 2.9).
    """
    if max_deriv is None:
        max_deriv = n
    if not 0 <= max_deriv <= n:
        raise MorbenchError(
            f"derivative order {max_deriv} exceeds the modulating order {n}; raise mod_order."
        )
    F = fourier_integrals(f, grid, M + n)
    c = binomial_coefficients(n)
    k = np.arange(M + n + 1)
    jw = 1j * k * grid.w0 / freq_scale
    out = np.empty(F.shape[:-1] + (max_deriv + 1, M + 1), dtype=complex)
    for i in range(max_deriv + 1):
        G = (jw**i) * F
        acc = np.zeros(F.shape[:-1] + (M + 1,), dtype=complex)
        for kk in range(n + 1):
            acc += c[kk] * G[..., kk : kk + M + 1]
        out[..., i, :] = acc / grid.T
    return out
