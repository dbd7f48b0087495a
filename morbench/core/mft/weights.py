"""Banded covariance matrices of modulated noise (Shen 1993, Lemmas 2-4).

All covariances of this module have the structure

.. math::

    W = s\\,C\\,\\mathrm{diag}(D_0,\\dots,D_{M+p})\\,C^T,\\qquad
    C_{m,m+i} = c_i\\ (i=0..p),

where ``c`` are the binomial coefficients of the order-``p`` modulating
functions (eq. 2.7) and ``D_k >= 0`` is the noise spectrum seen at the
modulating frequency ``k w0``.  Element-wise
``W[m, m+l] = s * sum_{i=0}^{p-l} c_i c_{i+l} D_{m+l+i}`` for ``|l| <= p`` and
zero otherwise, i.e. ``W`` is banded with bandwidth ``p``:

* Lemma 2 (eq. 2.25/2.32, equation-error white noise): ``D_k = 1`` so that
  ``W[m, m+l] = (sigma^2/T) (-1)^l (2p)! / ((p-l)! (p+l)!)`` (Toeplitz).
* Lemma 3 (eq. 2.45-2.47, white output noise ``n`` and input noise ``v``):
  ``D_k = sigma_n^2 |A(j k w0)|^2 + sigma_v^2 |B(j k w0)|^2`` with the model
  polynomials ``A`` (denominator) and ``B`` (numerator); parameter dependent.
* Lemma 4 (eq. 2.62-2.64, 2.81-2.88): the real and imaginary parts of the
  modulated error are uncorrelated with ``W_R = (W + eta eta^T)/2`` and
  ``W_I = (W - eta eta^T)/2``, ``eta = (delta, 0, ..., 0)``,
  ``delta^2 = s * c_0^2 D_0``.  Because the ``k = 0`` column of ``C`` has its
  only entry in row 0, ``W_R``/``W_I`` are again of the above form with
  ``D_0`` doubled / set to zero, so they stay banded and positive definite.
  :func:`lemma4_solve` applies the thesis' Sherman-Morrison forms
  (2.104)-(2.105) instead; both agree to rounding.

Matrices are stored in LAPACK upper banded form (``ab[p + i - j, j] =
W[i, j]`` for ``i <= j``) and factored with
:func:`scipy.linalg.cholesky_banded`; nothing is ever inverted densely.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import factorial

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded
from scipy.linalg.lapack import dtbtrs

from morbench.core.errors import MorbenchError
from morbench.core.mft.modulation import binomial_coefficients

__all__ = [
    "BandedSPD",
    "banded_from_spectrum",
    "equation_error_covariance",
    "lemma2_element",
    "measurement_noise_spectrum",
    "measurement_noise_covariance",
    "real_imag_covariances",
    "lemma4_solve",
    "SpectralFactor",
    "whiteners",
]


@dataclass(frozen=True)
class BandedSPD:
    """A symmetric positive definite banded matrix in upper banded storage.

    Attributes
    ----------
    ab : ``(p + 1, size)`` array, ``ab[p + i - j, j] = W[i, j]`` (``i <= j``).
    """

    ab: np.ndarray
    _chol: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        ab = np.ascontiguousarray(self.ab, dtype=float)
        object.__setattr__(self, "ab", ab)
        try:
            U = cholesky_banded(ab, lower=False)
        except np.linalg.LinAlgError as exc:
            raise MorbenchError(
                "modulated-noise covariance is not positive definite; "
                "check the model/noise settings "
                "(e.g. a numerator with a zero at a modulating frequency under input noise)."
            ) from exc
        object.__setattr__(self, "_chol", U)

    @property
    def bandwidth(self) -> int:
        """Number of super-diagonals ``p``."""
        return self.ab.shape[0] - 1

    @property
    def size(self) -> int:
        """Matrix dimension ``M + 1``."""
        return self.ab.shape[1]

    def cholesky(self) -> np.ndarray:
        """Upper banded Cholesky factor ``U`` with ``W = U^T U``."""
        return self._chol

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``W^{-1} b`` via :func:`scipy.linalg.cho_solve_banded`."""
        return cho_solve_banded((self._chol, False), np.asarray(b, dtype=float))

    def whiten(self, b: np.ndarray) -> np.ndarray:
        """``U^{-T} b`` so that ``||whiten(r)||^2 = r^T W^{-1} r`` (banded triangular solve)."""
        b = np.asarray(b, dtype=float)
        b2 = b.reshape(b.shape[0], -1)
        x, info = dtbtrs(self._chol, b2, uplo="U", trans="T", diag="N")
        if info != 0:  # pragma: no cover - cholesky succeeded so U is nonsingular
            raise MorbenchError("banded triangular solve failed; the covariance is singular.")
        return x.reshape(b.shape)

    def logdet(self) -> float:
        """``log det W``."""
        return float(2.0 * np.sum(np.log(self._chol[-1])))

    def to_dense(self) -> np.ndarray:
        """Dense copy (for tests and small diagnostics only)."""
        p, n = self.bandwidth, self.size
        W = np.zeros((n, n))
        for lag in range(p + 1):
            d = self.ab[p - lag, lag:]
            W[np.arange(n - lag), np.arange(lag, n)] = d
            W[np.arange(lag, n), np.arange(n - lag)] = d
        return W


