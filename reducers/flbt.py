"""Frequency-limited balanced truncation (Gawronski and Juang 1990).

Ordinary balanced truncation balances the Gramians

.. math:: P = \\frac{1}{2\\pi}\\int_{-\\infty}^{\\infty} (j\\nu I - A)^{-1} B B^T
          (j\\nu I - A)^{-H}\\, d\\nu, \\qquad Q = \\text{(dual, with } C^T C)

Frequency-limited balanced truncation (FL-BT) integrates only over the band
``w1 <= |nu| <= w2`` (both signs, so the Gramians stay real).  Gawronski and Juang show that the
band Gramians have the closed form

.. math:: P_\\Omega = S P + P S^T, \\qquad Q_\\Omega = S^T Q + Q S, \\qquad
          S = S(\\omega_2) - S(\\omega_1),

.. math:: S(\\omega) = \\frac{1}{2\\pi}\\int_{-\\omega}^{\\omega} (j\\nu I - A)^{-1} d\\nu
          = \\frac{j}{2\\pi} \\log\\big((A + j\\omega I)(A - j\\omega I)^{-1}\\big)

(principal matrix logarithm; ``S(0) = 0``, ``S(inf) = I/2``, so the band ``(0, inf)`` gives
back ``P`` and ``Q``).  Because ``S`` is a function of ``A`` it commutes with ``A``, and the same
``P_Omega`` solves ``A X + X A^T + S B B^T + B B^T S^T = 0``.

Numerics, in order:

1. The plant is first brought to an ordinary balanced realization (square-root method on the
   Cholesky factors of P and Q from SLICOT SB03OD, Hammarling's method), so that ``A`` is well
   scaled: the companion form python-control builds from a transfer function (H6 has
   coefficients up to 3e10) is not.  States whose Hankel singular value is below
   ``n * eps * sigma_1`` (uncontrollable or unobservable) are dropped there.
2. ``S(omega)`` is computed as ``Im logm(-A + j omega I) / pi``.  This is the Gawronski-Juang
   logarithm rewritten with ``log(Z W^-1) = log Z - log W`` for the commuting pair
   ``Z = -A - j omega I``, ``W = conj(Z)``: both have their spectrum in the open right half
   plane, so each principal logarithm is far from its branch cut, whereas
   ``(A + j omega I)(A - j omega I)^-1`` has eigenvalues that tend to -1, *on* the cut, as
   ``omega`` grows.  ``tests/test_reducer_flbt.py`` checks the two forms agree and both against
   quadrature of the integral.
3. **Definiteness.** ``P_Omega`` is an integral of positive semidefinite matrices, so it is PSD
   in exact arithmetic (so is ``Q_Omega``); what is *indefinite* is the right-hand side
   ``X = S B B^T + B B^T S^T`` of its Lyapunov equation (rank 2 for SISO, one negative
   eigenvalue in general).  Two consequences, both known from the literature (Gugercin and
   Antoulas 2004): the computed ``S P + P S^T`` can have negative eigenvalues at rounding level
   (narrow bands subtract two nearly equal ``P(omega)``; plants with a huge Hankel-singular-value
   spread), and the FL-balanced reduced model is *not guaranteed stable* (the reduced Lyapunov
   equation has an indefinite right-hand side, so the usual stability proof fails).  Option
   ``gramians``:

   * ``"gj"`` (default): the Gawronski-Juang Gramians themselves, PSD part taken
     (eigen-decomposition, negative eigenvalues set to zero; on H1..H6 the smallest eigenvalue
     is positive, >= 1e-10 of the largest, so this changes nothing there).  Factors
     ``L = U_+ sqrt(Lambda_+)``.  This is the method of the paper; its reduced model can be
     unstable: in the committed results the truncated ``flbt`` model is stable in every
     band of H1..H6, while the residualized ``flbt-matchdc`` one is unstable on H1 high,
     H2 high and the default bands of H4, H5 and H6 (each such row says so in its note).
   * ``"modified"``: Gugercin and Antoulas (2004) (also Benner, Kuerschner and Saak 2016):
     replace ``X = U Lambda U^T`` by ``|X| = U |Lambda| U^T`` and solve
     ``A P~ + P~ A^T + |X| = 0`` (SB03OD, a Cholesky factor directly).  ``P~ >= P_Omega`` in the
     Loewner order; truncation *and* residualization of the balanced ``(P~, Q~)`` are stable
     (the reduced Lyapunov equations keep a PSD right-hand side), at the price of a less
     sharp band selection.

4. Square-root balancing: with ``P_Omega = Lc Lc^T``, ``Q_Omega = Lo Lo^T``, the SVD
   ``Lo^T Lc = U Sigma V^T`` (LAPACK gesdd on an already balanced, well scaled product) gives
   ``T = Lc V_r Sigma_r^-1/2``, ``W = Lo U_r Sigma_r^-1/2``, ``W^T T = I``, and the truncated
   model ``(W^T A T, W^T B, C T, D)``.  Only the ``r`` kept singular values are inverted; the
   order is refused when ``sigma_r`` is at rounding level (the band Gramians have lower rank).
5. ``matchdc`` (class :class:`FrequencyLimitedBTMatchDC`): singular perturbation instead of
   truncation in the same FL-balanced coordinates.  The discarded coordinates are spanned by
   ``null(W^T)`` (uniquely determined by the oblique projection), so residualization needs no
   inverse of the small singular values:
   ``Ar = A11 - A12 A22^-1 A21``, ... with ``D_r = D - C2 A22^-1 B2``; the DC gain is exact.

With ``gramians="gj"`` the plugin returns what the projection gives, stable or not; the harness
scores an unstable model (``hinf_error = inf``).  ``gramians="modified"`` preserves stability.

6. **Sparse plants** (:class:`morbench.plants.SparsePlant`, ``gramians="gj"``, truncation):
   never densified.  The band Gramians are the same integrals computed by quadrature from
   sparse solves, as low-rank factors (:func:`morbench.core.lowrank.lowrank_gramians`; PSD by
   construction, so step 3's PSD part is not needed), and the square-root projection uses only
   n x r matrices (:func:`morbench.core.lowrank.lowrank_truncation`).  On a 200-state heat rod the
   reduced model agrees with the dense path to 1e-11 relative (tests/test_lowrank.py).
   Residualization (``flbt-matchdc``) and ``gramians="modified"`` need the complement of the
   projection or ``S(w)`` (both n x n): they densify, within the plant's memory limit.

Limits tested: band ``(0, inf)`` reproduces ``control.balred(..., method="truncate")`` (and
``"matchdc"``) to rounding; bands ``[1e-9, 1e9]`` to 1e-7 relative.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from morbench.core.balanced import (
    balanced_realization,
    gramian_factors,
    project,
    square_root_projection,
)
from morbench.core.bands import Band, resolve_band
from morbench.core.errors import MorbenchError
from morbench.core.lowrank import lowrank_gramians, lowrank_truncation
from morbench.core.mimo_score import check_mimo_plant, is_mimo
from morbench.core.plants import SparsePlant, as_dense
from morbench.core.plugins import Option, ReducerBase
from morbench.core.reduction_result import ReductionResult
from morbench.core.systems import as_ss, check_order, check_plant, system_order

__all__ = [
    "FrequencyLimitedBT",
    "FrequencyLimitedBTMatchDC",
    "balanced_realization",
    "band_s_matrix",
    "fl_gramians",
    "flbt_reduce",
    "gramian_factors",
]

_GRAMIANS = ("gj", "modified")


def band_s_matrix(a: np.ndarray, w: float) -> np.ndarray:
    """``S(w) = (1/2pi) int_{-w}^{w} (j nu I - A)^-1 d nu`` of a stable ``A`` (real matrix).

    Computed as ``Im logm(-A + j w I) / pi`` (see the module docstring); ``S(0) = 0`` and
    ``S(inf) = I/2`` exactly.
    """
    n = a.shape[0]
    if w == 0.0:
        return np.zeros((n, n))
    if math.isinf(w):
        return 0.5 * np.eye(n)
    lg = sla.logm(-a + 1j * w * np.eye(n))
    return np.asarray(lg, dtype=complex).imag / math.pi


def _check_edges(w1: float, w2: float) -> None:
    if not (w1 >= 0 and w2 > w1) or math.isnan(w1) or math.isnan(w2):
        raise MorbenchError(
            f"flbt needs band edges 0 <= w1 < w2 (rad/s, inf allowed), got {w1}:{w2}"
        )


def _psd_factor(x: np.ndarray) -> tuple[np.ndarray, float]:
    """A factor ``L`` with ``L L^T`` = PSD part of symmetric ``x``; and min eig / max eig."""
    x = 0.5 * (x + x.T)
    lam, u = np.linalg.eigh(x)
    top = max(float(np.abs(lam).max()), np.finfo(float).tiny)
    pos = lam > 0
    return u[:, pos] * np.sqrt(lam[pos]), float(lam.min()) / top


def fl_gramians(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, w1: float, w2: float
) -> tuple[np.ndarray, np.ndarray]:
    """The Gawronski-Juang band Gramians ``(P_Omega, Q_Omega)`` of ``(A, B, C)`` (A stable)."""
    _check_edges(w1, w2)
    lc, lo = gramian_factors(a, b, c)
    s = band_s_matrix(a, w2) - band_s_matrix(a, w1)
    p, q = lc @ lc.T, lo @ lo.T
    pw = s @ p + p @ s.T
    qw = s.T @ q + q @ s
    return 0.5 * (pw + pw.T), 0.5 * (qw + qw.T)


def _fl_factors(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, w1: float, w2: float, gramians: str
) -> tuple[np.ndarray, np.ndarray]:
    """Factors of the band Gramians, treated for indefiniteness as ``gramians`` says."""
    s = band_s_matrix(a, w2) - band_s_matrix(a, w1)
    if gramians == "gj":
        lc, lo = gramian_factors(a, b, c)
        p, q = lc @ lc.T, lo @ lo.T
        fc, _ = _psd_factor(s @ p + p @ s.T)
        fo, _ = _psd_factor(s.T @ q + q @ s)
        return fc, fo
    # "modified": |X| of the Lyapunov right-hand sides, Cholesky factors by SB03OD.
    xb = s @ b @ b.T + b @ b.T @ s.T
    xc = s.T @ c.T @ c + c.T @ c @ s
    bt = _abs_factor(xb)
    ct_ = _abs_factor(xc)
    return gramian_factors(a, bt, ct_.T)


def _abs_factor(x: np.ndarray) -> np.ndarray:
    """``F`` with ``F F^T = |x|`` (eigenvalues made positive), columns for nonzero eigenvalues."""
    x = 0.5 * (x + x.T)
    lam, u = np.linalg.eigh(x)
    keep = np.abs(lam) > x.shape[0] * np.finfo(float).eps * max(np.abs(lam).max(), 1e-300)
    return u[:, keep] * np.sqrt(np.abs(lam[keep]))


def flbt_reduce(
    plant: ct.LTI,
    order: int,
    w1: float,
    w2: float,
    *,
    matchdc: bool = False,
    gramians: str = "gj",
) -> ct.StateSpace:
    """Frequency-limited balanced truncation (or residualization) of a stable plant.

    ``w1 = 0`` and ``w2 = math.inf`` are allowed (ordinary balanced truncation is ``(0, inf)``).
    A p x m plant (dense, stable) is reduced by the same formulas.
    """
    if is_mimo(plant):
        check_mimo_plant(plant)
    else:
        check_plant(plant)
    if gramians not in _GRAMIANS:
        raise MorbenchError(
            f"gramians must be one of {', '.join(_GRAMIANS)}, got {gramians!r}"
        )
    _check_edges(float(w1), float(w2))
    n = system_order(plant)
    if not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    bal, _ = balanced_realization(as_ss(plant))
    a, b, c, d = (np.asarray(m, dtype=float) for m in (bal.A, bal.B, bal.C, bal.D))
    if order > a.shape[0]:
        raise MorbenchError(
            f"the plant is not minimal: it has {a.shape[0]} controllable and observable states, "
            f"fewer than the order {order}; lower the order"
        )
    if order == a.shape[0]:
        return ct.ss(a, b, c, d)
    fc, fo = _fl_factors(a, b, c, float(w1), float(w2), gramians)
    t, w, _ = square_root_projection(fc, fo, order, "band-limited Gramians")
    return ct.ss(*project(a, b, c, d, t, w, residualize=matchdc))


class FrequencyLimitedBT(ReducerBase):
    """Frequency-limited balanced truncation (Gawronski-Juang 1990) in the band passed in.

    Options: ``gramians`` = ``"gj"`` (default; the paper's Gramians, PSD part) or
    ``"modified"`` (Gugercin-Antoulas, stability preserving).  See the module docstring.
    """

    name = "flbt"
    option_spec = {"gramians": Option("str", choices=("gj", "modified"))}
    description = "frequency-limited balanced truncation in the band (Gawronski-Juang 1990)"
    needs = "plant"
    uses_band = True
    #: takes a p x m plant (dense, stable): the band Gramians do not assume one port
    mimo = True
    unstable_reason = (
        "Gawronski-Juang band Gramians do not guarantee a stable reduced model "
        "(use -o gramians=modified for a stability-preserving variant)"
    )
    _matchdc = False

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        gramians = (settings or {}).get("gramians", "gj")
        b = resolve_band(band, None, self.name)
        if isinstance(plant, SparsePlant) and gramians == "gj" and not self._matchdc:
            _check_edges(b.w1, b.w2)
            check_order(plant, order)
            g = lowrank_gramians(plant, b.w1, b.w2)
            model, sigma = lowrank_truncation(plant, order, g)
            return ReductionResult(model, info={
                "method": "low-rank band Gramians by quadrature (morbench.lowrank)",
                "quadrature_nodes": g.nodes, "band_hsv": [float(x) for x in sigma[:order + 1]]})
        why = self.name + (" residualization" if self._matchdc else " with gramians=modified")
        plant = as_dense(plant, why)  # densified within the plant's memory limit
        return flbt_reduce(plant, order, b.w1, b.w2, matchdc=self._matchdc, gramians=gramians)


class FrequencyLimitedBTMatchDC(FrequencyLimitedBT):
    """Frequency-limited balanced residualization: FL-balanced coordinates, DC gain matched."""

    name = "flbt-matchdc"
    description = "frequency-limited balanced residualization, DC gain matched (Gawronski-Juang)"
    _matchdc = True
