"""Optimal Hankel-norm approximation (Glover 1984), with the D-term of the sum-of-tail bound.

SLICOT's AB09CD is not wrapped by slycot 0.7, so this is Glover's all-pass dilation written out
(Glover 1984, Thm 6.3 and §9; Zhou, Doyle and Glover, *Robust and Optimal Control*, 1996,
Thm 8.6 and Cor. 8.8):

1. Balanced realization ``(A, B, C, D)`` of ``G`` with Hankel singular values
   ``sigma_1 >= ... >= sigma_n`` (square-root method on SLICOT SB03OD Cholesky factors; the
   uncontrollable/unobservable part, sigma below ``n * eps * sigma_1``, is removed).
2. ``sigma = sigma_{r+1}`` with multiplicity ``m`` (``sigma_{r+1} = ... = sigma_{r+m}``, equal to
   ``repeat_rtol`` relative).  Reorder the states so that ``Sigma = diag(Sigma_1, sigma I_m)``
   and partition ``A, B, C`` conformally.  A repeated ``sigma_{r+1}`` is handled: the balanced
   equations give ``B_2 B_2^T = C_2^T C_2``, so a unitary ``U`` with ``B_2 = -C_2^T U`` exists
   (``U = -pinv(C_2^T) B_2``; ``+-1`` for SISO).  An order that *splits* a repeated value
   (``sigma_r = sigma_{r+1}``) is refused: the optimal approximant then has a lower degree, and
   the message names the orders that work.
3. With ``Gamma = Sigma_1^2 - sigma^2 I``::

       A^ = Gamma^-1 (sigma^2 A11^T + Sigma_1 A11 Sigma_1 - sigma C1^T U B1^T)
       B^ = Gamma^-1 (Sigma_1 B1 + sigma C1^T U)
       C^ = C1 Sigma_1 + sigma U B1^T
       D^ = D - sigma U

   ``G - G^`` is all-pass with gain ``sigma`` and ``A^`` has exactly ``r`` stable eigenvalues
   and ``n - r - m`` anti-stable ones.
4. Stable/anti-stable split ``G^ = G^_s + F`` (ordered real Schur form and a Sylvester
   equation).  ``G^_s`` (order ``r``) is an optimal Hankel-norm approximation:
   ``||G - G^_s||_H = sigma_{r+1}``, the least possible for any order-``r`` model.
5. D-term (Glover §9): ``F(-s)`` is stable with Hankel singular values
   ``sigma_{r+m+1}, ..., sigma_n``; approximating it recursively (drop its smallest value, repeat
   down to order 0, each step an all-pass dilation of the same kind) leaves a constant ``D_0``
   with ``||F - D_0||_inf <= sum`` of its distinct Hankel singular values.  The returned model is
   ``G_r = G^_s + D_0``; it has the same Hankel-norm error and

   ``sigma_{r+1} <= ||G - G_r||_inf <= sigma_{r+1} + sum_{k > r+m} sigma_k <= sum_{k > r} sigma_k``

   (half the balanced-truncation bound).  ``feedthrough="none"`` returns ``G^_s`` alone.

Tests (``tests/test_reducer_hankel.py``) check on H1..H6 the all-pass property of ``G - G^``,
the Hankel-norm error ``= sigma_{r+1}``, both H-inf bounds, and a plant with a repeated value.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from morbench.core.balanced import balanced_realization
from morbench.core.bands import Band
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.mimo_score import check_mimo_plant, is_mimo
from morbench.core.plants import as_dense
from morbench.core.plugins import Option, ReducerBase
from morbench.core.reduction_result import ReductionResult
from morbench.core.score import hinf_error
from morbench.core.systems import as_ss, check_plant, system_order

__all__ = ["HankelNormApproximation", "allpass_dilation", "hankel_reduce"]

_FEEDTHROUGH = ("glover", "none")


def _groups(hsv: np.ndarray, rtol: float) -> list[list[int]]:
    """Indices of equal (to ``rtol`` relative) Hankel singular values, in decreasing order."""
    groups: list[list[int]] = []
    for i, s in enumerate(hsv):
        if groups and abs(hsv[groups[-1][0]] - s) <= rtol * hsv[groups[-1][0]]:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def allpass_dilation(
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    hsv: np.ndarray,
    order: int,
    rtol: float = 1e-8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Glover's ``(A^, B^, C^, D^)`` for a *balanced* ``(A, B, C, D)`` and order ``order``.

    Returns the dilation and the multiplicity ``m`` of ``sigma_{order+1}``.
    """
    n = a.shape[0]
    groups = _groups(hsv, rtol)
    starts = [g[0] for g in groups]
    if order not in starts and order < n:
        g = next(g for g in groups if order in g)
        lo, hi = g[0], g[-1] + 1
        raise MorbenchError(
            f"order {order} splits a repeated Hankel singular value (sigma_{lo + 1} = ... = "
            f"sigma_{hi} = {hsv[lo]:.6g}); the optimal approximant then has degree {lo}: ask for "
            f"order {lo or hi} or {hi}"
        )
    grp = next(g for g in groups if g[0] == order)
    m = len(grp)
    sigma = float(np.mean(hsv[grp]))
    keep = [i for i in range(n) if i not in grp]
    s1 = hsv[keep]
    a11 = a[np.ix_(keep, keep)]
    b1, b2 = b[keep], b[grp]
    c1, c2 = c[:, keep], c[:, grp]
    u = -np.linalg.pinv(c2.T) @ b2
    gam = s1**2 - sigma**2
    ah = (sigma**2 * a11.T + s1[:, None] * a11 * s1[None, :] - sigma * c1.T @ u @ b1.T)
    ah = ah / gam[:, None]
    bh = (s1[:, None] * b1 + sigma * c1.T @ u) / gam[:, None]
    ch = c1 * s1[None, :] + sigma * u @ b1.T
    dh = d - sigma * u
    return ah, bh, ch, dh, m