def banded_from_spectrum(D: np.ndarray, p: int, M: int, scale: float = 1.0) -> BandedSPD:
    """``W = scale * C diag(D) C^T`` in banded form (common form of eq. 2.30/2.46).

    Parameters
    ----------
    D : spectrum at ``k = 0..M+p`` (length ``M + p + 1``, non-negative).
    p : modulating order (bandwidth).
    M : highest modulating index.
    scale : overall factor (``sigma^2 / T`` for Lemma 2).
    """
    D = np.asarray(D, dtype=float)
    if D.shape != (M + p + 1,):
        raise MorbenchError(
            f"spectrum must have M+p+1 = {M + p + 1} entries, got {D.shape}; pass D at k = 0..M+p."
        )
    if np.any(~np.isfinite(D)) or np.any(D < 0):
        raise MorbenchError(
            "noise spectrum must be finite and non-negative; check the model parameters."
        )
    c = binomial_coefficients(p)
    ab = np.zeros((p + 1, M + 1))
    for lag in range(min(p, M) + 1):
        # W[m, m+lag] for m = 0..M-lag
        acc = np.zeros(M + 1 - lag)
        for i in range(p - lag + 1):
            acc += c[i] * c[i + lag] * D[lag + i : lag + i + M + 1 - lag]
        ab[p - lag, lag:] = scale * acc
    return BandedSPD(ab)


def lemma2_element(n: int, lag: int, sigma2: float = 1.0, T: float = 1.0) -> float:
    """Closed form (2.32): ``(sigma^2/T) (-1)^lag (2n)! / ((n-lag)! (n+lag)!)``,
    0 if ``|lag| > n``."""
    lag = abs(lag)
    if lag > n:
        return 0.0
    return sigma2 / T * (-1) ** lag * factorial(2 * n) / (factorial(n - lag) * factorial(n + lag))


def equation_error_covariance(p: int, M: int, sigma2: float = 1.0, T: float = 1.0) -> BandedSPD:
    """Lemma 2 (eq. 2.25/2.32): banded Toeplitz covariance of modulated white noise.

    ``sigma2`` is the intensity of the continuous white noise
    (``E e(t1) e(t2) = sigma2 delta(t1 - t2)``); for sampled noise of per-sample
    variance ``s2`` with step ``h`` use ``sigma2 = s2 * h``.
    """
    return banded_from_spectrum(np.ones(M + p + 1), p, M, sigma2 / T)


