"""Balanced realizations, Gramian factors and Hankel singular values (the shared numerics of
the balancing reducers ``bt``, ``flbt``, ``hankel`` and of the Hankel bound of the scores).

Square-root method throughout (Laub, Heath, Paige and Ward 1987; Tombs and Postlethwaite 1987):
the Cholesky factors ``P = Lc Lc^T``, ``Q = Lo Lo^T`` of the Gramians come from SLICOT SB03OD
(Hammarling's method, never forming P or Q), and the Hankel singular values are the singular
values of ``Lo^T Lc`` -- non-negative and sorted by construction, never NaN, whereas
``sqrt(eig(P Q))`` (``control.hsvd``) takes square roots of slightly negative or complex
rounding-level eigenvalues on ill-conditioned plants (NaN and index-shifted sigmas on
random order-30/40 plants).
"""

from __future__ import annotations

import warnings

import control as ct
import numpy as np
import scipy.linalg as sla
import slycot

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.systems import as_ss, check_plant

__all__ = [
    "balanced_realization", "gramian_factors", "hankel_singular_values", "project",
    "square_root_projection",
]


def gramian_factors(
    a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cholesky factors ``Lc``, ``Lo`` with ``P = Lc Lc^T``, ``Q = Lo Lo^T`` (SLICOT SB03OD).

    ``A P + P A^T + B B^T = 0`` and ``A^T Q + Q A + C^T C = 0``.  Hammarling's method computes
    the factors without forming ``P`` and ``Q``, which keeps the small Hankel singular values
    accurate.  ``A`` must be stable.

    Both factors come from SB03OD's ``trans='N'`` form (``P`` as the observability Gramian of
    the dual ``(A^T, B^T)``): the ``trans='T'`` call (used here before) returned a wrong
    factor on some plants (relative Lyapunov residual 2.7e-4, Hankel singular values off by up
    to 8 %, on ``control.rss(6)`` with ``numpy.random.seed(6001)``; tests/test_balanced.py).
    Each factor's Lyapunov residual is checked; if it is not at rounding level the Gramian is
    recomputed by Bartels-Stewart (SciPy) and factored by ``eigh``, with a MorbenchWarning.
    """
    return _factor(a.T, b.T), _factor(a, c)


def _factor(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``L`` with ``L L^T = X``, ``A^T X + X A + C^T C = 0`` (SB03OD, trans='N': X = U^T U)."""
    n, p = a.shape[0], c.shape[0]
    if p > n:  # more outputs than states (MIMO): only C^T C = R^T R matters, R is n x n
        c = np.linalg.qr(c, mode="r")
        p = n
    cpad = np.zeros((max(p, n), n))  # SB03OD returns U in the same array: at least n x n
    cpad[:p] = c
    try:
        u, scale, _ = slycot.sb03od(n, p, np.array(a, order="F"), np.zeros((n, n)), cpad, "C",
                                    trans="N")
    except (ValueError, ArithmeticError) as e:
        raise MorbenchError(
            f"the Gramians could not be computed (SLICOT SB03OD: {e}); the plant must be "
            "stable with poles not too close to the imaginary axis"
        ) from None
    f = np.triu(u[:n, :n]).T / scale
    x = f @ f.T
    rhs = c.T @ c
    res = np.linalg.norm(a.T @ x + x @ a + rhs)
    ref = 2 * np.linalg.norm(a) * np.linalg.norm(x) + np.linalg.norm(rhs)
    if np.all(np.isfinite(f)) and res <= 1e-9 * max(ref, np.finfo(float).tiny):
        return f
    warnings.warn(
        f"SLICOT SB03OD's Gramian factor has relative Lyapunov residual {res / ref:.2g}; "
        "recomputed by Bartels-Stewart (scipy.linalg.solve_continuous_lyapunov)",
        MorbenchWarning, stacklevel=3,
    )
    x = sla.solve_continuous_lyapunov(a.T, -rhs)
    lam, v = np.linalg.eigh(0.5 * (x + x.T))
    return v * np.sqrt(np.clip(lam, 0.0, None))


