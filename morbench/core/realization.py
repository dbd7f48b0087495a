"""Gilbert's diagonal realization check for a transfer-function matrix (Shen 1993, §5.3.5).

For ``H(s) = N(s) / d(s)`` with one common denominator of distinct roots ``lambda_i``
(eq. 5.28)::

    H(s) = D + sum_i R_i / (s - lambda_i),     R_i = N(lambda_i) / d'(lambda_i),

and the minimal realization has order ``n = sum_i rank R_i`` (eq. 5.29).  The numerical rank of
``R_i`` drops every singular value below ``delta_SVD = sigma_max * ||R_i||_inf`` (the thesis'
tolerance; ``sigma_max`` is the precision of the estimated matrix elements, e.g. the largest
Monte Carlo standard deviation of the numerator coefficients).  Each ``R_i`` of rank ``rho_i``
factors as ``C_i B_i`` from its SVD; complex-conjugate pole pairs are turned into real
``2 rho_i`` blocks, so the realization is real.

python-control's ``minreal``/``ss`` (slycot ``td04ad``) give a minimal realization too, but with
a rank decision of their own (a fixed relative tolerance) that cannot take the estimate's
precision; this module is the thesis' rank test, written out.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["GilbertResult", "gilbert_realization"]


@dataclass(frozen=True)
class GilbertResult:
    """What :func:`gilbert_realization` found.

    Attributes
    ----------
    poles : (r,) the distinct roots of the common denominator.
    residues : (r, p, m) complex residue matrices ``R_i``.
    singular_values : (r, min(p, m)) singular values of each ``R_i``.
    tolerances : (r,) ``delta_SVD`` used for each ``R_i``.
    ranks : (r,) numerical ranks ``rho_i``.
    order : ``sum rho_i`` (eq. 5.29), the minimal order.
    realization : the real minimal ``control.StateSpace``.
    """

    poles: np.ndarray
    residues: np.ndarray
    singular_values: np.ndarray
    tolerances: np.ndarray
    ranks: np.ndarray
    order: int
    realization: ct.StateSpace

    @property
    def all_rank_one(self) -> bool:
        return bool(np.all(self.ranks == 1))


def _common_denominator(H: ct.TransferFunction) -> tuple[np.ndarray, np.ndarray]:
    """``(den, N)`` with ``N`` (p, m, n + 1) the numerators over the monic common ``den``."""
    p, m = H.noutputs, H.ninputs
    den0 = np.atleast_1d(np.asarray(H.den[0][0], dtype=float))
    den0 = den0 / den0[0]
    n = den0.size - 1
    N = np.zeros((p, m, n + 1))
    for k in range(p):
        for j in range(m):
            d = np.atleast_1d(np.asarray(H.den[k][j], dtype=float))
            b = np.atleast_1d(np.asarray(H.num[k][j], dtype=float)) / d[0]
            d = d / d[0]
            if d.size != den0.size or not np.allclose(d, den0, rtol=1e-10, atol=1e-12):
                raise MorbenchError(
                    "gilbert_realization needs one common denominator in every entry; the "
                    f"entry ({k + 1}, {j + 1}) differs -- identify with a constrained method "
                    "(Algorithm 6/7) or bring the entries to a common denominator first.")
            if b.size > n + 1:
                raise MorbenchError(f"entry ({k + 1}, {j + 1}) is improper; only proper models "
                                    "have a state-space realization.")
            N[k, j, n + 1 - b.size:] = b
    return den0, N


def _check_distinct(lam: np.ndarray, pole_separation: float) -> None:
    """Refuse roots closer than ``pole_separation`` (relative to their magnitude)."""
    n = lam.size
    for i in range(n):
        for k in range(i + 1, n):
            if abs(lam[i] - lam[k]) <= pole_separation * max(1.0, abs(lam[i])):
                raise MorbenchError(
                    f"the denominator has a repeated pole near {lam[i]:.6g}; Gilbert's diagonal "
                    "realization needs distinct poles (use control.minreal instead).")


def _residues(den: np.ndarray, Np: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """The residue matrices ``R_i = N(lambda_i) / A'(lambda_i)`` of the strictly proper part.

    Returns an ``(n, p, m)`` complex array, one ``p x m`` matrix per pole.
    """
    p, m = Np.shape[:2]
    dd = np.polyder(den)
    R = np.empty((lam.size, p, m), dtype=complex)
    for i, li in enumerate(lam):
        R[i] = np.array([[np.polyval(Np[k, j, 1:], li) for j in range(m)] for k in range(p)])
        R[i] /= np.polyval(dd, li)
    return R


def _diagonal_blocks(lam: np.ndarray, R: np.ndarray, ranks: np.ndarray, p: int,
                     m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C`` of Gilbert's realization: ``rho_i`` states per real pole, ``2 rho_i`` per
    complex pair (in real coordinates), from the SVD ``R_i = C_i B_i``."""
    A_blocks, B_rows, C_cols = [], [], []
    done = np.zeros(lam.size, dtype=bool)
    for i, li in enumerate(lam):
        if done[i] or ranks[i] == 0:
            done[i] = True
            continue
        Uu, s, Vh = np.linalg.svd(R[i])
        rho = ranks[i]
        Ci = Uu[:, :rho] * s[:rho]
        Bi = Vh[:rho]
        if abs(li.imag) <= 1e-12 * max(1.0, abs(li)):
            A_blocks.append(np.eye(rho) * li.real)
            B_rows.append(Bi.real)
            C_cols.append(Ci.real)
            done[i] = True
        else:
            # the conjugate root carries the conjugate residue; z = x1 + j x2 gives
            # x1' = Re(l) x1 - Im(l) x2 + Re(B) u, x2' = Im(l) x1 + Re(l) x2 + Im(B) u,
            # y = 2 (Re(C) x1 - Im(C) x2)
            kc = int(np.argmin(np.abs(lam - np.conj(li)) + done * 1e300))
            done[i] = done[kc] = True
            a, b = li.real, li.imag
            eye = np.eye(rho)
            A_blocks.append(np.block([[a * eye, -b * eye], [b * eye, a * eye]]))
            B_rows.append(np.vstack([Bi.real, Bi.imag]))
            C_cols.append(np.hstack([2 * Ci.real, -2 * Ci.imag]))
    if int(sum(blk.shape[0] for blk in A_blocks)):
        from scipy.linalg import block_diag

        return block_diag(*A_blocks), np.vstack(B_rows), np.hstack(C_cols)
    return np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0))