def _polyval_jw(coef: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.polyval(np.asarray(coef, dtype=complex), 1j * w)


def measurement_noise_spectrum(
    den: np.ndarray,
    num: np.ndarray,
    w: np.ndarray,
    *,
    noise: str = "output",
    variance_ratio: float = 1.0,
) -> np.ndarray:
    """``D_k = sigma_n^2 |A(j w_k)|^2 + sigma_v^2 |B(j w_k)|^2`` (eq. 2.45-2.46).

    Parameters
    ----------
    den, num : descending coefficients of ``A`` (denominator) and ``B``.
    w : frequencies ``k w0`` (possibly divided by a frequency scale together
        with correspondingly scaled coefficients).
    noise : ``"output"`` (``sigma_v = 0``), ``"input"`` (``sigma_n = 0``) or
        ``"both"``.
    variance_ratio : ``sigma_v^2 / sigma_n^2`` for ``noise="both"``
        (thesis remark 4 after Algorithm 2: only the ratio matters).
    """
    if noise not in ("output", "input", "both"):
        raise MorbenchError(f"unknown noise model {noise!r}; use 'output', 'input' or 'both'.")
    if not (np.isfinite(variance_ratio) and variance_ratio >= 0):
        raise MorbenchError(
            f"variance_ratio must be finite and >= 0, got {variance_ratio}; "
            "pass sigma_v^2/sigma_n^2."
        )
    w = np.asarray(w, dtype=float)
    A2 = np.abs(_polyval_jw(den, w)) ** 2
    B2 = np.abs(_polyval_jw(num, w)) ** 2
    if noise == "output":
        D = A2
    elif noise == "input":
        D = B2
    else:
        D = A2 + variance_ratio * B2
    # floor: keep W positive definite if a polynomial vanishes at some k w0
    Dmax = float(np.max(D)) if D.size else 1.0
    if not np.isfinite(Dmax) or Dmax <= 0:
        raise MorbenchError(
            "the noise spectrum vanishes at every modulating frequency; check the model."
        )
    return np.maximum(D, 1e-13 * Dmax)


def measurement_noise_covariance(
    den: np.ndarray,
    num: np.ndarray,
    w0: float,
    p: int,
    M: int,
    *,
    noise: str = "output",
    variance_ratio: float = 1.0,
    sigma2: float = 1.0,
    T: float = 1.0,
) -> BandedSPD:
    """Lemma 3 (eq. 2.46): ``W_s = g(theta)``, banded with bandwidth ``p``."""
    D = measurement_noise_spectrum(
        den, num, w0 * np.arange(M + p + 1), noise=noise, variance_ratio=variance_ratio
    )
    return banded_from_spectrum(D, p, M, sigma2 / T)


def _real_imag_spectra(D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lemma 4 (eq. 2.82/2.83): the real part's spectrum has D_0 doubled, the imaginary's zeroed."""
    DR = np.array(D, dtype=float)
    DR[0] *= 2.0
    DI = np.array(D, dtype=float)
    DI[0] = 0.0
    return DR, DI


def real_imag_covariances(
    D: np.ndarray, p: int, M: int, scale: float = 1.0, *, exact: bool = False
) -> tuple[BandedSPD, BandedSPD]:
    """Covariances ``(W_R, W_I)`` of the real and imaginary modulated errors (Lemma 4).

    ``exact=False`` is the thesis' approximation used for all its results
    (§2.3.2 remark 4): ``W_R = W_I = W/2``.  ``exact=True`` gives eq. 2.82/2.83
    (equivalently the inverses 2.104/2.105): ``D_0`` doubled for ``W_R`` and
    zeroed for ``W_I``.
    """
    D = np.asarray(D, dtype=float)
    if not exact:
        W = banded_from_spectrum(D, p, M, 0.5 * scale)
        return W, W
    DR, DI = _real_imag_spectra(D)
    return banded_from_spectrum(DR, p, M, 0.5 * scale), banded_from_spectrum(DI, p, M, 0.5 * scale)


def lemma4_solve(W: BandedSPD, delta: float, b: np.ndarray, part: str) -> np.ndarray:
    """Apply ``W_R^{-1}`` (2.104) or ``W_I^{-1}`` (2.105) to ``b`` with one banded factor of ``W``.

    ``W_R^{-1} = 2 W^{-1} (I - Lambda / (1 + delta^2 w_I11))``,
    ``W_I^{-1} = 2 W^{-1} (I + Lambda / (1 - delta^2 w_I11))``,
    ``Lambda = eta eta^T W^{-1}``, ``w_I11 = (W^{-1})_{00}``.
    """
    if part not in ("R", "I"):
        raise MorbenchError(f"part must be 'R' or 'I', got {part!r}.")
    b = np.asarray(b, dtype=float)
    e0 = np.zeros(W.size)
    e0[0] = 1.0
    g = W.solve(e0)  # first column of W^{-1}
    w11 = g[0]
    Wb = W.solve(b)
    # W^{-1} Lambda b = W^{-1} eta eta^T W^{-1} b = delta^2 g (W^{-1} b)_0
    corr = delta**2 * np.multiply.outer(g, Wb[0]) if b.ndim > 1 else delta**2 * g * Wb[0]
    sign = -1.0 if part == "R" else 1.0
    denom = 1.0 + delta**2 * w11 if part == "R" else 1.0 - delta**2 * w11
    return 2.0 * (Wb + sign * corr / denom)


class SpectralFactor:
    """Whitening for ``W = scale * C diag(D) C^T`` without forming ``W``.

    With the thin QR factorization ``D^{1/2} C^T = Q R`` one has
    ``W = scale * R^T R`` (``R`` is, up to row signs, the banded Cholesky
    factor) and, for any Fourier-domain vector ``x``,
    ``U^{-T} (C x) = Q^T D^{-1/2} x / sqrt(scale)``.  This avoids the
    cancellation in ``C D C^T`` and the amplification by ``R^{-T}`` that make
    the banded route lose all accuracy when ``cond(W)`` approaches
    ``1/eps`` (Lemma 2's Toeplitz matrix has ``cond ~ (2M/pi)^(2p)``, e.g.
    ``1e36`` for ``p = 10``, ``M = 200``; cf. the thesis' remarks in §2.3.3).
    Columns with ``D_k = 0`` (Lemma 4's ``W_I``) are dropped; the matching
    ``x_k`` must vanish, which holds for imaginary parts at ``k = 0``.
    """

    def __init__(self, D: np.ndarray, p: int, M: int, scale: float = 1.0) -> None:
        from scipy.linalg import qr

        D = np.asarray(D, dtype=float)
        keep = D > 0
        c = binomial_coefficients(p)
        Ct = np.zeros((M + p + 1, M + 1))
        for m in range(M + 1):
            Ct[m : m + p + 1, m] = c
        Ct = Ct[keep]
        sq = np.sqrt(D[keep])
        Q, _ = qr(sq[:, None] * Ct, mode="economic")
        self._Q = Q
        self._keep = keep
        self._w = 1.0 / (sq * np.sqrt(scale))

    def whiten_spectral(self, x: np.ndarray) -> np.ndarray:
        """``Q^T D^{-1/2} x`` for Fourier-domain ``x`` (length ``M + p + 1`` along axis 0)."""
        x = np.asarray(x, dtype=float)[self._keep]
        w = self._w.reshape((-1,) + (1,) * (x.ndim - 1))
        return self._Q.T @ (w * x)


def whiteners(
    D: np.ndarray, p: int, M: int, scale: float = 1.0, *, exact: bool = False, method: str = "auto"
) -> tuple[object, object]:
    """Whitening operators for the real and imaginary parts (Lemma 4).

    ``method="banded"`` returns :class:`BandedSPD` pairs from
    :func:`real_imag_covariances`; ``"spectral"`` returns
    :class:`SpectralFactor` pairs; ``"auto"`` uses the banded Cholesky unless
    it fails or its diagonal shows ``cond(W) > 1e10`` (high ``p`` and ``M``).
    """
    if method not in ("auto", "banded", "spectral"):
        raise MorbenchError(
            f"unknown whitening method {method!r}; use 'auto', 'banded' or 'spectral'."
        )
    D = np.asarray(D, dtype=float)
    if method != "spectral":
        try:
            WR, WI = real_imag_covariances(D, p, M, scale, exact=exact)
        except MorbenchError:
            if method == "banded":
                raise
        else:
            ok = all(np.min(W.cholesky()[-1]) > 1e-5 * np.max(W.cholesky()[-1]) for W in (WR, WI))
            if ok or method == "banded":
                return WR, WI
    if not exact:
        F = SpectralFactor(D, p, M, 0.5 * scale)
        return F, F
    DR, DI = _real_imag_spectra(D)
    return SpectralFactor(DR, p, M, 0.5 * scale), SpectralFactor(DI, p, M, 0.5 * scale)