def _stable_split(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, n_stable: int
) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """``(A, B, C) = stable part + anti-stable part`` (ordered Schur form, Sylvester equation)."""
    n = a.shape[0]
    if n == 0:
        e = np.zeros((0, 0))
        return (e, b[:0], c[:, :0]), (e, b[:0], c[:, :0])
    t, z, sdim = sla.schur(a, output="real", sort="lhp")
    if sdim != n_stable:
        raise MorbenchError(
            f"the all-pass dilation has {sdim} stable poles instead of {n_stable}: the Hankel "
            "singular values are too close for double precision; try a different order"
        )
    k = n_stable
    t11, t12, t22 = t[:k, :k], t[:k, k:], t[k:, k:]
    x = sla.solve_sylvester(t11, -t22, -t12)  # T11 X - X T22 = -T12
    bz, cz = z.T @ b, c @ z
    b_s = bz[:k] - x @ bz[k:]
    c_u = cz[:, :k] @ x + cz[:, k:]
    return (t11, b_s, cz[:, :k]), (t22, bz[k:], c_u)


def _glover_d0(a: np.ndarray, b: np.ndarray, c: np.ndarray, rtol: float) -> np.ndarray:
    """Glover's constant ``D0`` for a stable strictly proper ``(A, B, C)``.

    Successive optimal Hankel-norm approximations, each dropping the smallest (group of)
    Hankel singular value(s), down to order 0; ``||G - D0||_inf <= sum`` of the distinct values.
    """
    d = np.zeros((c.shape[0], b.shape[1]))
    if a.shape[0] == 0:
        return d
    sys, hsv = balanced_realization(ct.ss(a, b, c, d))
    a, b, c, d = (np.asarray(mat, dtype=float) for mat in (sys.A, sys.B, sys.C, sys.D))
    while a.shape[0] > 0:
        last = _groups(hsv, rtol)[-1]
        r = last[0]
        ah, bh, ch, dh, _ = allpass_dilation(a, b, c, d, hsv, r, rtol)
        # all of A^ is stable now (no anti-stable part); rebalance to keep the recursion exact
        d = dh
        if r == 0:
            break
        sys, hsv = balanced_realization(ct.ss(ah, bh, ch, np.zeros_like(dh)))
        a, b, c = (np.asarray(mat, dtype=float) for mat in (sys.A, sys.B, sys.C))
    return d


def hankel_reduce(
    plant: ct.LTI,
    order: int,
    *,
    feedthrough: str = "glover",
    repeat_rtol: float = 1e-8,
    full_output: bool = False,
) -> Any:
    """Optimal Hankel-norm approximation of order ``order`` (see the module docstring).

    With ``full_output=True`` returns ``(model, info)`` where ``info`` has the Hankel singular
    values ``hsv``, ``multiplicity`` of sigma_{r+1}, the dilation ``dilation`` (a StateSpace
    ``G^`` with ``G - G^`` all-pass) and ``d0``.  A MIMO plant must be square (p = m: the
    unitary ``U`` of step 2 is p x m) and stable.
    """
    if is_mimo(plant):
        check_mimo_plant(plant)
        if plant.ninputs != plant.noutputs:
            raise MorbenchError(f"hankel takes square MIMO plants (p = m); this one is "
                                f"{plant.noutputs} x {plant.ninputs}")
    else:
        check_plant(plant)
    if feedthrough not in _FEEDTHROUGH:
        raise MorbenchError(
            f"feedthrough must be one of {', '.join(_FEEDTHROUGH)}, got {feedthrough!r}"
        )
    if not (isinstance(repeat_rtol, float | int) and 0 <= repeat_rtol < 1):
        raise MorbenchError(f"repeat_rtol must be a number in [0, 1), got {repeat_rtol!r}")
    n = system_order(plant)
    if not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    bal, hsv = balanced_realization(as_ss(plant))
    a, b, c, d = (np.asarray(m, dtype=float) for m in (bal.A, bal.B, bal.C, bal.D))
    nmin = a.shape[0]
    if order >= nmin:
        raise MorbenchError(
            f"the plant has only {nmin} controllable and observable states; ask for an order "
            f"below {nmin}"
        )
    ah, bh, ch, dh, m = allpass_dilation(a, b, c, d, hsv, order, float(repeat_rtol))
    (a_s, b_s, c_s), (a_u, b_u, c_u) = _stable_split(ah, bh, ch, order)
    d0 = np.zeros_like(dh)
    if feedthrough == "glover" and a_u.shape[0] > 0:
        # F(s) = C_u (sI - A_u)^-1 B_u; F(-s) = C_u (sI + A_u)^-1 (-B_u) is stable.
        d0 = _glover_d0(-a_u, -b_u, c_u, float(repeat_rtol))
    model = ct.ss(a_s, b_s, c_s, dh + d0)
    if not full_output:
        return model
    info = {
        "hsv": hsv,
        "multiplicity": m,
        "dilation": ct.ss(ah, bh, ch, dh),
        "d0": d0,
    }
    return model, info