def project(
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    t: np.ndarray,
    w: np.ndarray,
    residualize: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Oblique projection ``(W^T A T, W^T B, C T, D)``, or singular perturbation of the rest.

    ``W^T T = I`` is assumed.  For residualization the discarded coordinates are
    ``x = T2 z`` with ``span T2 = null(W^T)`` and dual ``W2`` spanning ``null(T^T)``, which are
    fixed by the projection itself.
    """
    ar, br, cr, dr = w.T @ a @ t, w.T @ b, c @ t, d.copy()
    if not residualize or t.shape[1] == a.shape[0]:
        return ar, br, cr, dr
    t2 = sla.null_space(w.T)
    w2 = sla.null_space(t.T)
    m = w2.T @ t2
    w2 = w2 @ np.linalg.inv(m).T  # now W2^T T2 = I
    a12, a21, a22 = w.T @ a @ t2, w2.T @ a @ t, w2.T @ a @ t2
    b2, c2 = w2.T @ b, c @ t2
    if np.linalg.cond(a22) > 1e12:
        raise MorbenchError(
            "residualization needs the discarded part's A22 to be invertible, and it is singular "
            "here; use truncation (flbt) instead of flbt-matchdc"
        )
    x_a = np.linalg.solve(a22, a21)
    x_b = np.linalg.solve(a22, b2)
    return ar - a12 @ x_a, br - a12 @ x_b, cr - c2 @ x_a, dr - c2 @ x_b


def square_root_projection(
    lc: np.ndarray, lo: np.ndarray, order: int, what: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Square-root balancing projection from Gramian factors: ``(T, W, singular values)``."""
    u, s, vt = np.linalg.svd(lo.T @ lc)
    if s.size < order or s[order - 1] <= max(s.size, lc.shape[0]) * np.finfo(float).eps * s[0]:
        raise MorbenchError(
            f"the {what} have numerical rank below the requested order {order}; "
            "lower the order or widen the band"
        )
    sr = 1.0 / np.sqrt(s[:order])
    t = lc @ vt[:order].T * sr
    w = lo @ u[:, :order] * sr
    return t, w, s


def balanced_realization(sys: ct.StateSpace) -> tuple[ct.StateSpace, np.ndarray]:
    """A minimal balanced realization of a stable system and its Hankel singular values.

    States with Hankel singular value below ``n * eps * sigma_1`` are removed.
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    lc, lo = gramian_factors(a, b, c)
    s = np.linalg.svd(lo.T @ lc, compute_uv=False)
    keep = int(np.sum(s > n * np.finfo(float).eps * s[0])) if s[0] > 0 else 0
    if keep == 0:
        raise MorbenchError("the plant has zero Hankel singular values (a constant gain)")
    t, w, s = square_root_projection(lc, lo, keep, "Gramians")
    ar, br, cr, dr = project(a, b, c, d, t, w, residualize=False)
    return ct.ss(ar, br, cr, dr), s[:keep]


def hankel_singular_values(plant: ct.LTI) -> np.ndarray:
    """The Hankel singular values of a stable plant, largest first (square-root method).

    ``sigma = svd(Lo^T Lc)`` with the SB03OD Cholesky factors of the Gramians: every value is
    a non-negative finite number (zero for uncontrollable or unobservable directions).
    """
    check_plant(plant)
    s = as_ss(plant)
    a, b, c = (np.asarray(m, dtype=float) for m in (s.A, s.B, s.C))
    if a.shape[0] == 0:
        return np.zeros(0)
    lc, lo = gramian_factors(a, b, c)
    hsv = np.linalg.svd(lo.T @ lc, compute_uv=False)
    if not np.all(np.isfinite(hsv)):  # pragma: no cover - SB03OD returned non-finite factors
        raise MorbenchError("the Hankel singular values are not finite: the plant is too ill "
                            "conditioned; balance or rescale it")
    return hsv
