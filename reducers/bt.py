"""Balanced truncation and balanced residualization (Moore 1981; Shen's "B-R" rows).

Thin plugins over python-control's :func:`control.balred`, which calls SLICOT: AB09AD
(square-root balanced truncation) and AB09ND (singular-perturbation balanced approximation,
i.e. balanced residualization, MATLAB's ``modred(..., 'MatchDC')``, which is what the thesis'
``MODRED`` printed).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import control as ct
import numpy as np

from morbench.core.balanced import hankel_singular_values
from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import check_mimo_plant, hankel_singular_values_mimo, is_mimo
from morbench.core.plants import is_large
from morbench.core.plugins import Option, ReducerBase
from morbench.core.reduction_result import ReductionResult
from morbench.core.systems import as_ss, check_order, check_plant, is_stable, poles
from morbench.reduction.pymor_bridge import (
    PYMOR_AVAILABLE,
    pymor_attr,
    pymor_model,
    pymor_warnings,
    to_statespace,
)


def _balred(plant: ct.LTI, order: int, method: str, allow_unstable: bool) -> ct.StateSpace:
    check_plant(plant, need_stable=False)
    if not is_stable(plant) and not allow_unstable:
        p = poles(plant)
        raise MorbenchError(
            f"the plant has {int((p.real >= 0).sum())} unstable pole(s); balanced reduction "
            "needs a stable plant. Pass allow_unstable=True to keep the unstable part exactly "
            "and reduce the stable part (SLICOT's stable/unstable split)"
        )
    order = check_order(plant, order)
    sys = as_ss(plant)
    try:
        red = ct.balred(sys, order, method=method)
    except ValueError as e:  # SLICOT refuses, e.g. a non-minimal order request
        raise MorbenchError(f"balanced reduction to order {order} failed: {e}") from None
    if red.nstates != order:
        raise MorbenchError(
            f"balanced reduction returned {red.nstates} states instead of {order}: "
            "the plant's Hankel singular values vanish beyond that order (non-minimal plant)"
        )
    return red


def _reduce_mimo(plant: ct.LTI, order: int, method: str) -> ReductionResult:
    """A p x m plant: the same SLICOT routines (AB09AD / AB09ND take any p, m), stable plants
    only, with the Hankel bounds of its MIMO Hankel singular values."""
    sys = check_mimo_plant(plant)
    n = sys.nstates
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(f"order must be between 1 and {n - 1} for this {n}-state plant, "
                            f"got {order!r}")
    try:
        red = ct.balred(sys, int(order), method=method)
    except ValueError as e:
        raise MorbenchError(f"balanced reduction to order {order} failed: {e}") from None
    if red.nstates != order:
        raise MorbenchError(f"balanced reduction returned {red.nstates} states instead of "
                            f"{order}: the Hankel singular values vanish beyond that order")
    hsv = hankel_singular_values_mimo(sys)
    return ReductionResult(red, bounds={"hinf_lower": float(hsv[order]),
                                        "hinf_upper": float(2 * np.sum(hsv[order:]))})


def _low_rank_bt(plant: Any, order: int) -> ReductionResult:
    """Balanced truncation of a sparse plant by pyMOR (low-rank ADI factors of the Gramians,
    never a dense n x n matrix), with pyMOR's error bounds."""
    with pymor_warnings("bt"):  # ADI non-convergence becomes a MorbenchWarning on the row
        bt = pymor_attr("reductors.bt", "BTReductor", "bt")(pymor_model(plant, "bt"))
        try:
            rom = bt.reduce(int(order))
        except ValueError as e:  # e.g. Gramian factors of rank < r when ADI stops early
            raise MorbenchError(f"pyMOR's low-rank BT failed: {e}; lower the order") from None
        upper = np.asarray(bt.error_bounds(), dtype=float).reshape(-1)
    red = to_statespace(rom)
    red = ct.ss(red.A, red.B, red.C, np.array([[plant.D]]))
    bounds = {"hinf_upper": float(upper[order - 1])} if upper.size >= order else {}
    return ReductionResult(red, bounds=bounds,
                           info={"method": "pyMOR BTReductor (low-rank ADI Gramian factors)"})


class _Balanced(ReducerBase):
    """Shared by truncation and residualization: one option, one call into SLICOT."""

    needs = "plant"
    option_spec = {"allow_unstable": Option("bool", help="reduce the stable part only")}
    #: takes a p x m plant (a dense python-control system; stable)
    mimo: ClassVar[bool] = True
    _method: ClassVar[str] = "truncate"

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        allow_unstable = bool((settings or {}).get("allow_unstable", False))
        if is_mimo(plant):
            if allow_unstable:
                raise MorbenchError(f"{self.name}: allow_unstable is for SISO plants; a MIMO "
                                    "plant must be stable")
            return _reduce_mimo(plant, order, self._method)
        if is_large(plant):
            if self._method == "truncate" and PYMOR_AVAILABLE:
                return _low_rank_bt(plant, order)
            why = (f"{self.name} (dense SLICOT; "
                   + ("pyMOR's low-rank BT truncates only)" if PYMOR_AVAILABLE else
                      "install morbench[peers] for pyMOR's low-rank BT)"))
            plant = plant.to_statespace(why=why)
        red = _balred(plant, order, self._method, allow_unstable)
        if not is_stable(plant):
            return ReductionResult(red)
        hsv = hankel_singular_values(plant)  # sigma_{r+1} <= ||G - Gr||_inf <= 2 sum_{k>r}
        return ReductionResult(red, bounds={"hinf_lower": float(hsv[order]),
                                            "hinf_upper": float(2 * np.sum(hsv[order:]))})


class BalancedTruncation(_Balanced):
    """Square-root balanced truncation: keeps the ``order`` largest Hankel singular values.

    Error bound: ``sigma_{r+1} <= ||G - Gr||_inf <= 2 * sum_{k>r} sigma_k``.
    """

    name = "bt"
    description = "balanced truncation (SLICOT AB09AD via python-control balred)"
    _method = "truncate"


class BalancedResidualization(_Balanced):
    """Balanced residualization (singular perturbation): matches the DC gain exactly.

    The thesis' B-R models are this method: MATLAB ``modred`` defaults to ``'MatchDC'``.
    Same error bound as truncation; exact at s = 0 instead of s = inf.
    """

    name = "bt-matchdc"
    description = "balanced residualization, DC gain matched (SLICOT AB09ND; MATLAB modred MatchDC)"
    _method = "matchdc"