class HankelNormApproximation(ReducerBase):
    """Optimal Hankel-norm approximation (Glover 1984) with the sum-of-tail D-term.

    ``||G - Gr||_H = sigma_{r+1}`` and
    ``sigma_{r+1} <= ||G - Gr||_inf <= sigma_{r+1} + ... + sigma_n``.
    Options: ``feedthrough`` (``"glover"`` default, or ``"none"``), ``repeat_rtol``.
    """

    name = "hankel"
    option_spec = {
        "feedthrough": Option("str", choices=("glover", "none")),
        "repeat_rtol": Option("float", lo=0, lo_strict=True),
    }
    description = "optimal Hankel-norm approximation (Glover 1984 all-pass dilation, D-term)"
    needs = "plant"
    #: takes a square p x p plant (dense, stable)
    mimo = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        plant = as_dense(plant, self.name)  # a sparse plant is densified within the limit
        s = settings or {}
        feedthrough = s.get("feedthrough", "glover")
        repeat_rtol = float(s.get("repeat_rtol", 1e-8))
        model, info = hankel_reduce(plant, order, feedthrough=feedthrough,
                                    repeat_rtol=repeat_rtol, full_output=True)
        return checked_against_bound(plant, order, model, info["hsv"], info["multiplicity"],
                                     feedthrough)


def checked_against_bound(plant: ct.LTI, order: int, model: ct.StateSpace, hsv: np.ndarray,
                          multiplicity: int, feedthrough: str) -> ReductionResult:
    """The model with its guaranteed H-inf bounds, checked; balanced truncation if it fails.

    Lower bound ``sigma_{r+1}`` (no order-r model does better), upper bound
    ``sigma_{r+1} + sum_{k > r+m} sigma_k`` with Glover's D-term (module docstring, step 5).
    A computed error above the upper bound (by more than 1e-6 relative) or below the lower one
    means the all-pass dilation lost accuracy (n = 40, r = 8 gave 61.8 against a
    bound of 14.7): then the balanced truncation of the plant is returned (its own bound
    ``2 sum_{k>r} sigma_k``) with a :class:`MorbenchWarning` saying so.
    """
    lower = float(hsv[order])
    upper = float(hsv[order] + np.sum(hsv[order + multiplicity:])) \
        if feedthrough == "glover" else math.inf
    err = hinf_error(plant, model)
    bounds = {"hinf_lower": lower, "hinf_upper": upper}
    if lower * (1 - 1e-6) <= err <= upper * (1 + 1e-6):
        return ReductionResult(model, bounds=bounds, info=_info(model, err, bounds, False))
    warnings.warn(
        f"hankel: the H-inf error {err:.6g} of the order-{order} Hankel-norm approximation is "
        f"outside its guaranteed bounds [{lower:.6g}, {upper:.6g}] (the all-pass dilation lost "
        "accuracy on this plant); returned balanced truncation instead",
        MorbenchWarning, stacklevel=2,
    )
    bt = ct.balred(as_ss(plant), order, method="truncate")
    bounds = {"hinf_lower": lower, "hinf_upper": float(2 * np.sum(hsv[order:]))}
    return ReductionResult(bt, bounds=bounds,
                           info=_info(bt, hinf_error(plant, bt), bounds, True))


def _info(model: ct.LTI, err: float, bounds: dict[str, float], fell_back: bool
          ) -> dict[str, Any]:
    info = {"hinf_error": err, **bounds}
    if fell_back:
        info["fallback"] = "balanced truncation (bound check failed)"
    return info