def gilbert_realization(H: ct.TransferFunction, precision: float | None = None,
                        *, pole_separation: float = 1e-6) -> GilbertResult:
    """Gilbert's realization of a p x m transfer-function matrix with one common denominator.

    Parameters
    ----------
    H : control.TransferFunction
        Every entry over the same denominator (as Algorithms 6 and 7 return).
    precision : float, optional
        ``sigma_max`` of the tolerance ``delta_SVD = sigma_max ||R_i||_inf`` (§5.3.5): the
        precision of the estimated matrix elements.  Default ``1e-8`` (exact data).
    pole_separation : float
        Roots closer than this (relative to their magnitude) are refused as repeated: Gilbert's
        scheme assumes distinct poles.

    Returns
    -------
    GilbertResult

    Raises
    ------
    MorbenchError
        Entries with different denominators, an improper entry, repeated poles, or a negative
        precision.
    """
    if not isinstance(H, ct.TransferFunction):
        raise MorbenchError("gilbert_realization takes a control.TransferFunction; convert with "
                            "control.tf(...).")
    sig = 1e-8 if precision is None else float(precision)
    if not np.isfinite(sig) or sig < 0:
        raise MorbenchError(f"precision must be >= 0, got {precision!r}.")
    den, N = _common_denominator(H)
    p, m = N.shape[:2]
    Dmat = N[:, :, 0].copy()  # direct term (leading coefficients over the monic den)
    Np = N - Dmat[:, :, None] * den[None, None, :]  # strictly proper remainder
    lam = np.roots(den)
    _check_distinct(lam, pole_separation)
    R = _residues(den, Np, lam)
    sv = np.array([np.linalg.svd(Ri, compute_uv=False) for Ri in R])
    tol = np.array([sig * np.max(np.sum(np.abs(Ri), axis=1)) for Ri in R])
    ranks = np.array([int(np.sum(s > t)) for s, t in zip(sv, tol, strict=True)])
    A, B, C = _diagonal_blocks(lam, R, ranks, p, m)
    order = A.shape[0]
    return GilbertResult(poles=lam, residues=R, singular_values=sv, tolerances=tol, ranks=ranks,
                         order=order, realization=ct.ss(A, B, C, Dmat))
